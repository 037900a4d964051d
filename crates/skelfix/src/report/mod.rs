//! The reproduction report: every tracker and baseline on one split, as `report.md` and
//! `report.html` with SVG and PNG figures (the paper's Fig. 3-7 analogues), the paper's own
//! numbers beside ours, and what is needed to reproduce the run.
//!
//! The document is built once as blocks and rendered to both formats, so the two cannot
//! disagree.

pub mod canvas;
pub mod charts;

use crate::dataset::{PairedDataset, Split};
use crate::experiment::{EvalReport, MethodResult};
use crate::metrics::accuracy::frame_errors;
use crate::refine::methods::{self, Figure, MethodFamily};
use crate::refine::{run, Refiner};
use crate::skeleton::joints::paper_parent_slots;
use crate::skeleton::{Sequence, PAPER_JOINTS};
use crate::{Error, Result};
use canvas::{Canvas, Color};
use charts::{color, Point, Series, SkeletonPanel};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How to reproduce a report.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub command: String,
    pub git_revision: String,
    pub dataset_fingerprint: String,
    pub model_fingerprint: String,
    /// Training seeds of the model's networks.
    pub seeds: Vec<(String, u64)>,
    pub split: String,
    pub tuning_objective: String,
}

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

/// One block of the document.
enum Block {
    Heading(u8, String),
    Para(String),
    Table(Vec<String>, Vec<Vec<String>>),
    Figure(String, String),
    Code(String),
}

fn mm(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1}", v * 1000.0)
    } else {
        "–".into()
    }
}
fn f5(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.5}")
    } else {
        "–".into()
    }
}

/// A value with the decimals its size needs (0.00035, 0.0213, 31.99).
fn sig(v: f64) -> String {
    let a = v.abs();
    if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 0.1 {
        format!("{v:.3}")
    } else if a >= 0.01 {
        format!("{v:.4}")
    } else {
        format!("{v:.5}")
    }
}

/// The registry's family of a result (a method the registry no longer knows counts as raw).
fn family(name: &str) -> MethodFamily {
    methods::get(name).map_or(MethodFamily::Raw, |m| m.family)
}

/// The paper's APE (m) or AJE (m/frame^3) for a method, where it gives one.
fn paper_value(name: &str, ape: bool) -> Option<f64> {
    let p = methods::get(name).ok()?.paper?;
    if ape {
        p.ape_m
    } else {
        p.aje_m_per_frame3
    }
}

/// The methods the registry shows in `figure`, in its order.
fn shown_in(figure: Figure) -> Vec<&'static str> {
    methods::METHODS
        .iter()
        .filter(|m| m.shown_in(figure))
        .map(|m| m.id)
        .collect()
}

/// A figure file pair written by [`write`].
pub struct FigureFile {
    pub stem: String,
    pub caption: String,
    pub canvas: Canvas,
}

fn figures(report: &EvalReport, worst: &[WorstFrame]) -> Vec<FigureFile> {
    let ms = &report.methods;
    let names: Vec<String> = ms.iter().map(|m| m.name.clone()).collect();
    let paper = paper_value;
    let mut figs = Vec::new();
    // Fig. 3 / 4 analogues.
    for (stem, ape) in [("ape", true), ("aje", false)] {
        let ours: Vec<Option<f64>> = ms
            .iter()
            .map(|m| {
                Some(if ape {
                    m.metrics.ape_m * 1000.0
                } else {
                    m.metrics.aje_m_per_frame3
                })
            })
            .collect();
        let theirs: Vec<Option<f64>> = names
            .iter()
            .map(|n| paper(n, ape).map(|v| if ape { v * 1000.0 } else { v }))
            .collect();
        let (title, label, caption) = if ape {
            (
                format!("Average position error, {} split (Fig. 3 analogue)", report.split),
                "APE (mm), lower is better",
                "Average position error per method (mm). Orange: the paper's value on its own data, where it gives one.",
            )
        } else {
            (
                format!("Average jerk error, {} split (Fig. 4 analogue)", report.split),
                "AJE (m/frame^3 at 30 Hz), lower is better",
                "Average jerk error per method (m/frame^3, backward third difference at 30 Hz). Orange: the paper's value on its own data.",
            )
        };
        figs.push(FigureFile {
            stem: stem.into(),
            caption: caption.into(),
            canvas: charts::hbars(
                &title,
                label,
                &names,
                &[
                    Series {
                        name: "skelfix, UI-PRMD".into(),
                        color: color(0),
                        values: ours,
                    },
                    Series {
                        name: "paper, its data".into(),
                        color: color(1),
                        values: theirs,
                    },
                ],
            ),
        });
    }
    // Fig. 5 / 6 analogues: the jerk-error histograms.
    let bins: Vec<String> = (0..10)
        .map(|k| {
            if k == 9 {
                ">.27".into()
            } else {
                format!("{:.2}-{:.2}", 0.03 * k as f64, 0.03 * (k + 1) as f64).replace("0.", ".")
            }
        })
        .collect();
    let pick = |wanted: &[&str]| -> Vec<Series> {
        wanted
            .iter()
            .filter_map(|w| ms.iter().find(|m| m.name == *w))
            .enumerate()
            .map(|(k, m)| Series {
                name: m.name.clone(),
                color: color(k),
                values: m
                    .metrics
                    .jerk_error_histogram
                    .iter()
                    .map(|v| Some(*v))
                    .collect(),
            })
            .collect()
    };
    for (stem, set, what) in [
        (
            "jerk_histogram_paper",
            shown_in(Figure::JerkHistogramPaper),
            "the paper's trackers (Fig. 5 analogue)",
        ),
        (
            "jerk_histogram_baselines",
            shown_in(Figure::JerkHistogramBaselines),
            "sknnkf against the tuned classic filters (Fig. 6 analogue)",
        ),
    ] {
        let series = pick(&set);
        if series.is_empty() {
            continue;
        }
        figs.push(FigureFile {
            stem: stem.into(),
            caption: format!(
                "Jerk-error histogram of {what}: each bin holds the sum of the jerk errors in its range (m/frame^3) divided by 48 x frames, so the bins add up to the AJE; log scale. The first bin is small vibration; the right-hand bins are jumps."
            ),
            canvas: charts::vbars(
                &format!("Jerk-error histogram: {what}"),
                "jerk error |j - j_mocap| (m/frame^3)",
                "AJE share per bin (m/frame^3, log)",
                &bins,
                &series,
                true,
            ),
        });
    }
    // Pareto: APE vs AJE, labelled with per-frame latency.
    let points: Vec<Point> = ms
        .iter()
        .map(|m| Point {
            label: format!("{} ({:.0} us)", m.name, m.median_step_us),
            x: m.metrics.ape_m * 1000.0,
            y: m.metrics.aje_m_per_frame3,
            color: match family(&m.name) {
                MethodFamily::Raw => Color::BLACK,
                MethodFamily::Paper => color(0),
                MethodFamily::Baseline => color(1),
                MethodFamily::Tuned => color(2),
                MethodFamily::Guarded => color(3),
            },
        })
        .collect();
    figs.push(FigureFile {
        stem: "pareto".into(),
        caption: "Accuracy against smoothness: APE (mm) and AJE (m/frame^3, log) of every method; blue the paper's trackers, orange the classic filters at their documented defaults, green the tuned ones, black raw Kinect. The dashed line joins the methods no other method beats on both. Every method is causal (no look-ahead); the label gives its median per-frame time on one core.".into(),
        canvas: charts::pareto(
            &format!("APE against AJE, {} split (all methods causal; label: per-frame time)", report.split),
            "APE (mm)",
            "AJE (m/frame^3, log)",
            &points,
            true,
        ),
    });
    // Per-joint APE.
    let joints: Vec<String> = PAPER_JOINTS.iter().map(|j| j.name().to_string()).collect();
    let per_joint: Vec<Series> = shown_in(Figure::PerJointApe)
        .iter()
        .filter_map(|w| ms.iter().find(|m| m.name == *w))
        .enumerate()
        .map(|(k, m)| Series {
            name: m.name.clone(),
            color: color(k),
            values: joints
                .iter()
                .map(|j| m.metrics.per_joint_ape_m.get(j).map(|v| v * 1000.0))
                .collect(),
        })
        .collect();
    if !per_joint.is_empty() {
        figs.push(FigureFile {
            stem: "per_joint_ape".into(),
            caption: "Position error per joint (mm) for raw Kinect, pDRNN, the Kalman fusion, sKNNkF and the tuned Holt filter.".into(),
            canvas: charts::vbars(
                "Position error per joint",
                "joint (the paper's 16)",
                "APE (mm)",
                &joints,
                &per_joint,
                false,
            ),
        });
    }
    // Fig. 7 analogue.
    if !worst.is_empty() {
        let slots = paper_parent_slots();
        let bones: Vec<(usize, usize)> = slots
            .iter()
            .enumerate()
            .filter_map(|(s, p)| p.map(|p| (p, s)))
            .collect();
        let faint = Color(190, 190, 190);
        let mut panels = Vec::new();
        for w in worst {
            let head = format!("m{:02} s{:02} frame {}", w.exercise, w.subject, w.frame);
            panels.push(SkeletonPanel {
                title: format!("{head}: Kinect, {:.0} mm", w.raw_error_m * 1000.0),
                poses: vec![
                    (w.mocap.clone(), faint, 2.0),
                    (w.kinect.clone(), color(1), 2.5),
                ],
            });
            panels.push(SkeletonPanel {
                title: format!("{head}: mocap"),
                poses: vec![(w.mocap.clone(), Color::BLACK, 2.5)],
            });
            panels.push(SkeletonPanel {
                title: format!("{head}: sknnkf"),
                poses: vec![
                    (w.mocap.clone(), faint, 2.0),
                    (w.refined.clone(), color(0), 2.5),
                ],
            });
        }
        figs.push(FigureFile {
            stem: "skeletons".into(),
            caption: "Front view (x right, y up, metres to scale) of the frame where raw Kinect is worst in each of several exercises: raw Kinect, mocap, and sknnkf; grey behind each is the mocap pose.".into(),
            canvas: charts::skeletons(
                "Worst raw-Kinect frames: Kinect, mocap, sknnkf (Fig. 7 analogue)",
                &panels,
                &bones,
                3,
                &[
                    ("raw Kinect".into(), color(1)),
                    ("mocap".into(), Color::BLACK),
                    ("sknnkf".into(), color(0)),
                    ("mocap behind".into(), faint),
                ],
            ),
        });
    }
    figs
}

fn find<'a>(ms: &'a [MethodResult], name: &str) -> Option<&'a MethodResult> {
    ms.iter().find(|m| m.name == name)
}

/// Sentences on where a classic filter wins: per metric, the best method, and whether a
/// baseline beats every paper tracker there.
fn verdicts(ms: &[MethodResult]) -> Vec<String> {
    type Get = fn(&MethodResult) -> f64;
    let metrics: [(&str, Get, bool, &str); 7] = [
        (
            "APE + 8 AJE (m; the baselines' tuning objective)",
            |m| m.metrics.ape_m + 8.0 * m.metrics.aje_m_per_frame3,
            true,
            "",
        ),
        ("APE", |m| m.metrics.ape_m * 1000.0, true, "mm"),
        ("AJE", |m| m.metrics.aje_m_per_frame3, true, "m/frame^3"),
        (
            "acceleration error",
            |m| m.metrics.accel_error_mm_per_frame2,
            true,
            "mm/frame^2",
        ),
        ("bone-length CV", |m| m.metrics.bone_length_cv, true, ""),
        ("PCK at 10 cm", |m| m.metrics.pck_10cm, false, ""),
        ("per-frame time", |m| m.median_step_us, true, "us"),
    ];
    let mut out = Vec::new();
    for (label, get, lower, unit) in metrics {
        let better = |a: f64, b: f64| if lower { a < b } else { a > b };
        let cands: Vec<&MethodResult> = ms
            .iter()
            .filter(|m| m.name != "kinect" && get(m).is_finite())
            .collect();
        let Some(best) = cands
            .iter()
            .copied()
            .reduce(|a, b| if better(get(b), get(a)) { b } else { a })
        else {
            continue;
        };
        let best_tracker = cands
            .iter()
            .copied()
            .filter(|m| family(&m.name) == MethodFamily::Paper)
            .reduce(|a, b| if better(get(b), get(a)) { b } else { a });
        let s = match best_tracker {
            Some(t) if family(&best.name) != MethodFamily::Paper => format!(
                "**{label}: a classic filter wins.** {} reaches {} {unit} against the best paper tracker's {} ({}); its APE is {} mm.",
                best.name,
                sig(get(best)),
                sig(get(t)),
                t.name,
                mm(best.metrics.ape_m)
            ),
            _ => format!("{label}: best is {} ({} {unit}).", best.name, sig(get(best))),
        };
        out.push(s);
    }
    out
}

fn document(report: &EvalReport, prov: &Provenance, figs: &[FigureFile]) -> Vec<Block> {
    let ms = &report.methods;
    let mut b = Vec::new();
    b.push(Block::Heading(1, "skelfix reproduction report".into()));
    b.push(Block::Para(format!(
        "Every tracker of Park, Moon & Suh (2016) and the classic filters users run today, on the **{}** split of the paired dataset {}: one causal per-frame refiner each, run from a reset state over every repetition. Units: positions in metres (tables in mm), jerk in m/frame^3 at 30 Hz (backward third difference) and m/s^3.",
        report.split, report.dataset_fingerprint
    )));
    b.push(Block::Heading(2, "Reproduce".into()));
    b.push(Block::Code(format!(
        "{}\n\ngit revision:        {}\ndataset fingerprint: {}\nmodel fingerprint:   {}\ntraining seeds:      {}\ntuning objective:    {}",
        prov.command,
        prov.git_revision,
        prov.dataset_fingerprint,
        prov.model_fingerprint,
        prov
            .seeds
            .iter()
            .map(|(n, s)| format!("{n} {s}"))
            .collect::<Vec<_>>()
            .join(", "),
        prov.tuning_objective
    )));
    b.push(Block::Heading(2, "All methods".into()));
    let header: Vec<String> = [
        "method",
        "kind",
        "APE mm",
        "AJE m/f^3",
        "AJE m/s^3",
        "accel mm/f^2",
        "bone CV",
        "PCK 5 cm",
        "PCK 10 cm",
        "worst-10% APE mm",
        "us/frame",
    ]
    .map(String::from)
    .to_vec();
    let rows = ms
        .iter()
        .map(|m| {
            let x = &m.metrics;
            vec![
                m.name.clone(),
                family(&m.name).label().into(),
                mm(x.ape_m),
                f5(x.aje_m_per_frame3),
                format!("{:.1}", x.aje_m_per_s3),
                format!("{:.2}", x.accel_error_mm_per_frame2),
                format!("{:.4}", x.bone_length_cv),
                format!("{:.3}", x.pck_5cm),
                format!("{:.3}", x.pck_10cm),
                mm(x.worst_frames_ape_m),
                format!("{:.1}", m.median_step_us),
            ]
        })
        .collect();
    b.push(Block::Table(header, rows));
    b.push(Block::Heading(2, "Against the paper".into()));
    b.push(Block::Para("The paper's numbers come from its own recordings (one subject about 3 m from the sensor, 11 activities, test performers also in the training data); ours from UI-PRMD's held-out subjects. Compare the changes relative to raw Kinect, not the absolute values.".into()));
    let kin = find(ms, "kinect");
    let rel = |v: f64, base: Option<f64>| match base {
        Some(b) if b > 0.0 && v.is_finite() => format!("{:+.0}%", 100.0 * (v - b) / b),
        _ => "–".into(),
    };
    let pk = (paper_value("kinect", true), paper_value("kinect", false));
    let rows = methods::METHODS
        .iter()
        .filter(|m| m.paper.is_some())
        .filter_map(|method| {
            let name = method.id;
            let p = method.paper?;
            let (pa, pj, note) = (p.ape_m, p.aje_m_per_frame3, p.note);
            let m = find(ms, name)?;
            Some(vec![
                name.to_string(),
                mm(m.metrics.ape_m),
                rel(m.metrics.ape_m, kin.map(|k| k.metrics.ape_m)),
                pa.map_or("–".into(), mm),
                pa.map_or("–".into(), |v| rel(v, pk.0)),
                f5(m.metrics.aje_m_per_frame3),
                rel(
                    m.metrics.aje_m_per_frame3,
                    kin.map(|k| k.metrics.aje_m_per_frame3),
                ),
                pj.map_or("–".into(), f5),
                pj.map_or("–".into(), |v| rel(v, pk.1)),
                note.to_string(),
            ])
        })
        .collect();
    b.push(Block::Table(
        [
            "tracker",
            "APE mm",
            "vs Kinect",
            "paper APE mm",
            "paper vs Kinect",
            "AJE",
            "vs Kinect",
            "paper AJE",
            "paper vs Kinect",
            "paper's text",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    b.push(Block::Heading(2, "Where each method wins".into()));
    for v in verdicts(ms) {
        b.push(Block::Para(v));
    }
    b.push(Block::Heading(2, "Tuned baselines".into()));
    b.push(Block::Para(format!(
        "Each `-tuned` filter starts from its family's default and is tuned on the validation split only, minimising {}. Lower is better; the tuned value is never above the default by construction, and the test-split numbers above are the check that it generalises.",
        prov.tuning_objective
    )));
    let rows = ms
        .iter()
        .filter_map(|m| {
            let t = m.tuning.as_ref()?;
            Some(vec![
                m.name.clone(),
                format!("{:.5}", t.objective_start),
                format!("{:.5}", t.objective_tuned),
                t.evaluations.to_string(),
                serde_json::to_string(&t.config).unwrap_or_default(),
            ])
        })
        .collect::<Vec<_>>();
    b.push(Block::Table(
        [
            "method",
            "J default (valid)",
            "J tuned (valid)",
            "runs",
            "parameters",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    b.push(Block::Heading(2, "Per exercise".into()));
    let exercises: Vec<String> = ms
        .first()
        .map(|m| m.per_exercise.keys().cloned().collect())
        .unwrap_or_default();
    for (title, ape) in [
        ("APE (mm) per exercise", true),
        ("AJE (m/frame^3) per exercise", false),
    ] {
        b.push(Block::Para(format!("**{title}**")));
        let mut header = vec!["method".to_string()];
        header.extend(exercises.iter().cloned());
        let rows = ms
            .iter()
            .map(|m| {
                let mut r = vec![m.name.clone()];
                for e in &exercises {
                    r.push(m.per_exercise.get(e).map_or("–".into(), |x| {
                        if ape {
                            mm(x.ape_m)
                        } else {
                            f5(x.aje_m_per_frame3)
                        }
                    }));
                }
                r
            })
            .collect();
        b.push(Block::Table(header, rows));
    }
    b.push(Block::Heading(2, "Figures".into()));
    for f in figs {
        b.push(Block::Figure(f.stem.clone(), f.caption.clone()));
    }
    b
}

fn markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(s, "{} {t}\n", "#".repeat(*l as usize));
            }
            Block::Para(t) => {
                let _ = writeln!(s, "{t}\n");
            }
            Block::Code(t) => {
                let _ = writeln!(s, "```text\n{t}\n```\n");
            }
            Block::Table(h, rows) => {
                let _ = writeln!(s, "| {} |", h.join(" | "));
                let _ = writeln!(s, "|{}|", vec!["---"; h.len()].join("|"));
                for r in rows {
                    let _ = writeln!(s, "| {} |", r.join(" | ").replace('\n', " "));
                }
                s.push('\n');
            }
            Block::Figure(stem, caption) => {
                let _ = writeln!(
                    s,
                    "![{stem}](figures/{stem}.png)\n\n*{caption}* ([SVG](figures/{stem}.svg))\n"
                );
            }
        }
    }
    s
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Markdown's `**bold**` and `` `code` `` in HTML.
fn inline(t: &str) -> String {
    let mut out = String::new();
    let e = esc(t);
    let mut bold = false;
    let mut code = false;
    let mut chars = e.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '*' && chars.peek() == Some(&'*') {
            chars.next();
            out.push_str(if bold { "</b>" } else { "<b>" });
            bold = !bold;
        } else if c == '`' {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        } else {
            out.push(c);
        }
    }
    out
}

fn html(blocks: &[Block]) -> String {
    let mut s = String::from(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>skelfix report</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}td:first-child,th:first-child{text-align:left}pre{background:#f5f5f5;padding:1em;overflow-x:auto}figure{margin:1.5em 0}img{max-width:100%}</style>\n</head><body>\n",
    );
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(s, "<h{l}>{}</h{l}>", esc(t));
            }
            Block::Para(t) => {
                let _ = writeln!(s, "<p>{}</p>", inline(t));
            }
            Block::Code(t) => {
                let _ = writeln!(s, "<pre>{}</pre>", esc(t));
            }
            Block::Table(h, rows) => {
                s.push_str("<table><tr>");
                for c in h {
                    let _ = write!(s, "<th>{}</th>", esc(c));
                }
                s.push_str("</tr>\n");
                for r in rows {
                    s.push_str("<tr>");
                    for c in r {
                        let _ = write!(s, "<td>{}</td>", esc(c));
                    }
                    s.push_str("</tr>\n");
                }
                s.push_str("</table>\n");
            }
            Block::Figure(stem, caption) => {
                let _ = writeln!(
                    s,
                    "<figure><img src=\"figures/{stem}.svg\" alt=\"{stem}\"><figcaption>{} (<a href=\"figures/{stem}.png\">PNG</a>)</figcaption></figure>",
                    inline(caption)
                );
            }
        }
    }
    s.push_str("</body></html>\n");
    s
}

/// Writes `dir/report.md`, `dir/report.html`, `dir/report.json` and `dir/figures/*.{svg,png}`;
/// returns the files written.
pub fn write(
    dir: &Path,
    report: &EvalReport,
    prov: &Provenance,
    worst: &[WorstFrame],
) -> Result<Vec<PathBuf>> {
    let figdir = dir.join("figures");
    std::fs::create_dir_all(&figdir).map_err(|e| Error::io(&figdir, e))?;
    let figs = figures(report, worst);
    let mut written = Vec::new();
    let mut put = |path: PathBuf, bytes: &[u8]| -> Result<()> {
        std::fs::write(&path, bytes).map_err(|e| Error::io(&path, e))?;
        written.push(path);
        Ok(())
    };
    for f in &figs {
        put(
            figdir.join(format!("{}.svg", f.stem)),
            f.canvas.to_svg().as_bytes(),
        )?;
        put(figdir.join(format!("{}.png", f.stem)), &f.canvas.to_png())?;
    }
    let blocks = document(report, prov, &figs);
    put(dir.join("report.md"), markdown(&blocks).as_bytes())?;
    put(dir.join("report.html"), html(&blocks).as_bytes())?;
    #[derive(Serialize)]
    struct Json<'a> {
        provenance: &'a Provenance,
        #[serde(flatten)]
        report: &'a EvalReport,
    }
    let json = serde_json::to_string_pretty(&Json {
        provenance: prov,
        report,
    })
    .map_err(|e| Error::Data(format!("report JSON: {e}")))?;
    put(dir.join("report.json"), json.as_bytes())?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::ExerciseResult;
    use crate::metrics::accuracy::Accumulator;

    fn method(name: &str, ape: f64, aje: f64) -> MethodResult {
        let mut metrics = Accumulator::default().finish();
        metrics.ape_m = ape;
        metrics.aje_m_per_frame3 = aje;
        metrics.jerk_error_histogram =
            vec![aje * 0.9, aje * 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        MethodResult {
            name: name.into(),
            family: family(name),
            causal: true,
            lag_frames: 0,
            metrics,
            per_exercise: [(
                "m01".to_string(),
                ExerciseResult {
                    ape_m: ape,
                    aje_m_per_frame3: aje,
                    frames: 10,
                },
            )]
            .into_iter()
            .collect(),
            median_step_us: 1.0,
            config: None,
            tuning: None,
        }
    }

    /// A report from known numbers: every file is written, the PNGs are PNGs, the markdown
    /// carries the provenance and both our number and the paper's, and a classic filter that
    /// wins on AJE is said to win.
    #[test]
    fn report_files_say_what_the_numbers_say() {
        let report = EvalReport {
            split: "test".into(),
            dataset_fingerprint: "abc".into(),
            methods: vec![
                method("kinect", 0.05, 0.006),
                method("sknnkf", 0.032, 0.0017),
                method("holt-smooth", 0.078, 0.0004),
            ],
        };
        let prov = Provenance {
            command: "skelfix report --dataset D --model M -o R".into(),
            git_revision: "0123abc".into(),
            dataset_fingerprint: "abc".into(),
            model_fingerprint: "def".into(),
            seeds: vec![("pdrnn".into(), 1)],
            split: "test".into(),
            tuning_objective: "J".into(),
        };
        let dir = std::env::temp_dir().join(format!("skelfix-report-{}", std::process::id()));
        let files = write(&dir, &report, &prov, &[]).unwrap();
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(md.contains("0123abc") && md.contains("skelfix report --dataset D"));
        assert!(
            md.contains("| sknnkf | 32.0 |"),
            "our APE in the paper table"
        );
        assert!(md.contains("| 45.4 |"), "the paper's sKNNkF APE beside it");
        assert!(md.contains("AJE: a classic filter wins"), "{md}");
        let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
        assert!(html.contains("<table>") && html.contains("figures/ape.svg"));
        for f in &files {
            if f.extension().is_some_and(|e| e == "png") {
                let b = std::fs::read(f).unwrap();
                assert_eq!(&b[1..4], b"PNG", "{}", f.display());
            }
        }
        assert!(files.iter().any(|f| f.ends_with("figures/pareto.png")));
        std::fs::remove_dir_all(&dir).ok();
    }
}
