//! The model shipped inside the library (`crates/skelfix/models/default/`, with its model card):
//! what `refine`, `eval`, `report` and live use run when no `--model` is given, so a fresh
//! clone refines with the learned trackers without a dataset or a training run.

use super::model::Model;
use crate::Result;
use std::path::Path;

/// The shipped model's files, by path relative to [`SHIPPED_DIR`]: member 1's, then each
/// further member's subdirectory.
const FILES: &[(&str, &[u8])] = &[
    (
        "model.json",
        include_bytes!("../../../models/default/model.json"),
    ),
    (
        "weights.safetensors",
        include_bytes!("../../../models/default/weights.safetensors"),
    ),
    (
        "member-2/model.json",
        include_bytes!("../../../models/default/member-2/model.json"),
    ),
    (
        "member-2/weights.safetensors",
        include_bytes!("../../../models/default/member-2/weights.safetensors"),
    ),
    (
        "member-3/model.json",
        include_bytes!("../../../models/default/member-3/model.json"),
    ),
    (
        "member-3/weights.safetensors",
        include_bytes!("../../../models/default/member-3/weights.safetensors"),
    ),
    (
        "member-4/model.json",
        include_bytes!("../../../models/default/member-4/model.json"),
    ),
    (
        "member-4/weights.safetensors",
        include_bytes!("../../../models/default/member-4/weights.safetensors"),
    ),
];

/// Where the shipped model's files live in the source tree (for messages).
pub const SHIPPED_DIR: &str = "crates/skelfix/models/default";

impl Model {
    /// The shipped model, checked like any model directory (format version, shapes,
    /// checksums, members).
    pub fn shipped() -> Result<Model> {
        let dir = Path::new(SHIPPED_DIR);
        Model::load_with(
            dir,
            &|p| {
                let rel = p.strip_prefix(dir).ok().and_then(|r| r.to_str());
                FILES
                    .iter()
                    .find(|(name, _)| Some(*name) == rel)
                    .map(|(_, bytes)| bytes.to_vec())
                    .ok_or_else(|| {
                        crate::Error::format(p, "not among the shipped model's embedded files")
                    })
            },
            false,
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
        // Member 1 carries every network (the soft-KNN trackers' vDRNN+ among them).
        for net in crate::refine::drnn::NetworkKind::ALL {
            assert!(m.network(net).is_ok(), "{net}");
        }
        assert!(m.kalman.is_some());
        assert_eq!(m.n_members(), 4);
        assert_eq!(m.views, crate::refine::drnn::Views::PlainAndMirrored);
        for member in m.each_member() {
            assert!(member
                .network(crate::refine::drnn::NetworkKind::Pdrnn)
                .is_ok());
            assert!(member
                .network(crate::refine::drnn::NetworkKind::Vdrnn)
                .is_ok());
            assert!(member.kalman.is_some());
        }
        // Every embedded file is read: none is carried in the binary for nothing.
        let listed = 2 * m.n_members();
        assert_eq!(
            FILES.len(),
            listed,
            "embedded files against the members listed"
        );
        let bytes: usize = FILES.iter().map(|(_, b)| b.len()).sum();
        assert!(bytes <= 12 << 20, "the shipped model's files exceed 12 MB");
    }
}
