//! Formats with one frame rate and no per-frame times (C3D, BVH) need frames on a regular grid.

use crate::skeleton::{resample, ResampleOptions, Sequence};
use crate::{Error, Result};
use std::path::Path;

/// Largest distance of a frame time from the regular grid, as a share of the frame interval,
/// for the frames to be written as they are.
const GRID_TOLERANCE: f64 = 0.25;

/// The frame rate to write `seq` at (its median rate; 30 Hz for a single frame) and the frames
/// on that grid: `seq` itself when every time is within a quarter frame of `t0 + i / rate`,
/// else `seq` resampled to that rate (dropped frames bridged up to 0.25 s, longer gaps not
/// tracked), with a warning on stderr naming the output.
pub(crate) fn on_rate_grid(path: &Path, seq: &Sequence) -> Result<(f64, Sequence)> {
    if seq.is_empty() {
        return Err(Error::format(path, "no frames to write"));
    }
    let rate = seq.rate().unwrap_or(30.0);
    if !(rate.is_finite() && rate > 0.0 && rate <= crate::skeleton::resample::MAX_RATE_HZ) {
        return Err(Error::format(
            path,
            format!("median frame rate {rate} Hz cannot be written as one rate"),
        ));
    }
    let t0 = seq.frames[0].time;
    let on_grid = seq
        .frames
        .iter()
        .enumerate()
        .all(|(i, f)| ((f.time - t0) * rate - i as f64).abs() <= GRID_TOLERANCE);
    if on_grid {
        return Ok((rate, seq.clone()));
    }
    eprintln!(
        "warning: {}: frame times are irregular (dropped frames); written resampled to {rate:.3} Hz",
        path.display()
    );
    let opts = ResampleOptions {
        rate,
        ..Default::default()
    };
    Ok((rate, resample(seq, &opts)?))
}
