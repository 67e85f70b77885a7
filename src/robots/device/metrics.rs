//! What a device run measures, from what the plant did: the tracking errors of the controlled
//! coordinates, and for a movement protocol in task space the path error (the distance from
//! the straight line of each movement, while it moves), movement time and peak speed (where
//! the speed crosses a fraction of its peak), smoothness (SPARC, Balasubramanian et al. 2015),
//! the interaction force at the brace, the loops' gaps and the actuators' saturation.

use super::trajectory::Movement;
use crate::cosim::tracking::{Running, TrackingErrors};
use crate::metrics::Metrics;

/// SPARC's cut-off frequency, Hz, and amplitude threshold (Balasubramanian et al. 2015).
pub const SPARC_CUTOFF_HZ: f64 = 10.0;
/// See [`SPARC_CUTOFF_HZ`].
pub const SPARC_THRESHOLD: f64 = 0.05;

/// The spectral arc length of a speed profile sampled at `fs_hz`: the profile's magnitude
/// spectrum (zero-padded to 2^(⌈log₂ N⌉ + 4) points, normalised by its value at 0 Hz) up to
/// the last frequency below [`SPARC_CUTOFF_HZ`] above [`SPARC_THRESHOLD`], its arc length
/// with the frequency axis normalised to that band, negated. −1.6 for a minimum-jerk profile,
/// more negative when less smooth.
pub fn sparc(speed: &[f64], fs_hz: f64) -> Option<f64> {
    if speed.len() < 4 {
        return None;
    }
    let n = speed.len();
    let nfft = 1usize << ((n as f64).log2().ceil() as u32 + 4);
    let df = fs_hz / nfft as f64;
    let bins = ((SPARC_CUTOFF_HZ / df).floor() as usize).min(nfft / 2);
    let mag: Vec<f64> = (0..=bins)
        .map(|k| {
            let w = -std::f64::consts::TAU * k as f64 / nfft as f64;
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in speed.iter().enumerate() {
                let (s, c) = (w * i as f64).sin_cos();
                re += v * c;
                im += v * s;
            }
            re.hypot(im)
        })
        .collect();
    let peak = mag.iter().cloned().fold(0.0, f64::max);
    if peak <= 0.0 {
        return None;
    }
    let m: Vec<f64> = mag.iter().map(|x| x / peak).collect();
    let last = m.iter().rposition(|x| *x >= SPARC_THRESHOLD)?;
    if last == 0 {
        return None;
    }
    let band = last as f64 * df;
    Some(
        -(1..=last)
            .map(|k| ((df / band).powi(2) + (m[k] - m[k - 1]).powi(2)).sqrt())
            .sum::<f64>(),
    )
}

/// One movement's samples.
#[derive(Clone, Debug, Default)]
struct Stroke {
    speed: Vec<f64>,
    t: Vec<f64>,
}

/// The run's accumulators.
pub struct Accumulators {
    /// Tracking of the controlled coordinates.
    pub tracking: TrackingErrors,
    /// Path error while moving, m.
    pub path: Running,
    /// Interaction force magnitude, N.
    pub interaction: Running,
    /// Largest loop gap, m (None without loops).
    pub loop_gap_m: Option<f64>,
    /// Physics steps with an actuator at a bound.
    pub saturated_steps: u64,
    /// Physics steps.
    pub steps: u64,
    /// Largest motor effort, N·m.
    pub peak_motor_effort: f64,
    /// Largest cable tension, N.
    pub peak_tension_n: f64,
    strokes: Vec<Stroke>,
    current: Option<usize>,
    /// Fraction of the peak speed that starts and ends a movement.
    pub threshold: f64,
    /// Whether the run has a movement protocol.
    pub protocol: bool,
    /// Whether the run has a human.
    pub human: bool,
    /// The physics rate, Hz.
    pub fs_hz: f64,
}

impl Accumulators {
    /// Empty accumulators.
    pub fn new(
        tracking: TrackingErrors,
        protocol: bool,
        human: bool,
        loops: bool,
        fs_hz: f64,
        threshold: f64,
    ) -> Self {
        Accumulators {
            tracking,
            path: Running::default(),
            interaction: Running::default(),
            loop_gap_m: loops.then_some(0.0),
            saturated_steps: 0,
            steps: 0,
            peak_motor_effort: 0.0,
            peak_tension_n: 0.0,
            strokes: Vec::new(),
            current: None,
            threshold,
            protocol,
            human,
            fs_hz,
        }
    }

    /// A task-space sample at `t_s`: the point `x` with speed `speed` in movement `m`.
    pub fn task_sample(&mut self, t_s: f64, m: &Movement, x: [f64; 2], speed: f64) {
        if self.current != Some(m.index) {
            self.strokes.push(Stroke::default());
            self.current = Some(m.index);
        }
        if let Some(s) = self.strokes.last_mut() {
            s.speed.push(speed);
            s.t.push(t_s);
        }
        if m.moving {
            let (t, _) = super::controller::frame_of(m);
            let r = [x[0] - m.from[0], x[1] - m.from[1]];
            self.path.push((r[0] * t[1] - r[1] * t[0]).abs());
        }
    }

    /// Writes the metrics.
    pub fn write(&self, m: &mut Metrics) {
        self.tracking.write(m);
        let mm = |x: Option<f64>| x.map(|v| 1000.0 * v);
        if self.protocol {
            m.maybe("path_error_rms_mm", mm(self.path.rms()));
            m.maybe("path_error_max_mm", mm(self.path.max_abs()));
            let (mut time, mut peak, mut smooth) = (Vec::new(), Vec::new(), Vec::new());
            for s in &self.strokes {
                let top = s.speed.iter().cloned().fold(0.0, f64::max);
                if top <= 0.0 {
                    continue;
                }
                let on = s.speed.iter().position(|v| *v >= self.threshold * top);
                let off = s.speed.iter().rposition(|v| *v >= self.threshold * top);
                if let (Some(a), Some(b)) = (on, off) {
                    time.push(s.t[b] - s.t[a]);
                    if let Some(x) = sparc(&s.speed[a..=b], self.fs_hz) {
                        smooth.push(x);
                    }
                }
                peak.push(top);
            }
            let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
            m.maybe("movement_time_s", mean(&time));
            m.maybe("peak_speed_mps", mean(&peak));
            m.maybe("sparc", mean(&smooth));
            m.number("movements", self.strokes.len() as f64);
        } else {
            for k in [
                "path_error_rms_mm",
                "path_error_max_mm",
                "movement_time_s",
                "peak_speed_mps",
                "sparc",
                "movements",
            ] {
                m.absent(k);
            }
        }
        if self.human {
            m.maybe("interaction_force_rms_n", self.interaction.rms());
            m.maybe("interaction_force_max_n", self.interaction.max_abs());
        } else {
            m.absent("interaction_force_rms_n");
            m.absent("interaction_force_max_n");
        }
        m.maybe("loop_gap_max_mm", mm(self.loop_gap_m));
        m.number(
            "saturated_fraction",
            self.saturated_steps as f64 / self.steps.max(1) as f64,
        );
        m.number("peak_motor_effort", self.peak_motor_effort);
        m.number("peak_tension_n", self.peak_tension_n);
    }
}
