//! Recording formats, one module each, all reading into [`Sequence`] (Kinect v2 joints, metres,
//! seconds) and, where it makes sense, writing from it.
//!
//! | id | module | read | write |
//! |---|---|---|---|
//! | `csv` | [`csv`] canonical CSV | yes | yes |
//! | `jsonl` | [`jsonl`] JSON Lines stream | yes | yes |
//! | `ui-prmd-kinect` | [`ui_prmd`] positions + angles, FK | yes | |
//! | `ui-prmd-vicon` | [`ui_prmd`] markers to joint centres | yes | |
//! | `bvh` | [`bvh`] hierarchy + motion, FK, units, joint maps | yes | |
//! | `kinect-json` | [`kinect_json`] SDK body frames (file or folder) | yes | |
//! | `krajjat-tsv` | [`krajjat`] TSV with a key/value header | yes | |
//! | `ntu` | [`ntu`] NTU RGB+D `.skeleton` | yes | |

pub mod bvh;
pub mod csv;
pub mod joint_map;
pub mod jsonl;
pub mod kinect_json;
pub mod krajjat;
pub mod ntu;
pub mod text;
pub mod ui_prmd;

pub use joint_map::JointMap;
pub use text::read_text;

use crate::skeleton::Sequence;
use crate::{Error, Result};
use std::path::Path;

/// A format the library reads (and for some, writes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Csv,
    Jsonl,
    UiPrmdKinect,
    UiPrmdVicon,
    Bvh,
    KinectJson,
    KrajjatTsv,
    Ntu,
}

impl Format {
    pub fn id(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Jsonl => "jsonl",
            Format::UiPrmdKinect => "ui-prmd-kinect",
            Format::UiPrmdVicon => "ui-prmd-vicon",
            Format::Bvh => "bvh",
            Format::KinectJson => "kinect-json",
            Format::KrajjatTsv => "krajjat-tsv",
            Format::Ntu => "ntu",
        }
    }
    pub fn from_id(id: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.id() == id)
    }
    pub const ALL: [Format; 4] = [
        Format::Csv,
        Format::Jsonl,
        Format::UiPrmdKinect,
        Format::UiPrmdVicon,
    ];
}

/// Options for [`read`].
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Force a format instead of detecting it.
    pub format: Option<Format>,
    /// Joint map for formats with foreign joint names (BVH, TSV); guessed when absent.
    pub joint_map: Option<JointMap>,
    /// BVH only: metres per file unit (inferred from the skeleton's height when absent).
    pub bvh_unit_m: Option<f64>,
}

/// Tells the format from the file name, then from the first bytes of its content.
pub fn detect(path: &Path) -> Result<Format> {
    if path.is_dir() {
        return Ok(Format::KinectJson);
    }
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let stem = name.trim_end_matches(".gz");
    if stem.ends_with(".bvh") {
        return Ok(Format::Bvh);
    }
    if stem.ends_with(".skeleton") {
        return Ok(Format::Ntu);
    }
    if stem.ends_with(".tsv") {
        return Ok(Format::KrajjatTsv);
    }
    if stem.ends_with(".csv") {
        return Ok(Format::Csv);
    }
    if stem.ends_with(".jsonl") || stem.ends_with(".ndjson") {
        return Ok(Format::Jsonl);
    }
    let text = read_text(path)?;
    let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let commas = first.split(',').count();
    if first.trim_start().starts_with('{') {
        // One SDK body frame per file vs. one skelfix frame per line.
        return Ok(if text.contains("\"Bodies\"") {
            Format::KinectJson
        } else {
            Format::Jsonl
        });
    }
    if first.trim_start().starts_with("HIERARCHY") {
        return Ok(Format::Bvh);
    }
    if first.contains('\t') {
        return Ok(Format::KrajjatTsv);
    }
    match commas {
        66 => Ok(Format::UiPrmdKinect),
        117 => Ok(Format::UiPrmdVicon),
        _ if first.starts_with('#') || first.to_ascii_lowercase().starts_with("time,") => {
            Ok(Format::Csv)
        }
        n => Err(Error::UnknownFormat {
            path: path.to_path_buf(),
            hint: format!("first line has {n} comma-separated fields; pass --format"),
        }),
    }
}

/// Reads any supported file.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<Sequence> {
    let format = match opts.format {
        Some(f) => f,
        None => detect(path)?,
    };
    match format {
        Format::Csv => csv::read(path),
        Format::Jsonl => jsonl::read(path),
        Format::UiPrmdKinect => {
            let angles = ui_prmd::angles_path_for(path).ok_or_else(|| {
                Error::format(path, "UI-PRMD Kinect positions need their angles file (kinect/angles/<rep>_angles.txt.gz)")
            })?;
            ui_prmd::read_kinect(path, &angles)
        }
        Format::UiPrmdVicon => ui_prmd::read_vicon(path),
        Format::Bvh => bvh::read(
            path,
            &bvh::BvhOptions {
                unit_m: opts.bvh_unit_m,
                joint_map: opts.joint_map.clone(),
            },
        ),
        Format::KinectJson => kinect_json::read(path),
        Format::KrajjatTsv => krajjat::read(path, opts.joint_map.as_ref()),
        Format::Ntu => ntu::read(path),
    }
}

/// Writes a sequence in a writable format, chosen by the file name (`.csv` or `.jsonl`).
pub fn write(path: &Path, seq: &Sequence) -> Result<()> {
    let name = path.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".jsonl") || name.ends_with(".ndjson") {
        jsonl::write(path, seq)
    } else if name.ends_with(".csv") {
        csv::write(path, seq)
    } else {
        Err(Error::format(path, "output must end in .csv or .jsonl"))
    }
}
