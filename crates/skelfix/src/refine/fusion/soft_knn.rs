//! Soft-KNN (Sec. 4.1, Eq. 4-5): the mean of the mocap targets of the K nearest training poses,
//! per component keeping only neighbours whose implied velocity agrees with a refined velocity.
//!
//! For frame t and component j (of 48), with query q_t, training keys k_i and targets m_i:
//! `v_{i,t}^j = k_i^j - prev^j` (prev = the previous soft-KNN output `ẑ_{t-1}`, or, in the
//! naive ablation, the previous query), and neighbour i counts for j when
//! `p_j(|v_{i,t}^j - u_t^j|) > θ`, u being the gating velocity (vDRNN's, vDRNN+'s, or raw).
//! `ẑ_t^j` is the mean of the counted neighbours' `m_i^j`; `ẑ_0 = q_0`.
//!
//! Choices the text leaves open (NOTES.md), fixed here and documented:
//! - `p_j` is the normalised zero-mean Gaussian density `exp(-d^2 / 2σ_j^2) / (σ_j sqrt(2π))`
//!   with `σ_j^2` = mean of `(v^M - u)^2` over the validation split. As θ applies to a density,
//!   the gate is `d < σ_j sqrt(2 ln(1 / (θ σ_j sqrt(2π))))`, precomputed per component.
//! - When no neighbour survives for a component, `ẑ_t^j = q_t^j` (the query's own value).
//!
//! Exact search: squared distances `|x|^2 - 2 q.x + |q|^2` over keys centred on their mean
//! (f32, which keeps the cancellation small at metre scale), then a partial selection of the K
//! smallest; tested against a linear scan. Buffers are reused: a query allocates nothing.

use crate::skeleton::{PoseVector, POSE_DIM};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Where neighbours are compared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KnnFrame {
    /// The paper's: absolute 48-vectors.
    Absolute,
    /// Poses relative to their own root (SpineMid): keys `k_i - root(k_i)`, targets
    /// `m_i - root(k_i)`; each neighbour is placed at the query's root before gating and
    /// averaging. On UI-PRMD the sensor moved between exercises, so absolute neighbours come from
    /// recordings at a similar place, not in a similar pose (measured: `sknn` APE 83 mm against
    /// raw Kinect's 49.5 mm with `absolute`); the same reason as the pDRNN's pose encoding.
    #[default]
    RootRelative,
}

/// Soft-KNN settings. Defaults: the paper's K = 300, θ = 0.05; root-relative neighbours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SoftKnnConfig {
    pub k: usize,
    pub theta: f64,
    pub frame: KnnFrame,
}

impl Default for SoftKnnConfig {
    fn default() -> Self {
        SoftKnnConfig {
            k: 300,
            theta: 0.05,
            frame: KnnFrame::RootRelative,
        }
    }
}

impl SoftKnnConfig {
    pub fn validate(&self) -> Result<()> {
        if self.k == 0 {
            return Err(Error::config("k", self.k, "needs at least one neighbour"));
        }
        if !(self.theta.is_finite() && self.theta > 0.0) {
            return Err(Error::config(
                "theta",
                self.theta,
                "must be a positive density threshold",
            ));
        }
        Ok(())
    }
}

/// Exact K-nearest-neighbour search over fixed keys.
#[derive(Clone, Debug)]
pub struct NeighbourIndex {
    n: usize,
    mean: [f32; POSE_DIM],
    keys: Vec<f32>,
    norms: Vec<f32>,
    dist: Vec<f32>,
    order: Vec<u32>,
    q: [f32; POSE_DIM],
}

impl NeighbourIndex {
    pub fn new(keys: &[PoseVector]) -> Result<Self> {
        if keys.is_empty() {
            return Err(Error::Data("soft-KNN: no training poses".into()));
        }
        let n = keys.len();
        let mut mean = [0.0f64; POSE_DIM];
        for k in keys {
            for d in 0..POSE_DIM {
                mean[d] += k[d] / n as f64;
            }
        }
        let mut flat = Vec::with_capacity(n * POSE_DIM);
        let mut norms = Vec::with_capacity(n);
        for k in keys {
            let mut s = 0.0f32;
            for d in 0..POSE_DIM {
                let v = (k[d] - mean[d]) as f32;
                flat.push(v);
                s += v * v;
            }
            norms.push(s);
        }
        Ok(NeighbourIndex {
            n,
            mean: mean.map(|m| m as f32),
            keys: flat,
            norms,
            dist: vec![0.0; n],
            order: (0..n as u32).collect(),
            q: [0.0; POSE_DIM],
        })
    }

    pub fn len(&self) -> usize {
        self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Indices of the `k` nearest keys to `query` (unordered); valid until the next call.
    pub fn knn(&mut self, query: &PoseVector, k: usize) -> &[u32] {
        let k = k.min(self.n);
        let mut qn = 0.0f32;
        for d in 0..POSE_DIM {
            self.q[d] = query[d] as f32 - self.mean[d];
            qn += self.q[d] * self.q[d];
        }
        for (i, row) in self.keys.chunks_exact(POSE_DIM).enumerate() {
            // Eight independent partial sums: float addition is not reassociated by the
            // compiler, so one running sum would be a serial chain; this vectorises.
            let mut acc = [0.0f32; 8];
            for (ca, cb) in row.chunks_exact(8).zip(self.q.chunks_exact(8)) {
                for l in 0..8 {
                    acc[l] += ca[l] * cb[l];
                }
            }
            self.dist[i] = self.norms[i] - 2.0 * acc.iter().sum::<f32>() + qn;
        }
        for (i, o) in self.order.iter_mut().enumerate() {
            *o = i as u32;
        }
        if k < self.n {
            let dist = &self.dist;
            self.order.select_nth_unstable_by(k - 1, |a, b| {
                dist[*a as usize].total_cmp(&dist[*b as usize])
            });
        }
        &self.order[..k]
    }
}

/// Brute-force oracle: the `k` nearest by f64 Euclidean distance, sorted.
pub fn knn_linear_scan(keys: &[PoseVector], query: &PoseVector, k: usize) -> Vec<usize> {
    let mut d: Vec<(f64, usize)> = keys
        .iter()
        .enumerate()
        .map(|(i, x)| {
            (
                x.iter()
                    .zip(query)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>(),
                i,
            )
        })
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    d.into_iter().take(k).map(|(_, i)| i).collect()
}

/// A fitted soft-KNN: the training set, and per component the velocity gate.
#[derive(Clone, Debug)]
pub struct SoftKnn {
    pub config: SoftKnnConfig,
    index: NeighbourIndex,
    keys: Vec<f32>,
    targets: Vec<f32>,
    /// Per-component standard deviation of the gating velocity's error (m/frame).
    pub sigma: PoseVector,
    /// Largest |v_i - u| that passes the density threshold, per component.
    pub gate: PoseVector,
    sums: PoseVector,
    counts: [u32; POSE_DIM],
    q: PoseVector,
}

fn root_shifted(v: &PoseVector, root: &[f64; 3]) -> PoseVector {
    let mut w = *v;
    for k in 0..POSE_DIM {
        w[k] -= root[k % 3];
    }
    w
}

/// Maximal velocity disagreement that passes `p(d) > θ` for the normalised Gaussian.
pub fn gate_distance(sigma: f64, theta: f64) -> f64 {
    let peak = 1.0 / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    if theta >= peak {
        return -1.0; // nothing passes: every component falls back
    }
    sigma * (2.0 * (peak / theta).ln()).sqrt()
}

impl SoftKnn {
    /// `keys`/`targets`: the training set (absolute 48-vectors); `sigma2`: per-component
    /// variance of the gating velocity's error on the validation split.
    pub fn new(
        config: SoftKnnConfig,
        keys: &[PoseVector],
        targets: &[PoseVector],
        sigma2: &PoseVector,
    ) -> Result<Self> {
        config.validate()?;
        if keys.len() != targets.len() {
            return Err(Error::Data(format!(
                "soft-KNN: {} keys but {} targets",
                keys.len(),
                targets.len()
            )));
        }
        let mut sigma = [0.0; POSE_DIM];
        let mut gate = [0.0; POSE_DIM];
        for d in 0..POSE_DIM {
            if !(sigma2[d].is_finite() && sigma2[d] > 0.0) {
                return Err(Error::config(
                    "soft-KNN sigma^2",
                    sigma2[d],
                    "variances must be finite and > 0",
                ));
            }
            sigma[d] = sigma2[d].sqrt();
            gate[d] = gate_distance(sigma[d], config.theta);
        }
        // Root-relative: keys and targets relative to each key's own root (slot 0, SpineMid).
        let rel = |v: &PoseVector, key: &PoseVector| match config.frame {
            KnnFrame::Absolute => *v,
            KnnFrame::RootRelative => root_shifted(v, &[key[0], key[1], key[2]]),
        };
        let keys_rel: Vec<PoseVector> = keys.iter().map(|k| rel(k, k)).collect();
        let targets_rel: Vec<PoseVector> =
            targets.iter().zip(keys).map(|(t, k)| rel(t, k)).collect();
        Ok(SoftKnn {
            index: NeighbourIndex::new(&keys_rel)?,
            keys: keys_rel.iter().flat_map(|k| k.map(|v| v as f32)).collect(),
            targets: targets_rel
                .iter()
                .flat_map(|k| k.map(|v| v as f32))
                .collect(),
            q: [0.0; POSE_DIM],
            config,
            sigma,
            gate,
            sums: [0.0; POSE_DIM],
            counts: [0; POSE_DIM],
        })
    }

    /// Eq. 4-5 for one frame: `query` (q_t), `prev` (ẑ_{t-1} or the naive variant's
    /// q_{t-1}), `velocity` (u_t). Writes ẑ_t into `out`.
    pub fn estimate(
        &mut self,
        query: &PoseVector,
        prev: &PoseVector,
        velocity: &PoseVector,
        out: &mut PoseVector,
    ) {
        self.sums = [0.0; POSE_DIM];
        self.counts = [0; POSE_DIM];
        let k = self.config.k;
        // The query's root places root-relative neighbours (zero shift when absolute).
        let root = match self.config.frame {
            KnnFrame::Absolute => [0.0; 3],
            KnnFrame::RootRelative => [query[0], query[1], query[2]],
        };
        self.q = root_shifted(query, &root);
        let nn = self.index.knn(&self.q, k);
        for &i in nn {
            let i = i as usize;
            let key = &self.keys[i * POSE_DIM..(i + 1) * POSE_DIM];
            let tgt = &self.targets[i * POSE_DIM..(i + 1) * POSE_DIM];
            for d in 0..POSE_DIM {
                let v = key[d] as f64 + root[d % 3] - prev[d];
                if (v - velocity[d]).abs() < self.gate[d] {
                    self.sums[d] += tgt[d] as f64 + root[d % 3];
                    self.counts[d] += 1;
                }
            }
        }
        for d in 0..POSE_DIM {
            out[d] = if self.counts[d] > 0 {
                self.sums[d] / self.counts[d] as f64
            } else {
                query[d]
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn random_poses(n: usize, rng: &mut Rng) -> Vec<PoseVector> {
        (0..n)
            .map(|_| {
                let mut p = [0.0; POSE_DIM];
                for (d, v) in p.iter_mut().enumerate() {
                    *v = rng.normal() * 0.2 + if d % 3 == 2 { 2.5 } else { 0.0 };
                }
                p
            })
            .collect()
    }

    /// The fast search returns exactly the oracle's K nearest (as sets), up to exact ties
    /// within f32 rounding: every returned point is no farther than the oracle's K-th by more
    /// than 1e-4 relative.
    #[test]
    fn knn_matches_linear_scan() {
        let mut rng = Rng::new(21);
        let keys = random_poses(3000, &mut rng);
        let mut index = NeighbourIndex::new(&keys).unwrap();
        for _ in 0..20 {
            let q = random_poses(1, &mut rng)[0];
            for k in [1, 17, 300] {
                let oracle = knn_linear_scan(&keys, &q, k);
                let mut got: Vec<usize> = index.knn(&q, k).iter().map(|&i| i as usize).collect();
                got.sort();
                let mut want = oracle.clone();
                want.sort();
                let d = |i: usize| {
                    keys[i]
                        .iter()
                        .zip(&q)
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>()
                };
                let kth = d(*oracle.last().unwrap());
                assert_eq!(got.len(), k);
                assert!(got.iter().all(|&i| d(i) <= kth * (1.0 + 1e-4)), "k = {k}");
                let same = got.iter().filter(|i| want.binary_search(i).is_ok()).count();
                assert!(same + 1 >= k, "k = {k}: {same} of {k} agree");
            }
        }
    }

    /// Root-relative soft-KNN is translation-equivariant: moving the query and the previous
    /// output by a vector moves the estimate by that vector (1e-6 m, f32 storage).
    #[test]
    fn root_relative_estimate_moves_with_the_query() {
        let mut rng = Rng::new(5);
        let keys = random_poses(200, &mut rng);
        let targets: Vec<PoseVector> = keys.iter().map(|k| k.map(|v| v + 0.01)).collect();
        let cfg = SoftKnnConfig {
            k: 20,
            ..Default::default()
        };
        let mut s = SoftKnn::new(cfg, &keys, &targets, &[1e-2; POSE_DIM]).unwrap();
        let q = keys[3].map(|v| v + 0.001);
        let (prev, vel) = (keys[3], [0.001; POSE_DIM]);
        let (mut a, mut b) = ([0.0; POSE_DIM], [0.0; POSE_DIM]);
        s.estimate(&q, &prev, &vel, &mut a);
        let d = [1.5, -0.2, 0.7];
        let shift = |v: &PoseVector| {
            let mut w = *v;
            for (k, x) in w.iter_mut().enumerate() {
                *x += d[k % 3];
            }
            w
        };
        s.estimate(&shift(&q), &shift(&prev), &vel, &mut b);
        for k in 0..POSE_DIM {
            assert!((b[k] - a[k] - d[k % 3]).abs() < 1e-6, "component {k}");
        }
    }

    #[test]
    fn gate_is_where_the_density_crosses_theta() {
        let (s, th) = (0.01, 0.05);
        let g = gate_distance(s, th);
        let p = |d: f64| (-d * d / (2.0 * s * s)).exp() / (s * (2.0 * std::f64::consts::PI).sqrt());
        assert!((p(g) - th).abs() < 1e-9);
        assert!(
            gate_distance(10.0, 0.05) < 0.0,
            "a wide Gaussian's peak is below theta: nothing passes"
        );
    }

    #[test]
    fn estimate_averages_agreeing_neighbours_and_falls_back() {
        // Two training poses; the query sits between; only one agrees in velocity.
        let a = [0.0; POSE_DIM];
        let b = [1.0; POSE_DIM];
        let ta = [10.0; POSE_DIM];
        let tb = [20.0; POSE_DIM];
        let mut s = SoftKnn::new(
            SoftKnnConfig {
                k: 2,
                theta: 0.05,
                frame: KnnFrame::Absolute,
            },
            &[a, b],
            &[ta, tb],
            &[0.01; POSE_DIM],
        )
        .unwrap();
        let q = [0.5; POSE_DIM];
        let prev = [0.0; POSE_DIM];
        let mut out = [0.0; POSE_DIM];
        // Velocity of a relative to prev is 0, of b is 1: a gating velocity of 0 keeps only a.
        s.estimate(&q, &prev, &[0.0; POSE_DIM], &mut out);
        assert!(out.iter().all(|v| (*v - 10.0).abs() < 1e-9));
        // A gating velocity far from both: the query's own value.
        s.estimate(&q, &prev, &[0.5; POSE_DIM], &mut out);
        assert!(out.iter().all(|v| (*v - 0.5).abs() < 1e-9));
    }
}
