//! Integrators for the papers' analytic models, independent of the physics engine.

/// One classical Runge–Kutta (RK4) step of `ẋ = f(t, x)` from `(t, x)` over `dt`.
pub fn rk4_step<const N: usize>(
    f: &impl Fn(f64, &[f64; N]) -> [f64; N],
    t: f64,
    x: &[f64; N],
    dt: f64,
) -> [f64; N] {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| -> [f64; N] {
        std::array::from_fn(|i| a[i] + s * b[i])
    };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * dt, &add(x, &k1, 0.5 * dt));
    let k3 = f(t + 0.5 * dt, &add(x, &k2, 0.5 * dt));
    let k4 = f(t + dt, &add(x, &k3, dt));
    std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_on_a_harmonic_oscillator() {
        let f = |_t: f64, x: &[f64; 2]| [x[1], -x[0]];
        let err = |dt: f64| {
            let n = (1.0 / dt).round() as usize;
            let mut x = [1.0, 0.0];
            for i in 0..n {
                x = rk4_step(&f, i as f64 * dt, &x, dt);
            }
            (x[0] - 1f64.cos()).abs()
        };
        let order = (err(0.1) / err(0.05)).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}");
    }
}
