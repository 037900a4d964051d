//! Training windows (Sec. 3.2): every run of `window` consecutive frames inside one repetition,
//! stride 1, whose targets are all known; inputs and targets normalised per dimension with
//! statistics of the training frames.

use serde::{Deserialize, Serialize};

/// Per-dimension affine normalisation `(x - mean) / std`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl Normalizer {
    /// Fits on rows of `dim` values; a standard deviation below 1e-6 is floored (a constant
    /// dimension then passes through centred).
    pub fn fit<'a>(rows: impl Iterator<Item = &'a [f64]>, dim: usize) -> Normalizer {
        let mut n = 0.0f64;
        let mut s = vec![0.0f64; dim];
        let mut s2 = vec![0.0f64; dim];
        for r in rows {
            n += 1.0;
            for k in 0..dim {
                s[k] += r[k];
                s2[k] += r[k] * r[k];
            }
        }
        let n = n.max(1.0);
        let mean: Vec<f64> = s.iter().map(|v| v / n).collect();
        let std: Vec<f32> = (0..dim)
            .map(|k| ((s2[k] / n - mean[k] * mean[k]).max(0.0).sqrt().max(1e-6)) as f32)
            .collect();
        Normalizer {
            mean: mean.iter().map(|v| *v as f32).collect(),
            std,
        }
    }
    pub fn apply(&self, x: &[f64], out: &mut [f32]) {
        for k in 0..self.mean.len() {
            out[k] = ((x[k] as f32) - self.mean[k]) / self.std[k];
        }
    }
    pub fn invert(&self, y: &[f32], out: &mut [f64]) {
        for k in 0..self.mean.len() {
            out[k] = (y[k] * self.std[k] + self.mean[k]) as f64;
        }
    }
    /// Loss weights that make squared error in normalised units equal to squared error in the
    /// original units up to one constant: `std_d^2 / mean(std^2)`. So the objective stays the
    /// paper's sum of squared errors in metres.
    pub fn sse_weights(&self) -> Vec<f32> {
        let m = self.std.iter().map(|s| (s * s) as f64).sum::<f64>() / self.std.len().max(1) as f64;
        self.std
            .iter()
            .map(|s| ((s * s) as f64 / m) as f32)
            .collect()
    }
}

/// One sequence of inputs and (possibly missing) targets, in original units.
pub struct SeriesPair {
    pub inputs: Vec<Vec<f64>>,
    pub targets: Vec<Option<Vec<f64>>>,
}

/// All windows of a split, frames stored once.
pub struct WindowSet {
    pub window: usize,
    pub in_dim: usize,
    pub out_dim: usize,
    pub inputs: Vec<f32>,
    pub targets: Vec<f32>,
    pub starts: Vec<usize>,
}

impl WindowSet {
    pub fn build(
        series: &[SeriesPair],
        window: usize,
        in_norm: &Normalizer,
        out_norm: &Normalizer,
    ) -> WindowSet {
        let in_dim = in_norm.mean.len();
        let out_dim = out_norm.mean.len();
        let mut set = WindowSet {
            window,
            in_dim,
            out_dim,
            inputs: Vec::new(),
            targets: Vec::new(),
            starts: Vec::new(),
        };
        let mut buf_in = vec![0.0f32; in_dim];
        let mut buf_out = vec![0.0f32; out_dim];
        for s in series {
            let base = set.inputs.len() / in_dim;
            let mut run = 0usize;
            for (t, (x, y)) in s.inputs.iter().zip(&s.targets).enumerate() {
                in_norm.apply(x, &mut buf_in);
                set.inputs.extend_from_slice(&buf_in);
                match y {
                    Some(y) => {
                        out_norm.apply(y, &mut buf_out);
                        set.targets.extend_from_slice(&buf_out);
                        run += 1;
                    }
                    None => {
                        set.targets.extend(std::iter::repeat_n(0.0, out_dim));
                        run = 0;
                    }
                }
                if run >= window {
                    set.starts.push(base + t + 1 - window);
                }
            }
        }
        set
    }

    pub fn n_windows(&self) -> usize {
        self.starts.len()
    }

    /// Time-major inputs and targets of windows `ids` (`window x ids.len() x dim`).
    pub fn gather(&self, ids: &[usize], x: &mut Vec<f32>, y: &mut Vec<f32>) {
        let (t, b) = (self.window, ids.len());
        x.resize(t * b * self.in_dim, 0.0);
        y.resize(t * b * self.out_dim, 0.0);
        for step in 0..t {
            for (r, &w) in ids.iter().enumerate() {
                let f = self.starts[w] + step;
                let xo = (step * b + r) * self.in_dim;
                x[xo..xo + self.in_dim]
                    .copy_from_slice(&self.inputs[f * self.in_dim..(f + 1) * self.in_dim]);
                let yo = (step * b + r) * self.out_dim;
                y[yo..yo + self.out_dim]
                    .copy_from_slice(&self.targets[f * self.out_dim..(f + 1) * self.out_dim]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_skip_missing_targets_and_sequence_borders() {
        let mk = |n: usize, missing: &[usize]| SeriesPair {
            inputs: (0..n).map(|i| vec![i as f64]).collect(),
            targets: (0..n)
                .map(|i| (!missing.contains(&i)).then(|| vec![i as f64]))
                .collect(),
        };
        let series = vec![mk(10, &[4]), mk(5, &[])];
        let norm = Normalizer {
            mean: vec![0.0],
            std: vec![1.0],
        };
        let set = WindowSet::build(&series, 3, &norm, &norm);
        // First sequence: windows at 0,1 (before 4), 5,6,7 (after); second at 10,11,12.
        assert_eq!(set.starts, vec![0, 1, 5, 6, 7, 10, 11, 12]);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        set.gather(&[2, 5], &mut x, &mut y);
        // Time-major: step 0 of both windows, then step 1, ...
        assert_eq!(x, vec![5.0, 0.0, 6.0, 1.0, 7.0, 2.0]);
    }

    #[test]
    fn normalizer_round_trips() {
        let rows = [vec![1.0, 10.0], vec![3.0, 10.0]];
        let n = Normalizer::fit(rows.iter().map(|r| r.as_slice()), 2);
        let mut z = [0.0f32; 2];
        n.apply(&[3.0, 10.0], &mut z);
        assert!((z[0] - 1.0).abs() < 1e-6 && z[1].abs() < 1e-6);
        let mut back = [0.0f64; 2];
        n.invert(&z, &mut back);
        assert!((back[0] - 3.0).abs() < 1e-6 && (back[1] - 10.0).abs() < 1e-4);
    }
}
