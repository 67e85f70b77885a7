//! What a stretch test's recording shows: the limb on its joint; the resistance against angle
//! of every pass as the rig read it (a 2D view, one curve per speed, drawn as the passes go);
//! the angle against the profile; the resistance of each pass against time (one plot, one
//! series per speed); the motor's torque and the limb's inertial torque; the patient model's
//! torques, marked as the model's; the tracking error. And the PNG of the curves.

use super::controller::{Command, Measured};
use super::metrics::Pass;
use super::Setup;
use crate::error::Result;
use crate::human::patient::{JointInput, JointTorques};
use crate::trace::style::{self, rgb};
use crate::trace::{GeometryKind, Layout, SeriesId, StaticPoints, StaticStrips, Trace, TrackId};

/// One control instant's values for the record.
pub(super) struct Sample<'a> {
    pub t: f64,
    pub step: i64,
    pub q: f64,
    pub cmd: &'a Command,
    pub delivered_nm: f64,
    /// The latest reading, and the pass it belongs to.
    pub reading: Option<(Option<usize>, Measured)>,
    pub patient: Option<&'a JointTorques>,
}

/// Width of the curves' plot in the plane, per degree of stretch, m.
const X_PER_DEG: f64 = 0.01;
/// Height of the curves' plot in the plane, m.
const PLOT_HEIGHT: f64 = 1.0;

/// The stretch test's series and tracks, declared in a trace.
pub(super) struct Recorder {
    angle: [SeriesId; 2],
    resistance: Vec<SeriesId>,
    torque: [SeriesId; 3],
    model: [SeriesId; 3],
    error: SeriesId,
    limb: TrackId,
    curves: TrackId,
    /// Per pass, the latest resistance in each bin of the angle grid.
    bins: Vec<Vec<Option<f64>>>,
    step_deg: f64,
    direction: f64,
    from_deg: f64,
    /// The resistance axis: its ends and tick step, N·m.
    y_axis: [f64; 3],
    outline: Vec<[f64; 2]>,
}

impl Recorder {
    /// Declares the stretch test's trace.
    pub(super) fn declare(setup: &Setup) -> (Self, Trace) {
        let mut t = Trace::default();
        let angle = [
            t.add_plot_series("angle_deg", "deg", "joint", "actual", style::BLUE),
            t.add_plot_series("angle_deg", "deg", "joint", "desired", style::light(0)),
        ];
        let names = setup.protocol.names();
        let resistance = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let v = setup.protocol.speeds_radps[i].to_degrees();
                t.add_series(
                    "plots/resistance_nm",
                    &format!("resistance_{n}_nm"),
                    &format!("{n} {} deg/s", crate::metrics::fmt(v)),
                    style::series(i),
                )
            })
            .collect();
        let torque = [
            t.add_plot_series("torque_nm", "nm", "motor", "delivered", style::BLUE),
            t.add_plot_series("torque_nm", "nm", "motor", "commanded", style::light(0)),
            t.add_plot_series("torque_nm", "nm", "inertial", "model", style::GREY),
        ];
        let model = [
            t.add_plot_series("patient_model_nm", "nm", "model", "total", style::PURPLE),
            t.add_plot_series("patient_model_nm", "nm", "model", "passive", style::GREEN),
            t.add_plot_series("patient_model_nm", "nm", "model", "reflex", style::RED),
        ];
        let error = t.add_plot_series("error_deg", "err_deg", "joint", "", style::BLUE);
        let outline = setup.limb.outline();
        let limb = t.add_track(
            "rig/limb",
            GeometryKind::Strip { strips: 1 },
            outline.len(),
            &[rgb(60, 60, 200)],
            &[0.008],
        );
        let p = &setup.protocol;
        let from_deg = p.pass(0).map_or(0.0, |s| s.from_rad.to_degrees());
        let span_deg = p
            .pass(0)
            .map_or(0.0, |s| (s.to_rad - s.from_rad).abs().to_degrees());
        let step_deg = setup.file.record.curve_step_deg;
        let n = (span_deg / step_deg).ceil() as usize + 1;
        let colors: Vec<u32> = (0..names.len()).map(style::series).collect();
        let curves = t.add_track(
            "curves/resistance",
            GeometryKind::Strip {
                strips: names.len(),
            },
            n * names.len(),
            &colors,
            &[0.004],
        );
        let y_axis = nice_range(forecast_nm(setup));
        let rec = Self {
            angle,
            resistance,
            torque,
            model,
            error,
            limb,
            curves,
            bins: vec![vec![None; n]; names.len()],
            step_deg,
            direction: p.direction,
            from_deg,
            y_axis,
            outline,
        };
        rec.statics(&mut t, setup, span_deg);
        t.layout = Some(layout(setup));
        (rec, t)
    }

    /// The plane point of stretch `x_deg` and resistance `r_nm` in the curves' plot.
    fn point(&self, x_deg: f64, r_nm: f64) -> [f64; 2] {
        let [lo, hi, _] = self.y_axis;
        [X_PER_DEG * x_deg, PLOT_HEIGHT * (r_nm - lo) / (hi - lo)]
    }

    /// The curves' axes, ticks and labels, and the limb's fixed segment and range.
    fn statics(&self, t: &mut Trace, setup: &Setup, span_deg: f64) {
        let [lo, hi, step] = self.y_axis;
        let (x1, zero) = (X_PER_DEG * span_deg, self.point(0.0, 0.0)[1]);
        let mut strips = vec![
            vec![
                [0.0, 0.0],
                [x1, 0.0],
                [x1, PLOT_HEIGHT],
                [0.0, PLOT_HEIGHT],
                [0.0, 0.0],
            ],
            vec![[0.0, zero], [x1, zero]],
        ];
        let (mut points, mut labels) = (Vec::new(), Vec::new());
        let joint = setup.joint.name();
        // Ticks every 30° of joint angle (10° in a range under 60°), and at both ends.
        let every = if span_deg < 60.0 { 10.0 } else { 30.0 };
        let a0 = self.from_deg.min(self.from_deg + self.direction * span_deg);
        let mut angles = vec![a0, a0 + span_deg];
        let mut a = (a0 / every).ceil() * every;
        while a < a0 + span_deg - 0.2 * every {
            if a > a0 + 0.2 * every {
                angles.push(a);
            }
            a += every;
        }
        for a in angles {
            let x = X_PER_DEG * self.direction * (a - self.from_deg);
            strips.push(vec![[x, 0.0], [x, -0.03]]);
            points.push([x, -0.06]);
            labels.push(format!("{}°", crate::metrics::fmt(a)));
        }
        let ticks = ((hi - lo) / step).round() as usize;
        for k in 0..=ticks {
            let r = lo + k as f64 * step;
            let y = self.point(0.0, r)[1];
            strips.push(vec![[-0.03, y], [0.0, y]]);
            points.push([-0.16, y]);
            labels.push(format!("{} N·m", crate::metrics::fmt(r + 0.0)));
        }
        points.push([0.5 * x1, -0.14]);
        labels.push(format!("{joint} angle, {} stretched →", setup.group_name()));
        t.static_strips.push(StaticStrips {
            path: "curves/axes".into(),
            strips,
            color: style::DARK_GREY,
            radius_m: 0.002,
        });
        t.statics.push(StaticPoints {
            path: "curves/labels".into(),
            points,
            labels,
            color: style::DARK_GREY,
            radius_m: 0.001,
        });
        // The limb's reach at the normal range's ends, so that the view holds the whole motion.
        let reach = self
            .outline
            .iter()
            .map(|p| p[0].hypot(p[1]))
            .fold(0.0, f64::max);
        let end = |deg: f64| {
            let (s, c) = deg.to_radians().sin_cos();
            vec![[0.0, 0.0], [reach * c, reach * s]]
        };
        let mut rig = vec![end(setup.range_deg[0]), end(setup.range_deg[1])];
        if let Some(len) = setup.limb.proximal_m {
            rig.push(match setup.joint {
                crate::human::limb::LimbJoint::Ankle => vec![[0.0, 0.0], [0.0, len]],
                _ => vec![[0.0, 0.0], [-len, 0.0]],
            });
        }
        t.static_strips.push(StaticStrips {
            path: "rig/range".into(),
            strips: rig,
            color: style::GREY,
            radius_m: 0.003,
        });
        let [r0, r1] = setup.range_deg;
        t.statics.push(StaticPoints {
            path: "rig/joint".into(),
            points: vec![[0.0, 0.0], end(r0)[1], end(r1)[1]],
            labels: vec![
                format!("{joint} (motor)"),
                format!("{}°", crate::metrics::fmt(r0)),
                format!("{}°", crate::metrics::fmt(r1)),
            ],
            color: style::GREY,
            radius_m: 0.008,
        });
    }

    /// A reading of pass `i`, into its curve.
    pub(super) fn reading(&mut self, i: usize, m: &Measured) {
        let x = self.direction * (m.angle_rad.to_degrees() - self.from_deg);
        let k = (x / self.step_deg).round();
        if let Some(bin) = self
            .bins
            .get_mut(i)
            .and_then(|b| b.get_mut(k.max(0.0) as usize))
        {
            *bin = Some(m.resistance_nm);
        }
    }

    /// Adds one sample.
    pub(super) fn sample(&self, t: &mut Trace, s: Sample) {
        t.begin_sample(s.t, s.step);
        t.push(self.angle[0], s.q.to_degrees());
        t.push(self.angle[1], s.cmd.desired.0.to_degrees());
        for (i, id) in self.resistance.iter().enumerate() {
            let v = match s.reading {
                Some((Some(j), m)) if j == i => m.resistance_nm,
                _ => f64::NAN,
            };
            t.push(*id, v);
        }
        let inertial = s.reading.map_or(f64::NAN, |(_, m)| m.inertial_nm);
        t.push(self.torque[0], s.delivered_nm);
        t.push(self.torque[1], s.cmd.torque_nm);
        t.push(self.torque[2], inertial);
        let (total, passive, reflex) = s.patient.map_or((0.0, 0.0, 0.0), |p| {
            (p.total_nm(), p.passive_nm, p.reflex_nm)
        });
        t.push(self.model[0], total);
        t.push(self.model[1], passive);
        t.push(self.model[2], reflex);
        t.push(self.error, (s.cmd.desired.0 - s.q).to_degrees());
        let (sn, cs) = s.q.sin_cos();
        let limb: Vec<[f64; 2]> = self
            .outline
            .iter()
            .map(|p| [cs * p[0] - sn * p[1], sn * p[0] + cs * p[1]])
            .collect();
        t.push_points(self.limb, &limb);
        let mut pts = Vec::with_capacity(self.bins.len() * self.bins[0].len());
        for bins in &self.bins {
            // Bins not reached yet hold the last point reached (the origin before any).
            let mut last = self.point(0.0, 0.0);
            for (k, b) in bins.iter().enumerate() {
                if let Some(r) = b {
                    last = self.point(k as f64 * self.step_deg, *r);
                }
                pts.push(last);
            }
        }
        t.push_points(self.curves, &pts);
    }
}

/// The patient model's largest and smallest resistance along the nominal profile, N·m: the
/// curves' axis, drawn before the run (the model alone, stepped on the profile's angles).
fn forecast_nm(setup: &Setup) -> [f64; 2] {
    let Some(model) = &setup.patient else {
        return [0.0, 1.0];
    };
    let p = &setup.protocol;
    let dt = setup.schedule.dt_s;
    let mut state = model.start(setup.file.scenario.seed, &[p.desired(0.0).0], dt);
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for k in 0..setup.schedule.total_steps {
        let t = k as f64 * dt;
        let (q, v, _) = p.desired(t);
        model.step(
            &mut state,
            t,
            dt,
            &[JointInput {
                angle_rad: q,
                rate_radps: v,
                voluntary_nm: 0.0,
            }],
        );
        if p.pass_at(t).is_some() {
            let r = -p.direction * state.out[0].total_nm();
            lo = lo.min(r);
            hi = hi.max(r);
        }
    }
    [lo, hi]
}

/// A range from `r` rounded out to whole steps of 1, 2 or 5 × 10ⁿ N·m: its ends and the step.
fn nice_range([lo, hi]: [f64; 2]) -> [f64; 3] {
    let span = (hi - lo).max(1e-3);
    let raw = span / 4.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    [(lo / step).floor() * step, (hi / step).ceil() * step, step]
}

/// The PNG of the passes' resistance against angle, with the catch marked.
pub(super) fn write_png(
    setup: &Setup,
    passes: &[Pass],
    catch_rad: Option<f64>,
    path: &std::path::Path,
) -> Result<()> {
    let curves: Vec<(String, Vec<(f64, f64)>)> = passes
        .iter()
        .map(|p| {
            (
                format!(
                    "{} {} deg/s",
                    p.name,
                    crate::metrics::fmt(p.speed_radps.to_degrees())
                ),
                p.curve()
                    .into_iter()
                    .map(|(a, r)| (a.to_degrees(), r))
                    .collect(),
            )
        })
        .collect();
    let marks: Vec<(String, f64)> = catch_rad
        .map(|c| {
            (
                format!("catch {}°", crate::metrics::fmt(c.to_degrees())),
                c.to_degrees(),
            )
        })
        .into_iter()
        .collect();
    let joint = setup.joint.name();
    crate::plot::xy_curves(
        path,
        &format!(
            "{}: resistance against {joint} angle, {} stretched",
            setup.file.scenario.name,
            setup.group_name()
        ),
        (&format!("{joint} angle (deg)"), "resistance (N·m)"),
        &curves,
        setup.protocol.direction < 0.0,
        &marks,
    )
}

/// The recording's layout: the limb and the curves on the left, the time plots on the right.
fn layout(setup: &Setup) -> Layout {
    let joint = setup.joint.name();
    Layout::Horizontal(
        vec![
            Layout::Vertical(vec![
                Layout::spatial(
                    &format!("Resistance against {joint} angle (measured)"),
                    "/curves",
                    &[],
                ),
                Layout::spatial("Limb", "/rig", &[]),
            ]),
            Layout::Vertical(vec![
                Layout::time_series("Joint angle (deg)", "/plots/angle_deg"),
                Layout::time_series("Resistance, measured (N·m)", "/plots/resistance_nm"),
                Layout::Tabs(vec![
                    Layout::time_series("Motor and inertial torque (N·m)", "/plots/torque_nm"),
                    Layout::time_series("Patient model's torques (N·m)", "/plots/patient_model_nm"),
                    Layout::time_series("Tracking error (deg)", "/plots/error_deg"),
                ]),
            ]),
        ],
        vec![0.5, 0.5],
    )
}
