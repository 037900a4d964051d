//! `skelfix eval --suite` and `eval --recording FILE`: the cross-domain suite's tables.

use skelfix::experiment::suite::SuiteReport;
use skelfix::metrics::naturalness::Naturalness;

fn opt(v: Option<f64>, scale: f64, prec: usize) -> String {
    v.map_or("-".into(), |v| format!("{:.*}", prec, v * scale))
}

/// One naturalness row: jerk median and p95 (m/s^3), bone CV (%), still added / RMS (mm).
fn nat_row(label: &str, n: &Naturalness) -> String {
    format!(
        "  {label:<22} {:>9} {:>9} {:>7} {:>8} {:>8} {:>6}",
        opt(n.jerk_median_m_per_s3, 1.0, 2),
        opt(n.jerk_p95_m_per_s3, 1.0, 1),
        opt(n.bone_length_cv, 100.0, 2),
        opt(n.still_added_motion_mm, 1.0, 2),
        opt(n.still_refined_rms_mm, 1.0, 2),
        n.still_windows
    )
}

fn nat_header() -> String {
    format!(
        "  {:<22} {:>9} {:>9} {:>7} {:>8} {:>8} {:>6}",
        "", "jerk med", "jerk p95", "bone", "still+", "still", "still"
    ) + &format!(
        "\n  {:<22} {:>9} {:>9} {:>7} {:>8} {:>8} {:>6}",
        "", "m/s^3", "m/s^3", "CV %", "mm", "rms mm", "wins"
    )
}

/// The suite as text: per recording, per sweep setting, the UI-PRMD test split, and every check
/// a method fails against raw.
pub fn print(report: &SuiteReport) {
    let Some(first) = report.methods.first() else {
        return;
    };
    for (i, rec) in first.recordings.iter().enumerate() {
        println!(
            "recording {} ({} Hz raw)",
            rec.name,
            opt(rec.raw_rate_hz, 1.0, 1)
        );
        println!("{}", nat_header());
        println!("{}", nat_row("raw, own clock", &rec.raw));
        if let Some(input) = &rec.input {
            println!("{}", nat_row("raw resampled to 30 Hz", input));
        }
        for m in &report.methods {
            println!("{}", nat_row(&m.method, &m.recordings[i].method));
        }
    }
    if !first.sweep.is_empty() {
        println!(
            "\nsweep ({} test reps per setting): APE mm, AJE mm/frame^3",
            report.sweep_reps.len()
        );
        let mut head = format!("  {:<18} {:>13}", "setting", "raw");
        for m in &report.methods {
            head += &format!(" {:>13}", m.method);
        }
        println!("{head}");
        for (s, row) in first.sweep.iter().enumerate() {
            let mut line = format!(
                "  {:<18} {:>6.1} {:>6.2}",
                row.name,
                1000.0 * row.raw_ape_m,
                1000.0 * row.raw_aje_m_per_frame3
            );
            for m in &report.methods {
                let r = &m.sweep[s];
                line += &format!(
                    " {:>6.1} {:>6.2}",
                    1000.0 * r.method_ape_m,
                    1000.0 * r.method_aje_m_per_frame3
                );
            }
            println!("{line}");
        }
    }
    if let Some(u) = &first.ui_prmd {
        println!(
            "\nUI-PRMD test split ({} reps, {} frames): APE mm, AJE mm/frame^3, naturalness",
            u.reps, u.frames
        );
        println!("{}", nat_header() + "     APE     AJE");
        println!(
            "{} {:>7.1} {:>7.2}",
            nat_row("raw", &u.raw_naturalness),
            1000.0 * u.raw_ape_m,
            1000.0 * u.raw_aje_m_per_frame3
        );
        for m in &report.methods {
            let Some(u) = &m.ui_prmd else { continue };
            println!(
                "{} {:>7.1} {:>7.2}",
                nat_row(&m.method, &u.naturalness),
                1000.0 * u.ape_m,
                1000.0 * u.aje_m_per_frame3
            );
        }
    }
    println!("\nworse than raw:");
    for m in &report.methods {
        if m.worse_than_raw.is_empty() {
            println!("  {}: none", m.method);
        }
        for w in &m.worse_than_raw {
            println!("  {}: {w}", m.method);
        }
    }
}
