//! The limb force calculator of section 4.3: the patient's force from the two load cells.
//!
//! Torques about the limb joint (Eq. 22 with θ̈ = 0): the cables pull the splint along their
//! directions, cable 1 towards flexion, cable 2 towards extension, so
//! F_p = F_LC2 cos α₂ − F_LC1 cos α₁ + F_g(θ), F_p positive towards flexion. The printed (23)
//! has F_LC1 in both terms (a misprint: (22) has F_LC2 cos α₂) and writes −F_g where the sign
//! only depends on how F_g is defined. F_g(θ), the weight's share, is not computed from a model
//! of the limb: during a relaxed calibration cycle (F_p = 0) it is F_LC1 cos α₁ − F_LC2 cos α₂,
//! binned by θ into a lookup table; afterwards F_p is read against the table, interpolated
//! linearly, and low-passed.

/// A lookup table of values by angle: means per bin, linear between bin centres.
#[derive(Clone, Debug, PartialEq)]
pub struct LookupTable {
    low_rad: f64,
    bin_rad: f64,
    sums: Vec<f64>,
    counts: Vec<u32>,
}

impl LookupTable {
    /// A table over [`low_rad`, `high_rad`] in bins of `bin_rad`.
    pub fn new(low_rad: f64, high_rad: f64, bin_rad: f64) -> Self {
        let n = (((high_rad - low_rad) / bin_rad).ceil() as usize).max(1);
        Self {
            low_rad,
            bin_rad,
            sums: vec![0.0; n],
            counts: vec![0; n],
        }
    }

    fn bin(&self, theta: f64) -> Option<usize> {
        let k = ((theta - self.low_rad) / self.bin_rad).floor();
        (k >= 0.0 && (k as usize) < self.sums.len()).then_some(k as usize)
    }

    /// Adds a sample at θ (outside the table: ignored).
    pub fn add(&mut self, theta: f64, value: f64) {
        if let Some(k) = self.bin(theta) {
            self.sums[k] += value;
            self.counts[k] += 1;
        }
    }

    /// The fraction of the bins over [`low`, `high`] that hold a sample.
    pub fn coverage(&self, low: f64, high: f64) -> f64 {
        let (Some(a), Some(b)) = (self.bin(low), self.bin(high - 1e-12)) else {
            return 0.0;
        };
        let filled = (a..=b).filter(|&k| self.counts[k] > 0).count();
        filled as f64 / (b - a + 1) as f64
    }

    /// The value at θ: linear between the centres of the nearest filled bins, the nearest
    /// one's beyond them; `None` when the table is empty.
    pub fn value(&self, theta: f64) -> Option<f64> {
        let centre = |k: usize| self.low_rad + (k as f64 + 0.5) * self.bin_rad;
        let mean = |k: usize| self.sums[k] / f64::from(self.counts[k]);
        let filled = |k: &usize| self.counts[*k] > 0;
        let pos = ((theta - self.low_rad) / self.bin_rad - 0.5).floor();
        let below = (0..self.sums.len())
            .rev()
            .filter(filled)
            .find(|&k| (k as f64) <= pos);
        let above = (0..self.sums.len())
            .filter(filled)
            .find(|&k| (k as f64) > pos);
        match (below, above) {
            (Some(a), Some(b)) => {
                let u = (theta - centre(a)) / (centre(b) - centre(a));
                Some(mean(a) + u * (mean(b) - mean(a)))
            }
            (Some(a), None) => Some(mean(a)),
            (None, Some(b)) => Some(mean(b)),
            (None, None) => None,
        }
    }
}

/// The calculator: calibrating, then estimating.
#[derive(Clone, Debug)]
pub struct ForceCalculator {
    table: LookupTable,
    calibrate_until_s: f64,
    filter_s: f64,
    filtered: Option<f64>,
}

impl ForceCalculator {
    /// A calculator that calibrates until `calibrate_until_s`, over angles in
    /// [`low_rad`, `high_rad`] in bins of `bin_rad`, low-passing its estimate with time constant
    /// `filter_s`.
    pub fn new(
        low_rad: f64,
        high_rad: f64,
        bin_rad: f64,
        calibrate_until_s: f64,
        filter_s: f64,
    ) -> Self {
        Self {
            table: LookupTable::new(low_rad, high_rad, bin_rad),
            calibrate_until_s,
            filter_s,
            filtered: None,
        }
    }

    /// The table so far.
    pub fn table(&self) -> &LookupTable {
        &self.table
    }

    /// One sample at time `t_s`, every `dt_s`: the load cells' tensions (N), the cables'
    /// angles to the limb normal (rad) and the limb angle. `None` while calibrating.
    pub fn step(
        &mut self,
        t_s: f64,
        dt_s: f64,
        theta: f64,
        load_cells_n: [f64; 2],
        alpha: [f64; 2],
    ) -> Option<f64> {
        let cables = load_cells_n[1] * alpha[1].cos() - load_cells_n[0] * alpha[0].cos();
        if t_s < self.calibrate_until_s {
            // Relaxed: F_p = 0, so F_g(θ) = −(F_LC2 cos α₂ − F_LC1 cos α₁).
            self.table.add(theta, -cables);
            return None;
        }
        let raw = cables + self.table.value(theta)?;
        let a = if self.filter_s > 0.0 {
            dt_s / (dt_s + self.filter_s)
        } else {
            1.0
        };
        let f = match self.filtered {
            Some(prev) => prev + a * (raw - prev),
            None => raw,
        };
        self.filtered = Some(f);
        Some(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibrated_table_returns_the_weight_and_the_calculator_the_push() {
        // A limb whose weight shows as 3 cos θ N in the cables, pulled by 40 N on cable 2.
        let weight = |th: f64| 3.0 * th.cos();
        let (lo, hi) = (1.0f64, 2.1f64);
        let mut c = ForceCalculator::new(lo - 0.1, hi + 0.1, 0.01, 100.0, 0.0);
        let dt = 0.01;
        let alpha = [0.05f64, 0.1];
        for k in 0..10_000 {
            let t = k as f64 * dt;
            // Sweep lo..hi..lo over the 100 s calibration.
            let u = (t / 50.0) % 2.0;
            let th = lo + (hi - lo) * if u < 1.0 { u } else { 2.0 - u };
            let t2 = 40.0;
            let t1 = (t2 * alpha[1].cos() + weight(th)) / alpha[0].cos();
            assert_eq!(c.step(t, dt, th, [t1, t2], alpha), None);
        }
        assert!((c.table().coverage(lo, hi) - 1.0).abs() < 1e-12);
        for th in [1.05, 1.5, 2.0] {
            let got = c.table().value(th).unwrap_or(f64::NAN);
            assert!((got - weight(th)).abs() < 0.02, "{th}: {got}");
            // A push of 2.5 N towards flexion slackens cable 1 by 2.5 / cos α₁.
            let t2 = 40.0;
            let t1 = (t2 * alpha[1].cos() + weight(th) - 2.5) / alpha[0].cos();
            let f = c.step(200.0, dt, th, [t1, t2], alpha).unwrap_or(f64::NAN);
            assert!((f - 2.5).abs() < 0.02, "{th}: {f}");
        }
    }

    #[test]
    fn an_empty_or_partial_table_says_so() {
        let mut t = LookupTable::new(0.0, 1.0, 0.1);
        assert_eq!(t.value(0.5), None);
        t.add(0.15, 2.0);
        t.add(0.85, 4.0);
        assert!((t.coverage(0.0, 1.0) - 0.2).abs() < 1e-12);
        assert_eq!(t.value(0.0), Some(2.0));
        assert_eq!(t.value(1.0), Some(4.0));
        assert!((t.value(0.5).unwrap_or(f64::NAN) - 3.0).abs() < 1e-12);
    }
}
