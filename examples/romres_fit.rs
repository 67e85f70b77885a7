//! ROMRES's identification from Table B.1, printed: Z, each elevator's zero, the pulley radii
//! and offsets, and row by row the table's H and Ψ beside the fit's.
//! `cargo run --release --example romres_fit`

use rehabsim::robots::romres::identify::{fit, rows, SUBJECT_TRAVEL_M};

fn main() {
    let f = fit();
    let g = f.geometry;
    println!(
        "Z = {:.3} m (limb joint to pulley 2), X = {} m, L = {} m",
        g.z_m, g.pulley_spacing_m, g.limb_length_m
    );
    for i in 0..2 {
        println!(
            "elevator {}: zero {:.4} m above the limb joint; pulley {}: radius {:.2} mm, offset {:.1} rad",
            i + 1,
            g.zero_above_joint_m[i],
            i + 1,
            1000.0 * g.pulley_radius_m[i],
            f.psi_offset_rad[i]
        );
    }
    println!(
        "fit: H RMS {:.1} mm, Psi relative RMS {:.1} %",
        1000.0 * f.h_rms_m,
        100.0 * f.psi_rel_rms
    );
    println!("\n| t (s) | theta (deg) | H1 table / fit (mm) | H2 table / fit (mm) | Psi1 table / fit (rad) | Psi2 table / fit (rad) |");
    println!("|---|---|---|---|---|---|");
    for r in rows() {
        let h: Vec<f64> = (0..2)
            .map(|i| {
                let [lo, hi] = SUBJECT_TRAVEL_M[i];
                g.perpendicular_height(i, r.theta).clamp(lo, hi)
            })
            .collect();
        println!(
            "| {:.0} | {:.1} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} / {:.2} | {:.2} / {:.2} |",
            r.t_s,
            r.theta.to_degrees(),
            1000.0 * r.h[0],
            1000.0 * h[0],
            1000.0 * r.h[1],
            1000.0 * h[1],
            r.psi[0],
            f.psi(0, r.theta, r.h[0]),
            r.psi[1],
            f.psi(1, r.theta, r.h[1]),
        );
    }
}
