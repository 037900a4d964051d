//! Where each method wins: per metric, the best method, and whether a classic filter beats
//! every paper tracker there.

use super::values::{family, mm, sig};
use crate::experiment::MethodResult;
use crate::refine::methods::MethodFamily;

/// Sentences on where a classic filter wins: per metric, the best method, and whether a
/// baseline beats every paper tracker there.
pub(super) fn verdicts(ms: &[MethodResult]) -> Vec<String> {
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
