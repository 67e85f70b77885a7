//! Where the towers stand for a `[limb]` exercise: each pulley's horizontal distance from the
//! limb's joint and each elevator's zero (H = 0) above it, so that each elevator can keep its
//! cable perpendicular to the limb across the exercise's range within its travel.
//!
//! For a tower at x = ±d, the height that makes the cable perpendicular at limb angle θ is
//! where the limb's normal through the splint, L(cos θ, sin θ) + t(−sin θ, cos θ), meets
//! x = ±d (the corrected Eqs. 25–26). Over the range (widened by [`RANGE_MARGIN_DEG`] either
//! side: the limb overshoots its ends a little at each reversal) those heights span more the
//! farther the tower stands, roughly d |cot θ_min − cot θ_max|. Each tower is then placed as
//! far out as its elevator's travel (less [`TRAVEL_MARGIN_M`] at each end) still spans them,
//! up to [`FARTHEST_M`] (a longer cable turns less for a millimetre of elevator error), and
//! never nearer than [`CLEARANCE_M`] beyond the farthest the limb reaches on its side; its
//! zero centres the heights in the travel. On the side where the body lies (the fixed segment
//! and what lies beyond it, on the bed or the seat), a cable square to the limb heads down
//! towards the body once the limb is past upright: there the tower may stand no farther out
//! than where the cable's height, over the whole range, stays above the body's top
//! (`Limb::body`). Where no tower both clears the limb and is spanned by its elevator's travel
//! (and clears the body), the exercise cannot keep its cable perpendicular: an error naming the
//! range's keys.

use crate::error::Result;
use crate::scenario::Scenario;

/// Between the limb's farthest point on a tower's side (its outline: the joints and the toes
/// or the hand) and the tower's axis, m: room for the column and the pulley's motor, which
/// the paper does not size (rehabsim's allowance).
pub const CLEARANCE_M: f64 = 0.15;
/// The farthest a tower is placed from the limb's joint, m (the dummy arm's pulley 2 stands
/// 1.74 m away).
pub const FARTHEST_M: f64 = 1.8;
/// Travel kept free at each end of an elevator's, m.
pub const TRAVEL_MARGIN_M: f64 = 0.01;
/// The range is widened by this either side for the placement, deg.
pub const RANGE_MARGIN_DEG: f64 = 1.0;
/// The search's step in the tower's distance, m.
const STEP_M: f64 = 0.001;

/// The towers' placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Each pulley's x from the limb's joint (pulley 1 negative), m.
    pub pulley_x_m: [f64; 2],
    /// Each elevator's zero above the limb's joint, m.
    pub zero_above_joint_m: [f64; 2],
    /// How far the limb reaches towards each tower over the range, m.
    pub reach_m: [f64; 2],
    /// The span of perpendicular heights each elevator travels, m.
    pub span_m: [f64; 2],
}

/// What the placement works from.
pub struct Limb<'a> {
    /// The joint's name, for the error.
    pub joint: &'a str,
    /// Joint to splint, m.
    pub splint_m: f64,
    /// The limb's joint centres and end in its body frame (x along the splint's segment), m.
    pub outline: &'a [[f64; 2]],
    /// The side the body lies on (0: pulley 1's, −x; 1: pulley 2's) and the height above the
    /// joint it reaches there, m.
    pub body: (usize, f64),
}

/// The height above the joint where the limb's normal through the splint meets x = `x`.
fn perpendicular_at(splint_m: f64, theta: f64, x: f64) -> f64 {
    let (s, c) = theta.sin_cos();
    let t = (x - splint_m * c) / -s;
    splint_m * s + t * c
}

/// The angles the placement covers: the range widened by the margin, every half degree.
fn angles(range_deg: [f64; 2]) -> Vec<f64> {
    let (lo, hi) = (
        range_deg[0] - RANGE_MARGIN_DEG,
        range_deg[1] + RANGE_MARGIN_DEG,
    );
    let n = ((hi - lo) / 0.5).ceil() as usize;
    (0..=n)
        .map(|k| (lo + (hi - lo) * k as f64 / n as f64).to_radians())
        .collect()
}

/// Places the towers for `limb` over `range_deg` (θ_min, θ_max) within each elevator's
/// `travel_m` (`rig`: the rig's URDF, for the error).
pub fn place(
    scenario: &Scenario,
    limb: &Limb,
    range_deg: [f64; 2],
    travel_m: [[f64; 2]; 2],
    rig: &str,
) -> Result<Placement> {
    let thetas = angles(range_deg);
    let mut out = Placement {
        pulley_x_m: [0.0; 2],
        zero_above_joint_m: [0.0; 2],
        reach_m: [0.0; 2],
        span_m: [0.0; 2],
    };
    for i in 0..2 {
        let side = if i == 0 { -1.0 } else { 1.0 };
        let reach = thetas
            .iter()
            .flat_map(|&th| {
                let (s, c) = f64::sin_cos(th);
                limb.outline
                    .iter()
                    .map(move |p| side * (p[0] * c - p[1] * s))
            })
            .fold(0.0f64, f64::max);
        let nearest = reach + CLEARANCE_M;
        let heights = |d: f64| -> [f64; 2] {
            thetas
                .iter()
                .map(|&th| perpendicular_at(limb.splint_m, th, side * d))
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[a, b], y| {
                    [a.min(y), b.max(y)]
                })
        };
        let [lo, hi] = travel_m[i];
        let room = hi - lo - 2.0 * TRAVEL_MARGIN_M;
        let steps = ((FARTHEST_M - nearest) / STEP_M).floor().max(0.0) as usize;
        let (body_side, body_top) = limb.body;
        let clears = |[a, _]: [f64; 2]| i != body_side || a >= body_top;
        let fits = (0..=steps)
            .map(|k| FARTHEST_M - k as f64 * STEP_M)
            .map(|d| (d, heights(d)))
            .find(|&(_, [a, b])| b - a <= room && clears([a, b]));
        let Some((d, [a, b])) = fits else {
            let [a, b] = heights(nearest);
            if !clears([a, b]) {
                return Err(scenario.error_at(
                    "exercise.theta_min_deg",
                    format!(
                        "cannot keep cable {} perpendicular to the {} across exercise.theta_min_deg..theta_max_deg = {}..{} deg: even with its tower as near as the limb allows ({nearest:.3} m from the joint: the limb reaches {reach:.3} m that way, and {CLEARANCE_M} m clear), the cable square to the limb comes down to {a:.3} m above the joint, into the body lying on that side (its top {body_top} m above the joint); narrow the range, or move the splint farther from the joint",
                        i + 1,
                        limb.joint,
                        range_deg[0],
                        range_deg[1],
                    ),
                ));
            }
            return Err(scenario.error_at(
                "exercise.theta_min_deg",
                format!(
                    "cannot keep cable {} perpendicular to the {} across exercise.theta_min_deg..theta_max_deg = {}..{} deg: with its tower as near as the limb allows ({nearest:.3} m from the joint: the limb reaches {reach:.3} m that way, and {CLEARANCE_M} m clear), elevator {} would have to travel {:.3} m, and joint 'elevator{}' of {rig} travels {:.3} m ({TRAVEL_MARGIN_M} m kept free at each end); narrow the range, or give the elevator a longer travel",
                    i + 1,
                    limb.joint,
                    range_deg[0],
                    range_deg[1],
                    i + 1,
                    b - a,
                    i + 1,
                    hi - lo
                ),
            ));
        };
        out.pulley_x_m[i] = side * d;
        out.zero_above_joint_m[i] = 0.5 * (a + b) - 0.5 * (lo + hi);
        out.reach_m[i] = reach;
        out.span_m[i] = b - a;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario() -> Scenario {
        Scenario::from_text(
            "[scenario]\nname = \"t\"\nrobot = \"romres\"\nduration_s = 1.0\n",
            "t.toml",
            std::path::Path::new("."),
            &[],
        )
        .unwrap()
    }

    #[test]
    fn the_towers_keep_the_perpendicular_heights_within_the_travel_and_clear_of_the_limb() {
        let outline = [[0.0, 0.0], [0.43, 0.0]];
        let limb = Limb {
            joint: "knee",
            splint_m: 0.3,
            outline: &outline,
            body: (0, -1.0),
        };
        let travel = [[0.15, 0.7], [0.15, 0.7]];
        let p = place(&scenario(), &limb, [60.0, 120.0], travel, "rig").unwrap();
        for i in 0..2 {
            let d = p.pulley_x_m[i].abs();
            assert!(d >= p.reach_m[i] + CLEARANCE_M - 1e-9, "{p:?}");
            assert!((p.reach_m[i] - 0.43 * 59f64.to_radians().cos()).abs() < 1e-9);
            assert!(p.span_m[i] <= 0.55 - 2.0 * TRAVEL_MARGIN_M + 1e-12, "{p:?}");
            for deg in [60.0f64, 75.0, 90.0, 105.0, 120.0] {
                let h = perpendicular_at(0.3, deg.to_radians(), p.pulley_x_m[i])
                    - p.zero_above_joint_m[i];
                assert!(h > 0.15 && h < 0.7, "{i} {deg}: {h}");
            }
        }
        // The same limb over a range no travel spans.
        assert!(place(&scenario(), &limb, [20.0, 160.0], travel, "rig").is_err());
        // A body on pulley 1's side, 0.1 m high: past upright the tower comes nearer, so that
        // the cable stays above it.
        let body = Limb {
            body: (0, 0.1),
            ..limb
        };
        let q = place(&scenario(), &body, [60.0, 120.0], travel, "rig").unwrap();
        assert!(q.pulley_x_m[0] > p.pulley_x_m[0], "{q:?} {p:?}");
        let lowest = perpendicular_at(0.3, 121f64.to_radians(), q.pulley_x_m[0]);
        assert!(lowest >= 0.1 - 1e-9, "{lowest}");
    }

    #[test]
    fn the_normal_through_the_splint_meets_the_tower_at_the_perpendicular_height() {
        // A vertical limb: horizontal cables at the splint's height.
        assert!((perpendicular_at(0.4, std::f64::consts::FRAC_PI_2, 1.0) - 0.4).abs() < 1e-12);
        // At 45°, the normal falls 1 m per metre towards +x.
        let th = std::f64::consts::FRAC_PI_4;
        let s = 0.4 * th.cos();
        assert!((perpendicular_at(0.4, th, s + 1.0) - (s - 1.0)).abs() < 1e-12);
    }
}
