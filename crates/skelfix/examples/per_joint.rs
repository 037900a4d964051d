//! Per-joint test APE of a model's pDRNN against raw Kinect (diagnostic).
//! Usage: cargo run --release --example per_joint -- DATASET MODEL
use skelfix::dataset::{self, Split};
use skelfix::refine::drnn::{Model, PdrnnRefiner};
use skelfix::skeleton::PAPER_JOINTS;

fn main() -> skelfix::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let ds = dataset::load(std::path::Path::new(&args[1]))?;
    let model = Model::load(std::path::Path::new(&args[2]))?;
    let mut r = PdrnnRefiner::new(model.network("pdrnn")?)?;
    for split in [Split::Train, Split::Valid, Split::Test] {
        let mut raw = [0.0f64; 16];
        let mut refined = [0.0f64; 16];
        let mut n = 0.0;
        for rep in ds.split(split) {
            let out = skelfix::refine::run(&mut r, &rep.kinect)?;
            for ((k, o), m) in rep
                .kinect
                .frames
                .iter()
                .zip(&out.frames)
                .zip(&rep.mocap.frames)
            {
                if PAPER_JOINTS.iter().any(|j| m.get(*j).is_none()) {
                    continue;
                }
                n += 1.0;
                for (s, j) in PAPER_JOINTS.iter().enumerate() {
                    raw[s] += (k.position(*j) - m.position(*j)).norm();
                    refined[s] += (o.position(*j) - m.position(*j)).norm();
                }
            }
        }
        println!(
            "{split:?}: mean kinect {:.1} mm, pdrnn {:.1} mm",
            1000.0 * raw.iter().sum::<f64>() / (16.0 * n),
            1000.0 * refined.iter().sum::<f64>() / (16.0 * n)
        );
        for (s, j) in PAPER_JOINTS.iter().enumerate() {
            print!(
                "{}:{:.0}/{:.0} ",
                &j.name()[..j.name().len().min(9)],
                1000.0 * raw[s] / n,
                1000.0 * refined[s] / n
            );
        }
        println!();
    }
    Ok(())
}
