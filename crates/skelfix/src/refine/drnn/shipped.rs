//! The model shipped inside the library (`crates/skelfix/models/default/`, with its model card):
//! what `refine`, `eval`, `report` and live use run when no `--model` is given, so a fresh
//! clone refines with the learned trackers without a dataset or a training run.

use super::model::Model;
use crate::Result;
use std::path::Path;

const MODEL_JSON: &str = include_str!("../../../models/default/model.json");
const WEIGHTS: &[u8] = include_bytes!("../../../models/default/weights.safetensors");

/// Where the shipped model's files live in the source tree (for messages).
pub const SHIPPED_DIR: &str = "crates/skelfix/models/default";

impl Model {
    /// The shipped model, checked like any model file (format version, shapes, checksums).
    pub fn shipped() -> Result<Model> {
        let dir = Path::new(SHIPPED_DIR);
        Model::parse(
            &dir.join("model.json"),
            MODEL_JSON,
            &dir.join("weights.safetensors"),
            WEIGHTS,
        )
    }

    /// The model in `dir`, or the shipped one when none is given.
    pub fn load_or_shipped(dir: Option<&Path>) -> Result<Model> {
        match dir {
            Some(d) => Model::load(d),
            None => Model::shipped(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_model_loads_and_has_every_network_the_guarded_trackers_need() {
        let m = Model::shipped().unwrap();
        for net in crate::refine::drnn::NetworkKind::ALL {
            assert!(m.network(net).is_ok(), "{net}");
        }
        assert!(m.kalman.is_some());
        assert!(
            WEIGHTS.len() <= 10 << 20,
            "the shipped weights exceed 10 MB"
        );
    }
}
