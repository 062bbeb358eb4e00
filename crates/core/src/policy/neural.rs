//! The neural duty-cycle policy (thesis eq 5.1–5.3, 5.9; MODEL §12).
//!
//! `h_k = σ(Σ_i w_ik u_i + b_h)` for four hidden units sharing one bias, `y = σ(Σ_k w_k h_k + b_o)`,
//! `n = sin²(w_f y)`, with `σ(z) = 1/(1 + e^{−z})` (eq 4.8, `a = 1`, `c = 0`). Inputs: 1-DOF
//! `(x, ẋ, F̃)` (19 parameters); 2-DOF `(x, ẋ, F_x, y, ẏ, F_y)` relative to the contact point
//! (31 parameters). Parameters are ordered neuron by neuron, as thesis table 5.2 lists them:
//! `[w_11 … w_I1, w_12 … w_I2, w_13 …, w_14 …, b_h, w_1 w_2 w_3 w_4, b_o, w_f]`.

use super::DutyPolicy;
use crate::error::ParamError;

/// Hidden units.
pub const HIDDEN: usize = 4;
/// The largest input count supported (the arm's six).
pub const MAX_INPUTS: usize = 6;

/// A trained network; evaluation is allocation-free and a few dozen flops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeuralPolicy {
    inputs: usize,
    /// `w[k][i]`: weight from input `i` to hidden unit `k`.
    w: [[f64; MAX_INPUTS]; HIDDEN],
    b_h: f64,
    w_o: [f64; HIDDEN],
    b_o: f64,
    w_f: f64,
}

/// The logistic sigmoid `1/(1 + e^{−z})`; saturates to exactly 0 or 1 for large `|z|`, never NaN
/// for finite `z`.
#[inline(always)]
pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

impl NeuralPolicy {
    /// Number of parameters of a network with `inputs` inputs: `4·inputs + 1 + 4 + 1 + 1`.
    pub const fn parameter_count(inputs: usize) -> usize {
        HIDDEN * inputs + 1 + HIDDEN + 2
    }

    /// A network with `inputs` inputs from its parameter vector (order in the module docs).
    pub fn from_params(inputs: usize, p: &[f64]) -> Result<Self, ParamError> {
        if inputs == 0 || inputs > MAX_INPUTS {
            return Err(ParamError::new(
                "inputs",
                inputs as f64,
                format!("must be 1 to {MAX_INPUTS}"),
            ));
        }
        let want = Self::parameter_count(inputs);
        if p.len() != want {
            return Err(ParamError::new(
                "parameters",
                p.len() as f64,
                format!("a network with {inputs} inputs has {want} parameters"),
            ));
        }
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            return Err(ParamError::new(
                format!("parameters[{i}]"),
                p[i],
                "must be finite",
            ));
        }
        let mut w = [[0.0; MAX_INPUTS]; HIDDEN];
        for (k, row) in w.iter_mut().enumerate() {
            row[..inputs].copy_from_slice(&p[k * inputs..(k + 1) * inputs]);
        }
        let o = HIDDEN * inputs;
        let mut w_o = [0.0; HIDDEN];
        w_o.copy_from_slice(&p[o + 1..o + 1 + HIDDEN]);
        Ok(Self {
            inputs,
            w,
            b_h: p[o],
            w_o,
            b_o: p[o + 1 + HIDDEN],
            w_f: p[o + 2 + HIDDEN],
        })
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The parameter vector (order in the module docs).
    pub fn params(&self) -> Vec<f64> {
        let mut p = Vec::with_capacity(Self::parameter_count(self.inputs));
        for row in &self.w {
            p.extend_from_slice(&row[..self.inputs]);
        }
        p.push(self.b_h);
        p.extend_from_slice(&self.w_o);
        p.push(self.b_o);
        p.push(self.w_f);
        p
    }

    /// `n = sin²(w_f y)` for `features` (only the first `inputs` are read).
    #[inline]
    pub fn eval(&self, features: &[f64]) -> f64 {
        let u = &features[..self.inputs];
        let mut z = self.b_o;
        for k in 0..HIDDEN {
            let mut a = self.b_h;
            for (wi, ui) in self.w[k].iter().zip(u) {
                a += wi * ui;
            }
            z += self.w_o[k] * sigmoid(a);
        }
        let s = (self.w_f * sigmoid(z)).sin();
        s * s
    }
}

impl DutyPolicy for NeuralPolicy {
    #[inline]
    fn duty(&mut self, _t: f64, features: &[f64]) -> f64 {
        self.eval(features)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_set_weights_give_the_hand_computed_duty() {
        // Neuron k sees only input k−1 with weight 1 (neuron 4 sees nothing); b_h = 0.
        let mut p = vec![0.0; 19];
        p[0] = 1.0; // w_11
        p[4] = 1.0; // w_22
        p[8] = 1.0; // w_33
        p[12] = 0.5; // b_h
        p[13..17].copy_from_slice(&[1.0, -1.0, 2.0, 0.5]);
        p[17] = -0.25; // b_o
        p[18] = 1.3; // w_f
        let net = NeuralPolicy::from_params(3, &p).unwrap();
        let (x, v, f) = (0.2, -0.4, 1.5);
        let s = |z: f64| 1.0 / (1.0 + (-z).exp());
        let h = [s(x + 0.5), s(v + 0.5), s(f + 0.5), s(0.5)];
        let y = s(h[0] - h[1] + 2.0 * h[2] + 0.5 * h[3] - 0.25);
        let want = (1.3 * y).sin().powi(2);
        assert!((net.eval(&[x, v, f]) - want).abs() < 1e-15);
        assert_eq!(net.params(), p);
    }

    #[test]
    fn parameter_counts_match_the_thesis() {
        assert_eq!(NeuralPolicy::parameter_count(3), 19);
        assert_eq!(NeuralPolicy::parameter_count(6), 31);
        assert!(NeuralPolicy::from_params(3, &[0.0; 18]).is_err());
        let mut p = [0.0; 19];
        p[7] = f64::NAN;
        assert_eq!(
            NeuralPolicy::from_params(3, &p).unwrap_err().field,
            "parameters[7]"
        );
    }

    #[test]
    fn saturated_units_stay_finite() {
        let p = [1e6; 19];
        let net = NeuralPolicy::from_params(3, &p).unwrap();
        for u in [[1e3, -1e3, 1e3], [-1e9, 0.0, 0.0]] {
            let n = net.eval(&u);
            assert!((0.0..=1.0).contains(&n), "{n}");
        }
    }
}
