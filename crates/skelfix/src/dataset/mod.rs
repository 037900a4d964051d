//! Paired Kinect/mocap datasets: the builder for UI-PRMD and the on-disk format.

pub mod mix;
pub mod pair_quality;
pub mod store;
pub mod ui_prmd;
mod ui_prmd_align;
mod ui_prmd_gaps;
mod ui_prmd_offsets;
mod ui_prmd_pairing;
mod ui_prmd_report;

pub use store::{load, PairedDataset, PairedRep, RepInfo, Split};
pub use ui_prmd::{build, BuildReport, UiPrmdConfig};
