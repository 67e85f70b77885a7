//! PNG plots of sweeps and of training curves (plotters, bitmap backend). Text is drawn with DejaVu Sans, shipped in
//! `assets/` (see `assets/DejaVuSans.LICENSE`), so that plots need no system fonts.

use crate::error::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// A plot's drawing area: plotters draws into an RGB buffer of ours, which [`write_png`] encodes.
pub type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws a picture of `(width, height)` pixels with `draw` and writes it to `path` as a PNG,
/// atomically (`<stem>.partial.png` beside it, then renamed). plotters only draws: the PNG is
/// encoded here with the `png` crate that Rerun's `image` already builds, instead of plotters'
/// `bitmap_encoder`, which would build a second, older `image` and `png`.
pub fn write_png(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(Root<'_>) -> std::result::Result<(), String>,
) -> Result<()> {
    register_font();
    let parent = path.parent().unwrap_or(Path::new("."));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "plot".into());
    let partial = parent.join(format!("{stem}.partial.png"));
    let mut rgb = vec![0u8; width as usize * height as usize * 3];
    let result = draw(BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area())
        .and_then(|_| encode_png((width, height), &rgb))
        .and_then(|bytes| std::fs::write(&partial, bytes).map_err(|e| e.to_string()))
        .and_then(|_| std::fs::rename(&partial, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result.map_err(|message| Error::Write {
        path: path.to_path_buf(),
        message,
    })
}

/// An 8-bit RGB picture, row by row from the top, as a PNG file's bytes.
fn encode_png((width, height): (u32, u32), rgb: &[u8]) -> std::result::Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// The paper's figure as a dashed horizontal line across `x`, with its legend entry.
fn reference_line<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    x: (f64, f64),
    r: f64,
    label: String,
) -> std::result::Result<(), String> {
    let red = RGBColor(213, 94, 0);
    chart
        .draw_series(DashedLineSeries::new(
            [(x.0, r), (x.1, r)],
            8,
            6,
            red.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], red.stroke_width(2)));
    Ok(())
}

/// The legend of the labelled series, boxed on a translucent white.
fn legend<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
) -> std::result::Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())
}

/// A line plot of `y` against the swept values `x` (labels kept as given), with the paper's
/// figure as a dashed line where there is one.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    x: &[String],
    y: &[Option<f64>],
    y_label: &str,
    reference: Option<f64>,
) -> Result<()> {
    let (title, x_label, y_label) = (
        crate::metrics::label(title),
        crate::metrics::label(x_label),
        crate::metrics::label(y_label),
    );
    let (title, x_label, y_label) = (title.as_str(), x_label.as_str(), y_label.as_str());
    let xs: Vec<f64> = match x
        .iter()
        .map(|s| s.parse::<f64>())
        .collect::<std::result::Result<Vec<_>, _>>()
    {
        Ok(v) => v,
        Err(_) => (0..x.len()).map(|i| i as f64).collect(),
    };
    let pts: Vec<(f64, f64)> = xs
        .iter()
        .zip(y)
        .filter_map(|(a, b)| b.filter(|v| v.is_finite()).map(|b| (*a, b)))
        .collect();
    write_png(path, (800, 500), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1) = bounds(pts.iter().map(|p| p.0));
        let (y0, y1) = bounds(pts.iter().map(|p| p.1).chain(reference));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), BLUE.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        if let Some(r) = reference {
            reference_line(
                &mut chart,
                (x0, x1),
                r,
                format!("paper: {}", crate::metrics::fmt(r)),
            )?;
            legend(&mut chart)?;
        }
        chart
            .draw_series(
                pts.iter()
                    .map(|&(a, b)| Circle::new((a, b), 4, BLUE.filled())),
            )
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })
}

/// Curves over epochs (Fig. 4's training and validation loss): each `(name, values)` against
/// 1, 2, …, on a logarithmic y axis, with the paper's figure as a dashed line where there is one.
pub fn epoch_curves(
    path: &Path,
    title: &str,
    y_label: &str,
    curves: &[(&str, &[f64])],
    reference: Option<(&str, f64)>,
) -> Result<()> {
    let n = curves.iter().map(|c| c.1.len()).max().unwrap_or(0).max(2);
    let positive = curves
        .iter()
        .flat_map(|c| c.1.iter().copied())
        .chain(reference.map(|r| r.1))
        .filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() {
        (lo / 1.5, hi * 1.5)
    } else {
        (1e-3, 1.0)
    };
    let colours = [
        RGBColor(0, 114, 178),
        RGBColor(230, 159, 0),
        RGBColor(0, 158, 115),
    ];
    write_png(path, (800, 500), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(1.0..n as f64, (lo..hi).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("epoch")
            .y_desc(y_label)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| crate::metrics::fmt(*y))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (name, v)) in curves.iter().enumerate() {
            let c = colours[i % colours.len()];
            chart
                .draw_series(LineSeries::new(
                    v.iter()
                        .enumerate()
                        .filter(|(_, y)| **y > 0.0)
                        .map(|(k, y)| ((k + 1) as f64, *y)),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(*name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if let Some((name, r)) = reference {
            let label = format!("{name}: {}", crate::metrics::fmt(r));
            reference_line(&mut chart, (1.0, n as f64), r, label)?;
        }
        legend(&mut chart)?;
        root.present().map_err(|e| e.to_string())
    })
}

/// Curves `y(x)`, each `(name, points)`, on one pair of axes with a legend, and labelled vertical
/// dashed marks at `marks` (label, x); with `x_reversed` the x axis runs from its largest value
/// on the left to its smallest on the right (a joint angle falling as a stretch goes on).
pub fn xy_curves(
    path: &Path,
    title: &str,
    (x_label, y_label): (&str, &str),
    curves: &[(String, Vec<(f64, f64)>)],
    x_reversed: bool,
    marks: &[(String, f64)],
) -> Result<()> {
    // Reversed: plot −x, and label the ticks with x.
    let s = if x_reversed { -1.0 } else { 1.0 };
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let all = || curves.iter().flat_map(|c| c.1.iter().filter(finite));
    let (x0, x1) = bounds(all().map(|p| s * p.0));
    let (y0, y1) = bounds(all().map(|p| p.1));
    let colours = [
        RGBColor(0, 114, 178),
        RGBColor(230, 159, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(86, 180, 233),
        RGBColor(213, 94, 0),
    ];
    write_png(path, (900, 560), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&|x| crate::metrics::fmt((s * x * 1e6).round() / 1e6 + 0.0))
            .y_label_formatter(&|y| crate::metrics::fmt((y * 1e6).round() / 1e6 + 0.0))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (name, pts)) in curves.iter().enumerate() {
            let c = colours[i % colours.len()];
            chart
                .draw_series(LineSeries::new(
                    pts.iter().filter(finite).map(|&(x, y)| (s * x, y)),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        let grey = RGBColor(90, 90, 90);
        for (label, x) in marks {
            chart
                .draw_series(DashedLineSeries::new(
                    [(s * x, y0), (s * x, y1)],
                    8,
                    6,
                    grey.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], grey.stroke_width(2))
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

/// A heat map of `z[i][j]` over swept values `x[i]` (columns) and `y[j]` (rows), each cell
/// labelled with its value, with a colour bar; where the paper gives the metric's figure
/// (`reference`, lower is better), the cells within it are outlined and the title says so.
pub fn heat_map(
    path: &Path,
    title: &str,
    (x_label, x): (&str, &[String]),
    (y_label, y): (&str, &[String]),
    z: &[Vec<Option<f64>>],
    reference: Option<f64>,
) -> Result<()> {
    let finite: Vec<f64> = z
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = bounds(finite.iter().copied());
    let cells: Vec<Vec<Cell>> = z
        .iter()
        .map(|col| {
            col.iter()
                .map(|v| match v {
                    Some(v) if v.is_finite() => {
                        let u = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                        Cell {
                            color: ViridisRGB::get_color(u),
                            text: crate::metrics::fmt(*v),
                            dark_text: u > 0.6,
                            outlined: reference.is_some_and(|r| *v <= r),
                        }
                    }
                    _ => Cell::failed(),
                })
                .collect()
        })
        .collect();
    let bar = ColorBar {
        lo,
        hi,
        unit: crate::metrics::describe(title).1,
    };
    let title = match reference {
        Some(r) => format!(
            "{}; outlined: within the paper's {}",
            crate::metrics::label(title),
            crate::metrics::fmt(r)
        ),
        None => crate::metrics::label(title),
    };
    grid_plot(
        path,
        &title,
        (&crate::metrics::label(x_label), x),
        (&crate::metrics::label(y_label), y),
        &cells,
        Extra::Bar(bar),
    )
}

/// A map of a categorical result (a text metric such as a classification) over swept values
/// `x[i]` (columns) and `y[j]` (rows): one colour per category, named in a legend.
pub fn category_map(
    path: &Path,
    title: &str,
    x_axis: (&str, &[String]),
    y_axis: (&str, &[String]),
    z: &[Vec<Option<String>>],
) -> Result<()> {
    let mut names: Vec<&str> = z.iter().flatten().flatten().map(String::as_str).collect();
    names.sort_unstable();
    names.dedup();
    // Okabe and Ito's colour-blind-safe palette.
    const PALETTE: [RGBColor; 7] = [
        RGBColor(230, 159, 0),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(86, 180, 233),
        RGBColor(204, 121, 167),
        RGBColor(0, 114, 178),
        RGBColor(240, 228, 66),
    ];
    let color = |n: &str| {
        let i = names.iter().position(|m| *m == n).unwrap_or(0);
        PALETTE[i % PALETTE.len()]
    };
    let cells: Vec<Vec<Cell>> = z
        .iter()
        .map(|col| {
            col.iter()
                .map(|v| match v {
                    Some(n) => Cell {
                        color: color(n),
                        text: String::new(),
                        dark_text: false,
                        outlined: false,
                    },
                    None => Cell::failed(),
                })
                .collect()
        })
        .collect();
    let legend: Vec<(String, RGBColor)> = names.iter().map(|n| (n.to_string(), color(n))).collect();
    grid_plot(
        path,
        &crate::metrics::label(title),
        (&crate::metrics::label(x_axis.0), x_axis.1),
        (&crate::metrics::label(y_axis.0), y_axis.1),
        &cells,
        Extra::Legend(&legend),
    )
}

/// The colour scale of a heat map: its range and unit.
struct ColorBar {
    lo: f64,
    hi: f64,
    unit: String,
}

/// What a grid plot shows beside its cells.
enum Extra<'a> {
    /// A colour bar (numbers).
    Bar(ColorBar),
    /// A legend of categories.
    Legend(&'a [(String, RGBColor)]),
}

/// One cell of a grid plot.
struct Cell {
    color: RGBColor,
    text: String,
    dark_text: bool,
    /// Drawn with a frame (meets the paper's figure).
    outlined: bool,
}

impl Cell {
    fn failed() -> Self {
        Self {
            color: RGBColor(200, 200, 200),
            text: "failed".into(),
            dark_text: true,
            outlined: false,
        }
    }
}

/// Cells over two swept axes, with a colour bar at the right or a legend strip below.
fn grid_plot(
    path: &Path,
    title: &str,
    (x_label, x): (&str, &[String]),
    (y_label, y): (&str, &[String]),
    cells: &[Vec<Cell>],
    extra: Extra,
) -> Result<()> {
    write_png(path, (800, 600), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (area, strip, bar_area) = match &extra {
            Extra::Legend(l) if !l.is_empty() => {
                let (a, b) = root.split_vertically(560);
                (a, Some(b), None)
            }
            Extra::Bar(_) => {
                let (a, b) = root.split_horizontally(690);
                (a, None, Some(b))
            }
            Extra::Legend(_) => (root.clone(), None, None),
        };
        let (nx, ny) = (x.len(), y.len());
        let mut chart = ChartBuilder::on(&area)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (0..nx.saturating_sub(1)).into_segmented(),
                (0..ny.saturating_sub(1)).into_segmented(),
            )
            .map_err(|e| e.to_string())?;
        let label = |names: &[String], v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_labels(nx + 1)
            .y_labels(ny + 1)
            .x_label_formatter(&|v| label(x, v))
            .y_label_formatter(&|v| label(y, v))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, col) in cells.iter().enumerate() {
            for (j, c) in col.iter().enumerate() {
                let (e0, e1) = (SegmentValue::Exact(i), SegmentValue::Exact(j));
                let (f0, f1) = (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1));
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(e0, e1), (f0, f1)],
                        c.color.filled(),
                    )))
                    .map_err(|e| e.to_string())?;
                if c.outlined {
                    let inset = |k: usize| SegmentValue::Exact(k);
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(inset(i), inset(j)), (inset(i + 1), inset(j + 1))],
                            RGBColor(213, 94, 0).stroke_width(4),
                        )))
                        .map_err(|e| e.to_string())?;
                }
                if c.text.is_empty() {
                    continue;
                }
                let text_color = if c.dark_text { BLACK } else { WHITE };
                chart
                    .draw_series(std::iter::once(Text::new(
                        c.text.clone(),
                        (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
                        ("sans-serif", 15)
                            .into_font()
                            .color(&text_color)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
        if let (Some(b), Extra::Bar(bar)) = (&bar_area, &extra) {
            // A vertical viridis strip from lo (bottom) to hi (top), labelled at both ends and
            // the middle, the unit above it.
            let (top, bottom, x0, x1) = (60i32, 520i32, 10i32, 34i32);
            let n = 100;
            for k in 0..n {
                let u = (k as f64 + 0.5) / n as f64;
                let y1 = bottom - ((bottom - top) as f64 * k as f64 / n as f64) as i32;
                let y0 = bottom - ((bottom - top) as f64 * (k + 1) as f64 / n as f64) as i32;
                b.draw(&Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    ViridisRGB::get_color(u).filled(),
                ))
                .map_err(|e| e.to_string())?;
            }
            let font = ("sans-serif", 14).into_font();
            for (u, y) in [(0.0, bottom), (0.5, (top + bottom) / 2), (1.0, top)] {
                let v = bar.lo + u * (bar.hi - bar.lo);
                b.draw(&Text::new(
                    crate::metrics::fmt(v),
                    (x1 + 4, y - 7),
                    font.clone(),
                ))
                .map_err(|e| e.to_string())?;
            }
            if !bar.unit.is_empty() {
                b.draw(&Text::new(bar.unit.clone(), (x0, top - 24), font.clone()))
                    .map_err(|e| e.to_string())?;
            }
        }
        if let (Some(strip), Extra::Legend(legend)) = (strip, &extra) {
            let mut x0 = 90;
            for (name, color) in legend.iter() {
                strip
                    .draw(&Rectangle::new([(x0, 8), (x0 + 22, 28)], color.filled()))
                    .map_err(|e| e.to_string())?;
                strip
                    .draw(&Text::new(
                        name.replace('_', " "),
                        (x0 + 30, 10),
                        ("sans-serif", 16).into_font(),
                    ))
                    .map_err(|e| e.to_string())?;
                x0 += 40 + 10 * name.len() as i32;
            }
        }
        root.present().map_err(|e| e.to_string())
    })
}

/// The range of `v` with 5 % padding (a unit range when empty or flat).
pub fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}
