//! The worst raw-Kinect frames of a split, with a refiner's output there: the skeleton figure's
//! data (Fig. 7 analogue).

use crate::dataset::{PairedDataset, Split};
use crate::metrics::accuracy::frame_errors;
use crate::refine::{run, Refiner};
use crate::skeleton::{Sequence, PAPER_JOINTS};
use crate::Result;

/// The worst frame of one test repetition, for the skeleton figure (Fig. 7 analogue).
#[derive(Clone, Debug)]
pub struct WorstFrame {
    pub exercise: u32,
    pub subject: u32,
    pub frame: usize,
    pub raw_error_m: f64,
    pub kinect: Vec<[f64; 3]>,
    pub mocap: Vec<[f64; 3]>,
    pub refined: Vec<[f64; 3]>,
}

fn joints_of(seq: &Sequence, t: usize) -> Option<Vec<[f64; 3]>> {
    let f = seq.frames.get(t)?;
    PAPER_JOINTS
        .iter()
        .map(|j| f.get(*j).map(|p| p.to_array()))
        .collect()
}

/// For `n` exercises (those with the largest raw error), the frame where raw Kinect is worst,
/// with `refiner`'s output at that frame.
pub fn worst_frames(
    ds: &PairedDataset,
    split: Split,
    refiner: &mut dyn Refiner,
    n: usize,
) -> Result<Vec<WorstFrame>> {
    let mut best: std::collections::BTreeMap<u32, (f64, usize, usize)> = Default::default();
    let reps: Vec<_> = ds.split(split).collect();
    for (ri, r) in reps.iter().enumerate() {
        for (t, e) in frame_errors(&r.kinect, &r.mocap).into_iter().enumerate() {
            if let Some(e) = e {
                let slot = best.entry(r.info.exercise).or_insert((0.0, ri, t));
                if e > slot.0 {
                    *slot = (e, ri, t);
                }
            }
        }
    }
    let mut chosen: Vec<_> = best.into_iter().collect();
    chosen.sort_by(|a, b| b.1 .0.total_cmp(&a.1 .0));
    let mut out = Vec::new();
    for (exercise, (err, ri, t)) in chosen.into_iter().take(n) {
        let r = reps[ri];
        let est = run(refiner, &r.kinect)?;
        let (Some(kinect), Some(mocap), Some(refined)) = (
            joints_of(&r.kinect, t),
            joints_of(&r.mocap, t),
            joints_of(&est, t),
        ) else {
            continue;
        };
        out.push(WorstFrame {
            exercise,
            subject: r.info.subject,
            frame: t,
            raw_error_m: err,
            kinect,
            mocap,
            refined,
        });
    }
    out.sort_by_key(|w| w.exercise);
    Ok(out)
}
