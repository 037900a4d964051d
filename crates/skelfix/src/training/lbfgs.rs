//! Limited-memory BFGS with a strong-Wolfe line search (Nocedal & Wright, Numerical
//! Optimization, 2nd ed.: two-loop recursion Alg. 7.4, line search Alg. 3.5-3.6 with cubic
//! interpolation), full batch, as the paper trains its networks (Sec. 3.2).
//!
//! The objective returns its value and gradient at a point in one pass, so every evaluation the
//! line search makes is reused: the accepted point's gradient starts the next iteration.

use serde::{Deserialize, Serialize};

/// L-BFGS settings. Defaults: memory 10, strong Wolfe c1 = 1e-4, c2 = 0.9, at most 25
/// evaluations per line search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LbfgsConfig {
    pub memory: usize,
    pub max_iterations: usize,
    /// Stop when the largest gradient component is below this.
    pub gradient_tolerance: f64,
    /// Stop when the objective changes by less than this between iterations.
    pub change_tolerance: f64,
    pub c1: f64,
    pub c2: f64,
    pub max_line_search: usize,
}

impl Default for LbfgsConfig {
    fn default() -> Self {
        LbfgsConfig {
            memory: 10,
            max_iterations: 100,
            gradient_tolerance: 1e-7,
            change_tolerance: 1e-10,
            c1: 1e-4,
            c2: 0.9,
            max_line_search: 25,
        }
    }
}

/// Why the optimiser stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    MaxIterations,
    Gradient,
    NoProgress,
    Callback,
    LineSearchFailed,
}

/// What the callback sees after each iteration.
pub struct Iteration<'a> {
    pub iteration: usize,
    pub evaluations: usize,
    pub value: f64,
    pub x: &'a [f32],
}

fn dot(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f64) * (*y as f64))
        .sum()
}

/// Minimises `f` from `x`. `f(x, grad)` writes the gradient and returns the value.
/// `callback` returns `false` to stop (e.g. early stopping). Returns the stop reason and the
/// number of evaluations; `x` holds the last accepted point.
pub fn minimize(
    f: &mut dyn FnMut(&[f32], &mut [f32]) -> f64,
    x: &mut [f32],
    cfg: &LbfgsConfig,
    callback: &mut dyn FnMut(&Iteration) -> bool,
) -> (Stop, usize) {
    let n = x.len();
    let mut g = vec![0.0f32; n];
    let mut value = f(x, &mut g);
    let mut evals = 1;
    let mut s_hist: Vec<Vec<f32>> = Vec::new();
    let mut y_hist: Vec<Vec<f32>> = Vec::new();
    let mut rho: Vec<f64> = Vec::new();
    let mut d = vec![0.0f32; n];
    let mut alpha = vec![0.0f64; cfg.memory.max(1)];
    let mut trial = vec![0.0f32; n];
    let mut g_new = vec![0.0f32; n];
    let mut h_diag = 1.0f64;
    for it in 0..cfg.max_iterations {
        let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs() as f64));
        if gmax <= cfg.gradient_tolerance {
            return (Stop::Gradient, evals);
        }
        // Two-loop recursion: d = -H g.
        for (di, gi) in d.iter_mut().zip(&g) {
            *di = -gi;
        }
        let k = s_hist.len();
        for i in (0..k).rev() {
            alpha[i] = rho[i] * dot(&s_hist[i], &d);
            let a = alpha[i] as f32;
            for (dj, yj) in d.iter_mut().zip(&y_hist[i]) {
                *dj -= a * yj;
            }
        }
        for dj in d.iter_mut() {
            *dj *= h_diag as f32;
        }
        for i in 0..k {
            let beta = rho[i] * dot(&y_hist[i], &d);
            let c = (alpha[i] - beta) as f32;
            for (dj, sj) in d.iter_mut().zip(&s_hist[i]) {
                *dj += c * sj;
            }
        }
        let mut gtd = dot(&g, &d);
        if gtd > -1e-20 {
            // Not a descent direction (curvature information went stale): restart.
            s_hist.clear();
            y_hist.clear();
            rho.clear();
            for (di, gi) in d.iter_mut().zip(&g) {
                *di = -gi;
            }
            gtd = dot(&g, &d);
            h_diag = 1.0;
        }
        // First iteration: a step of unit length in parameter space at most.
        let t0 = if it == 0 {
            (1.0 / g.iter().map(|v| v.abs() as f64).sum::<f64>()).min(1.0)
        } else {
            1.0
        };
        let ls = strong_wolfe(f, x, &d, value, gtd, t0, cfg, &mut trial, &mut g_new);
        evals += ls.evals;
        let Some((t, f_new)) = ls.accepted else {
            return (Stop::LineSearchFailed, evals);
        };
        // x_{k+1} = x_k + t d; s = t d, y = g_{k+1} - g_k.
        let mut s = vec![0.0f32; n];
        let mut y = vec![0.0f32; n];
        for i in 0..n {
            s[i] = (t as f32) * d[i];
            x[i] += s[i];
            y[i] = g_new[i] - g[i];
        }
        g.copy_from_slice(&g_new);
        let ys = dot(&y, &s);
        if ys > 1e-10 {
            if s_hist.len() == cfg.memory {
                s_hist.remove(0);
                y_hist.remove(0);
                rho.remove(0);
            }
            h_diag = ys / dot(&y, &y);
            s_hist.push(s);
            y_hist.push(y);
            rho.push(1.0 / ys);
        }
        let change = (value - f_new).abs();
        value = f_new;
        if !callback(&Iteration {
            iteration: it + 1,
            evaluations: evals,
            value,
            x,
        }) {
            return (Stop::Callback, evals);
        }
        if change < cfg.change_tolerance {
            return (Stop::NoProgress, evals);
        }
    }
    (Stop::MaxIterations, evals)
}

struct LineSearch {
    accepted: Option<(f64, f64)>,
    evals: usize,
}

/// Evaluates `f` at `x + t d` into (`trial` point, `g_out` gradient).
fn eval_at(
    f: &mut dyn FnMut(&[f32], &mut [f32]) -> f64,
    x: &[f32],
    d: &[f32],
    t: f64,
    trial: &mut [f32],
    g_out: &mut [f32],
) -> f64 {
    for i in 0..x.len() {
        trial[i] = x[i] + (t as f32) * d[i];
    }
    f(trial, g_out)
}

/// Minimiser of the cubic through (x1, f1, g1), (x2, f2, g2), clamped to `bounds`
/// (Nocedal & Wright eq. 3.59).
fn cubic_min(x1: f64, f1: f64, g1: f64, x2: f64, f2: f64, g2: f64, bounds: (f64, f64)) -> f64 {
    let (lo, hi) = bounds;
    let d1 = g1 + g2 - 3.0 * (f1 - f2) / (x1 - x2);
    let d2sq = d1 * d1 - g1 * g2;
    if d2sq >= 0.0 {
        let d2 = d2sq.sqrt();
        let m = if x1 <= x2 {
            x2 - (x2 - x1) * ((g2 + d2 - d1) / (g2 - g1 + 2.0 * d2))
        } else {
            x1 - (x1 - x2) * ((g1 + d2 - d1) / (g1 - g2 + 2.0 * d2))
        };
        if m.is_finite() {
            return m.clamp(lo, hi);
        }
    }
    (lo + hi) / 2.0
}

#[allow(clippy::too_many_arguments)]
fn strong_wolfe(
    f: &mut dyn FnMut(&[f32], &mut [f32]) -> f64,
    x: &[f32],
    d: &[f32],
    f0: f64,
    gtd0: f64,
    mut t: f64,
    cfg: &LbfgsConfig,
    trial: &mut [f32],
    g_out: &mut [f32],
) -> LineSearch {
    let mut evals = 0;
    // Bracketing phase (Alg. 3.5).
    let (mut t_prev, mut f_prev, mut gtd_prev) = (0.0, f0, gtd0);
    let mut g_prev: Option<Vec<f32>> = None;
    let mut bracket: Option<[(f64, f64, f64); 2]> = None;
    let mut g_lo_hi: [Option<Vec<f32>>; 2] = [None, None];
    let mut best: Option<(f64, f64)> = None;
    while evals < cfg.max_line_search {
        let fv = eval_at(f, x, d, t, trial, g_out);
        evals += 1;
        let gtd = dot(g_out, d);
        if !fv.is_finite() {
            // Overshot into overflow: shrink.
            t *= 0.1;
            continue;
        }
        if fv > f0 + cfg.c1 * t * gtd0 || (evals > 1 && fv >= f_prev) {
            bracket = Some([(t_prev, f_prev, gtd_prev), (t, fv, gtd)]);
            g_lo_hi = [g_prev.take(), Some(g_out.to_vec())];
            break;
        }
        if gtd.abs() <= -cfg.c2 * gtd0 {
            return LineSearch {
                accepted: Some((t, fv)),
                evals,
            };
        }
        if gtd >= 0.0 {
            bracket = Some([(t_prev, f_prev, gtd_prev), (t, fv, gtd)]);
            g_lo_hi = [g_prev.take(), Some(g_out.to_vec())];
            break;
        }
        best = Some((t, fv));
        let next = cubic_min(
            t_prev,
            f_prev,
            gtd_prev,
            t,
            fv,
            gtd,
            (t + 0.01 * (t - t_prev), t * 10.0),
        );
        t_prev = t;
        f_prev = fv;
        gtd_prev = gtd;
        g_prev = Some(g_out.to_vec());
        t = next;
    }
    let Some(mut br) = bracket else {
        // Ran out of evaluations while still descending: accept the best sufficient decrease.
        return match best {
            Some((tb, fb)) => {
                eval_at(f, x, d, tb, trial, g_out);
                LineSearch {
                    accepted: Some((tb, fb)),
                    evals: evals + 1,
                }
            }
            None => LineSearch {
                accepted: None,
                evals,
            },
        };
    };
    // Zoom phase (Alg. 3.6).
    let mut insufficient = false;
    let dnorm = d.iter().fold(0.0f64, |m, v| m.max(v.abs() as f64));
    loop {
        let (lo, hi) = if br[0].1 <= br[1].1 { (0, 1) } else { (1, 0) };
        if evals >= cfg.max_line_search || (br[1].0 - br[0].0).abs() * dnorm < 1e-12 {
            let (tl, fl, _) = br[lo];
            if tl == 0.0 || fl >= f0 {
                return LineSearch {
                    accepted: None,
                    evals,
                };
            }
            match &g_lo_hi[lo] {
                Some(g) => g_out.copy_from_slice(g),
                None => {
                    eval_at(f, x, d, tl, trial, g_out);
                    evals += 1;
                }
            }
            return LineSearch {
                accepted: Some((tl, fl)),
                evals,
            };
        }
        let (a, b) = (br[0].0.min(br[1].0), br[0].0.max(br[1].0));
        let mut tz = cubic_min(br[0].0, br[0].1, br[0].2, br[1].0, br[1].1, br[1].2, (a, b));
        let eps = 0.1 * (b - a);
        if (b - tz).min(tz - a) < eps {
            if insufficient || tz >= b || tz <= a {
                tz = if (tz - b).abs() < (tz - a).abs() {
                    b - eps
                } else {
                    a + eps
                };
                insufficient = false;
            } else {
                insufficient = true;
            }
        } else {
            insufficient = false;
        }
        let fv = eval_at(f, x, d, tz, trial, g_out);
        evals += 1;
        let gtd = dot(g_out, d);
        if !fv.is_finite() || fv > f0 + cfg.c1 * tz * gtd0 || fv >= br[lo].1 {
            br[hi] = (tz, if fv.is_finite() { fv } else { f64::MAX }, gtd);
            g_lo_hi[hi] = Some(g_out.to_vec());
        } else {
            if gtd.abs() <= -cfg.c2 * gtd0 {
                return LineSearch {
                    accepted: Some((tz, fv)),
                    evals,
                };
            }
            if gtd * (br[hi].0 - br[lo].0) >= 0.0 {
                br[hi] = br[lo];
                g_lo_hi[hi] = g_lo_hi[lo].take();
            }
            br[lo] = (tz, fv, gtd);
            g_lo_hi[lo] = Some(g_out.to_vec());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_rosenbrock() {
        // f = sum (1 - x_i)^2 + 100 (x_{i+1} - x_i^2)^2, minimum 0 at all ones.
        let mut f = |x: &[f32], g: &mut [f32]| -> f64 {
            g.fill(0.0);
            let mut v = 0.0f64;
            for i in 0..x.len() - 1 {
                let (a, b) = (x[i] as f64, x[i + 1] as f64);
                v += (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
                g[i] += (-2.0 * (1.0 - a) - 400.0 * a * (b - a * a)) as f32;
                g[i + 1] += (200.0 * (b - a * a)) as f32;
            }
            v
        };
        let mut x = vec![-1.2f32, 1.0, -1.2, 1.0];
        let cfg = LbfgsConfig {
            max_iterations: 500,
            ..Default::default()
        };
        let mut values = Vec::new();
        let (stop, _) = minimize(&mut f, &mut x, &cfg, &mut |it| {
            values.push(it.value);
            true
        });
        assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-2), "{x:?} ({stop:?})");
        // Every accepted step decreases the objective (sufficient decrease).
        assert!(values.windows(2).all(|w| w[1] <= w[0]));
    }

    #[test]
    fn callback_stops() {
        let mut f = |x: &[f32], g: &mut [f32]| -> f64 {
            g[0] = 2.0 * x[0];
            (x[0] * x[0]) as f64
        };
        let mut x = vec![3.0f32];
        let (stop, _) = minimize(&mut f, &mut x, &LbfgsConfig::default(), &mut |it| {
            it.iteration < 1
        });
        assert_eq!(stop, Stop::Callback);
    }
}
