//! Time alignment `t_ref = a * t_kinect + b` by search (UI-PRMD's two systems were segmented
//! separately, so each repetition needs its own map; SOURCE.md: median a = 0.995).
//!
//! The cost is the caller's (mean distance of some feature after mapping the times); this module
//! only searches: a coarse grid over (a, b), then a pattern search that halves its steps.

use serde::{Deserialize, Serialize};

/// Bounds and resolution of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeSearch {
    pub a_min: f64,
    pub a_max: f64,
    /// Offset range in seconds.
    pub b_min: f64,
    pub b_max: f64,
    /// Grid points along each axis of the coarse pass.
    pub grid: usize,
    /// Stop refining when both steps are below this (a units and seconds).
    pub tolerance: f64,
}

impl Default for TimeSearch {
    fn default() -> Self {
        TimeSearch {
            a_min: 0.7,
            a_max: 1.4,
            b_min: -1.5,
            b_max: 1.5,
            grid: 29,
            tolerance: 1e-4,
        }
    }
}

/// The map found and its cost.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeMap {
    pub a: f64,
    pub b: f64,
    pub cost: f64,
}

impl TimeMap {
    pub fn apply(&self, t: f64) -> f64 {
        self.a * t + self.b
    }
}

/// Minimises `cost(a, b)` within the bounds. Non-finite costs mean "not allowed".
pub fn search_time_map(mut cost: impl FnMut(f64, f64) -> f64, s: &TimeSearch) -> TimeMap {
    let n = s.grid.max(2);
    let mut best = TimeMap {
        a: 1.0,
        b: 0.0,
        cost: f64::INFINITY,
    };
    let da = (s.a_max - s.a_min) / (n - 1) as f64;
    let db = (s.b_max - s.b_min) / (n - 1) as f64;
    for i in 0..n {
        for k in 0..n {
            let a = s.a_min + da * i as f64;
            let b = s.b_min + db * k as f64;
            let c = cost(a, b);
            if c.is_finite() && c < best.cost {
                best = TimeMap { a, b, cost: c };
            }
        }
    }
    if !best.cost.is_finite() {
        return best;
    }
    refine_time_map(cost, best, da, db, s)
}

/// Pattern search from `start` with initial steps `da`, `db`.
pub fn refine_time_map(
    mut cost: impl FnMut(f64, f64) -> f64,
    start: TimeMap,
    mut da: f64,
    mut db: f64,
    s: &TimeSearch,
) -> TimeMap {
    let mut best = start;
    while da > s.tolerance || db > s.tolerance {
        let mut improved = false;
        for (ua, ub) in [
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1.0, -1.0),
            (-1.0, 1.0),
        ] {
            let a = (best.a + ua * da).clamp(s.a_min, s.a_max);
            let b = (best.b + ub * db).clamp(s.b_min, s.b_max);
            let c = cost(a, b);
            if c.is_finite() && c < best.cost {
                best = TimeMap { a, b, cost: c };
                improved = true;
            }
        }
        if !improved {
            da *= 0.5;
            db *= 0.5;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_known_map_of_a_signal() {
        // Reference r(t) = sin(2t) + 0.3 sin(5t); kinect sees r(1.03 t - 0.2).
        let r = |t: f64| (2.0 * t).sin() + 0.3 * (5.0 * t).sin();
        let tk: Vec<f64> = (0..120).map(|i| i as f64 / 30.0).collect();
        let k: Vec<f64> = tk.iter().map(|&t| r(1.03 * t - 0.2)).collect();
        let m = search_time_map(
            |a, b| {
                tk.iter()
                    .zip(&k)
                    .map(|(&t, &v)| (r(a * t + b) - v).powi(2))
                    .sum::<f64>()
                    / tk.len() as f64
            },
            &TimeSearch::default(),
        );
        assert!(
            (m.a - 1.03).abs() < 1e-3 && (m.b + 0.2).abs() < 1e-3,
            "{m:?}"
        );
    }
}
