//! The training objective over a window set: mean of the weighted squared errors (the paper's
//! sum of squared errors divided by a constant, which leaves the minimiser unchanged and keeps
//! L-BFGS's first step finite; raw sums over 10^7 terms overflow it).
//!
//! Determinism: the windows are split into a number of parts that depends on the window count
//! alone (never on the thread count); each part sums its chunks in order into its own
//! gradient, and the parts are added in order. Threads only decide who computes which part,
//! so 1, 2 or 64 threads give the same bits. A worker that panics makes the call an error
//! (its share is never silently dropped).

use super::window_grad::{self, ChunkScratch};
use super::windows::WindowSet;
use crate::refine::drnn::{Layout, Scratch};
use crate::{Error, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

/// Fewest windows per part (below this the products get too thin to pay for a thread).
const MIN_PART: usize = 64;
/// Most parts (each holds one gradient-sized buffer).
const MAX_PARTS: usize = 16;

/// Parts for `n` windows: a function of `n` only.
fn parts(n: usize) -> usize {
    (n / MIN_PART).clamp(1, MAX_PARTS)
}

/// Per-thread buffers.
#[derive(Default)]
struct Worker {
    chunk: ChunkScratch,
    /// The per-window path (architectures `window_grad` does not cover: LSTM).
    legacy: Scratch,
    x: Vec<f32>,
    y: Vec<f32>,
}

#[derive(Default)]
struct Workspace {
    workers: Vec<Worker>,
    grads: Vec<Mutex<Vec<f32>>>,
}

pub struct Objective<'a> {
    layout: &'a Layout,
    set: &'a WindowSet,
    weights: &'a [f32],
    threads: usize,
    /// Windows per chunk inside a part (bounds memory: activations are about
    /// window x chunk x width x layers floats).
    chunk: usize,
    work: Mutex<Workspace>,
}

impl<'a> Objective<'a> {
    /// `threads` workers (at least one), chunks of `chunk` windows. `chunk` changes the
    /// summation order (so the bits); `threads` does not.
    pub fn new(
        layout: &'a Layout,
        set: &'a WindowSet,
        weights: &'a [f32],
        threads: usize,
        chunk: usize,
    ) -> Self {
        Objective {
            layout,
            set,
            weights,
            threads: threads.max(1),
            chunk: chunk.max(1),
            work: Mutex::new(Workspace::default()),
        }
    }

    fn scale(&self, n_windows: usize) -> f64 {
        1.0 / (n_windows.max(1) * self.set.window * self.set.out_dim) as f64
    }

    /// Loss of one chunk; adds its gradient to `grad` when given.
    fn chunk(
        &self,
        p: &[f32],
        ids: &[usize],
        scale: f64,
        grad: Option<&mut [f32]>,
        w: &mut Worker,
    ) -> f64 {
        let (layout, set) = (self.layout, self.set);
        if window_grad::supports(layout) {
            return match grad {
                Some(g) => window_grad::loss_and_grad(
                    layout,
                    p,
                    set,
                    ids,
                    self.weights,
                    scale,
                    g,
                    &mut w.chunk,
                ),
                None => window_grad::loss(layout, p, set, ids, self.weights, scale, &mut w.chunk),
            };
        }
        set.gather(ids, &mut w.x, &mut w.y);
        let (b, t) = (ids.len(), set.window);
        match grad {
            Some(g) => {
                layout.loss_and_grad(p, &w.x, &w.y, self.weights, b, t, scale, g, &mut w.legacy)
            }
            None => {
                layout.forward(p, &w.x, b, t, &mut w.legacy);
                let out = set.out_dim;
                let mut loss = 0.0f64;
                for (k, (a, b)) in layout.outputs(&w.legacy).iter().zip(&w.y).enumerate() {
                    let e = a - b;
                    loss += (self.weights[k % out] * e * e) as f64;
                }
                loss * scale
            }
        }
    }

    /// Loss over `ids` split into parts; the gradient into `grad` when given.
    fn run(&self, p: &[f32], ids: &[usize], grad: Option<&mut [f32]>) -> Result<f64> {
        let scale = self.scale(ids.len());
        let n_parts = parts(ids.len());
        let bounds = |k: usize| k * ids.len() / n_parts;
        let with_grad = grad.is_some();
        let mut guard = self.work.lock().unwrap_or_else(PoisonError::into_inner);
        let work = &mut *guard;
        let threads = self.threads.min(n_parts);
        work.workers.resize_with(threads, Worker::default);
        if with_grad {
            work.grads.resize_with(n_parts, || Mutex::new(Vec::new()));
        }
        let mut losses = vec![0.0f64; n_parts];
        let next = AtomicUsize::new(0);
        let losses_out: Vec<Mutex<f64>> = (0..n_parts).map(|_| Mutex::new(0.0)).collect();
        let grads = &work.grads;
        let task = |w: &mut Worker| loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= n_parts {
                break;
            }
            let part = &ids[bounds(k)..bounds(k + 1)];
            let mut loss = 0.0;
            if with_grad {
                let mut g = grads[k].lock().unwrap_or_else(PoisonError::into_inner);
                g.clear();
                g.resize(p.len(), 0.0);
                for c in part.chunks(self.chunk) {
                    loss += self.chunk(p, c, scale, Some(&mut g), w);
                }
            } else {
                for c in part.chunks(self.chunk) {
                    loss += self.chunk(p, c, scale, None, w);
                }
            }
            *losses_out[k].lock().unwrap_or_else(PoisonError::into_inner) = loss;
        };
        if threads == 1 {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| task(&mut work.workers[0])))
                .map_err(|_| Error::WorkerPanicked {
                task: "computing the training loss",
            })?;
        } else {
            let ok = std::thread::scope(|s| {
                let handles: Vec<_> = work
                    .workers
                    .iter_mut()
                    .map(|w| s.spawn(|| task(w)))
                    .collect();
                // Join every worker before judging, so none outlives the call.
                handles
                    .into_iter()
                    .map(|h| h.join().is_ok())
                    .fold(true, |a, b| a & b)
            });
            if !ok {
                return Err(Error::WorkerPanicked {
                    task: "computing the training loss",
                });
            }
        }
        for (l, m) in losses.iter_mut().zip(&losses_out) {
            *l = *m.lock().unwrap_or_else(PoisonError::into_inner);
        }
        if let Some(grad) = grad {
            grad.fill(0.0);
            for g in &work.grads[..n_parts] {
                let g = g.lock().unwrap_or_else(PoisonError::into_inner);
                for (a, b) in grad.iter_mut().zip(g.iter()) {
                    *a += b;
                }
            }
        }
        Ok(losses.iter().sum())
    }

    /// Floating-point operations of one full-batch [`Objective::value_and_grad`] (matrix
    /// products, as [`window_grad::gradient_flops`] counts them; `None` for the LSTM).
    pub fn gradient_flops(&self) -> Option<f64> {
        if !window_grad::supports(self.layout) {
            return None;
        }
        let ids: Vec<usize> = (0..self.set.n_windows()).collect();
        let n_parts = parts(ids.len());
        let mut total = 0.0;
        for k in 0..n_parts {
            let part = &ids[k * ids.len() / n_parts..(k + 1) * ids.len() / n_parts];
            for c in part.chunks(self.chunk) {
                let f = window_grad::distinct_frames(self.set, c);
                total += window_grad::gradient_flops(self.layout, f, c.len(), self.set.window);
            }
        }
        Some(total)
    }

    /// Value and gradient over `ids` (all windows when `None`).
    pub fn value_and_grad(
        &self,
        p: &[f32],
        grad: &mut [f32],
        ids: Option<&[usize]>,
    ) -> Result<f64> {
        match ids {
            Some(ids) => self.run(p, ids, Some(grad)),
            None => {
                let all: Vec<usize> = (0..self.set.n_windows()).collect();
                self.run(p, &all, Some(grad))
            }
        }
    }

    /// Value only (validation), same scaling.
    pub fn value(&self, p: &[f32]) -> Result<f64> {
        let all: Vec<usize> = (0..self.set.n_windows()).collect();
        self.run(p, &all, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::refine::drnn::NetworkConfig;
    use crate::rng::Rng;
    use crate::training::windows::{Normalizer, SeriesPair};

    fn data() -> (Layout, WindowSet) {
        let layout = NetworkConfig {
            input_dim: 4,
            output_dim: 3,
            hidden: vec![10, 12, 9],
            ..Default::default()
        }
        .layout()
        .unwrap();
        let mut rng = Rng::new(1);
        let series: Vec<SeriesPair> = (0..3)
            .map(|_| SeriesPair {
                inputs: (0..300)
                    .map(|_| (0..4).map(|_| rng.normal()).collect())
                    .collect(),
                targets: (0..300)
                    .map(|_| Some((0..3).map(|_| rng.normal()).collect()))
                    .collect(),
            })
            .collect();
        let id = |d: usize| Normalizer {
            mean: vec![0.0; d],
            std: vec![1.0; d],
        };
        let set = WindowSet::build(&series, 7, &id(4), &id(3));
        (layout, set)
    }

    /// 1, 2, 3 and 5 threads give the same loss and gradient bit for bit (several parts, and
    /// chunks smaller than a part).
    #[test]
    fn thread_count_does_not_change_a_bit() {
        let (layout, set) = data();
        assert!(parts(set.n_windows()) > 3);
        let p = layout.init(2);
        let w = vec![1.0f32, 0.5, 2.0];
        let run = |threads: usize| {
            let obj = Objective::new(&layout, &set, &w, threads, 50);
            let mut g = vec![0.0f32; layout.n_params];
            let l = obj.value_and_grad(&p, &mut g, None).unwrap();
            (
                l.to_bits(),
                g.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                obj.value(&p).unwrap(),
            )
        };
        let one = run(1);
        assert!(one.1.iter().any(|&b| b != 0));
        for t in [2, 3, 5] {
            let other = run(t);
            assert_eq!(one.0, other.0, "{t} threads: loss");
            assert!(one.1 == other.1, "{t} threads: gradient");
            assert_eq!(one.2.to_bits(), other.2.to_bits(), "{t} threads: value");
        }
        assert_eq!(f64::from_bits(one.0).to_bits(), one.2.to_bits());
    }

    /// A worker that panics (here: loss weights shorter than the output, indexed past their
    /// end) makes the call an error on one thread and on two, instead of a partial sum.
    #[test]
    fn a_panicking_worker_is_an_error() {
        let (layout, set) = data();
        let p = layout.init(2);
        let short = [1.0f32];
        for threads in [1, 2] {
            let obj = Objective::new(&layout, &set, &short, threads, 50);
            let mut g = vec![0.0f32; layout.n_params];
            let e = obj.value_and_grad(&p, &mut g, None).unwrap_err();
            assert!(matches!(e, Error::WorkerPanicked { .. }), "{e}");
            assert!(obj.value(&p).is_err());
        }
    }
}
