//! Planar linkage geometry shared by closed-loop robots: the position analysis of a dyad (two
//! links meeting at a pin, each pivoting about a known point) and the transmission angle.
//! A four-bar's coupler pin is a dyad on the crank pin and the rocker's ground pivot; a
//! Stephenson III six-bar adds a second dyad on the four-bar's coupler point.

/// The pin of a dyad: the point at distance `lp` from `p` and `lq` from `q`, on the side
/// `branch` picks (+1: to the left of the direction p → q, −1: to its right). `None` when
/// the two circles do not meet (the dyad cannot assemble).
pub fn dyad(p: [f64; 2], lp: f64, q: [f64; 2], lq: f64, branch: f64) -> Option<[f64; 2]> {
    let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
    let d = dx.hypot(dy);
    if d.is_nan() || d <= 0.0 || d > lp + lq || d < (lp - lq).abs() {
        return None;
    }
    // Along p → q to the foot of the pin, then across.
    let a = (lp * lp - lq * lq + d * d) / (2.0 * d);
    let h = (lp * lp - a * a).max(0.0).sqrt();
    let (ux, uy) = (dx / d, dy / d);
    let s = branch.signum();
    Some([p[0] + a * ux - s * h * uy, p[1] + a * uy + s * h * ux])
}

/// The transmission angle at `joint` between the links to `a` and to `b`, in [0, π] rad: how
/// well a force along one link turns the other (π/2 best; near 0 or π the dyad locks).
pub fn transmission_angle(a: [f64; 2], joint: [f64; 2], b: [f64; 2]) -> f64 {
    let (u, v) = (
        [a[0] - joint[0], a[1] - joint[1]],
        [b[0] - joint[0], b[1] - joint[1]],
    );
    let cross = u[0] * v[1] - u[1] * v[0];
    let dot = u[0] * v[0] + u[1] * v[1];
    cross.abs().atan2(dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    #[test]
    fn a_dyad_pin_is_at_both_lengths_on_the_chosen_side() {
        let (p, q) = ([0.1, -0.2], [0.5, 0.3]);
        for branch in [1.0, -1.0] {
            let c = dyad(p, 0.4, q, 0.35, branch).unwrap();
            assert!((dist(c, p) - 0.4).abs() < 1e-12);
            assert!((dist(c, q) - 0.35).abs() < 1e-12);
            // Left of p → q for +1.
            let side = (q[0] - p[0]) * (c[1] - p[1]) - (q[1] - p[1]) * (c[0] - p[0]);
            assert!(side * branch > 0.0, "{branch}: {side}");
        }
        // Too far apart, or one circle inside the other: no pin.
        assert!(dyad(p, 0.1, q, 0.1, 1.0).is_none());
        assert!(dyad(p, 1.0, q, 0.1, 1.0).is_none());
        assert!(dyad(p, 0.3, p, 0.3, 1.0).is_none());
    }

    #[test]
    fn a_grashof_crank_rocker_closes_over_a_whole_turn() {
        // Ground A (0, 0), B (0.35, 0); crank 0.1, coupler 0.4, rocker 0.3 (s + l < p + q).
        let (a, b) = ([0.0, 0.0], [0.35, 0.0]);
        let mut worst = 0.0f64;
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for k in 0..3600 {
            let th = std::f64::consts::TAU * k as f64 / 3600.0;
            let d = [a[0] + 0.1 * th.cos(), a[1] + 0.1 * th.sin()];
            let c = dyad(d, 0.4, b, 0.3, -1.0).expect("the crank turns fully");
            worst = worst
                .max((dist(c, d) - 0.4).abs())
                .max((dist(c, b) - 0.3).abs());
            let mu = transmission_angle(d, c, b);
            lo = lo.min(mu);
            hi = hi.max(mu);
        }
        assert!(worst < 1e-12, "{worst}");
        // The classic bounds: cos μ = (c² + r² − (g ∓ a)²) / (2 c r).
        let mu = |x: f64| ((0.4f64.powi(2) + 0.3f64.powi(2) - x * x) / (2.0 * 0.4 * 0.3)).acos();
        assert!((lo - mu(0.25)).abs() < 1e-4, "{lo} vs {}", mu(0.25));
        assert!((hi - mu(0.45)).abs() < 1e-4, "{hi} vs {}", mu(0.45));
    }

    #[test]
    fn the_transmission_angle_is_between_the_links() {
        let j = [0.0, 0.0];
        assert!(
            (transmission_angle([1.0, 0.0], j, [0.0, 2.0]) - std::f64::consts::FRAC_PI_2).abs()
                < 1e-15
        );
        assert!(
            (transmission_angle([1.0, 0.0], j, [-1.0, 0.0]) - std::f64::consts::PI).abs() < 1e-15
        );
        assert!(transmission_angle([1.0, 0.0], j, [3.0, 0.0]).abs() < 1e-15);
    }
}
