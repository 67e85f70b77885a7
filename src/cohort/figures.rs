//! A cohort's figures: box plots of per-subject values by condition (the six-bar paper's Fig. 8),
//! and a series' mean ± SD over subjects across a cycle (its Fig. 5).

use super::report::{self, mean_sd, median};
use super::Plan;
use crate::error::Result;
use crate::plot::{bounds, write_png};
use crate::study::RunResult;
use plotters::prelude::*;
use std::path::Path;

const PALETTE: [RGBColor; 4] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
];

/// Writes the cohort's PNGs into `out`; returns how many.
pub fn write(
    plan: &Plan,
    results: &[RunResult],
    beside: Option<&crate::robots::RunOutput>,
    out: &Path,
) -> Result<usize> {
    let keys = if plan.cohort.plots.is_empty() {
        report::varying(plan, results)
    } else {
        plan.cohort.plots.clone()
    };
    let mut n = 0;
    for k in &keys {
        let groups = report::by_condition(plan, results, k);
        if groups.iter().all(|(_, v)| v.is_empty()) {
            continue;
        }
        let file = out.join(format!("box_{}.png", k.replace(['/', '.'], "_")));
        box_plot(&file, k, &groups, plan.subjects.len())?;
        n += 1;
    }
    if let Some(c) = &plan.cohort.curve {
        let name = c
            .beside
            .as_deref()
            .and_then(|f| Path::new(f).file_stem())
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let curves = report::curves(plan, results, beside.map(|o| (name.as_str(), o)));
        curve_plot(&out.join("curve.png"), c, &curves)?;
        n += 1;
    }
    Ok(n)
}

/// Box plots (median, quartiles, whiskers to the extremes, every subject a dot) of `groups`.
fn box_plot(path: &Path, key: &str, groups: &[(String, Vec<f64>)], subjects: usize) -> Result<()> {
    let label = crate::metrics::label(key);
    let (y0, y1) = bounds(groups.iter().flat_map(|(_, v)| v.iter().copied()));
    write_png(path, (700, 500), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let n = groups.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{label}: {subjects} subjects"), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..n - 0.5, y0..y1)
            .map_err(|e| e.to_string())?;
        let names: Vec<String> = groups
            .iter()
            .map(|(c, _)| {
                if c.is_empty() {
                    "all".into()
                } else {
                    c.clone()
                }
            })
            .collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups.len())
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                    names[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .y_desc(label.as_str())
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (_, v)) in groups.iter().enumerate() {
            if v.is_empty() {
                continue;
            }
            let color = PALETTE[i % PALETTE.len()];
            let mut s = v.clone();
            s.sort_by(f64::total_cmp);
            let q = |f: f64| s[((s.len() - 1) as f64 * f).round() as usize];
            let (lo, q1, med, q3, hi) = (s[0], q(0.25), median(&s), q(0.75), s[s.len() - 1]);
            let x = i as f64;
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.25, q1), (x + 0.25, q3)],
                    color.mix(0.3).filled(),
                )])
                .map_err(|e| e.to_string())?;
            for (a, b) in [
                ((x - 0.25, med), (x + 0.25, med)),
                ((x, q3), (x, hi)),
                ((x, lo), (x, q1)),
            ] {
                chart
                    .draw_series(LineSeries::new([a, b], color.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            }
            chart
                .draw_series(v.iter().enumerate().map(|(k, &y)| {
                    let jitter = 0.12 * (((k * 7919) % 11) as f64 / 10.0 - 0.5);
                    Circle::new((x + jitter, y), 3, BLACK.filled())
                }))
                .map_err(|e| e.to_string())?;
            let (m, sd) = mean_sd(v);
            chart
                .draw_series([Text::new(
                    format!("{} ± {}", crate::metrics::fmt(m), crate::metrics::fmt(sd)),
                    (x + 0.27, med),
                    ("sans-serif", 13),
                )])
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())
    })
}

/// Each condition's mean curve over a cycle with a ± SD band.
fn curve_plot(path: &Path, c: &super::CurveSection, curves: &[report::Curve]) -> Result<()> {
    let (y0, y1) = bounds(curves.iter().flat_map(|(_, _, m, s)| {
        m.iter()
            .zip(s)
            .flat_map(|(m, s)| [m - s, m + s])
            .filter(|v| v.is_finite())
            .collect::<Vec<_>>()
    }));
    let title = format!(
        "{}: mean ± SD over subjects across a cycle of {}",
        crate::metrics::label(&c.y),
        crate::metrics::label(&c.x)
    );
    write_png(path, (800, 500), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title.as_str(), ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..c.period, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(crate::metrics::label(&c.x))
            .y_desc(crate::metrics::label(&c.y))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        let w = c.period / c.bins as f64;
        for (i, (name, x, m, s)) in curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64, f64)> = x
                .iter()
                .zip(m.iter().zip(s))
                .filter(|(_, (m, s))| m.is_finite() && s.is_finite())
                .map(|(x, (m, s))| (x + 0.5 * w, *m, *s))
                .collect();
            let band: Vec<(f64, f64)> = pts
                .iter()
                .map(|p| (p.0, p.1 + p.2))
                .chain(pts.iter().rev().map(|p| (p.0, p.1 - p.2)))
                .collect();
            chart
                .draw_series([Polygon::new(band, color.mix(0.2).filled())])
                .map_err(|e| e.to_string())?;
            let label = if name.is_empty() {
                "mean"
            } else {
                name.as_str()
            };
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })
}
