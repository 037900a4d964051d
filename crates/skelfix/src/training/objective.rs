//! The training objective over a window set: mean of the weighted squared errors (the paper's
//! sum of squared errors divided by a constant, which leaves the minimiser unchanged and keeps
//! L-BFGS's first step finite; raw sums over 10^7 terms overflow it), computed in parallel over
//! chunks of windows and summed.

use super::windows::WindowSet;
use crate::refine::drnn::{Layout, Scratch};

pub struct Objective<'a> {
    pub layout: &'a Layout,
    pub set: &'a WindowSet,
    pub weights: &'a [f32],
    pub threads: usize,
    /// Windows per batch inside a thread (bounds memory: activations are
    /// window x chunk x width x layers floats).
    pub chunk: usize,
}

impl Objective<'_> {
    fn scale(&self, n_windows: usize) -> f64 {
        1.0 / (n_windows.max(1) * self.set.window * self.set.out_dim) as f64
    }

    /// Value and gradient over `ids` (all windows when `None`).
    pub fn value_and_grad(&self, p: &[f32], grad: &mut [f32], ids: Option<&[usize]>) -> f64 {
        let all: Vec<usize>;
        let ids = match ids {
            Some(i) => i,
            None => {
                all = (0..self.set.n_windows()).collect();
                &all
            }
        };
        let scale = self.scale(ids.len());
        let threads = self.threads.max(1).min(ids.len().max(1));
        let per = ids.len().div_ceil(threads);
        let parts: Vec<(f64, Vec<f32>)> = std::thread::scope(|s| {
            let handles: Vec<_> = ids
                .chunks(per.max(1))
                .map(|part| {
                    s.spawn(move || {
                        let mut g = vec![0.0f32; p.len()];
                        let mut scratch = Scratch::default();
                        let (mut x, mut y) = (Vec::new(), Vec::new());
                        let mut loss = 0.0;
                        for c in part.chunks(self.chunk.max(1)) {
                            self.set.gather(c, &mut x, &mut y);
                            loss += self.layout.loss_and_grad(
                                p,
                                &x,
                                &y,
                                self.weights,
                                c.len(),
                                self.set.window,
                                scale,
                                &mut g,
                                &mut scratch,
                            );
                        }
                        (loss, g)
                    })
                })
                .collect();
            handles.into_iter().filter_map(|h| h.join().ok()).collect()
        });
        grad.fill(0.0);
        let mut loss = 0.0;
        for (l, g) in parts {
            loss += l;
            for (a, b) in grad.iter_mut().zip(&g) {
                *a += b;
            }
        }
        loss
    }

    /// Value only (validation), same scaling.
    pub fn value(&self, p: &[f32]) -> f64 {
        let ids: Vec<usize> = (0..self.set.n_windows()).collect();
        let scale = self.scale(ids.len());
        let threads = self.threads.max(1).min(ids.len().max(1));
        let per = ids.len().div_ceil(threads).max(1);
        let out = self.set.out_dim;
        std::thread::scope(|s| {
            let handles: Vec<_> = ids
                .chunks(per)
                .map(|part| {
                    s.spawn(move || {
                        let mut scratch = Scratch::default();
                        let (mut x, mut y) = (Vec::new(), Vec::new());
                        let mut loss = 0.0f64;
                        for c in part.chunks(self.chunk.max(1)) {
                            self.set.gather(c, &mut x, &mut y);
                            self.layout
                                .forward(p, &x, c.len(), self.set.window, &mut scratch);
                            for (k, (a, b)) in
                                self.layout.outputs(&scratch).iter().zip(&y).enumerate()
                            {
                                let e = a - b;
                                loss += (self.weights[k % out] * e * e) as f64;
                            }
                        }
                        loss * scale
                    })
                })
                .collect();
            handles.into_iter().filter_map(|h| h.join().ok()).sum()
        })
    }
}
