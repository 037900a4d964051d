//! The report's chart types on a [`Canvas`]: horizontal grouped bars (one row per method),
//! vertical grouped bars (histogram bins, joints), a labelled scatter with its Pareto front, and
//! skeleton panels. Every chart carries a title, axis labels with units and a legend.

use super::canvas::{Anchor, Canvas, Color, PALETTE};

/// One bar series: a legend name, a colour, a value per category (`None`: no bar).
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub color: Color,
    pub values: Vec<Option<f64>>,
}

/// "Nice" axis ticks (1, 2, 5 x 10^k) covering [lo, hi].
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).floor() * step;
    let mut out = Vec::new();
    while t <= hi + step * 1e-9 {
        if t >= lo - step * 1e-9 {
            out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        }
        t += step;
    }
    out
}

/// A tick label with as many decimals as the step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil() as usize
    };
    format!("{v:.decimals$}")
}

/// The spacing of evenly spaced ticks (1 for fewer than two).
fn tick_step(t: &[f64]) -> f64 {
    if t.len() > 1 {
        t[1] - t[0]
    } else {
        1.0
    }
}

/// Vertical grid lines at the x ticks `xt` (placed by `sx`) from `y0` to `y1`, labelled
/// below `y0`.
fn x_grid(c: &mut Canvas, xt: &[f64], sx: impl Fn(f64) -> f64, y0: f64, y1: f64) {
    let step = tick_step(xt);
    for t in xt {
        c.line(vec![(sx(*t), y0), (sx(*t), y1)], Color::LIGHT, 1.0);
        c.text(
            sx(*t),
            y0 + 14.0,
            &tick_label(*t, step),
            11.0,
            Anchor::Middle,
        );
    }
}

/// Horizontal grid lines at the y ticks `yt` (placed by `sy`) from `x0` to `x1`, labelled
/// left of `x0`.
fn y_grid(c: &mut Canvas, yt: &[f64], sy: impl Fn(f64) -> f64, x0: f64, x1: f64) {
    let step = tick_step(yt);
    for t in yt {
        c.line(vec![(x0, sy(*t)), (x1, sy(*t))], Color::LIGHT, 1.0);
        c.text(x0 - 6.0, sy(*t), &tick_label(*t, step), 11.0, Anchor::End);
    }
}

fn legend(c: &mut Canvas, x: f64, y: f64, items: &[(String, Color)]) {
    for (k, (name, color)) in items.iter().enumerate() {
        let yy = y + 18.0 * k as f64;
        c.rect(x, yy - 6.0, 12.0, 12.0, *color);
        c.text(x + 18.0, yy, name, 12.0, Anchor::Start);
    }
}

/// Horizontal grouped bars: a row per category, a bar per series; values on the x axis.
pub fn hbars(title: &str, x_label: &str, categories: &[String], series: &[Series]) -> Canvas {
    let label_w = 230.0;
    let row_h = 8.0 + 12.0 * series.len() as f64;
    let (top, bottom) = (50.0, 60.0);
    let height = top + bottom + row_h * categories.len() as f64;
    let width = 900.0;
    let legend_w = 200.0;
    let (x0, x1) = (label_w, width - legend_w - 20.0);
    let mut c = Canvas::new(width as u32, height as u32);
    c.text(width / 2.0, 20.0, title, 15.0, Anchor::Middle);
    let max = series
        .iter()
        .flat_map(|s| s.values.iter().flatten())
        .fold(0.0f64, |m, v| m.max(*v));
    let ts = ticks(0.0, if max > 0.0 { max * 1.05 } else { 1.0 }, 6);
    let xmax = *ts.last().unwrap_or(&1.0);
    let sx = |v: f64| x0 + (x1 - x0) * v / xmax;
    let step = if ts.len() > 1 { ts[1] - ts[0] } else { 1.0 };
    let y_end = top + row_h * categories.len() as f64;
    for t in &ts {
        c.line(vec![(sx(*t), top), (sx(*t), y_end)], Color::LIGHT, 1.0);
        c.text(
            sx(*t),
            y_end + 12.0,
            &tick_label(*t, step),
            11.0,
            Anchor::Middle,
        );
    }
    c.text((x0 + x1) / 2.0, y_end + 36.0, x_label, 13.0, Anchor::Middle);
    for (i, cat) in categories.iter().enumerate() {
        let ry = top + row_h * i as f64;
        c.text(x0 - 8.0, ry + row_h / 2.0, cat, 12.0, Anchor::End);
        for (k, s) in series.iter().enumerate() {
            if let Some(v) = s.values.get(i).copied().flatten() {
                let by = ry + 4.0 + 12.0 * k as f64;
                c.rect(x0, by, sx(v) - x0, 10.0, s.color);
            }
        }
    }
    c.line(vec![(x0, top), (x0, y_end)], Color::BLACK, 1.0);
    let items: Vec<(String, Color)> = series.iter().map(|s| (s.name.clone(), s.color)).collect();
    legend(&mut c, x1 + 20.0, top + 10.0, &items);
    c
}

/// Vertical grouped bars over categories, optionally on a log10 y axis (non-positive values
/// are left out there).
pub fn vbars(
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: &[String],
    series: &[Series],
    log_y: bool,
) -> Canvas {
    let rotated = categories.len() > 10;
    let (width, height) = (960.0, if rotated { 590.0 } else { 520.0 });
    let (x0, x1, y0, y1) = (
        90.0,
        width - 230.0,
        height - if rotated { 150.0 } else { 90.0 },
        50.0,
    );
    let mut c = Canvas::new(width as u32, height as u32);
    c.text(width / 2.0, 20.0, title, 15.0, Anchor::Middle);
    let vals: Vec<f64> = series
        .iter()
        .flat_map(|s| s.values.iter().flatten().copied())
        .filter(|v| !log_y || *v > 0.0)
        .collect();
    let max = vals.iter().fold(0.0f64, |m, v| m.max(*v));
    type Scale = Box<dyn Fn(f64) -> f64>;
    let (tick_vals, sy): (Vec<(f64, String)>, Scale) = if log_y {
        let min = vals.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        let (lo, hi) = (
            min.log10().floor(),
            max.log10().ceil().max(min.log10().floor() + 1.0),
        );
        let t = (lo as i32..=hi as i32)
            .map(|e| (10f64.powi(e), format!("1e{e}")))
            .collect();
        (
            t,
            Box::new(move |v: f64| y0 + (y1 - y0) * (v.log10() - lo) / (hi - lo)),
        )
    } else {
        let ts = ticks(0.0, if max > 0.0 { max * 1.05 } else { 1.0 }, 6);
        let top = *ts.last().unwrap_or(&1.0);
        let step = if ts.len() > 1 { ts[1] - ts[0] } else { 1.0 };
        (
            ts.iter().map(|t| (*t, tick_label(*t, step))).collect(),
            Box::new(move |v: f64| y0 + (y1 - y0) * v / top),
        )
    };
    for (t, label) in &tick_vals {
        c.line(vec![(x0, sy(*t)), (x1, sy(*t))], Color::LIGHT, 1.0);
        c.text(x0 - 6.0, sy(*t), label, 11.0, Anchor::End);
    }
    c.vtext(22.0, (y0 + y1) / 2.0, y_label, 13.0);
    let n = categories.len().max(1) as f64;
    let group = (x1 - x0) / n;
    let bar = (group * 0.8) / series.len().max(1) as f64;
    for (i, cat) in categories.iter().enumerate() {
        let gx = x0 + group * i as f64 + group * 0.1;
        for (k, s) in series.iter().enumerate() {
            if let Some(v) = s.values.get(i).copied().flatten() {
                if log_y && v <= 0.0 {
                    continue;
                }
                let top = sy(v);
                c.rect(gx + bar * k as f64, top, bar * 0.9, y0 - top, s.color);
            }
        }
        let cx = x0 + group * (i as f64 + 0.5);
        if rotated {
            c.shapes.push(super::canvas::Shape::Text {
                x: cx,
                y: y0 + 8.0 + 4.0 * cat.len() as f64,
                text: cat.clone(),
                size: 10.0,
                anchor: Anchor::Middle,
                color: Color::BLACK,
                vertical: true,
            });
        } else {
            c.text(cx, y0 + 14.0, cat, 10.0, Anchor::Middle);
        }
    }
    c.text(
        (x0 + x1) / 2.0,
        height - 16.0,
        x_label,
        13.0,
        Anchor::Middle,
    );
    c.line(vec![(x0, y1), (x0, y0), (x1, y0)], Color::BLACK, 1.0);
    let items: Vec<(String, Color)> = series.iter().map(|s| (s.name.clone(), s.color)).collect();
    legend(&mut c, x1 + 20.0, y1 + 10.0, &items);
    c
}

/// One point of a scatter: label, x, y, colour.
#[derive(Clone, Debug)]
pub struct Point {
    pub label: String,
    pub x: f64,
    pub y: f64,
    pub color: Color,
}

/// Labelled scatter with the lower-left Pareto front drawn (both axes: lower is better);
/// log10 y axis when `log_y`.
pub fn pareto(title: &str, x_label: &str, y_label: &str, points: &[Point], log_y: bool) -> Canvas {
    let (width, height) = (960.0, 640.0);
    let (x0, x1, y0, y1) = (90.0, width - 40.0, height - 70.0, 50.0);
    let mut c = Canvas::new(width as u32, height as u32);
    c.text(width / 2.0, 20.0, title, 15.0, Anchor::Middle);
    let xs: Vec<f64> = points.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = points
        .iter()
        .map(|p| p.y)
        .filter(|y| !log_y || *y > 0.0)
        .collect();
    let (xmin, xmax) = (
        xs.iter().fold(f64::INFINITY, |m, v| m.min(*v)),
        xs.iter().fold(0.0f64, |m, v| m.max(*v)),
    );
    let xt = ticks((xmin * 0.9).max(0.0), xmax * 1.05, 8);
    let (xa, xb) = (xt[0], *xt.last().unwrap_or(&1.0));
    let sx = |v: f64| x0 + (x1 - x0) * (v - xa) / (xb - xa).max(1e-12);
    x_grid(&mut c, &xt, sx, y0, y1);
    let (ymin, ymax) = (
        ys.iter().fold(f64::INFINITY, |m, v| m.min(*v)),
        ys.iter().fold(0.0f64, |m, v| m.max(*v)),
    );
    let (lo, hi) = if log_y {
        (
            ymin.log10().floor(),
            ymax.log10().ceil().max(ymin.log10().floor() + 1.0),
        )
    } else {
        (0.0, ymax * 1.05)
    };
    let sy = |v: f64| {
        let t = if log_y { v.log10() } else { v };
        y0 + (y1 - y0) * (t - lo) / (hi - lo).max(1e-12)
    };
    if log_y {
        for e in lo as i32..=hi as i32 {
            let v = 10f64.powi(e);
            c.line(vec![(x0, sy(v)), (x1, sy(v))], Color::LIGHT, 1.0);
            c.text(x0 - 6.0, sy(v), &format!("1e{e}"), 11.0, Anchor::End);
            for m in 2..10 {
                let w = v * m as f64;
                if w.log10() < hi {
                    c.line(vec![(x0, sy(w)), (x0 + 5.0, sy(w))], Color::GREY, 1.0);
                }
            }
        }
    } else {
        y_grid(&mut c, &ticks(0.0, hi, 6), sy, x0, x1);
    }
    c.line(vec![(x0, y1), (x0, y0), (x1, y0)], Color::BLACK, 1.0);
    c.text((x0 + x1) / 2.0, y0 + 40.0, x_label, 13.0, Anchor::Middle);
    c.vtext(22.0, (y0 + y1) / 2.0, y_label, 13.0);
    // The front: points no other point beats on both axes, by increasing x.
    let mut front: Vec<&Point> = points
        .iter()
        .filter(|p| {
            !points
                .iter()
                .any(|q| q.x <= p.x && q.y <= p.y && (q.x < p.x || q.y < p.y))
        })
        .collect();
    front.sort_by(|a, b| a.x.total_cmp(&b.x));
    if front.len() > 1 {
        c.dashed(
            front.iter().map(|p| (sx(p.x), sy(p.y))).collect(),
            Color::GREY,
            1.5,
        );
    }
    // Labels: the first of a few offsets that overlaps no label placed before; flipped to
    // the left of the point near the right edge.
    let mut placed: Vec<(f64, f64, f64, f64)> = Vec::new();
    for p in points {
        if log_y && p.y <= 0.0 {
            continue;
        }
        let (px, py) = (sx(p.x), sy(p.y));
        c.circle(px, py, 5.0, p.color);
        let w = 8.0 * p.label.chars().count() as f64;
        let left = px + 8.0 + w > width - 5.0;
        let mut spot = None;
        for dy in [
            -8.0, 8.0, -20.0, 20.0, -32.0, 32.0, -44.0, 44.0, -56.0, 56.0,
        ] {
            let x = if left { px - 8.0 - w } else { px + 8.0 };
            let b = (x, py + dy - 6.0, x + w, py + dy + 6.0);
            if !placed
                .iter()
                .any(|q| b.0 < q.2 && q.0 < b.2 && b.1 < q.3 && q.1 < b.3)
            {
                spot = Some((x, py + dy, b));
                break;
            }
        }
        let (x, y, b) = spot.unwrap_or_else(|| {
            let x = if left { px - 8.0 - w } else { px + 8.0 };
            (x, py - 8.0, (x, py - 14.0, x + w, py - 2.0))
        });
        placed.push(b);
        if (y - py).abs() > 10.0 {
            c.line(
                vec![(px, py), (if left { x + w } else { x }, y)],
                Color::GREY,
                0.8,
            );
        }
        c.text(x, y, &p.label, 10.0, Anchor::Start);
    }
    c
}

/// A front view (x right, y up) of skeletons: `bones` index pairs into each pose's joints.
pub struct SkeletonPanel {
    pub title: String,
    /// (pose joints in metres, colour, line width); drawn in order.
    pub poses: Vec<(Vec<[f64; 3]>, Color, f64)>,
}

/// A grid of skeleton panels, `columns` wide, all at the same scale (metres per pixel).
pub fn skeletons(
    title: &str,
    panels: &[SkeletonPanel],
    bones: &[(usize, usize)],
    columns: usize,
    legend_items: &[(String, Color)],
) -> Canvas {
    let cell = 260.0;
    let rows = panels.len().div_ceil(columns.max(1));
    let (width, height) = (cell * columns as f64 + 180.0, cell * rows as f64 + 50.0);
    let mut c = Canvas::new(width as u32, height as u32);
    c.text(width / 2.0, 18.0, title, 15.0, Anchor::Middle);
    // One scale for every panel: the largest extent of any pose.
    let mut extent: f64 = 0.5;
    for p in panels {
        for (pose, _, _) in &p.poses {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for j in pose {
                for a in 0..2 {
                    lo[a] = lo[a].min(j[a]);
                    hi[a] = hi[a].max(j[a]);
                }
            }
            extent = extent.max(hi[0] - lo[0]).max(hi[1] - lo[1]);
        }
    }
    let scale = (cell - 50.0) / (extent * 1.1);
    for (k, p) in panels.iter().enumerate() {
        let (cx, cy) = (
            cell * (k % columns) as f64 + cell / 2.0,
            40.0 + cell * (k / columns) as f64 + cell / 2.0,
        );
        c.text(cx, cy - cell / 2.0 + 12.0, &p.title, 10.0, Anchor::Middle);
        // Centre on the first pose's mean.
        let Some((first, _, _)) = p.poses.first() else {
            continue;
        };
        let n = first.len().max(1) as f64;
        let (mx, my) = (
            first.iter().map(|j| j[0]).sum::<f64>() / n,
            first.iter().map(|j| j[1]).sum::<f64>() / n,
        );
        for (pose, color, w) in &p.poses {
            let at = |j: &[f64; 3]| (cx + (j[0] - mx) * scale, cy + 10.0 - (j[1] - my) * scale);
            for (a, b) in bones {
                if let (Some(pa), Some(pb)) = (pose.get(*a), pose.get(*b)) {
                    c.line(vec![at(pa), at(pb)], *color, *w);
                }
            }
            for j in pose {
                let (x, y) = at(j);
                c.circle(x, y, w * 0.9, *color);
            }
        }
    }
    legend(&mut c, cell * columns as f64 + 20.0, 60.0, legend_items);
    // A scale bar: 0.5 m.
    let (bx, by) = (cell * columns as f64 + 20.0, height - 30.0);
    c.line(vec![(bx, by), (bx + 0.5 * scale, by)], Color::BLACK, 2.0);
    c.text(bx, by - 12.0, "0.5 m", 11.0, Anchor::Start);
    c
}

/// One panel of [`line_panels`]: its y-axis label and the series drawn in it (a value per x).
pub struct LinePanel {
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Line charts side by side over the same x values (each panel its own linear y axis from
/// the data's range), a marker at every point, one legend for all panels (the first panel's
/// series names).
pub fn line_panels(title: &str, x_label: &str, xs: &[f64], panels: &[LinePanel]) -> Canvas {
    let (panel_w, legend_w, height) = (420.0, 170.0, 440.0);
    let width = panel_w * panels.len().max(1) as f64 + legend_w;
    let mut c = Canvas::new(width as u32, height as u32);
    c.text(width / 2.0, 20.0, title, 15.0, Anchor::Middle);
    let xt = ticks(
        xs.iter().copied().fold(f64::INFINITY, f64::min).min(0.0),
        xs.iter().copied().fold(0.0, f64::max).max(1.0),
        6,
    );
    let (xa, xb) = (xt[0], *xt.last().unwrap_or(&1.0));
    for (p, panel) in panels.iter().enumerate() {
        let left = panel_w * p as f64;
        let (x0, x1, y0, y1) = (left + 80.0, left + panel_w - 20.0, height - 70.0, 50.0);
        let vals: Vec<f64> = panel
            .series
            .iter()
            .flat_map(|s| s.values.iter().flatten().copied())
            .filter(|v| v.is_finite())
            .collect();
        let (lo, hi) = (
            vals.iter().copied().fold(f64::INFINITY, f64::min),
            vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let (lo, hi) = if lo.is_finite() && hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else if lo.is_finite() {
            (lo - 0.5 * lo.abs().max(1e-6), hi + 0.5 * hi.abs().max(1e-6))
        } else {
            (0.0, 1.0)
        };
        let sx = |v: f64| x0 + (x1 - x0) * (v - xa) / (xb - xa).max(1e-12);
        let sy = |v: f64| y0 + (y1 - y0) * (v - lo) / (hi - lo);
        y_grid(&mut c, &ticks(lo, hi, 6), sy, x0, x1);
        x_grid(&mut c, &xt, sx, y0, y1);
        c.line(vec![(x0, y1), (x0, y0), (x1, y0)], Color::BLACK, 1.0);
        c.text((x0 + x1) / 2.0, y0 + 40.0, x_label, 13.0, Anchor::Middle);
        c.vtext(left + 20.0, (y0 + y1) / 2.0, &panel.y_label, 13.0);
        for s in &panel.series {
            let points: Vec<(f64, f64)> = xs
                .iter()
                .zip(&s.values)
                .filter_map(|(x, v)| v.filter(|v| v.is_finite()).map(|v| (sx(*x), sy(v))))
                .collect();
            for (px, py) in &points {
                c.circle(*px, *py, 3.5, s.color);
            }
            if points.len() > 1 {
                c.line(points, s.color, 2.0);
            }
        }
    }
    if let Some(first) = panels.first() {
        let items: Vec<(String, Color)> = first
            .series
            .iter()
            .map(|s| (s.name.clone(), s.color))
            .collect();
        legend(&mut c, width - legend_w + 10.0, 60.0, &items);
    }
    c
}

/// The default colour of series `k`.
pub fn color(k: usize) -> Color {
    PALETTE[k % PALETTE.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        let t = ticks(0.0, 1.0, 5);
        assert_eq!(t.len(), 6);
        for (k, v) in t.iter().enumerate() {
            assert!((v - 0.2 * k as f64).abs() < 1e-12, "{t:?}");
        }
        let t = ticks(0.0, 57.0, 6);
        assert_eq!(t.first(), Some(&0.0));
        assert!(*t.last().unwrap() >= 50.0 && t.len() <= 8, "{t:?}");
        assert_eq!(tick_label(0.004, 0.002), "0.004");
    }
}
