//! Training into a model directory: the networks, their file, and the fusion data the fused
//! trackers need, refitted because it depends on the networks it was fitted with.

use super::drnn::{train, MemberData, TrainConfig, TrainProgress, Which};
use crate::dataset::{PairedDataset, Split};
use crate::refine::drnn::{Model, NetworkKind, MAX_MEMBERS};
use crate::refine::fusion::{FusionData, KalmanParams};
use crate::{Error, Result};
use std::path::Path;

/// Trains `which` networks on `ds` (the ones trained before them are read from `dir` when
/// `which` is not [`Which::All`]), writes the model to `dir` and refits its fusion data.
/// With `cfg.members` > 1, members 2, 3, ... are trained after member 1 ([`TrainConfig::
/// for_member`]); they carry the pDRNN, the vDRNN and their Kalman parameters, which is all
/// the trackers that average members run (the soft-KNN trackers, the only users of vDRNN+,
/// run member 1 with the fusion data fitted to it).
pub fn train_into(
    dir: &Path,
    ds: &PairedDataset,
    cfg: &TrainConfig,
    which: Which,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<Model> {
    if !(1..=MAX_MEMBERS).contains(&cfg.members) {
        return Err(Error::config(
            "members",
            cfg.members,
            format!("between 1 and {MAX_MEMBERS}"),
        ));
    }
    if cfg.members > 1 && which != Which::All {
        return Err(Error::config(
            "members",
            cfg.members,
            "a model of several members is trained whole: drop --only, or train one member",
        ));
    }
    let existing = match which {
        Which::All | Which::Pdrnn => None,
        Which::Vdrnn | Which::VdrnnPlus => Some(Model::load(dir)?),
    };
    let mut model = train(ds, &cfg.for_member(1), which, existing, progress)?;
    model.members.clear();
    let real = (cfg.member_data == MemberData::AlternateReal && cfg.members > 1)
        .then(|| crate::dataset::mix::real_only(ds));
    for k in 2..=cfg.members {
        let data = match &real {
            Some(r) if k % 2 == 0 => r,
            _ => ds,
        };
        model
            .members
            .push(train_member(data, &cfg.for_member(k), k, progress)?);
    }
    model.save(dir)?;
    FusionData::refit(dir, &model, ds)?;
    Ok(model)
}

/// A further member: its pDRNN, then its vDRNN on that pDRNN's output, then the Kalman noise
/// of the two on the validation split (Sec. 4.2), as member 1's are trained.
fn train_member(
    ds: &PairedDataset,
    cfg: &TrainConfig,
    k: usize,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<Model> {
    let mut named = |p: &TrainProgress| {
        let network = format!("{} (member {k})", p.network);
        progress(&TrainProgress {
            network: &network,
            ..*p
        })
    };
    let m = train(ds, cfg, Which::Pdrnn, None, &mut named)?;
    let mut m = train(ds, cfg, Which::Vdrnn, Some(m), &mut named)?;
    m.kalman = Some(KalmanParams::fit(
        ds.split(Split::Valid),
        m.network(NetworkKind::Pdrnn)?,
        m.network(NetworkKind::Vdrnn)?,
    )?);
    Ok(m)
}
