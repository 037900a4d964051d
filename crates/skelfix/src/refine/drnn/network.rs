//! The deep recurrent network of Park et al. 2016, Sec. 3.1, Eq. 3:
//! `h^l_t = relu(W^l h^l_{t-1} + U^l a^{l-1}_t + b^l)` at the recurrent layer(s),
//! `a^l_t = relu(U^l a^{l-1}_t + b^l)` at the feed-forward ones, `y_t = V a^L_t + c` (linear).
//! Eq. 3 shows no biases; the networks here have them (a standard choice, documented).
//!
//! Three architectures: `drnn` (the paper's: one recurrent hidden layer, default the middle of
//! three), `stacked` (recurrence at every hidden layer) and `lstm` (one LSTM layer, then the
//! linear output), the two alternatives the paper compared and rejected.
//!
//! Parameters live in one flat `f32` vector (what L-BFGS optimises); [`Layout`] says where each
//! matrix sits. Matrices are row-major with the input dimension first (`U` is in x out), so a
//! batch `A (B x in)` maps as `A U`. Batches are time-major: step t of every window is one
//! contiguous `B x dim` block.
//!
//! The hidden layers of each architecture family are one `HiddenLayers` implementation:
//! `drnn` and `stacked` in `rnn.rs` (ReLU recurrence), `lstm` in `lstm.rs`. This file holds
//! what they share: the configuration and parameter layout, the scratch buffers, the linear
//! output layer and the loss.

use super::linalg::{add_bias_rows, col_sums_acc, gemm};
use super::lstm::LstmLayer;
use super::rnn::ReluLayers;
use crate::rng::Rng;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Architecture {
    Drnn,
    Stacked,
    Lstm,
}

/// Shape of a network. Defaults: the paper's 48 -> 3 x 256 ReLU -> 48, recurrence at the middle
/// hidden layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NetworkConfig {
    pub architecture: Architecture,
    pub input_dim: usize,
    pub output_dim: usize,
    /// Hidden layer widths (`lstm` uses the first only).
    pub hidden: Vec<usize>,
    /// Which hidden layer (0-based) has the recurrent connection, for `drnn`.
    pub recurrent_layer: usize,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        NetworkConfig {
            architecture: Architecture::Drnn,
            input_dim: 48,
            output_dim: 48,
            hidden: vec![256, 256, 256],
            recurrent_layer: 1,
        }
    }
}

/// Offsets of one hidden layer's parameters in the flat vector.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerSlots {
    pub input: usize,
    pub width: usize,
    pub u: usize,
    pub w: Option<usize>,
    pub b: usize,
}

/// Where every parameter lives.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub config: NetworkConfig,
    pub layers: Vec<LayerSlots>,
    pub v: usize,
    pub c: usize,
    pub n_params: usize,
}

impl NetworkConfig {
    /// Checks the shape and computes the layout.
    pub fn layout(&self) -> Result<Layout> {
        if self.input_dim == 0 || self.output_dim == 0 {
            return Err(Error::config(
                "input_dim/output_dim",
                format!("{}/{}", self.input_dim, self.output_dim),
                "must be > 0",
            ));
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(Error::config(
                "hidden",
                format!("{:?}", self.hidden),
                "needs at least one layer, all widths > 0",
            ));
        }
        if self.architecture == Architecture::Drnn && self.recurrent_layer >= self.hidden.len() {
            return Err(Error::config(
                "recurrent_layer",
                self.recurrent_layer,
                format!("must index one of the {} hidden layers", self.hidden.len()),
            ));
        }
        let mut off = 0;
        let mut layers = Vec::new();
        let mut input = self.input_dim;
        // The LSTM uses the first width only, with four gates' worth of parameters per unit.
        let (widths, gates): (Vec<usize>, usize) = match self.architecture {
            Architecture::Lstm => (vec![self.hidden[0]], 4),
            Architecture::Drnn | Architecture::Stacked => (self.hidden.clone(), 1),
        };
        for (l, &h) in widths.iter().enumerate() {
            let recurrent = match self.architecture {
                Architecture::Drnn => l == self.recurrent_layer,
                Architecture::Stacked | Architecture::Lstm => true,
            };
            let u = off;
            off += input * h * gates;
            let w = recurrent.then(|| {
                let w = off;
                off += h * h * gates;
                w
            });
            let b = off;
            off += h * gates;
            layers.push(LayerSlots {
                input,
                width: h,
                u,
                w,
                b,
            });
            input = h;
        }
        let v = off;
        off += input * self.output_dim;
        let c = off;
        off += self.output_dim;
        Ok(Layout {
            config: self.clone(),
            layers,
            v,
            c,
            n_params: off,
        })
    }
}

/// The hidden layers of one architecture family: everything between the input and the linear
/// output layer `y = V a^L + c`, which [`Layout`] handles for every family.
pub(super) trait HiddenLayers {
    /// Initialises the hidden layers' parameters in `p`, drawing from `rng` layer by layer.
    fn init(&self, layout: &Layout, p: &mut [f32], rng: &mut Rng);
    /// Forward over `b` windows of `t` steps (`x` time-major): fills `s.acts` (sized by the
    /// caller), and whatever else the backward pass needs.
    fn forward(&self, layout: &Layout, p: &[f32], x: &[f32], b: usize, t: usize, s: &mut Scratch);
    /// Backward from `s.dy` (the output layer's error, set by the caller) after
    /// [`HiddenLayers::forward`]: adds the hidden layers' gradients to `grad`.
    #[allow(clippy::too_many_arguments)]
    fn backward(
        &self,
        layout: &Layout,
        p: &[f32],
        x: &[f32],
        b: usize,
        t: usize,
        grad: &mut [f32],
        s: &mut Scratch,
    );
}

impl Layout {
    /// Width of the top hidden layer (the output layer's input).
    pub fn last_width(&self) -> usize {
        self.layers.last().map_or(0, |l| l.width)
    }

    /// The one place the architecture picks its hidden layers.
    fn hidden_layers(&self) -> &'static dyn HiddenLayers {
        match self.config.architecture {
            Architecture::Drnn | Architecture::Stacked => &ReluLayers,
            Architecture::Lstm => &LstmLayer,
        }
    }

    /// Seeded random initialisation: He-normal input weights for ReLU layers, recurrent weights
    /// N(0, 0.25 / h) (stable over short windows), output N(0, 1 / h), zero biases; the LSTM
    /// uniform(+-1/sqrt(h)) with forget-gate bias 1.
    pub fn init(&self, seed: u64) -> Vec<f32> {
        let mut rng = Rng::new(seed);
        let mut p = vec![0.0f32; self.n_params];
        self.hidden_layers().init(self, &mut p, &mut rng);
        let h = self.last_width();
        let s = (1.0 / h as f64).sqrt();
        for x in &mut p[self.v..self.v + h * self.config.output_dim] {
            *x = (rng.normal() * s) as f32;
        }
        p
    }
}

/// Buffers for one batch (reused between calls; grown as needed).
#[derive(Default)]
pub struct Scratch {
    pub(super) acts: Vec<Vec<f32>>,
    /// LSTM: gates (i, f, g, o after their nonlinearity) and cell states per step.
    pub(super) gates: Vec<f32>,
    pub(super) cells: Vec<f32>,
    pub(super) y: Vec<f32>,
    pub(super) dy: Vec<f32>,
    pub(super) da: Vec<Vec<f32>>,
    pub(super) dz: Vec<f32>,
    pub(super) carry: Vec<Vec<f32>>,
    pub(super) dc_carry: Vec<f32>,
}

pub(super) fn resize(v: &mut Vec<f32>, n: usize) {
    v.clear();
    v.resize(n, 0.0);
}

impl Layout {
    /// Forward pass over `b` windows of `t` steps; `x` is `t x b x input_dim` (time-major).
    /// Leaves outputs in `s.y` (`t x b x output_dim`) and activations for the backward pass.
    pub fn forward(&self, p: &[f32], x: &[f32], b: usize, t: usize, s: &mut Scratch) {
        let out = self.config.output_dim;
        s.acts.resize_with(self.layers.len(), Vec::new);
        for (l, slots) in self.layers.iter().enumerate() {
            resize(&mut s.acts[l], t * b * slots.width);
        }
        resize(&mut s.y, t * b * out);
        self.hidden_layers().forward(self, p, x, b, t, s);
        let hl = self.last_width();
        let last = &s.acts[self.layers.len() - 1];
        for step in 0..t {
            let yv = &mut s.y[step * b * out..(step + 1) * b * out];
            add_bias_rows(yv, &p[self.c..self.c + out]);
            gemm(
                b,
                hl,
                out,
                &last[step * b * hl..],
                false,
                &p[self.v..self.v + hl * out],
                false,
                1.0,
                yv,
            );
        }
    }

    /// Forward and backward over a batch. Loss = `scale * sum_t,b,d w_d (y - target)^2` (the
    /// paper's sum of squared errors, per-dimension weights `w`); adds its gradient to `grad`
    /// and returns the loss.
    #[allow(clippy::too_many_arguments)]
    pub fn loss_and_grad(
        &self,
        p: &[f32],
        x: &[f32],
        target: &[f32],
        weights: &[f32],
        b: usize,
        t: usize,
        scale: f64,
        grad: &mut [f32],
        s: &mut Scratch,
    ) -> f64 {
        self.forward(p, x, b, t, s);
        let out = self.config.output_dim;
        resize(&mut s.dy, t * b * out);
        let mut loss = 0.0f64;
        for (k, (dy, (y, tg))) in s.dy.iter_mut().zip(s.y.iter().zip(target)).enumerate() {
            let w = weights[k % out];
            let e = y - tg;
            loss += (w * e * e) as f64;
            *dy = (2.0 * scale) as f32 * w * e;
        }
        let hl = self.last_width();
        let n_layers = self.layers.len();
        // Output layer gradients.
        for step in 0..t {
            let dy = &s.dy[step * b * out..(step + 1) * b * out];
            let a = &s.acts[n_layers - 1][step * b * hl..(step + 1) * b * hl];
            gemm(
                hl,
                b,
                out,
                a,
                true,
                dy,
                false,
                1.0,
                &mut grad[self.v..self.v + hl * out],
            );
            col_sums_acc(dy, &mut grad[self.c..self.c + out]);
        }
        self.hidden_layers().backward(self, p, x, b, t, grad, s);
        loss * scale
    }

    /// Outputs of the last forward pass (`t x b x output_dim`).
    pub fn outputs<'a>(&self, s: &'a Scratch) -> &'a [f32] {
        &s.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(arch: Architecture, recurrent_layer: usize) -> Layout {
        NetworkConfig {
            architecture: arch,
            input_dim: 5,
            output_dim: 4,
            hidden: vec![7, 6, 5],
            recurrent_layer,
        }
        .layout()
        .unwrap()
    }

    /// Analytic gradients against central finite differences along random directions, in f64
    /// loss arithmetic. ReLU kinks can break a difference, so the median of 12 directions is
    /// compared; its relative error must be below 1e-2 (f32 arithmetic, step 1e-2 in a
    /// direction of norm 1).
    fn check_gradient(layout: &Layout) {
        let (b, t) = (3, 6);
        let mut rng = Rng::new(11);
        let p = layout.init(5);
        let d_in = layout.config.input_dim;
        let d_out = layout.config.output_dim;
        let x: Vec<f32> = (0..t * b * d_in).map(|_| rng.normal() as f32).collect();
        let tg: Vec<f32> = (0..t * b * d_out).map(|_| rng.normal() as f32).collect();
        let w: Vec<f32> = (0..d_out).map(|k| 0.5 + 0.25 * k as f32).collect();
        let mut s = Scratch::default();
        let mut g = vec![0.0f32; layout.n_params];
        layout.loss_and_grad(&p, &x, &tg, &w, b, t, 1.0, &mut g, &mut s);
        let mut rel = Vec::new();
        for _ in 0..12 {
            let d: Vec<f32> = (0..layout.n_params).map(|_| rng.normal() as f32).collect();
            let norm = d.iter().map(|v| (v * v) as f64).sum::<f64>().sqrt() as f32;
            let d: Vec<f32> = d.iter().map(|v| v / norm).collect();
            let eps = 1e-2f32;
            let at = |sign: f32, s: &mut Scratch| {
                let q: Vec<f32> = p.iter().zip(&d).map(|(a, b)| a + sign * eps * b).collect();
                let mut dummy = vec![0.0f32; layout.n_params];
                layout.loss_and_grad(&q, &x, &tg, &w, b, t, 1.0, &mut dummy, s)
            };
            let fd = (at(1.0, &mut s) - at(-1.0, &mut s)) / (2.0 * eps as f64);
            let an: f64 = g.iter().zip(&d).map(|(a, b)| (a * b) as f64).sum();
            rel.push((fd - an).abs() / fd.abs().max(an.abs()).max(1e-6));
        }
        let med = crate::math::median(&mut rel).unwrap();
        assert!(
            med < 1e-2,
            "{:?}: median relative error {med}",
            layout.config.architecture
        );
    }

    #[test]
    fn gradients_match_finite_differences() {
        for l in 0..3 {
            check_gradient(&small(Architecture::Drnn, l));
        }
        check_gradient(&small(Architecture::Stacked, 0));
        check_gradient(&small(Architecture::Lstm, 0));
    }

    #[test]
    fn layout_counts_parameters() {
        let l = NetworkConfig::default().layout().unwrap();
        // 48*256+256 + (256*256+256*256+256) + (256*256+256) + 256*48+48
        assert_eq!(
            l.n_params,
            48 * 256 + 256 + 2 * 256 * 256 + 256 + 256 * 256 + 256 + 256 * 48 + 48
        );
        let bad = NetworkConfig {
            recurrent_layer: 3,
            ..Default::default()
        };
        assert!(bad
            .layout()
            .unwrap_err()
            .to_string()
            .contains("recurrent_layer"));
    }

    #[test]
    fn window_outputs_do_not_depend_on_other_windows() {
        // Batching is only a speed-up: each window's outputs equal those of a batch of one.
        let layout = small(Architecture::Drnn, 1);
        let p = layout.init(1);
        let (b, t) = (4, 5);
        let mut rng = Rng::new(2);
        let x: Vec<f32> = (0..t * b * 5).map(|_| rng.normal() as f32).collect();
        let mut s = Scratch::default();
        layout.forward(&p, &x, b, t, &mut s);
        let all = s.y.clone();
        for w in 0..b {
            let xs: Vec<f32> = (0..t)
                .flat_map(|st| x[(st * b + w) * 5..(st * b + w + 1) * 5].to_vec())
                .collect();
            layout.forward(&p, &xs, 1, t, &mut s);
            for st in 0..t {
                for k in 0..4 {
                    assert!((s.y[st * 4 + k] - all[(st * b + w) * 4 + k]).abs() < 1e-5);
                }
            }
        }
    }
}
