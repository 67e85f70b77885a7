//! ROMRES, the cable-driven rehabilitation robot of Oyman, Korkut, Yılmaz, Bayraktaroglu and
//! Arslan, *Design and control of a cable-driven rehabilitation robot for upper and lower
//! limbs* (Robotica, 2021): a 1-DOF limb moved by two cables on motorised pulleys that
//! elevators carry up and down so that the cables stay perpendicular to the limb.
//!
//! - [`geometry`]: the paper's kinematics (Eqs. 1–3, 21, 25–26) and where its printed forms
//!   disagree with the geometry;
//! - [`identify`]: Z, the elevators' zero and the pulley radii, identified from Table B.1;
//! - [`controller`]: the 10-state machine, the pulley impedance controller, the cable-tension PD,
//!   the elevator PD, the limb force calculator and the disturbance observer, behind the
//!   controller port;
//! - [`config`]: the scenario files' sections; [`setup`], [`run`]: the scenario checked (a
//!   `[limb]`'s limb written from its subject and its towers placed: [`setup::limb`],
//!   [`setup::placement`]), and the plant on the shared loop;
//! - [`safety`]: its faults and supervisor (the brakes on pulleys and elevators);
//! - [`metrics`], [`recording`], [`validate`].
//!
//! Most loops here run over the two sides (pulley, cable, elevator, load cell `i`) and index
//! several parallel arrays by side, hence the allowance below.

#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod controller;
pub mod geometry;
pub mod identify;
pub mod metrics;
pub mod recording;
pub mod run;
pub mod safety;
pub mod setup;
pub mod validate;

pub use config::NAME;
pub use setup::Setup;

use crate::error::Result;
use crate::robots::{Prepared, RunOutput};
use crate::trace::TraceSink;

/// ROMRES in the robot registry.
pub static ROBOT: crate::robots::Entry = crate::robots::Entry {
    name: NAME,
    prepare: |s| Ok(Box::new(Setup::new(s)?)),
    validator: Some(validate::run),
    forget_kept: || {},
};

impl Prepared for Setup {
    fn common(&self) -> crate::robots::Common<'_> {
        let f = &self.file;
        crate::robots::Common::with_fmu(f.record.enabled, &f.reference, &self.model, &self.schedule)
    }

    fn own_metric_names(&self) -> Vec<String> {
        metrics::names(&self.file, self.patient.is_some())
    }

    fn safety(&self) -> Option<&crate::safety::Plan> {
        self.safety.as_ref()
    }

    fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        Setup::run(self, keep_trace, sink)
    }

    fn has_table(&self) -> bool {
        true
    }

    fn table(&self, output: &RunOutput) -> Option<String> {
        Some(self.appendix_b_table(&output.trace))
    }
}

impl Setup {
    /// The run sampled like the paper's Appendix B tables, every `[metrics] table_period_s`:
    /// time, Θ, Ψ₁, Ψ₂, T₁, T₂, F_p (the estimate), F_aa, F_sa (signed by the direction), H₁, H₂;
    /// or, with `[metrics] compare_table`, that table's rows beside the run's at its times
    /// ([`metrics::timed_table`]).
    pub fn appendix_b_table(&self, trace: &crate::trace::Trace) -> String {
        if let Some(t) = self.file.metrics.compare_table {
            return metrics::timed_table(t, trace);
        }
        // (series, decimals): Table B.1's precision, one digit more.
        let columns = [
            ("limb_actual_deg", 2),
            ("pulley1_actual_rad", 2),
            ("pulley2_actual_rad", 2),
            ("motor1_nm", 3),
            ("motor2_nm", 3),
            ("patient_estimated_n", 2),
            ("F_aa_n", 0),
            ("F_sa_n", 0),
            ("elevator1_actual_mm", 1),
            ("elevator2_actual_mm", 1),
        ];
        let series: Vec<Option<&Vec<f64>>> = columns
            .iter()
            .map(|(name, _)| {
                trace
                    .series
                    .iter()
                    .find(|s| s.csv_name == *name)
                    .map(|s| &s.values)
            })
            .collect();
        let mut out = String::from(
            "time_s,theta_deg,psi1_rad,psi2_rad,t1_nm,t2_nm,fp_n,faa_n,fsa_n,h1_mm,h2_mm\n",
        );
        let period = self.file.metrics.table_period_s;
        let mut next = 0.0;
        for (k, &t) in trace.time_s.iter().enumerate() {
            if t + 1e-9 < next {
                continue;
            }
            next += period;
            out.push_str(&format!("{t:.2}"));
            for (s, (_, decimals)) in series.iter().zip(&columns) {
                // Empty while the force calculator calibrates (its estimate is not yet).
                match s.and_then(|v| v.get(k)).copied().filter(|v| v.is_finite()) {
                    Some(v) => {
                        let text = format!("{v:.decimals$}", decimals = *decimals);
                        // A value that rounds to zero prints without a sign ("0.0", not "-0.0").
                        let text = match text.strip_prefix('-') {
                            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest,
                            _ => &text,
                        };
                        out.push(',');
                        out.push_str(text);
                    }
                    None => out.push(','),
                }
            }
            out.push('\n');
        }
        out
    }
}
