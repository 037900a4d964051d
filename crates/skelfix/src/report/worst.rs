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

/// Per exercise, the worst raw-Kinect frame of the split: (error m, repetition, frame).
fn worst_per_exercise(
    reps: &[&crate::dataset::PairedRep],
) -> std::collections::BTreeMap<u32, (f64, usize, usize)> {
    let mut best: std::collections::BTreeMap<u32, (f64, usize, usize)> = Default::default();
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
    best
}

/// For `n` exercises (those with the largest raw error), the frame where raw Kinect is worst,
/// with `refiner`'s output at that frame.
pub fn worst_frames(
    ds: &PairedDataset,
    split: Split,
    refiner: &mut dyn Refiner,
    n: usize,
) -> Result<Vec<WorstFrame>> {
    let reps: Vec<_> = ds.split(split).collect();
    let mut chosen: Vec<_> = worst_per_exercise(&reps).into_iter().collect();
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

/// The repetition holding the split's worst raw-Kinect frame, whole: raw, refined and mocap,
/// for the report's 3-D viewer ([`crate::view`]).
#[derive(Clone, Debug)]
pub struct WorstClip {
    pub exercise: u32,
    pub subject: u32,
    /// The worst frame (index into the repetition) and its raw error (m, mean over the
    /// paper's 16 joints).
    pub frame: usize,
    pub raw_error_m: f64,
    /// The method that refined it.
    pub method: String,
    pub raw: Sequence,
    pub refined: Sequence,
    pub mocap: Sequence,
}

/// The worst clip of `split` refined by `refiner` from a reset state (`None`: no repetition
/// with a frame both sides have).
pub fn worst_clip(
    ds: &PairedDataset,
    split: Split,
    refiner: &mut dyn Refiner,
) -> Result<Option<WorstClip>> {
    let reps: Vec<_> = ds.split(split).collect();
    let worst = worst_per_exercise(&reps)
        .into_iter()
        .max_by(|a, b| a.1 .0.total_cmp(&b.1 .0));
    let Some((exercise, (err, ri, t))) = worst else {
        return Ok(None);
    };
    let r = reps[ri];
    Ok(Some(WorstClip {
        exercise,
        subject: r.info.subject,
        frame: t,
        raw_error_m: err,
        method: refiner.name().to_string(),
        refined: run(refiner, &r.kinect)?,
        raw: r.kinect.clone(),
        mocap: r.mocap.clone(),
    }))
}
