//! A small multilayer perceptron on nalgebra: one hidden ReLU layer (the six-bar paper's
//! human-torque estimator h(F_sh, F_th, θ, θ̇) is 4 → 32 → 1, Eqs. 10–12), its gradient by
//! backpropagation, and the Adam optimiser with an L2 penalty.
//!
//! Inputs and target are standardised with the training set's means and deviations, which the
//! network keeps: [`Mlp::predict`] takes raw inputs and returns the target in its own unit.
//!
//! Parameters live in one flat vector, in this order (the weights file's too):
//! `w1` (hidden × inputs, row-major: row j holds hidden unit j's input weights), `b1`
//! (hidden), `w2` (hidden: the output's weight from each hidden unit), `b2` (1). That is the
//! layout of a PyTorch `nn.Sequential(nn.Linear(4, 32), nn.ReLU(), nn.Linear(32, 1))`'s
//! `state_dict` (`0.weight`, `0.bias`, `2.weight`, `2.bias`), see `scripts/`.
//!
//! Adam (Kingma & Ba 2015, Algorithm 1): m ← β₁m + (1−β₁)g, v ← β₂v + (1−β₂)g²,
//! m̂ = m/(1−β₁ᵗ), v̂ = v/(1−β₂ᵗ), θ ← θ − α m̂/(√v̂ + ε); the L2 term adds λθ to g (weights
//! only, not biases), as PyTorch's `Adam(weight_decay=λ)` does.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A one-hidden-layer ReLU network with its input and output standardisation.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// Inputs.
    pub inputs: usize,
    /// Hidden units.
    pub hidden: usize,
    /// The parameters, flat (see the module docs).
    pub params: Vec<f64>,
    /// Mean of each input over the training set.
    pub input_mean: Vec<f64>,
    /// Standard deviation of each input (1 where it is 0).
    pub input_std: Vec<f64>,
    /// Mean of the target.
    pub output_mean: f64,
    /// Standard deviation of the target (1 where it is 0).
    pub output_std: f64,
}

impl Mlp {
    /// A network with He-initialised weights (normal, σ = √(2/fan-in), by Box–Muller from
    /// a seeded ChaCha8), zero biases and identity standardisation.
    pub fn new(inputs: usize, hidden: usize, seed: u64) -> Mlp {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut normal = || {
            let (u1, u2): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        let n = Mlp::param_count(inputs, hidden);
        let mut params = vec![0.0; n];
        let s1 = (2.0 / inputs as f64).sqrt();
        let s2 = (2.0 / hidden as f64).sqrt();
        for p in params.iter_mut().take(hidden * inputs) {
            *p = s1 * normal();
        }
        for i in 0..hidden {
            params[hidden * inputs + hidden + i] = s2 * normal();
        }
        Mlp {
            inputs,
            hidden,
            params,
            input_mean: vec![0.0; inputs],
            input_std: vec![1.0; inputs],
            output_mean: 0.0,
            output_std: 1.0,
        }
    }

    /// Parameters of an `inputs` → `hidden` → 1 network.
    pub fn param_count(inputs: usize, hidden: usize) -> usize {
        hidden * inputs + 2 * hidden + 1
    }

    /// Whether parameter `i` is a weight (the L2 penalty's), not a bias.
    pub fn is_weight(&self, i: usize) -> bool {
        let (h, n) = (self.hidden, self.inputs);
        i < h * n || (h * n + h..h * n + 2 * h).contains(&i)
    }

    fn layers(&self) -> (DMatrix<f64>, DVector<f64>, DVector<f64>, f64) {
        let (h, n) = (self.hidden, self.inputs);
        let p = &self.params;
        (
            DMatrix::from_row_slice(h, n, &p[..h * n]),
            DVector::from_column_slice(&p[h * n..h * n + h]),
            DVector::from_column_slice(&p[h * n + h..h * n + 2 * h]),
            p[h * n + 2 * h],
        )
    }

    /// Standardised inputs.
    fn standardise(&self, x: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            self.inputs,
            (0..self.inputs).map(|i| (x[i] - self.input_mean[i]) / self.input_std[i]),
        )
    }

    /// The network's output for raw inputs `x`, in the target's unit.
    pub fn predict(&self, x: &[f64]) -> f64 {
        let (w1, b1, w2, b2) = self.layers();
        let a = (w1 * self.standardise(x) + b1).map(|z| z.max(0.0));
        self.output_mean + self.output_std * (w2.dot(&a) + b2)
    }

    /// Mean squared error on standardised targets over `batch` (inputs, target) plus
    /// ½λ|w|², and its gradient with respect to [`Mlp::params`].
    pub fn loss_and_gradient(&self, batch: &[(Vec<f64>, f64)], l2: f64) -> (f64, Vec<f64>) {
        let (w1, b1, w2, b2) = self.layers();
        let (h, n) = (self.hidden, self.inputs);
        let mut g = vec![0.0; self.params.len()];
        let mut loss = 0.0;
        let m = batch.len().max(1) as f64;
        for (x, y) in batch {
            let xs = self.standardise(x);
            let z = &w1 * &xs + &b1;
            let a = z.map(|v| v.max(0.0));
            let out = w2.dot(&a) + b2;
            let e = out - (y - self.output_mean) / self.output_std;
            loss += e * e / m;
            // d(e²/m)/d out = 2e/m.
            let d = 2.0 * e / m;
            for j in 0..h {
                g[h * n + h + j] += d * a[j];
                if z[j] > 0.0 {
                    let dz = d * w2[j];
                    g[h * n + j] += dz;
                    for i in 0..n {
                        g[j * n + i] += dz * xs[i];
                    }
                }
            }
            g[h * n + 2 * h] += d;
        }
        for (i, gi) in g.iter_mut().enumerate() {
            if self.is_weight(i) {
                loss += 0.5 * l2 * self.params[i] * self.params[i];
                *gi += l2 * self.params[i];
            }
        }
        (loss, g)
    }
}

/// The weights file's format tag.
pub const FORMAT: &str = "rehabsim-mlp/1";

impl Mlp {
    /// The weights file (JSON): `format`, `inputs` (the input names, in order), `hidden`,
    /// `activation` ("relu"), `input_mean`, `input_std`, `output_mean`, `output_std`, `w1`
    /// (hidden rows of `inputs` numbers), `b1`, `w2` (hidden numbers), `b2`, and `bits`: every
    /// number above as the hex of its IEEE-754 bits, in the order input_mean, input_std,
    /// output_mean, output_std, w1 row by row, b1, w2, b2, so that a file reads back bit for
    /// bit. A file without `bits` (one a script wrote) is read from its numbers.
    pub fn to_json(&self, input_names: &[&str]) -> serde_json::Value {
        let (h, n) = (self.hidden, self.inputs);
        let p = &self.params;
        let all: Vec<f64> = self
            .input_mean
            .iter()
            .chain(&self.input_std)
            .chain([&self.output_mean, &self.output_std])
            .chain(p)
            .copied()
            .collect();
        serde_json::json!({
            "format": FORMAT,
            "inputs": input_names,
            "hidden": h,
            "activation": "relu",
            "input_mean": self.input_mean,
            "input_std": self.input_std,
            "output_mean": self.output_mean,
            "output_std": self.output_std,
            "w1": (0..h).map(|j| p[j * n..(j + 1) * n].to_vec()).collect::<Vec<_>>(),
            "b1": p[h * n..h * n + h],
            "w2": p[h * n + h..h * n + 2 * h],
            "b2": p[h * n + 2 * h],
            "bits": all.iter().map(|x| format!("{:016x}", x.to_bits())).collect::<Vec<_>>().join(""),
        })
    }

    /// Reads a weights file; `file` names it in errors, `inputs` are the input names the
    /// caller feeds, in order, which the file must list.
    pub fn from_json(text: &str, file: &str, inputs: &[&str]) -> Result<Mlp, String> {
        let err = |m: String| format!("{file}: {m}");
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(format!("not JSON: {e}")))?;
        if v["format"] != FORMAT {
            return Err(err(format!(
                "'format' must be \"{FORMAT}\", got {}",
                v["format"]
            )));
        }
        let names: Vec<&str> = v["inputs"]
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_str()).collect())
            .unwrap_or_default();
        if names != inputs {
            return Err(err(format!(
                "'inputs' is {names:?}; this estimator feeds {inputs:?}, in that order"
            )));
        }
        if v["activation"] != "relu" {
            return Err(err(format!(
                "'activation' must be \"relu\", got {}",
                v["activation"]
            )));
        }
        let n = inputs.len();
        let h = v["hidden"]
            .as_u64()
            .filter(|&h| h > 0)
            .ok_or_else(|| err("'hidden' must be a positive integer".into()))?
            as usize;
        let nums = |key: &str, len: usize| -> Result<Vec<f64>, String> {
            let a = v[key]
                .as_array()
                .ok_or_else(|| err(format!("'{key}' must be an array of {len} numbers")))?;
            let x: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
            if x.len() != len || a.len() != len {
                return Err(err(format!(
                    "'{key}' has {} numbers; the {n}-{h}-1 network needs {len}",
                    a.len()
                )));
            }
            Ok(x)
        };
        let num = |key: &str| {
            v[key]
                .as_f64()
                .ok_or_else(|| err(format!("'{key}' must be a number")))
        };
        let rows = v["w1"]
            .as_array()
            .ok_or_else(|| err(format!("'w1' must be {h} rows of {n} numbers")))?;
        if rows.len() != h {
            return Err(err(format!(
                "'w1' has {} rows; 'hidden' says {h}",
                rows.len()
            )));
        }
        let mut params = Vec::with_capacity(Mlp::param_count(n, h));
        for (j, r) in rows.iter().enumerate() {
            let r: Vec<f64> = r
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default();
            if r.len() != n {
                return Err(err(format!(
                    "'w1' row {j} has {} numbers; the network has {n} inputs",
                    r.len()
                )));
            }
            params.extend(r);
        }
        params.extend(nums("b1", h)?);
        params.extend(nums("w2", h)?);
        params.push(num("b2")?);
        let mut net = Mlp {
            inputs: n,
            hidden: h,
            params,
            input_mean: nums("input_mean", n)?,
            input_std: nums("input_std", n)?,
            output_mean: num("output_mean")?,
            output_std: num("output_std")?,
        };
        if let Some(bits) = v["bits"].as_str() {
            let total = 2 * n + 2 + net.params.len();
            if bits.len() != 16 * total || !bits.is_ascii() {
                return Err(err(format!("'bits' must be {total} 16-digit hex numbers")));
            }
            let x: Vec<f64> = (0..total)
                .map(|i| u64::from_str_radix(&bits[16 * i..16 * i + 16], 16).map(f64::from_bits))
                .collect::<Result<_, _>>()
                .map_err(|_| err("'bits' is not hexadecimal".into()))?;
            // The bits are what was written; the numbers are for people and must agree.
            let exact: Vec<f64> = net
                .input_mean
                .iter()
                .chain(&net.input_std)
                .chain([&net.output_mean, &net.output_std])
                .chain(&net.params)
                .copied()
                .collect();
            let mut out = Vec::with_capacity(total);
            for (b, a) in x.into_iter().zip(&exact) {
                if (b - a).abs() > 1e-12 * a.abs().max(1e-300) {
                    return Err(err("'bits' disagrees with the numbers: edited by hand? drop 'bits' to use the numbers".into()));
                }
                out.push(b);
            }
            net.input_mean = out[..n].to_vec();
            net.input_std = out[n..2 * n].to_vec();
            net.output_mean = out[2 * n];
            net.output_std = out[2 * n + 1];
            net.params = out[2 * n + 2..].to_vec();
        }
        if net
            .input_std
            .iter()
            .chain([&net.output_std])
            .any(|s| !(s.is_finite() && *s > 0.0))
        {
            return Err(err("'input_std' and 'output_std' must be positive".into()));
        }
        if net
            .params
            .iter()
            .chain(&net.input_mean)
            .any(|x| !x.is_finite())
        {
            return Err(err("every weight and mean must be finite".into()));
        }
        Ok(net)
    }
}

/// The Adam optimiser's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    /// Step size α.
    pub learning_rate: f64,
    /// β₁.
    pub beta1: f64,
    /// β₂.
    pub beta2: f64,
    /// ε.
    pub epsilon: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    /// Adam with the published defaults (β₁ 0.9, β₂ 0.999, ε 1e-8) for `n` parameters.
    pub fn new(n: usize, learning_rate: f64) -> Adam {
        Adam {
            learning_rate,
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 1e-8,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One update of `params` with gradient `g`.
    pub fn step(&mut self, params: &mut [f64], g: &[f64]) {
        self.t += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let (c1, c2) = (1.0 - b1.powi(self.t), 1.0 - b2.powi(self.t));
        for i in 0..params.len() {
            self.m[i] = b1 * self.m[i] + (1.0 - b1) * g[i];
            self.v[i] = b2 * self.v[i] + (1.0 - b2) * g[i] * g[i];
            let (mh, vh) = (self.m[i] / c1, self.v[i] / c2);
            params[i] -= self.learning_rate * mh / (vh.sqrt() + self.epsilon);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch() -> Vec<(Vec<f64>, f64)> {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..40)
            .map(|_| {
                let x: Vec<f64> = (0..4).map(|_| rng.random_range(-2.0..2.0)).collect();
                let y = (x[0] * x[1]).sin() + 0.5 * x[2] - x[3].abs();
                (x, y)
            })
            .collect()
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let mut net = Mlp::new(4, 32, 7);
        net.input_mean = vec![0.1, -0.2, 0.0, 0.3];
        net.input_std = vec![1.5, 0.7, 1.0, 2.0];
        net.output_mean = 0.2;
        net.output_std = 1.3;
        for p in net.params.iter_mut().skip(4 * 32).take(32) {
            *p = 0.05; // biases off zero, so that the ReLUs' kinks are away from the samples
        }
        let b = batch();
        let (_, g) = net.loss_and_gradient(&b, 1e-3);
        let mut worst = 0.0f64;
        let scale = g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (i, gi) in g.iter().enumerate() {
            let h = 1e-6;
            let (mut up, mut down) = (net.clone(), net.clone());
            up.params[i] += h;
            down.params[i] -= h;
            let fd =
                (up.loss_and_gradient(&b, 1e-3).0 - down.loss_and_gradient(&b, 1e-3).0) / (2.0 * h);
            worst = worst.max((fd - gi).abs() / scale);
        }
        // Central differences at h = 1e-6 are good to about 1e-9 of the gradient's scale.
        assert!(
            worst < 1e-7,
            "largest gradient error {worst} of the largest component"
        );
    }

    #[test]
    fn adam_follows_the_published_update() {
        let mut a = Adam::new(2, 0.01);
        let mut p = vec![1.0, -2.0];
        let gs = [[0.5, -1.0], [0.2, 0.3], [-0.4, 0.1]];
        let (mut m, mut v) = ([0.0f64; 2], [0.0f64; 2]);
        let mut q = p.clone();
        for (t, g) in gs.iter().enumerate() {
            a.step(&mut p, g);
            let t = t as i32 + 1;
            for i in 0..2 {
                m[i] = 0.9 * m[i] + 0.1 * g[i];
                v[i] = 0.999 * v[i] + 0.001 * g[i] * g[i];
                let mh = m[i] / (1.0 - 0.9f64.powi(t));
                let vh = v[i] / (1.0 - 0.999f64.powi(t));
                q[i] -= 0.01 * mh / (vh.sqrt() + 1e-8);
            }
        }
        assert_eq!(p, q);
        // The first step moves every parameter by the learning rate, against its gradient.
        let mut b = Adam::new(1, 0.01);
        let mut x = vec![0.0];
        b.step(&mut x, &[123.0]);
        assert!((x[0] + 0.01).abs() < 1e-9, "{}", x[0]);
    }

    const NAMES: [&str; 4] = ["f_sh_n", "f_th_n", "crank_rad", "crank_radps"];

    #[test]
    fn the_weights_file_reads_back_bit_for_bit_and_bad_files_are_errors() {
        let mut net = Mlp::new(4, 32, 5);
        net.input_mean = vec![0.1, 1.0 / 3.0, -2.5, 7.0];
        net.input_std = vec![1.0, 0.1 + 0.2, 2.0, 3.0];
        net.output_mean = std::f64::consts::PI;
        let text = serde_json::to_string(&net.to_json(&NAMES)).unwrap();
        let back = Mlp::from_json(&text, "w.json", &NAMES).unwrap();
        let bits = |n: &Mlp| {
            n.params
                .iter()
                .chain(&n.input_std)
                .map(|p| p.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&back), bits(&net));
        assert_eq!(back.output_mean.to_bits(), net.output_mean.to_bits());
        // Without the bits, from the numbers.
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v.as_object_mut().unwrap().remove("bits");
        let approx = Mlp::from_json(&v.to_string(), "w.json", &NAMES).unwrap();
        let x = [3.0, -1.0, 0.5, 2.9];
        assert!((approx.predict(&x) - net.predict(&x)).abs() < 1e-12);
        // Wrong shape, wrong inputs, bad numbers.
        let mut w = v.clone();
        w["b1"] = serde_json::json!([0.0, 1.0]);
        assert!(Mlp::from_json(&w.to_string(), "w.json", &NAMES)
            .unwrap_err()
            .contains("'b1' has 2 numbers"));
        assert!(Mlp::from_json(&v.to_string(), "w.json", &NAMES[..3])
            .unwrap_err()
            .contains("'inputs'"));
        let mut w = v.clone();
        w["input_std"][0] = serde_json::json!(0.0);
        assert!(Mlp::from_json(&w.to_string(), "w.json", &NAMES)
            .unwrap_err()
            .contains("positive"));
        assert!(Mlp::from_json("{", "w.json", &NAMES)
            .unwrap_err()
            .starts_with("w.json: not JSON"));
    }

    #[test]
    fn training_fits_a_smooth_function_and_repeats_bit_for_bit() {
        let b = batch();
        let train = |seed| {
            let mut net = Mlp::new(4, 32, seed);
            let mut adam = Adam::new(net.params.len(), 1e-2);
            let first = net.loss_and_gradient(&b, 0.0).0;
            for _ in 0..600 {
                let (_, g) = net.loss_and_gradient(&b, 1e-5);
                adam.step(&mut net.params, &g);
            }
            (first, net.loss_and_gradient(&b, 0.0).0, net)
        };
        let (first, last, net) = train(11);
        assert!(last < 0.05 * first, "{first} -> {last}");
        let (_, _, again) = train(11);
        let bits = |n: &Mlp| n.params.iter().map(|p| p.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&net), bits(&again));
        assert_ne!(bits(&net), bits(&train(12).2));
    }
}
