//! What the paper does not publish, identified from its Appendix B: Z (the limb joint to pulley
//! 2), where each elevator's zero lies, and the pulleys' winding radii, from the passive
//! exercise of Table B.1 (limb angle Θ against the pulley angles Ψ₁, Ψ₂ and the elevator
//! heights H₁, H₂; `assets/romres_table_b1.csv`).
//!
//! The fit, with L = 0.46 m and X = 2.53 m (Table II):
//! - the elevators follow the perpendicular heights (the corrected (25)–(26), see
//!   [`super::geometry`]) clamped to the subject's travel (H₁ 0.15–0.53 m, H₂ 0–0.3 m): for a
//!   trial Z, each elevator's zero is the mean offset between the table's unsaturated heights
//!   and the perpendicular height at their angles;
//! - the pulleys pay out what the geometry asks: Ψ₁ = c₁ − ℓ₁(Θ, H₁)/r₁ and
//!   Ψ₂ = ℓ₂(Θ, H₂)/r₂ − c₂ at the table's own heights, linear in (1/rᵢ, cᵢ), solved by least
//!   squares weighted by 1/Ψ (the target is a relative error);
//! - Z is the one of a 1 mm grid over 1.2–2.4 m that minimises (H RMS / 20 mm)² + (Ψ relative
//!   RMS / 10 %)².
//!
//! One winding radius for both pulleys fits Ψ to 11.5 % RMS at best; a radius each fits it to
//! 9.0 % (8.3 and 10.3 mm: the cable, 3 mm thick, winds in layers, so the effective radius
//! differs with what each pulley holds). The table's rows on the way up and down at the same
//! angle differ by up to 3 rad in Ψ (the impulsive reversals and the tension controller move
//! pulley 2 against pulley 1), which no static geometry fits: that is most of what remains.

use super::geometry::Geometry;

/// The table, as shipped.
pub const TABLE_B1: &str = include_str!("../../../assets/romres_table_b1.csv");

/// L, m (Table II).
pub const LIMB_LENGTH_M: f64 = 0.46;
/// X, m (Table II).
pub const PULLEY_SPACING_M: f64 = 2.53;
/// The subject's elevator travel in Table B.1's exercise, m (section 5.3).
pub const SUBJECT_TRAVEL_M: [[f64; 2]; 2] = [[0.15, 0.53], [0.0, 0.3]];

/// One row of Table B.1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time, s.
    pub t_s: f64,
    /// Θ, rad.
    pub theta: f64,
    /// Ψ₁, Ψ₂, rad.
    pub psi: [f64; 2],
    /// T₁, T₂, N·m.
    pub torque_nm: [f64; 2],
    /// H₁, H₂, m.
    pub h: [f64; 2],
}

/// The rows of Table B.1.
pub fn rows() -> Vec<Row> {
    TABLE_B1
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("time"))
        .filter_map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            (v.len() == 11).then(|| Row {
                t_s: v[0],
                theta: v[1].to_radians(),
                psi: [v[2], v[3]],
                torque_nm: [v[4], v[5]],
                h: [v[9] / 1000.0, v[10] / 1000.0],
            })
        })
        .collect()
}

/// The identified set-up and how well it fits.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The geometry.
    pub geometry: Geometry,
    /// cᵢ of Ψ₁ = c₁ − ℓ₁/r₁ and Ψ₂ = ℓ₂/r₂ − c₂, rad.
    pub psi_offset_rad: [f64; 2],
    /// RMS of the modelled heights (clamped to the travel) against the table's, m.
    pub h_rms_m: f64,
    /// RMS of the modelled pulley angles' relative error.
    pub psi_rel_rms: f64,
}

impl Fit {
    /// Ψᵢ the fit gives at limb angle θ and elevator height h, rad.
    pub fn psi(&self, i: usize, theta: f64, h: f64) -> f64 {
        let l = self.geometry.cable_length(i, theta, h);
        let r = self.geometry.pulley_radius_m[i];
        if i == 0 {
            self.psi_offset_rad[0] - l / r
        } else {
            l / r - self.psi_offset_rad[1]
        }
    }
}

/// Weighted least squares of y ≈ a + b x with weights w: (a, b).
fn line(points: &[(f64, f64, f64)]) -> (f64, f64) {
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, w) in points {
        let w2 = w * w;
        s += w2;
        sx += w2 * x;
        sy += w2 * y;
        sxx += w2 * x * x;
        sxy += w2 * x * y;
    }
    let det = s * sxx - sx * sx;
    ((sy * sxx - sx * sxy) / det, (s * sxy - sx * sy) / det)
}

/// The fit at a given Z, with its cost.
fn fit_at(z: f64, rows: &[Row]) -> (f64, Fit) {
    let mut g = Geometry {
        limb_length_m: LIMB_LENGTH_M,
        pulley_spacing_m: PULLEY_SPACING_M,
        z_m: z,
        zero_above_joint_m: [0.0, 0.0],
        pulley_radius_m: [1.0, 1.0],
    };
    // Each elevator's zero from its unsaturated rows.
    for i in 0..2 {
        let [lo, hi] = SUBJECT_TRAVEL_M[i];
        let free: Vec<f64> = rows
            .iter()
            .filter(|r| r.h[i] > lo + 0.003 && r.h[i] < hi - 0.003)
            .map(|r| g.perpendicular_height(i, r.theta) - r.h[i])
            .collect();
        g.zero_above_joint_m[i] = free.iter().sum::<f64>() / free.len().max(1) as f64;
    }
    let mut h_sq = 0.0;
    for r in rows {
        for i in 0..2 {
            let [lo, hi] = SUBJECT_TRAVEL_M[i];
            let h = g.perpendicular_height(i, r.theta).clamp(lo, hi);
            h_sq += (h - r.h[i]).powi(2);
        }
    }
    let h_rms = (h_sq / (2 * rows.len()) as f64).sqrt();
    // Ψ₁ = c₁ − ℓ₁/r₁, Ψ₂ = ℓ₂/r₂ − c₂ at the table's own heights.
    let mut offset = [0.0; 2];
    let mut rel_sq = 0.0;
    for i in 0..2 {
        let pts: Vec<(f64, f64, f64)> = rows
            .iter()
            .map(|r| (g.cable_length(i, r.theta, r.h[i]), r.psi[i], 1.0 / r.psi[i]))
            .collect();
        let (a, b) = line(&pts);
        g.pulley_radius_m[i] = 1.0 / b.abs();
        offset[i] = if i == 0 { a } else { -a };
        rel_sq += pts
            .iter()
            .map(|&(x, y, _)| ((a + b * x - y) / y).powi(2))
            .sum::<f64>();
    }
    let psi_rel = (rel_sq / (2 * rows.len()) as f64).sqrt();
    let cost = (h_rms / 0.02).powi(2) + (psi_rel / 0.1).powi(2);
    (
        cost,
        Fit {
            geometry: g,
            psi_offset_rad: offset,
            h_rms_m: h_rms,
            psi_rel_rms: psi_rel,
        },
    )
}

/// The fit of the module docs.
pub fn fit() -> Fit {
    let rows = rows();
    let mut best: Option<(f64, Fit)> = None;
    for k in 1200..=2400 {
        let (cost, f) = fit_at(k as f64 / 1000.0, &rows);
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((cost, f));
        }
    }
    match best {
        Some((_, f)) => f,
        None => fit_at(1.7, &rows).1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_b1_is_read_whole() {
        let r = rows();
        assert_eq!(r.len(), 10);
        assert_eq!(r[2].t_s, 245.0);
        assert!((r[2].h[0] - 0.3002).abs() < 1e-12 && (r[2].h[1] - 0.2005).abs() < 1e-12);
    }

    #[test]
    fn the_fit_meets_its_targets() {
        let f = fit();
        assert!(f.h_rms_m < 0.02, "{}", f.h_rms_m);
        assert!(f.psi_rel_rms < 0.10, "{}", f.psi_rel_rms);
        let g = f.geometry;
        assert!((1.5..2.0).contains(&g.z_m), "{g:?}");
        assert!(
            g.pulley_radius_m.iter().all(|r| (0.005..0.015).contains(r)),
            "{g:?}"
        );
    }
}
