//! Training into a model directory: the networks, their file, and the fusion data the fused
//! trackers need, refitted because it depends on the networks it was fitted with.

use super::drnn::{train, TrainConfig, TrainProgress, Which};
use crate::dataset::PairedDataset;
use crate::refine::drnn::Model;
use crate::refine::fusion::FusionData;
use crate::Result;
use std::path::Path;

/// Trains `which` networks on `ds` (the ones trained before them are read from `dir` when
/// `which` is not [`Which::All`]), writes the model to `dir` and refits its fusion data.
pub fn train_into(
    dir: &Path,
    ds: &PairedDataset,
    cfg: &TrainConfig,
    which: Which,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<Model> {
    let existing = match which {
        Which::All | Which::Pdrnn => None,
        Which::Vdrnn | Which::VdrnnPlus => Some(Model::load(dir)?),
    };
    let model = train(ds, cfg, which, existing, progress)?;
    model.save(dir)?;
    FusionData::refit(dir, &model, ds)?;
    Ok(model)
}
