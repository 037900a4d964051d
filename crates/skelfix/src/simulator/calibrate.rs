//! Fitting the simulator on real pairs, and checking it against real pairs it was not fitted on.
//!
//! Calibration (training subjects only): per joint, the mean Kinect-minus-mocap offset in the
//! body frame; the spread of the per-subject offsets; and, on the residual after the offset
//! (tracked joints only, depth-normalised, each recording's mean removed): its variance v, its
//! autocorrelation at lags 1 and 5, giving the drift coefficient `ρ = (acf5 / acf1)^(1/4)`, and
//! the robust variance J of its third difference. White jitter of variance W adds 20 W to J (the
//! third-difference weights 1, 3, 3, 1 squared), the smooth drift of variance D adds c D, c
//! measured on the unit drift process (ρ, β); β is the grid value whose c best explains J over
//! all joints with no jitter, then `W = max(0, J - c v) / (20 - c)`. A joint's own drift is
//! the variance of its residual minus its parent's residual (what the parent's drift, shared
//! down the tree, does not explain), less W.
//!
//! The realism check simulates from the test subjects' mocap and compares, statistic by
//! statistic, with their real Kinect.

use super::kinect::{depth_scale, simulate_on_clock, SimConfig};
use crate::dataset::PairedRep;
use crate::math::percentile;
use crate::metrics::{bone_stats, jerk_norms_per_frame3};
use crate::skeleton::{body_frame, JointId, Sequence, TrackingState, N_JOINTS, PAPER_JOINTS};
use crate::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Joint `j`'s residual per frame: Kinect minus mocap minus the calibrated offset, divided by
/// the depth scale, tracked frames only, with the repetition's mean removed.
fn residuals(r: &PairedRep, j: JointId, cfg: &SimConfig) -> Vec<Option<Vec3>> {
    let o = Vec3::from_array(cfg.joint_offsets_m[j.index()]);
    let res: Vec<Option<Vec3>> = r
        .kinect
        .frames
        .iter()
        .zip(&r.mocap.frames)
        .map(|(k, m)| {
            let [right, up, fwd] = body_frame(m)?;
            let (pk, pm) = (k.get(j)?, m.get(j)?);
            if k.state(j) != TrackingState::Tracked {
                return None;
            }
            let e = pk - pm - (right * o.x + up * o.y + fwd * o.z);
            Some(e * (1.0 / depth_scale(pm, cfg.depth_exponent)))
        })
        .collect();
    centred(&res)
}

/// The mean of some vectors (zero for none).
fn mean_of<'a>(v: impl ExactSizeIterator<Item = &'a Vec3>) -> Vec3 {
    let n = v.len().max(1) as f64;
    v.fold(Vec3::ZERO, |a, b| a + *b) * (1.0 / n)
}

/// A series with the mean of its present values removed: the in-recording variation.
fn centred(series: &[Option<Vec3>]) -> Vec<Option<Vec3>> {
    let kept: Vec<Vec3> = series.iter().flatten().copied().collect();
    let mean = mean_of(kept.iter());
    series.iter().map(|e| e.map(|e| e - mean)).collect()
}

/// Fits [`SimConfig`] on `reps` (the training subjects' pairs); parameters the data cannot
/// show (occlusion, swaps, jumps, drops) keep `base`'s values.
pub fn calibrate(reps: &[&PairedRep], base: &SimConfig) -> Result<SimConfig> {
    if reps.is_empty() {
        return Err(Error::Empty {
            context: "calibration",
            what: "paired repetitions".into(),
        });
    }
    let mut cfg = base.clone();
    // Pass 1: offsets in the body frame: overall, and each repetition's mean (for the spread).
    let mut sum = vec![Vec3::ZERO; N_JOINTS];
    let mut n = [0usize; N_JOINTS];
    // (subject, joint) -> the repetition means.
    let mut rep_means: std::collections::BTreeMap<(u32, usize), Vec<Vec3>> = Default::default();
    for r in reps {
        let mut rs = vec![(Vec3::ZERO, 0usize); N_JOINTS];
        for (k, m) in r.kinect.frames.iter().zip(&r.mocap.frames) {
            let Some([right, up, fwd]) = body_frame(m) else {
                continue;
            };
            for j in JointId::ALL {
                let (Some(pk), Some(pm)) = (k.get(j), m.get(j)) else {
                    continue;
                };
                if k.state(j) != TrackingState::Tracked {
                    continue;
                }
                let e = pk - pm;
                let local = Vec3::new(e.dot(right), e.dot(up), e.dot(fwd));
                sum[j.index()] += local;
                n[j.index()] += 1;
                rs[j.index()].0 += local;
                rs[j.index()].1 += 1;
            }
        }
        for (j, (s, c)) in rs.into_iter().enumerate() {
            if c > 30 {
                rep_means
                    .entry((r.info.subject, j))
                    .or_default()
                    .push(s * (1.0 / c as f64));
            }
        }
    }
    for j in 0..N_JOINTS {
        if n[j] > 0 {
            cfg.joint_offsets_m[j] = (sum[j] * (1.0 / n[j] as f64)).to_array();
        }
    }
    // Spread between subjects, per component: the variance of the subject means less what the
    // repetition-to-repetition scatter alone puts there (one-way random effects), pooled over
    // joints.
    let (mut between, mut bn) = (0.0, 0usize);
    for j in 0..N_JOINTS {
        let means: Vec<(Vec3, f64)> = rep_means
            .iter()
            .filter(|((_, jj), _)| *jj == j)
            .map(|(_, v)| {
                let m = mean_of(v.iter());
                let within = if v.len() > 1 {
                    v.iter().map(|x| (*x - m).dot(*x - m) / 3.0).sum::<f64>()
                        / (v.len() - 1) as f64
                        / v.len() as f64
                } else {
                    f64::NAN
                };
                (m, within)
            })
            .collect();
        if means.len() < 2 {
            continue;
        }
        let grand = mean_of(means.iter().map(|m| &m.0));
        let var_s = means
            .iter()
            .map(|(m, _)| (*m - grand).dot(*m - grand) / 3.0)
            .sum::<f64>()
            / (means.len() - 1) as f64;
        let noise: Vec<f64> = means
            .iter()
            .map(|m| m.1)
            .filter(|v| v.is_finite())
            .collect();
        // With one repetition per subject the scatter cannot be told from the spread.
        if noise.is_empty() {
            continue;
        }
        let noise = noise.iter().sum::<f64>() / noise.len() as f64;
        between += (var_s - noise).max(0.0);
        bn += 1;
    }
    if bn > 0 {
        cfg.offset_spread_m = (between / bn as f64).sqrt();
    }
    // Pass 2: per joint, the residual's variance, autocorrelation at lags 1 and 5, robust
    // third-difference variance, and the variance of its difference from the parent's.
    let lags = [1usize, 5];
    let mut var = [0.0; N_JOINTS];
    let mut vn = [0usize; N_JOINTS];
    let mut cov = vec![[0.0; 2]; N_JOINTS];
    let mut cn = vec![[0usize; 2]; N_JOINTS];
    let mut jerk: Vec<Vec<f64>> = vec![Vec::new(); N_JOINTS];
    // Norms of the residual's third difference, all joints pooled: the tail is the glitches.
    let mut jerk_norms: Vec<f64> = Vec::new();
    let mut own = [0.0; N_JOINTS];
    let mut own_n = [0usize; N_JOINTS];
    // The same difference's variance along the bone (parent to joint).
    let mut own_along = [0.0; N_JOINTS];
    for r in reps {
        let all: Vec<Vec<Option<Vec3>>> = JointId::ALL
            .iter()
            .map(|j| residuals(r, *j, &cfg))
            .collect();
        for j in JointId::ALL {
            let i = j.index();
            let res = &all[i];
            if res.iter().flatten().count() < 30 {
                continue;
            }
            for e in res.iter().flatten() {
                var[i] += e.dot(*e) / 3.0;
                vn[i] += 1;
            }
            for (li, lag) in lags.iter().enumerate() {
                for t in *lag..res.len() {
                    if let (Some(a), Some(b)) = (res[t], res[t - lag]) {
                        cov[i][li] += a.dot(b) / 3.0;
                        cn[i][li] += 1;
                    }
                }
            }
            for w in res.windows(4) {
                if let (Some(a), Some(b), Some(c), Some(d)) = (w[0], w[1], w[2], w[3]) {
                    let j3 = d - c * 3.0 + b * 3.0 - a;
                    jerk[i].extend([j3.x.abs(), j3.y.abs(), j3.z.abs()]);
                    jerk_norms.push(j3.norm());
                }
            }
            if let Some(p) = j.parent() {
                for (t, (a, b)) in res.iter().zip(&all[p.index()]).enumerate() {
                    if let (Some(a), Some(b)) = (a, b) {
                        let d = *a - *b;
                        own[i] += d.dot(d) / 3.0;
                        own_n[i] += 1;
                        let m = &r.mocap.frames[t];
                        if let (Some(pj), Some(pp)) = (m.get(j), m.get(p)) {
                            let bone = (pj - pp).normalized();
                            if bone.is_finite() {
                                own_along[i] += d.dot(bone).powi(2);
                            }
                        }
                    }
                }
            }
        }
    }
    let fitted: Vec<usize> = (0..N_JOINTS)
        .filter(|i| vn[*i] >= 100 && jerk[*i].len() >= 300)
        .collect();
    let mut rhos = Vec::new();
    for &i in &fitted {
        let v = var[i] / vn[i] as f64;
        if cn[i][0] >= 100 && cn[i][1] >= 100 {
            let (a1, a5) = (
                cov[i][0] / cn[i][0] as f64 / v,
                cov[i][1] / cn[i][1] as f64 / v,
            );
            if a1 > 0.0 && a5 > 0.0 {
                rhos.push((a5 / a1).powf(0.25).clamp(0.5, 0.995));
            }
        }
    }
    if !rhos.is_empty() {
        cfg.drift_rho = crate::math::median(&mut rhos).unwrap_or(cfg.drift_rho);
    }
    // Robust: the median absolute third difference of a Gaussian is 0.6745 sigma. The heavy
    // tail (a Kinect leg lost for a few frames) belongs to the jump mechanism, not the jitter.
    let j_of: Vec<f64> = (0..N_JOINTS)
        .map(|i| {
            let mut v = jerk[i].clone();
            (crate::math::median(&mut v).unwrap_or(0.0) / 0.6745).powi(2)
        })
        .collect();
    let v_of = |i: usize| var[i] / vn[i].max(1) as f64;
    let (sum_j, sum_v) = fitted
        .iter()
        .fold((0.0, 0.0), |(a, b), &i| (a + j_of[i], b + v_of(i)));
    if sum_v > 0.0 {
        cfg.drift_smoothing = (0..19)
            .map(|k| 0.05 * k as f64)
            .min_by(|a, b| {
                let cost = |beta: f64| {
                    (unit_drift_jerk_variance(cfg.drift_rho, beta) * sum_v - sum_j).abs()
                };
                cost(*a).total_cmp(&cost(*b))
            })
            .unwrap_or(cfg.drift_smoothing);
    }
    let c = unit_drift_jerk_variance(cfg.drift_rho, cfg.drift_smoothing);
    let white: Vec<f64> = (0..N_JOINTS)
        .map(|i| {
            if fitted.contains(&i) {
                let v = v_of(i);
                ((j_of[i] - c * v).max(0.0) / (20.0 - c)).min(v)
            } else {
                0.0
            }
        })
        .collect();
    let mut shares = Vec::new();
    for &i in &fitted {
        cfg.jitter_m[i] = white[i].sqrt();
        // Own drift: what the parent's residual does not share (the difference also carries
        // both joints' jitter); a joint whose parent the mocap lacks owns all of its residual.
        let parent = JointId::ALL[i]
            .parent()
            .map(|p| p.index())
            .filter(|p| fitted.contains(p) && own_n[i] >= 100);
        let own_var = match parent {
            Some(p) => {
                // Per axis: along the bone, and across it (the mean of the two other axes).
                let n = own_n[i] as f64;
                let along = own_along[i] / n - white[i] - white[p];
                let across = (3.0 * own[i] / n - own_along[i] / n) / 2.0 - white[i] - white[p];
                if along > 0.0 && across > 0.0 {
                    shares.push((along / across).sqrt());
                }
                across
            }
            None => v_of(i) - white[i],
        };
        cfg.drift_m[i] = own_var.max(0.0).sqrt();
    }
    if !shares.is_empty() {
        cfg.along_bone_share = crate::math::median(&mut shares)
            .unwrap_or(cfg.along_bone_share)
            .clamp(0.0, 1.0);
    }
    // Mechanism 5, brief jumps, from the tail of the third difference: a jump of size s shows
    // as four large third differences (s, 3s, 3s, s) where it starts and four where it ends,
    // so with a tail share f above five times the median, the jump rate per joint and frame is
    // about f / 8, and the size about the tail's median over 2 (the weights' mean).
    if jerk_norms.len() > 1000 {
        let med = crate::math::median(&mut jerk_norms).unwrap_or(0.0);
        let tail: Vec<f64> = jerk_norms
            .iter()
            .copied()
            .filter(|v| *v > 5.0 * med)
            .collect();
        if !tail.is_empty() && med > 0.0 {
            let mut tail = tail;
            cfg.jump_probability = (tail.len() as f64 / jerk_norms.len() as f64 / 8.0).min(0.05);
            cfg.jump_m = crate::math::median(&mut tail).unwrap_or(cfg.jump_m) / 2.0;
        }
    }
    // The tree model must give each joint its measured variance: summing the own drifts down
    // the tree overshoots where neighbouring residuals are anti-correlated, so one factor
    // scales every own drift until the summed variance over the fitted joints matches.
    let implied = |cfg: &SimConfig, i: usize| {
        let mut v = cfg.jitter_m[i].powi(2);
        let mut j = Some(JointId::ALL[i]);
        while let Some(q) = j {
            v += cfg.drift_m[q.index()].powi(2);
            j = q.parent();
        }
        v
    };
    let (measured, modelled): (f64, f64) = fitted
        .iter()
        .fold((0.0, 0.0), |(a, b), &i| (a + v_of(i), b + implied(&cfg, i)));
    let white_sum: f64 = fitted.iter().map(|&i| white[i]).sum();
    if modelled > white_sum && measured > white_sum {
        let k = ((measured - white_sum) / (modelled - white_sum)).sqrt();
        for &i in &fitted {
            cfg.drift_m[i] *= k;
        }
    }
    // Joints the mocap lacks take the mean of the calibrated ones.
    if !fitted.is_empty() {
        let mj = fitted.iter().map(|i| cfg.jitter_m[*i]).sum::<f64>() / fitted.len() as f64;
        let md = fitted.iter().map(|i| cfg.drift_m[*i]).sum::<f64>() / fitted.len() as f64;
        for i in 0..N_JOINTS {
            if !fitted.contains(&i) {
                cfg.jitter_m[i] = mj;
                cfg.drift_m[i] = md;
            }
        }
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Variance of the third difference of the unit-variance drift process (ρ, β), measured on a
/// seeded 20,000-frame run of the same recursion the simulator uses.
pub fn unit_drift_jerk_variance(rho: f64, beta: f64) -> f64 {
    let mut rng = crate::rng::Rng::new(12345);
    let innov = (1.0 - rho * rho).sqrt();
    let (mut x, mut y) = (rng.normal(), 0.0);
    let mut ys = Vec::with_capacity(20_000);
    for t in 0..21_000 {
        x = rho * x + innov * rng.normal();
        y = beta * y + (1.0 - beta) * x;
        if t >= 1000 {
            ys.push(y);
        }
    }
    let var = ys.iter().map(|v| v * v).sum::<f64>() / ys.len() as f64;
    let j: f64 = ys
        .windows(4)
        .map(|w| (w[3] - 3.0 * w[2] + 3.0 * w[1] - w[0]).powi(2))
        .sum::<f64>()
        / (ys.len() - 3) as f64;
    j / var
}

/// One statistic of the realism check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RealismRow {
    pub statistic: String,
    pub real: f64,
    pub simulated: f64,
}

impl RealismRow {
    pub fn ratio(&self) -> f64 {
        self.simulated / self.real
    }
}

/// The statistics of a Kinect stream against its mocap, over the paper's 16 joints.
#[derive(Clone, Debug, Default)]
struct StreamStats {
    per_joint: Vec<(f64, usize)>,
    errors: Vec<f64>,
    jerks: Vec<f64>,
    bone_cv: Vec<f64>,
    acf: [(f64, usize); 3],
    var: (f64, usize),
}

const ACF_LAGS: [usize; 3] = [1, 5, 15];

impl StreamStats {
    fn add(&mut self, kinect: &Sequence, mocap: &Sequence) {
        if self.per_joint.is_empty() {
            self.per_joint = vec![(0.0, 0); PAPER_JOINTS.len()];
        }
        for (s, j) in PAPER_JOINTS.iter().enumerate() {
            let e: Vec<Option<Vec3>> = kinect
                .frames
                .iter()
                .zip(&mocap.frames)
                .map(|(k, m)| Some(k.get(*j)? - m.get(*j)?))
                .collect();
            for d in e.iter().flatten() {
                self.per_joint[s].0 += d.norm();
                self.per_joint[s].1 += 1;
                self.errors.push(d.norm());
            }
            if e.iter().flatten().count() < 20 {
                continue;
            }
            let c = centred(&e);
            for x in c.iter().flatten() {
                self.var.0 += x.dot(*x);
                self.var.1 += 1;
            }
            for (li, lag) in ACF_LAGS.iter().enumerate() {
                for t in *lag..c.len() {
                    if let (Some(a), Some(b)) = (c[t], c[t - lag]) {
                        self.acf[li].0 += a.dot(b);
                        self.acf[li].1 += 1;
                    }
                }
            }
        }
        let mut paper_only = kinect.clone();
        let mut mask = crate::skeleton::JointMask::EMPTY;
        for j in PAPER_JOINTS {
            if kinect.joints.contains(j) {
                mask.insert(j);
            }
        }
        paper_only.joints = mask;
        self.jerks.extend(jerk_norms_per_frame3(&paper_only));
        self.bone_cv.extend(
            bone_stats(&paper_only)
                .iter()
                .map(|b| b.cv)
                .filter(|v| v.is_finite()),
        );
    }

    fn rows(&mut self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for (s, j) in PAPER_JOINTS.iter().enumerate() {
            let (sum, n) = self.per_joint.get(s).copied().unwrap_or((0.0, 0));
            out.push((
                format!("mean error {} (m)", j.name()),
                sum / n.max(1) as f64,
            ));
        }
        let all = self.errors.iter().sum::<f64>() / self.errors.len().max(1) as f64;
        out.push(("mean error, all joints (m)".into(), all));
        for p in [50.0, 90.0, 99.0] {
            out.push((
                format!("error p{p:.0} (m)"),
                percentile(&mut self.errors, p).unwrap_or(f64::NAN),
            ));
        }
        let far = self.errors.iter().filter(|e| **e > 0.10).count() as f64;
        out.push((
            "share of joint-frames off by > 10 cm".into(),
            far / self.errors.len().max(1) as f64,
        ));
        out.push((
            "jerk median (m/frame^3)".into(),
            percentile(&mut self.jerks, 50.0).unwrap_or(f64::NAN),
        ));
        out.push((
            "jerk p95 (m/frame^3)".into(),
            percentile(&mut self.jerks, 95.0).unwrap_or(f64::NAN),
        ));
        out.push((
            "bone-length CV (mean over bones and recordings)".into(),
            self.bone_cv.iter().sum::<f64>() / self.bone_cv.len().max(1) as f64,
        ));
        let v = self.var.0 / self.var.1.max(1) as f64;
        for (li, lag) in ACF_LAGS.iter().enumerate() {
            let (c, n) = self.acf[li];
            out.push((
                format!("error autocorrelation, lag {lag}"),
                c / n.max(1) as f64 / v,
            ));
        }
        out
    }
}

/// Simulates every repetition in `reps` from its mocap (seeded by its position) and compares
/// the statistics with its real Kinect.
pub fn realism_check(reps: &[&PairedRep], cfg: &SimConfig, seed: u64) -> Result<Vec<RealismRow>> {
    let (mut real, mut sim) = (StreamStats::default(), StreamStats::default());
    for (i, r) in reps.iter().enumerate() {
        real.add(&r.kinect, &r.mocap);
        let s = simulate_on_clock(&r.mocap, cfg, seed.wrapping_add(i as u64 * 7919))?;
        sim.add(&s, &r.mocap);
    }
    Ok(real
        .rows()
        .into_iter()
        .zip(sim.rows())
        .map(|((statistic, real), (_, simulated))| RealismRow {
            statistic,
            real,
            simulated,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{RepInfo, Split};
    use crate::simulator::body::Body;
    use crate::simulator::motion::perform;

    /// Calibrating on pairs the simulator itself made (the eleven activities, one subject each)
    /// recovers its offsets (to 5 mm) and puts
    /// its simulated statistics within 30% of the "real" ones: the fit and the check agree
    /// with the model they assume.
    #[test]
    fn calibration_recovers_a_known_simulator() {
        let mut truth_cfg = SimConfig {
            swap_probability: 0.0,
            jump_probability: 0.0,
            drop_probability: 0.0,
            occluded_drift_m: 0.0,
            occluded_snap: 0.0,
            // No per-subject spread and a small drift: eleven short recordings could not
            // average larger ones out of the offset estimate.
            offset_spread_m: 0.0,
            drift_m: vec![0.006; N_JOINTS],
            ..Default::default()
        };
        truth_cfg.joint_offsets_m[JointId::AnkleLeft.index()] = [0.0, 0.05, -0.03];
        let mut reps = Vec::new();
        let mut rng = crate::rng::Rng::new(1);
        for (i, a) in crate::simulator::motion::ACTIVITIES.iter().enumerate() {
            let mocap = perform(a, &Body::random(&mut rng), &mut rng).unwrap();
            let kinect = simulate_on_clock(&mocap, &truth_cfg, i as u64).unwrap();
            reps.push(PairedRep {
                info: RepInfo {
                    id: format!("r{i}"),
                    exercise: i as u32 + 1,
                    subject: i as u32 + 1,
                    repetition: 1,
                    split: Split::Train,
                    n_frames: mocap.len(),
                    time_scale: 1.0,
                    time_offset_s: 0.0,
                    kinect_ape_m: 0.0,
                },
                kinect,
                mocap,
            });
        }
        let refs: Vec<&PairedRep> = reps.iter().collect();
        // One repetition per subject cannot show the between-subject spread: it stays the
        // base's (here the truth's, zero).
        let base = SimConfig {
            offset_spread_m: 0.0,
            ..Default::default()
        };
        let fitted = calibrate(&refs, &base).unwrap();
        let o = fitted.joint_offsets_m[JointId::AnkleLeft.index()];
        assert!(
            (o[1] - 0.05).abs() < 0.005 && (o[2] + 0.03).abs() < 0.005,
            "{o:?}"
        );
        let rows = realism_check(&refs, &fitted, 77).unwrap();
        let row = |name: &str| rows.iter().find(|r| r.statistic.starts_with(name)).unwrap();
        for name in [
            "mean error, all joints",
            "error p90",
            "error autocorrelation, lag 5",
        ] {
            let r = row(name).ratio();
            assert!((0.7..1.3).contains(&r), "{name}: ratio {r}");
        }
    }
}
