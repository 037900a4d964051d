//! Training into a model directory: the networks, their file, and the fusion data the fused
//! trackers need, refitted because it depends on the networks it was fitted with.

use super::drnn::{train, MemberData, TrainConfig, TrainProgress, Which};
use crate::dataset::pair_quality::training_pairs;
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
            "a model of several members is trained whole: drop --only, or pass --members 1",
        ));
    }
    let existing = match which {
        Which::All | Which::Pdrnn => None,
        Which::Vdrnn | Which::VdrnnPlus => Some(Model::load(dir)?),
    };
    // Retraining one network of one member would drop the others from the model file.
    if let Some(m) = existing.as_ref().filter(|m| !m.members.is_empty()) {
        return Err(Error::model(format!(
            "the model in {} has {} members: a model of several members is trained whole (drop --only)",
            dir.display(),
            m.n_members()
        )));
    }
    let ds = &*training_pairs(ds, cfg.max_time_stretch)?;
    // Checked before anything trains.
    let real = (cfg.member_data == MemberData::AlternateReal && cfg.members > 1)
        .then(|| alternate_real(ds))
        .transpose()?;
    let mut model = train(ds, &cfg.for_member(1), which, existing, progress)?;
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

/// The real pairs of a mixed set for `--member-data alternate-real`; a set without simulated
/// training pairs, or without real ones, would not give the members different data.
fn alternate_real(ds: &PairedDataset) -> Result<PairedDataset> {
    let real = crate::dataset::mix::real_only(ds);
    let (all, kept) = (
        ds.split(Split::Train).count(),
        real.split(Split::Train).count(),
    );
    if kept == all || kept == 0 {
        return Err(Error::config(
            "member_data",
            "alternate-real",
            format!(
                "dataset {} has {kept} real training repetitions of {all}: members 2, 4, ... would not see other pairs; use a mixed set (`skelfix dataset mix`) or --member-data all",
                ds.fingerprint
            ),
        ));
    }
    Ok(real)
}
