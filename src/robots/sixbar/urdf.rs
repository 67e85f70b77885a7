//! The six-bar as URDF: the spanning tree world{A: crank{D: coupler}, B: rocker, G: thigh{H:
//! shank}} with the pins as frames, and the two loop-closing pins C (coupler–rocker) and E
//! (coupler–shank) as `<rehabsim:loop>` elements. Every link frame sits at its joint to the
//! parent, aligned with the world, at the pose of heel strike (0 % of the gait cycle): all
//! joint coordinates are 0 there and both loops close. The crank's axis is chosen so that its
//! coordinate grows as the gait cycle advances (`0 -1 0` for a counter-clockwise crank,
//! `0 1 0` for a clockwise one): gait fraction = crank coordinate / 2π.
//!
//! Masses are an aluminium device: each link is built of rectangular bars between its pins
//! (binary links one bar, ternary links the triangle of three), [`SECTION_M`] in section,
//! [`DENSITY_KG_M3`]; each bar a slender rod (m l² / 12 about its middle). The crank also
//! carries the drive's reflected rotor inertia ([`REFLECTED_ROTOR_INERTIA_KGM2`]).

use super::geometry::{Design, Pose, LINKS, P2};
use std::fmt::Write;

/// The crank motor's rotor inertia reflected through its gearbox onto the crank (kg·m²): a
/// 5·10⁻⁶ kg·m² rotor behind 100:1, the size of motor that gives 120 N·m peak at the crank
/// from about 1.2 N·m. Added to the crank link's own inertia. (Without it the crank link
/// weighs 33 g against a 0.84 kg shank, and rapier's loop closures need about 100 solver
/// iterations to carry a crank impulse through the linkage within 1 %: a real drive is never
/// that light.)
pub const REFLECTED_ROTOR_INERTIA_KGM2: f64 = 0.05;

/// Bar section: 30 mm × 10 mm (m).
pub const SECTION_M: (f64, f64) = (0.030, 0.010);
/// Aluminium 6061 (kg/m³).
pub const DENSITY_KG_M3: f64 = 2700.0;

/// A link of bars between every pair of its pins (one bar for two pins, a triangle for
/// three): its mass (kg), centre of mass (in the pins' frame, m) and inertia about it (kg·m²).
pub fn bar_inertia(pins: &[P2]) -> (f64, P2, f64) {
    let per_m = SECTION_M.0 * SECTION_M.1 * DENSITY_KG_M3;
    let mut bars: Vec<(P2, P2)> = vec![];
    for i in 0..pins.len() {
        for j in i + 1..pins.len() {
            bars.push((pins[i], pins[j]));
        }
    }
    let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
    let mut parts = vec![];
    for (p, q) in bars {
        let l = (q[0] - p[0]).hypot(q[1] - p[1]);
        let mi = per_m * l;
        let c = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
        m += mi;
        mx += mi * c[0];
        my += mi * c[1];
        parts.push((mi, c, mi * l * l / 12.0));
    }
    let com = [mx / m, my / m];
    let i = parts
        .iter()
        .map(|(mi, c, ic)| ic + mi * ((c[0] - com[0]).powi(2) + (c[1] - com[1]).powi(2)))
        .sum();
    (m, com, i)
}

/// The URDF of a design; `comment` goes at the top (what produced it). `None` when the design
/// does not assemble at heel strike (its pose there is the URDF's zero).
pub fn write(d: &Design, comment: &str) -> Option<String> {
    let p: Pose = d.pose(d.crank_angle(0.0))?;
    let pins = p.link_pins();
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(s, "<!-- {} -->", comment.replace("--", "- -"));
    let _ = writeln!(s, r#"<robot name="sixbar" xmlns:rehabsim="urn:rehabsim">"#);
    let _ = writeln!(s, r#"  <link name="world"/>"#);
    let xz = |v: P2| format!("{:.9} 0 {:.9}", v[0], v[1]);
    let sub = |a: P2, b: P2| [a[0] - b[0], a[1] - b[1]];
    // (joint, parent, link index, origin in the parent frame, crank-style axis)
    let axis_crank = if d.crank_direction > 0.0 {
        "0 -1 0"
    } else {
        "0 1 0"
    };
    let joints = [
        ("crank_joint", "world", 0, p.a, axis_crank),
        ("coupler_joint", "crank", 1, sub(p.d, p.a), "0 -1 0"),
        ("rocker_joint", "world", 2, p.b, "0 -1 0"),
        ("hip_joint", "world", 3, p.g, "0 -1 0"),
        ("knee_joint", "thigh", 4, sub(p.h, p.g), "0 -1 0"),
    ];
    for (joint, parent, li, origin, axis) in joints {
        let name = LINKS[li];
        let (m, com, mut i) = bar_inertia(&pins[li]);
        if li == 0 {
            i += REFLECTED_ROTOR_INERTIA_KGM2;
        }
        let base = pins[li][0];
        let _ = writeln!(s, r#"  <joint name="{joint}" type="continuous">"#);
        let _ = writeln!(s, r#"    <parent link="{parent}"/><child link="{name}"/>"#);
        let _ = writeln!(
            s,
            r#"    <origin xyz="{}" rpy="0 0 0"/><axis xyz="{axis}"/>"#,
            xz(origin)
        );
        let _ = writeln!(s, "  </joint>");
        let _ = writeln!(s, r#"  <link name="{name}">"#);
        let _ = writeln!(
            s,
            r#"    <inertial><origin xyz="{}" rpy="0 0 0"/><mass value="{m:.9}"/>"#,
            xz(sub(com, base))
        );
        let _ = writeln!(
            s,
            r#"      <inertia ixx="{i:.9e}" ixy="0" ixz="0" iyy="{i:.9e}" iyz="0" izz="{i:.9e}"/></inertial>"#
        );
        let _ = writeln!(s, "  </link>");
    }
    // The pins that are not a joint of the tree, as frames.
    let frames = [
        ("coupler_C", "coupler", p.c, p.d),
        ("coupler_E", "coupler", p.e, p.d),
        ("rocker_C", "rocker", p.c, p.b),
        ("shank_E", "shank", p.e, p.h),
        ("ankle", "shank", p.k, p.h),
    ];
    for (frame, link, at, base) in frames {
        let _ = writeln!(s, r#"  <joint name="{frame}_joint" type="fixed">"#);
        let _ = writeln!(s, r#"    <parent link="{link}"/><child link="{frame}"/>"#);
        let _ = writeln!(
            s,
            r#"    <origin xyz="{}" rpy="0 0 0"/>"#,
            xz(sub(at, base))
        );
        let _ = writeln!(s, "  </joint>");
        let _ = writeln!(s, r#"  <link name="{frame}"/>"#);
    }
    let _ = writeln!(
        s,
        r#"  <rehabsim:loop name="close_C" frame1="coupler_C" frame2="rocker_C"/>"#
    );
    let _ = writeln!(
        s,
        r#"  <rehabsim:loop name="close_E" frame1="coupler_E" frame2="shank_E"/>"#
    );
    let _ = writeln!(s, "</robot>");
    Some(s)
}
