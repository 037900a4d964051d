//! What the fusion trackers need besides the networks, fitted once after training and saved in
//! the model directory (`fusion.json` + `fusion.safetensors`):
//! - the soft-KNN training sets over the training split's frames with complete mocap: keys
//!   S = pDRNN output z~_i, S- = raw Kinect z_i, S+ = Kalman output x_i; one target set z^M_i;
//! - gating variances on the validation split: mean of `(v^M - u)^2` for u = vDRNN's v~, the
//!   raw Kinect velocity, and vDRNN+'s v~+ (zero-mean Gaussians, Sec. 4.1 and 4.3);
//! - the Kalman noise of the `kf-pdrnn` ablation: Q from `v^M - v` (raw velocity), R as `kf`'s.

use super::kalman::{KalmanFusion, KalmanParams};
use crate::dataset::{PairedDataset, PairedRep, Split};
use crate::refine::drnn::model::{read_safetensors, write_safetensors};
use crate::refine::drnn::NetworkKind;
use crate::refine::drnn::{JointHold, Model, NetRunner, VdrnnRefiner};
use crate::refine::Refiner;
use crate::skeleton::relative::{to_absolute_vector, velocity};
use crate::skeleton::{PoseVector, PAPER_JOINTS, POSE_DIM};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const FUSION_JSON: &str = "fusion.json";
pub const FUSION_TENSORS: &str = "fusion.safetensors";

#[derive(Clone, Debug, PartialEq)]
pub struct FusionData {
    pub keys_pdrnn: Vec<PoseVector>,
    pub keys_raw: Vec<PoseVector>,
    pub keys_kalman: Vec<PoseVector>,
    pub targets: Vec<PoseVector>,
    pub params: FusionParams,
}

/// The small part, saved as JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusionParams {
    pub sigma2_vdrnn: Vec<f64>,
    pub sigma2_raw: Vec<f64>,
    pub sigma2_vdrnnplus: Vec<f64>,
    pub kalman_raw_control: KalmanParams,
    pub n_points: usize,
    pub tensor_fnv1a64: Vec<String>,
}

fn complete(f: &crate::Frame) -> bool {
    PAPER_JOINTS.iter().all(|j| f.get(*j).is_some())
}

/// Per-frame sources the fusion uses, run causally over one repetition.
struct Sources {
    nets: VdrnnRefiner,
    kf: KalmanFusion,
    vplus: NetRunner,
    hold: JointHold,
}

struct FrameValues {
    z_tilde: PoseVector,
    v_tilde: PoseVector,
    raw: PoseVector,
    x: PoseVector,
    v_plus: PoseVector,
}

impl Sources {
    fn new(model: &Model) -> Result<Self> {
        let p = model.network(NetworkKind::Pdrnn)?;
        let v = model.network(NetworkKind::Vdrnn)?;
        let kalman = model.kalman.clone().ok_or_else(|| {
            Error::model("the model has no Kalman parameters: train all networks first")
        })?;
        Ok(Sources {
            nets: VdrnnRefiner::new(p, v)?,
            kf: KalmanFusion::new(p, v, kalman)?,
            vplus: NetRunner::new(model.network(NetworkKind::VdrnnPlus)?)?,
            hold: JointHold::default(),
        })
    }
    fn run(&mut self, rep: &PairedRep) -> Result<Vec<FrameValues>> {
        self.nets.reset();
        self.kf.reset();
        self.vplus.reset();
        self.hold.reset();
        let mut prev_x: Option<PoseVector> = None;
        let mut out = Vec::with_capacity(rep.kinect.len());
        for f in &rep.kinect.frames {
            self.nets.step(f)?;
            self.kf.step(f)?;
            let mut raw = [0.0; POSE_DIM];
            to_absolute_vector(self.hold.apply(f), &mut raw);
            let x = *self.kf.state();
            let mut vp_in = [0.0; POSE_DIM];
            velocity(&x, prev_x.as_ref(), &mut vp_in);
            let mut v_plus = [0.0; POSE_DIM];
            self.vplus.push(&vp_in, &mut v_plus);
            prev_x = Some(x);
            out.push(FrameValues {
                z_tilde: *self.nets.pdrnn_pose(),
                v_tilde: *self.nets.velocity(),
                raw,
                x,
                v_plus,
            });
        }
        Ok(out)
    }
}

struct Moments {
    s: [f64; POSE_DIM],
    ss: [f64; POSE_DIM],
    n: f64,
}

impl Moments {
    fn new() -> Self {
        Moments {
            s: [0.0; POSE_DIM],
            ss: [0.0; POSE_DIM],
            n: 0.0,
        }
    }
    fn add(&mut self, e: &PoseVector) {
        for k in 0..POSE_DIM {
            self.s[k] += e[k];
            self.ss[k] += e[k] * e[k];
        }
        self.n += 1.0;
    }
    fn mean_square(&self) -> Vec<f64> {
        (0..POSE_DIM)
            .map(|k| (self.ss[k] / self.n.max(1.0)).max(1e-12))
            .collect()
    }
    fn variance(&self) -> Vec<f64> {
        let n = self.n.max(1.0);
        (0..POSE_DIM)
            .map(|k| (self.ss[k] / n - (self.s[k] / n).powi(2)).max(1e-12))
            .collect()
    }
}

impl FusionData {
    pub fn fit(ds: &PairedDataset, model: &Model) -> Result<FusionData> {
        let mut src = Sources::new(model)?;
        let (mut kp, mut kr, mut kk, mut tg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut m = [0.0; POSE_DIM];
        for rep in ds.split(Split::Train) {
            for (vals, fm) in src.run(rep)?.iter().zip(&rep.mocap.frames) {
                if complete(fm) {
                    to_absolute_vector(fm, &mut m);
                    kp.push(vals.z_tilde);
                    kr.push(vals.raw);
                    kk.push(vals.x);
                    tg.push(m);
                }
            }
        }
        if tg.is_empty() {
            return Err(Error::training(
                "fusion: the training split has no complete mocap frames",
            ));
        }
        let (mut g_v, mut g_raw, mut g_plus) = (Moments::new(), Moments::new(), Moments::new());
        for rep in ds.split(Split::Valid) {
            let vals = src.run(rep)?;
            let mut prev: Option<(PoseVector, PoseVector)> = None; // (mocap, raw) at t-1
            for (t, fm) in rep.mocap.frames.iter().enumerate() {
                if !complete(fm) {
                    prev = None;
                    continue;
                }
                to_absolute_vector(fm, &mut m);
                if let Some((pm, praw)) = prev {
                    let mut e = [0.0; POSE_DIM];
                    let v = &vals[t];
                    for k in 0..POSE_DIM {
                        e[k] = (m[k] - pm[k]) - v.v_tilde[k];
                    }
                    g_v.add(&e);
                    for k in 0..POSE_DIM {
                        e[k] = (m[k] - pm[k]) - (v.raw[k] - praw[k]);
                    }
                    g_raw.add(&e);
                    for k in 0..POSE_DIM {
                        e[k] = (m[k] - pm[k]) - v.v_plus[k];
                    }
                    g_plus.add(&e);
                }
                prev = Some((m, vals[t].raw));
            }
        }
        if g_v.n < 2.0 {
            return Err(Error::training(
                "fusion: the validation split has too few complete mocap frames",
            ));
        }
        let kalman = model
            .kalman
            .clone()
            .ok_or_else(|| Error::model("the model has no Kalman parameters"))?;
        let params = FusionParams {
            sigma2_vdrnn: g_v.mean_square(),
            sigma2_raw: g_raw.mean_square(),
            sigma2_vdrnnplus: g_plus.mean_square(),
            kalman_raw_control: KalmanParams {
                q: g_raw.variance(),
                r: kalman.r,
            },
            n_points: tg.len(),
            tensor_fnv1a64: Vec::new(),
        };
        Ok(FusionData {
            keys_pdrnn: kp,
            keys_raw: kr,
            keys_kalman: kk,
            targets: tg,
            params,
        })
    }

    pub fn save(&self, dir: &Path) -> Result<()> {
        let flat =
            |v: &[PoseVector]| -> Vec<f32> { v.iter().flat_map(|p| p.map(|x| x as f32)).collect() };
        let (a, b, c, d) = (
            flat(&self.keys_pdrnn),
            flat(&self.keys_raw),
            flat(&self.keys_kalman),
            flat(&self.targets),
        );
        let sums = write_safetensors(
            &dir.join(FUSION_TENSORS),
            &[
                ("keys_pdrnn", &a),
                ("keys_raw", &b),
                ("keys_kalman", &c),
                ("targets", &d),
            ],
        )?;
        let mut params = self.params.clone();
        params.tensor_fnv1a64 = sums;
        let p = dir.join(FUSION_JSON);
        let text = serde_json::to_string_pretty(&params)
            .map_err(|e| Error::serialise(p.display().to_string(), e))?;
        std::fs::write(&p, text).map_err(|e| Error::io(&p, e))
    }

    /// The fusion data saved in model directory `dir`, or, when there is none, fitted on
    /// `ds` and saved there (`notice` is told before the fit, which takes a while).
    pub fn load_or_fit(
        dir: &Path,
        model: &Model,
        ds: Option<&PairedDataset>,
        notice: &mut dyn FnMut(&str),
    ) -> Result<FusionData> {
        if dir.join(FUSION_JSON).exists() {
            return FusionData::load(dir);
        }
        let ds = ds.ok_or_else(|| Error::NoFusionData {
            model_dir: dir.to_path_buf(),
        })?;
        notice(&format!(
            "fitting the fusion data (soft-KNN sets, gating variances) on dataset {} ...",
            ds.fingerprint
        ));
        let f = FusionData::fit(ds, model)?;
        f.save(dir)?;
        Ok(f)
    }

    /// Fits the fusion data anew on `ds` and saves it in `dir` (after training, when the
    /// networks it was fitted with have changed). Models without the networks the fused
    /// trackers need get none.
    pub fn refit(dir: &Path, model: &Model, ds: &PairedDataset) -> Result<Option<FusionData>> {
        let p = dir.join(FUSION_JSON);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
        if !(model.networks.contains_key(&NetworkKind::VdrnnPlus) && model.kalman.is_some()) {
            return Ok(None);
        }
        let f = FusionData::fit(ds, model)?;
        f.save(dir)?;
        Ok(Some(f))
    }

    pub fn load(dir: &Path) -> Result<FusionData> {
        let p = dir.join(FUSION_JSON);
        let text = crate::io::read_text(&p)?;
        let params: FusionParams =
            serde_json::from_str(&text).map_err(|e| Error::parse(&p, e.line(), e.to_string()))?;
        if params.tensor_fnv1a64.len() != 4 {
            return Err(Error::format(&p, "expected checksums of 4 tensors"));
        }
        let n = params.n_points * POSE_DIM;
        let names = ["keys_pdrnn", "keys_raw", "keys_kalman", "targets"];
        let want: Vec<(&str, &str, usize)> = names
            .iter()
            .zip(&params.tensor_fnv1a64)
            .map(|(a, s)| (*a, s.as_str(), n))
            .collect();
        let t = read_safetensors(&dir.join(FUSION_TENSORS), &want)?;
        let unflat = |v: &[f32]| -> Vec<PoseVector> {
            v.chunks_exact(POSE_DIM)
                .map(|c| {
                    let mut p = [0.0; POSE_DIM];
                    for (a, b) in p.iter_mut().zip(c) {
                        *a = *b as f64;
                    }
                    p
                })
                .collect()
        };
        Ok(FusionData {
            keys_pdrnn: unflat(&t[0]),
            keys_raw: unflat(&t[1]),
            keys_kalman: unflat(&t[2]),
            targets: unflat(&t[3]),
            params,
        })
    }
}
