//! The swap detector ([`skelfix::refine::swaps`]) measured two ways.
//!
//! 1. Simulated swaps with known truth: into each UI-PRMD test repetition's Kinect frames,
//!    swaps of every left/right joint pair (as the simulator makes them) of 3 to 30 frames
//!    start at random frames, about one per 150 frames (seeded). Prints the share of swap
//!    episodes found (at least one frame flagged, and every frame flagged), the share of
//!    swapped frames whose arms were exchanged back, and the false alarms: flagged frames and flag onsets per 1000 frames
//!    outside the injected swaps (which counts any swap already in the recordings as false).
//! 2. Raw recordings: flag onsets per recording, with the first few frame times to look at.
//!
//! `cargo run --release -p skelfix --example swap_check -- DATASET [REC...]` (the suite's
//! `--recording` flags are accepted too).

use skelfix::dataset::{self, Split};
use skelfix::refine::swaps::SwapDetector;
use skelfix::skeleton::{Frame, JointId};

fn swap_sides(f: &Frame) -> Frame {
    let mut g = *f;
    for j in JointId::ALL {
        let m = j.mirror();
        if m != j && f.state(m).has_position() {
            g.set(j, f.position(m), f.state(m));
        }
    }
    g
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--recording")
        .collect();
    let Some(ds_path) = args.first() else {
        return Err("usage: swap_check DATASET [REC...]".into());
    };
    let ds = dataset::load(std::path::Path::new(ds_path))?;
    let mut rng = skelfix::rng::Rng::new(7);
    let (mut episodes, mut found_any, mut found_all) = (0usize, 0usize, 0usize);
    let (mut swapped_frames, mut corrected) = (0usize, 0usize);
    let (mut clean_frames, mut false_frames, mut false_onsets) = (0usize, 0usize, 0usize);
    for rep in ds.split(Split::Test) {
        let frames = &rep.kinect.frames;
        let mut truth = vec![false; frames.len()];
        let mut t = 0;
        while t < frames.len() {
            if rng.uniform() < 1.0 / 150.0 {
                let len = 3 + (rng.uniform() * 28.0) as usize;
                let end = (t + len).min(frames.len());
                truth[t..end].iter_mut().for_each(|v| *v = true);
                t = end + 10;
            } else {
                t += 1;
            }
        }
        let mut d = SwapDetector::default();
        let (mut in_episode, mut any, mut all, mut prev_flag) = (false, false, true, false);
        for (k, f) in frames.iter().enumerate() {
            let input = if truth[k] { swap_sides(f) } else { *f };
            d.check(&input);
            let flag = d.last_flags.iter().any(|v| *v);
            let flag_arms = d.last_flags[0];
            if truth[k] {
                if !in_episode {
                    (in_episode, any, all) = (true, false, true);
                    episodes += 1;
                }
                any |= flag;
                all &= flag;
                swapped_frames += 1;
                corrected += flag_arms as usize;
                if k + 1 == frames.len() || !truth[k + 1] {
                    found_any += any as usize;
                    found_all += all as usize;
                    in_episode = false;
                }
            } else {
                clean_frames += 1;
                false_frames += flag as usize;
                false_onsets += (flag && !prev_flag) as usize;
            }
            prev_flag = flag;
        }
    }
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
    let per_k = |a: usize| 1000.0 * a as f64 / clean_frames.max(1) as f64;
    println!(
        "simulated swaps on the UI-PRMD test split ({} frames):",
        swapped_frames + clean_frames
    );
    println!(
        "  {episodes} swap episodes: {:.1}% detected (a frame flagged), {:.1}% flagged on every frame; {:.1}% of {swapped_frames} swapped frames with the arms exchanged back",
        pct(found_any, episodes),
        pct(found_all, episodes),
        pct(corrected, swapped_frames)
    );
    println!(
        "  false alarms outside them: {:.2} flagged frames and {:.2} onsets per 1000 frames ({false_frames} frames, {false_onsets} onsets in {clean_frames})",
        per_k(false_frames),
        per_k(false_onsets)
    );
    for p in &args[1..] {
        let seq = skelfix::io::read(std::path::Path::new(p), &Default::default())?;
        let mut d = SwapDetector::default();
        let (mut onsets, mut flagged, mut prev) = (Vec::new(), 0usize, false);
        for f in &seq.frames {
            d.check(f);
            let flag = d.last_flags.iter().any(|v| *v);
            if flag && !prev {
                onsets.push(f.time);
            }
            flagged += flag as usize;
            prev = flag;
        }
        let name = std::path::Path::new(p)
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or(p);
        let first: Vec<String> = onsets.iter().take(4).map(|t| format!("{t:.2}s")).collect();
        println!(
            "{name}: {} frames, {} flag onsets, {flagged} flagged frames; first at {}",
            seq.len(),
            onsets.len(),
            first.join(", ")
        );
    }
    Ok(())
}
