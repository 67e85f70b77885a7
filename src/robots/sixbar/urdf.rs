//! The six-bar as URDF: the spanning tree world{A: crank{D: coupler}, B: rocker, G: thigh{H:
//! shank}} with the pins as frames, and the two loop-closing pins C (coupler–rocker) and E
//! (coupler–shank) as `<rehabsim:loop>` elements. Every link frame sits at its joint to the
//! parent, aligned with the world, at the pose of heel strike (0 % of the gait cycle): all
//! joint coordinates are 0 there and both loops close. The crank's axis is chosen so that its
//! coordinate grows as the gait cycle advances (`0 -1 0` for a counter-clockwise crank,
//! `0 1 0` for a clockwise one): gait fraction = crank coordinate / 2π.
//!
//! The bilateral trainer ([`write_bilateral`], the paper's Fig. 1a) is two copies of the
//! linkage on one crank: world{A: crank{D_right: coupler_right, D_left: coupler_left}, B:
//! rocker_right, B: rocker_left, G: thigh_right{H: shank_right}, G: thigh_left{H:
//! shank_left}}, every name of a side's link, joint, frame and loop suffixed `_right` or
//! `_left` (the crank's not: there is one). The right side is at heel strike at the URDF's
//! zero, the left a given fraction of the cycle behind it (half a cycle on the paper's
//! device); both in the one sagittal plane, their crank pins that fraction of a turn apart on
//! the one crank.
//!
//! Masses are an aluminium device: each link is built of rectangular bars between its pins
//! (binary links one bar, ternary links the triangle of three), [`SECTION_M`] in section,
//! [`DENSITY_KG_M3`]; each bar a slender rod (m l² / 12 about its middle). The crank also
//! carries the drive's reflected rotor inertia ([`REFLECTED_ROTOR_INERTIA_KGM2`]); the
//! bilateral crank is the two crank arms A–D (one bar each) and the one rotor.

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

/// The suffixes of the bilateral trainer's two sides' names, right then left.
pub const SIDE_SUFFIXES: [&str; 2] = ["_right", "_left"];

/// A link of bars between every pair of its pins (one bar for two pins, a triangle for
/// three): its mass (kg), centre of mass (in the pins' frame, m) and inertia about it (kg·m²).
pub fn bar_inertia(pins: &[P2]) -> (f64, P2, f64) {
    let mut bars: Vec<(P2, P2)> = vec![];
    for i in 0..pins.len() {
        for j in i + 1..pins.len() {
            bars.push((pins[i], pins[j]));
        }
    }
    bars_inertia(&bars)
}

/// A link of the given bars: its mass (kg), centre of mass (m) and inertia about it (kg·m²).
fn bars_inertia(bars: &[(P2, P2)]) -> (f64, P2, f64) {
    let per_m = SECTION_M.0 * SECTION_M.1 * DENSITY_KG_M3;
    let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
    let mut parts = vec![];
    for &(p, q) in bars {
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

fn xz(v: P2) -> String {
    format!("{:.9} 0 {:.9}", v[0], v[1])
}

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// The crank's axis: its coordinate grows with the gait.
fn crank_axis(d: &Design) -> &'static str {
    if d.crank_direction > 0.0 {
        "0 -1 0"
    } else {
        "0 1 0"
    }
}

/// The file's first lines: the XML declaration, `comment`, the robot element and its world.
fn head(s: &mut String, comment: &str) {
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(s, "<!-- {} -->", comment.replace("--", "- -"));
    let _ = writeln!(s, r#"<robot name="sixbar" xmlns:rehabsim="urn:rehabsim">"#);
    let _ = writeln!(s, r#"  <link name="world"/>"#);
}

/// A continuous joint and its child link: mass `m`, centre of mass `com_rel` (in the link's
/// frame) and inertia `i`.
fn joint_and_link(
    s: &mut String,
    (joint, parent, name): (&str, &str, &str),
    origin: P2,
    axis: &str,
    (m, com_rel, i): (f64, P2, f64),
) {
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
        xz(com_rel)
    );
    let _ = writeln!(
        s,
        r#"      <inertia ixx="{i:.9e}" ixy="0" ixz="0" iyy="{i:.9e}" iyz="0" izz="{i:.9e}"/></inertial>"#
    );
    let _ = writeln!(s, "  </link>");
}

/// One side's moving links but the crank, at pose `p` (its URDF zero), every name suffixed
/// `sfx`; the one-leg trainer's `crank` link first when `crank` is given (its axis).
fn side_links(s: &mut String, p: &Pose, sfx: &str, crank: Option<&str>) {
    let pins = p.link_pins();
    let n = |base: &str| format!("{base}{sfx}");
    let joints = [
        ("crank_joint".to_string(), "world".to_string(), 0, p.a),
        (n("coupler_joint"), "crank".into(), 1, sub(p.d, p.a)),
        (n("rocker_joint"), "world".into(), 2, p.b),
        (n("hip_joint"), "world".into(), 3, p.g),
        (n("knee_joint"), n("thigh"), 4, sub(p.h, p.g)),
    ];
    for (joint, parent, li, origin) in joints {
        let axis = match (li, crank) {
            (0, None) => continue,
            (0, Some(axis)) => axis,
            _ => "0 -1 0",
        };
        let name = if li == 0 {
            "crank".into()
        } else {
            n(LINKS[li])
        };
        let (m, com, mut i) = bar_inertia(&pins[li]);
        if li == 0 {
            i += REFLECTED_ROTOR_INERTIA_KGM2;
        }
        let base = pins[li][0];
        joint_and_link(
            s,
            (&joint, &parent, &name),
            origin,
            axis,
            (m, sub(com, base), i),
        );
    }
}

/// One side's pins that are not a joint of the tree, as frames, and its two loops.
fn side_frames(s: &mut String, p: &Pose, sfx: &str) -> Vec<String> {
    let frames = [
        ("coupler_C", "coupler", p.c, p.d),
        ("coupler_E", "coupler", p.e, p.d),
        ("rocker_C", "rocker", p.c, p.b),
        ("shank_E", "shank", p.e, p.h),
        ("ankle", "shank", p.k, p.h),
    ];
    for (frame, link, at, base) in frames {
        let _ = writeln!(s, r#"  <joint name="{frame}{sfx}_joint" type="fixed">"#);
        let _ = writeln!(
            s,
            r#"    <parent link="{link}{sfx}"/><child link="{frame}{sfx}"/>"#
        );
        let _ = writeln!(
            s,
            r#"    <origin xyz="{}" rpy="0 0 0"/>"#,
            xz(sub(at, base))
        );
        let _ = writeln!(s, "  </joint>");
        let _ = writeln!(s, r#"  <link name="{frame}{sfx}"/>"#);
    }
    vec![
        format!(
            r#"  <rehabsim:loop name="close_C{sfx}" frame1="coupler_C{sfx}" frame2="rocker_C{sfx}"/>"#
        ),
        format!(
            r#"  <rehabsim:loop name="close_E{sfx}" frame1="coupler_E{sfx}" frame2="shank_E{sfx}"/>"#
        ),
    ]
}

/// The URDF of a design; `comment` goes at the top (what produced it). `None` when the design
/// does not assemble at heel strike (its pose there is the URDF's zero).
pub fn write(d: &Design, comment: &str) -> Option<String> {
    let p: Pose = d.pose(d.crank_angle(0.0))?;
    let mut s = String::new();
    head(&mut s, comment);
    side_links(&mut s, &p, "", Some(crank_axis(d)));
    let loops = side_frames(&mut s, &p, "");
    for l in loops {
        let _ = writeln!(s, "{l}");
    }
    let _ = writeln!(s, "</robot>");
    Some(s)
}

/// The bilateral trainer's URDF (the module docs): two copies of design `d` on one crank, the
/// left `left_phase` of a gait cycle (a fraction in [0, 1)) behind the right; `comment` at the
/// top. `None` when a side does not assemble at the URDF's zero.
pub fn write_bilateral(d: &Design, left_phase: f64, comment: &str) -> Option<String> {
    let sides = [
        d.pose(d.crank_angle(0.0))?,
        d.pose(d.crank_angle(-left_phase))?,
    ];
    let mut s = String::new();
    head(&mut s, comment);
    // The crank: an arm A–D to each side's crank pin, and the rotor.
    let (m, com, i) = bars_inertia(&[(sides[0].a, sides[0].d), (sides[1].a, sides[1].d)]);
    joint_and_link(
        &mut s,
        ("crank_joint", "world", "crank"),
        sides[0].a,
        crank_axis(d),
        (m, sub(com, sides[0].a), i + REFLECTED_ROTOR_INERTIA_KGM2),
    );
    let mut loops = vec![];
    for (p, sfx) in sides.iter().zip(SIDE_SUFFIXES) {
        side_links(&mut s, p, sfx, None);
        loops.extend(side_frames(&mut s, p, sfx));
    }
    for l in loops {
        let _ = writeln!(s, "{l}");
    }
    let _ = writeln!(s, "</robot>");
    Some(s)
}
