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

use super::linalg::{add_bias_rows, col_sums_acc, gemm};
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
        let widths: Vec<usize> = match self.architecture {
            Architecture::Lstm => vec![self.hidden[0]],
            _ => self.hidden.clone(),
        };
        for (l, &h) in widths.iter().enumerate() {
            let gates = if self.architecture == Architecture::Lstm {
                4
            } else {
                1
            };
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

impl Layout {
    fn last_width(&self) -> usize {
        self.layers.last().map_or(0, |l| l.width)
    }
    fn is_lstm(&self) -> bool {
        self.config.architecture == Architecture::Lstm
    }

    /// Seeded random initialisation: He-normal input weights for ReLU layers, recurrent weights
    /// N(0, 0.25 / h) (stable over short windows), output N(0, 1 / h), zero biases; the LSTM
    /// uniform(+-1/sqrt(h)) with forget-gate bias 1.
    pub fn init(&self, seed: u64) -> Vec<f32> {
        let mut rng = Rng::new(seed);
        let mut p = vec![0.0f32; self.n_params];
        for l in &self.layers {
            if self.is_lstm() {
                let r = 1.0 / (l.width as f64).sqrt();
                let end = l.b;
                for x in &mut p[l.u..end] {
                    *x = rng.range(-r, r) as f32;
                }
                for x in &mut p[l.b + l.width..l.b + 2 * l.width] {
                    *x = 1.0; // forget gate (gate order i, f, g, o)
                }
            } else {
                let s = (2.0 / l.input as f64).sqrt();
                for x in &mut p[l.u..l.u + l.input * l.width] {
                    *x = (rng.normal() * s) as f32;
                }
                if let Some(w) = l.w {
                    let s = (0.25 / l.width as f64).sqrt();
                    for x in &mut p[w..w + l.width * l.width] {
                        *x = (rng.normal() * s) as f32;
                    }
                }
            }
        }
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
    acts: Vec<Vec<f32>>,
    /// LSTM: gates (i, f, g, o after their nonlinearity) and cell states per step.
    gates: Vec<f32>,
    cells: Vec<f32>,
    y: Vec<f32>,
    dy: Vec<f32>,
    da: Vec<Vec<f32>>,
    dz: Vec<f32>,
    carry: Vec<Vec<f32>>,
    dc_carry: Vec<f32>,
}

fn resize(v: &mut Vec<f32>, n: usize) {
    v.clear();
    v.resize(n, 0.0);
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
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
        if self.is_lstm() {
            self.forward_lstm(p, x, b, t, s);
        } else {
            for step in 0..t {
                for (l, ly) in self.layers.iter().enumerate() {
                    let h = ly.width;
                    let (below, rest) = s.acts.split_at_mut(l);
                    let cur = &mut rest[0];
                    let input: &[f32] = if l == 0 {
                        &x[step * b * ly.input..(step + 1) * b * ly.input]
                    } else {
                        &below[l - 1][step * b * ly.input..(step + 1) * b * ly.input]
                    };
                    let (prev, now) = cur.split_at_mut(step * b * h);
                    let z = &mut now[..b * h];
                    z.fill(0.0);
                    add_bias_rows(z, &p[ly.b..ly.b + h]);
                    gemm(
                        b,
                        ly.input,
                        h,
                        input,
                        false,
                        &p[ly.u..ly.u + ly.input * h],
                        false,
                        1.0,
                        z,
                    );
                    if let (Some(w), true) = (ly.w, step > 0) {
                        let hp = &prev[(step - 1) * b * h..];
                        gemm(b, h, h, hp, false, &p[w..w + h * h], false, 1.0, z);
                    }
                    for v in z.iter_mut() {
                        *v = v.max(0.0);
                    }
                }
            }
        }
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

    fn forward_lstm(&self, p: &[f32], x: &[f32], b: usize, t: usize, s: &mut Scratch) {
        let ly = &self.layers[0];
        let (h, i_dim) = (ly.width, ly.input);
        let w = ly.w.unwrap_or(0);
        resize(&mut s.gates, t * b * 4 * h);
        resize(&mut s.cells, t * b * h);
        for step in 0..t {
            let g = &mut s.gates[step * b * 4 * h..(step + 1) * b * 4 * h];
            add_bias_rows(g, &p[ly.b..ly.b + 4 * h]);
            gemm(
                b,
                i_dim,
                4 * h,
                &x[step * b * i_dim..],
                false,
                &p[ly.u..ly.u + i_dim * 4 * h],
                false,
                1.0,
                g,
            );
            if step > 0 {
                let hp = &s.acts[0][(step - 1) * b * h..step * b * h];
                gemm(b, h, 4 * h, hp, false, &p[w..w + h * 4 * h], false, 1.0, g);
            }
            for r in 0..b {
                let gr = &mut g[r * 4 * h..(r + 1) * 4 * h];
                for k in 0..h {
                    let (i, f, gg, o) = (
                        sigmoid(gr[k]),
                        sigmoid(gr[h + k]),
                        gr[2 * h + k].tanh(),
                        sigmoid(gr[3 * h + k]),
                    );
                    gr[k] = i;
                    gr[h + k] = f;
                    gr[2 * h + k] = gg;
                    gr[3 * h + k] = o;
                    let c_prev = if step > 0 {
                        s.cells[((step - 1) * b + r) * h + k]
                    } else {
                        0.0
                    };
                    let c = f * c_prev + i * gg;
                    s.cells[(step * b + r) * h + k] = c;
                    s.acts[0][(step * b + r) * h + k] = o * c.tanh();
                }
            }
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
        if self.is_lstm() {
            self.backward_lstm(p, x, b, t, grad, s);
        } else {
            self.backward_relu(p, x, b, t, grad, s);
        }
        loss * scale
    }

    fn backward_relu(
        &self,
        p: &[f32],
        x: &[f32],
        b: usize,
        t: usize,
        grad: &mut [f32],
        s: &mut Scratch,
    ) {
        let out = self.config.output_dim;
        let n_layers = self.layers.len();
        let hl = self.last_width();
        s.da.resize_with(n_layers, Vec::new);
        s.carry.resize_with(n_layers, Vec::new);
        for (l, ly) in self.layers.iter().enumerate() {
            resize(&mut s.da[l], b * ly.width);
            resize(&mut s.carry[l], b * ly.width);
        }
        for step in (0..t).rev() {
            // dA of the top hidden layer from the output.
            let dy = &s.dy[step * b * out..(step + 1) * b * out];
            gemm(
                b,
                out,
                hl,
                dy,
                false,
                &p[self.v..self.v + hl * out],
                true,
                0.0,
                &mut s.da[n_layers - 1],
            );
            for l in (0..n_layers).rev() {
                let ly = &self.layers[l];
                let h = ly.width;
                resize(&mut s.dz, b * h);
                let a = &s.acts[l][step * b * h..(step + 1) * b * h];
                let recurrent = ly.w.is_some();
                // dZ = (dA from above + recurrent carry) * relu'(z); relu'(z) = [a > 0].
                for (k, (dz, &ak)) in s.dz.iter_mut().zip(a).enumerate() {
                    let d = s.da[l][k] + if recurrent { s.carry[l][k] } else { 0.0 };
                    *dz = if ak > 0.0 { d } else { 0.0 };
                }
                let input: &[f32] = if l == 0 {
                    &x[step * b * ly.input..(step + 1) * b * ly.input]
                } else {
                    &s.acts[l - 1][step * b * ly.input..(step + 1) * b * ly.input]
                };
                gemm(
                    ly.input,
                    b,
                    h,
                    input,
                    true,
                    &s.dz,
                    false,
                    1.0,
                    &mut grad[ly.u..ly.u + ly.input * h],
                );
                col_sums_acc(&s.dz, &mut grad[ly.b..ly.b + h]);
                if let Some(w) = ly.w {
                    if step > 0 {
                        let hp = &s.acts[l][(step - 1) * b * h..step * b * h];
                        gemm(
                            h,
                            b,
                            h,
                            hp,
                            true,
                            &s.dz,
                            false,
                            1.0,
                            &mut grad[w..w + h * h],
                        );
                        gemm(
                            b,
                            h,
                            h,
                            &s.dz,
                            false,
                            &p[w..w + h * h],
                            true,
                            0.0,
                            &mut s.carry[l],
                        );
                    }
                }
                if l > 0 {
                    let (lower, upper) = s.da.split_at_mut(l);
                    let _ = upper;
                    gemm(
                        b,
                        h,
                        ly.input,
                        &s.dz,
                        false,
                        &p[ly.u..ly.u + ly.input * h],
                        true,
                        0.0,
                        &mut lower[l - 1],
                    );
                }
            }
        }
    }

    fn backward_lstm(
        &self,
        p: &[f32],
        x: &[f32],
        b: usize,
        t: usize,
        grad: &mut [f32],
        s: &mut Scratch,
    ) {
        let out = self.config.output_dim;
        let ly = &self.layers[0];
        let (h, i_dim) = (ly.width, ly.input);
        let w = ly.w.unwrap_or(0);
        s.da.resize_with(1, Vec::new);
        s.carry.resize_with(1, Vec::new);
        resize(&mut s.da[0], b * h);
        resize(&mut s.carry[0], b * h);
        resize(&mut s.dc_carry, b * h);
        resize(&mut s.dz, b * 4 * h);
        for step in (0..t).rev() {
            let dy = &s.dy[step * b * out..(step + 1) * b * out];
            gemm(
                b,
                out,
                h,
                dy,
                false,
                &p[self.v..self.v + h * out],
                true,
                0.0,
                &mut s.da[0],
            );
            let g = &s.gates[step * b * 4 * h..(step + 1) * b * 4 * h];
            for r in 0..b {
                for k in 0..h {
                    let idx = r * h + k;
                    let dh = s.da[0][idx] + s.carry[0][idx];
                    let (i, f, gg, o) = (
                        g[r * 4 * h + k],
                        g[r * 4 * h + h + k],
                        g[r * 4 * h + 2 * h + k],
                        g[r * 4 * h + 3 * h + k],
                    );
                    let c = s.cells[(step * b + r) * h + k];
                    let tc = c.tanh();
                    let c_prev = if step > 0 {
                        s.cells[((step - 1) * b + r) * h + k]
                    } else {
                        0.0
                    };
                    let dc = dh * o * (1.0 - tc * tc) + s.dc_carry[idx];
                    let dz = &mut s.dz[r * 4 * h..(r + 1) * 4 * h];
                    dz[k] = dc * gg * i * (1.0 - i);
                    dz[h + k] = dc * c_prev * f * (1.0 - f);
                    dz[2 * h + k] = dc * i * (1.0 - gg * gg);
                    dz[3 * h + k] = dh * tc * o * (1.0 - o);
                    s.dc_carry[idx] = dc * f;
                }
            }
            gemm(
                i_dim,
                b,
                4 * h,
                &x[step * b * i_dim..(step + 1) * b * i_dim],
                true,
                &s.dz,
                false,
                1.0,
                &mut grad[ly.u..ly.u + i_dim * 4 * h],
            );
            col_sums_acc(&s.dz, &mut grad[ly.b..ly.b + 4 * h]);
            if step > 0 {
                let hp = &s.acts[0][(step - 1) * b * h..step * b * h];
                gemm(
                    h,
                    b,
                    4 * h,
                    hp,
                    true,
                    &s.dz,
                    false,
                    1.0,
                    &mut grad[w..w + h * 4 * h],
                );
                gemm(
                    b,
                    4 * h,
                    h,
                    &s.dz,
                    false,
                    &p[w..w + h * 4 * h],
                    true,
                    0.0,
                    &mut s.carry[0],
                );
            }
        }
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
