//! `rts` and `rts-lag`: the per-joint constant-velocity Kalman filter of `kalman-cv`
//! ([`crate::refine::baselines::kalman`], the same parameters and restarts) smoothed backward
//! by RTS ([`super::smoother`]), over the whole recording or with a fixed lag.
//!
//! Per axis, with `F`, `Q` of the step from frame k to k + 1: `P-_{k+1} = F P_k F' + Q`,
//! `C_k = P_k F' (P-_{k+1})^-1`, `x^s_k = x_k + C_k (x^s_{k+1} - F x_k)`. A joint's
//! smoothing stops where its filter restarted (the joint was lost or at the origin).

use super::smoother::{LagSmoother, Smoothable};
use crate::refine::baselines::kalman::PolyKalman;
use crate::refine::baselines::{JointFilter, KalmanCvParams, DEFAULT_FRAME_TIME};
use crate::refine::{Lag, Refiner};
use crate::skeleton::{Frame, TrackingState, N_JOINTS};
use crate::Result;

/// One joint's filtered (or smoothed) state at one frame.
#[derive(Clone, Copy, Debug)]
pub struct JointRecord<const N: usize> {
    /// The joint had a sample and its filter ran.
    live: bool,
    /// Its filter (re)started at this frame: nothing before is smoothed through it.
    restarted: bool,
    x: [[f64; N]; 3],
    p: [[[f64; N]; N]; 3],
}

/// Every joint's record at one frame, with the output frame and the step to it.
#[derive(Clone, Debug)]
pub struct FrameRecord<const N: usize> {
    frame: Frame,
    dt: f64,
    joints: [JointRecord<N>; N_JOINTS],
}

/// The per-joint Kalman filter keeping records (`kalman-cv`'s `PerJoint` logic).
pub struct PolyKalmanRecords<const N: usize> {
    id: String,
    filters: Vec<PolyKalman<N>>,
    live: [bool; N_JOINTS],
    last_time: Option<f64>,
}

/// `rts` (lag [`Lag::Whole`]) or `rts-lag` (lag L frames) at `params`.
pub fn cv_rts(id: &str, params: &KalmanCvParams, lag: Lag) -> Result<Box<dyn Refiner>> {
    let filter = PolyKalman::cv(params)?;
    Ok(Box::new(LagSmoother::new(
        PolyKalmanRecords {
            id: id.to_string(),
            filters: vec![filter; N_JOINTS],
            live: [false; N_JOINTS],
            last_time: None,
        },
        lag,
    )))
}

/// Inverse of a small symmetric positive-definite matrix by Gauss-Jordan elimination.
fn invert<const N: usize>(m: &[[f64; N]; N]) -> [[f64; N]; N] {
    let mut a = *m;
    let mut inv = [[0.0; N]; N];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..N {
        let piv = (c..N)
            .max_by(|x, y| a[*x][c].abs().total_cmp(&a[*y][c].abs()))
            .unwrap_or(c);
        a.swap(c, piv);
        inv.swap(c, piv);
        let d = a[c][c];
        for k in 0..N {
            a[c][k] /= d;
            inv[c][k] /= d;
        }
        for r in 0..N {
            if r != c {
                let f = a[r][c];
                for k in 0..N {
                    a[r][k] -= f * a[c][k];
                    inv[r][k] -= f * inv[c][k];
                }
            }
        }
    }
    inv
}

fn mul<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..N).map(|k| a[i][k] * b[k][j]).sum()))
}

fn transpose<const N: usize>(a: &[[f64; N]; N]) -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

impl<const N: usize> Smoothable for PolyKalmanRecords<N> {
    type Record = FrameRecord<N>;
    fn name(&self) -> &str {
        &self.id
    }
    fn reset(&mut self) {
        for f in &mut self.filters {
            JointFilter::reset(f);
        }
        self.live = [false; N_JOINTS];
        self.last_time = None;
    }
    fn forward(&mut self, frame: &Frame) -> Result<FrameRecord<N>> {
        let dt = match self.last_time {
            Some(t) if frame.time > t => frame.time - t,
            _ => DEFAULT_FRAME_TIME,
        };
        self.last_time = Some(frame.time);
        let mut rec = FrameRecord {
            frame: *frame,
            dt,
            joints: [JointRecord {
                live: false,
                restarted: false,
                x: [[0.0; N]; 3],
                p: [[[0.0; N]; N]; 3],
            }; N_JOINTS],
        };
        for j in 0..N_JOINTS {
            if !super::has_sample(frame, j) {
                if self.live[j] {
                    JointFilter::reset(&mut self.filters[j]);
                    self.live[j] = false;
                }
                continue;
            }
            let restarted = !self.live[j];
            self.live[j] = true;
            let inferred = frame.states[j] == TrackingState::Inferred;
            rec.frame.positions[j] = self.filters[j].step(frame.positions[j], inferred, dt);
            let (x, p) = self.filters[j].state();
            rec.joints[j] = JointRecord {
                live: true,
                restarted,
                x: *x,
                p: *p,
            };
        }
        Ok(rec)
    }
    fn smooth(&self, rec: &mut FrameRecord<N>, next: &FrameRecord<N>, next_s: &FrameRecord<N>) {
        let f = PolyKalman::<N>::transition(next.dt);
        let ft = transpose(&f);
        for j in 0..N_JOINTS {
            let (jr, jn, js) = (&mut rec.joints[j], &next.joints[j], &next_s.joints[j]);
            if !jr.live || !jn.live || jn.restarted {
                continue;
            }
            let q = self.filters[j].process_noise(next.dt);
            let mut pos = rec.frame.positions[j].to_array();
            for (axis, p_axis) in pos.iter_mut().enumerate() {
                let (x, p) = (jr.x[axis], &jr.p[axis]);
                let mut pp = mul(&mul(&f, p), &ft);
                for i in 0..N {
                    for k in 0..N {
                        pp[i][k] += q[i][k];
                    }
                }
                let gain = mul(&mul(p, &ft), &invert(&pp));
                let xp: [f64; N] = std::array::from_fn(|i| (0..N).map(|k| f[i][k] * x[k]).sum());
                let d: [f64; N] = std::array::from_fn(|i| js.x[axis][i] - xp[i]);
                let xs: [f64; N] =
                    std::array::from_fn(|i| x[i] + (0..N).map(|k| gain[i][k] * d[k]).sum::<f64>());
                jr.x[axis] = xs;
                *p_axis = xs[0];
            }
            rec.frame.positions[j] = crate::Vec3::from_array(pos);
        }
    }
    fn frame(&self, rec: &FrameRecord<N>) -> Frame {
        rec.frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_covariance() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let i = mul(&m, &invert(&m));
        for r in 0..3 {
            for c in 0..3 {
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((i[r][c] - want).abs() < 1e-12, "{r},{c}: {}", i[r][c]);
            }
        }
    }
}
