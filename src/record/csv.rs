//! CSV writer: one row per trace sample, `t_s`, `step`, then every series by its CSV name.

use super::AtomicFile;
use crate::error::Result;
use crate::trace::Trace;
use std::fmt::Write as _;
use std::path::Path;

/// Renders the trace's series as CSV text.
pub fn to_csv(trace: &Trace) -> String {
    let mut out = String::from("t_s,step");
    for s in &trace.series {
        out.push(',');
        out.push_str(&s.csv_name);
    }
    out.push('\n');
    for i in 0..trace.len() {
        let _ = write!(out, "{},{}", trace.time_s[i], trace.step[i]);
        for s in &trace.series {
            let _ = write!(out, ",{}", s.values[i]);
        }
        out.push('\n');
    }
    out
}

/// Writes the trace's series to `path` atomically; `incomplete` (why the run stopped early)
/// becomes a last line `# INCOMPLETE: ...`.
pub fn write_csv(trace: &Trace, incomplete: Option<&str>, path: &Path) -> Result<()> {
    let mut text = to_csv(trace);
    if let Some(why) = incomplete {
        text.push_str(&format!("# INCOMPLETE: {why}\n"));
    }
    AtomicFile::new(path)?.write_all(text.as_bytes())
}
