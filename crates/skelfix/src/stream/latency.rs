//! A fixed-size latency histogram: constant memory however many samples it takes.
//!
//! Buckets are log-linear (16 per power of two, exact below 32 ns), so any quantile is reported
//! within 1/16 (6%) of the true sample, from 1 ns to the full `u64` range of nanoseconds.

use serde::Serialize;
use std::time::Duration;

/// Sub-buckets per power of two (2^4).
const SUB_BITS: u32 = 4;
const SUB: usize = 1 << SUB_BITS;
/// Values below `2 * SUB` ns get a bucket each; above, `SUB` buckets per power of two up to
/// 2^63: `(63 - SUB_BITS + 1) * SUB + SUB` buckets in all.
const BUCKETS: usize = (64 - SUB_BITS as usize) * SUB + SUB;

/// Latency samples in nanoseconds, counted into fixed buckets.
#[derive(Clone, Debug)]
pub struct LatencyHistogram {
    counts: Box<[u64]>,
    total: u64,
    max_ns: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram {
            counts: vec![0; BUCKETS].into_boxed_slice(),
            total: 0,
            max_ns: 0,
        }
    }
}

fn bucket(ns: u64) -> usize {
    if ns < SUB as u64 {
        return ns as usize;
    }
    let e = 63 - ns.leading_zeros(); // >= SUB_BITS
    let m = (ns >> (e - SUB_BITS)) as usize; // in [SUB, 2 * SUB)
    (e - SUB_BITS) as usize * SUB + m
}

/// The smallest value of bucket `i` and the bucket's width.
fn bucket_range(i: usize) -> (u64, u64) {
    if i < SUB {
        return (i as u64, 1);
    }
    let e = (i / SUB) as u32 - 1 + SUB_BITS;
    let m = (i % SUB + SUB) as u64;
    let shift = e - SUB_BITS;
    (m << shift, 1u64 << shift)
}

impl LatencyHistogram {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn record(&mut self, d: Duration) {
        self.record_ns(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
    }

    pub fn record_ns(&mut self, ns: u64) {
        self.counts[bucket(ns)] += 1;
        self.total += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    pub fn count(&self) -> u64 {
        self.total
    }

    /// The `q` quantile (0..=1) in seconds: the middle of the bucket holding the sample of rank
    /// `ceil(q * count)`, never above the largest sample. `None` with no samples.
    pub fn quantile_s(&self, q: f64) -> Option<f64> {
        if self.total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let (lo, width) = bucket_range(i);
                let mid = lo.saturating_add((width - 1) / 2).min(self.max_ns);
                return Some(mid as f64 * 1e-9);
            }
        }
        Some(self.max_ns as f64 * 1e-9)
    }

    pub fn max_s(&self) -> Option<f64> {
        (self.total > 0).then_some(self.max_ns as f64 * 1e-9)
    }

    /// Adds another histogram's samples.
    pub fn merge(&mut self, other: &LatencyHistogram) {
        for (a, b) in self.counts.iter_mut().zip(other.counts.iter()) {
            *a += b;
        }
        self.total += other.total;
        self.max_ns = self.max_ns.max(other.max_ns);
    }

    pub fn summary(&self) -> LatencySummary {
        LatencySummary {
            count: self.total,
            median_s: self.quantile_s(0.5),
            p99_s: self.quantile_s(0.99),
            max_s: self.max_s(),
        }
    }
}

/// Median, 99th percentile and maximum of a [`LatencyHistogram`], seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LatencySummary {
    pub count: u64,
    pub median_s: Option<f64>,
    pub p99_s: Option<f64>,
    pub max_s: Option<f64>,
}

impl std::fmt::Display for LatencySummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let us = |v: Option<f64>| v.map_or("n/a".to_string(), |s| format!("{:.1} us", s * 1e6));
        write!(
            f,
            "median {}, p99 {}, max {} ({} frames)",
            us(self.median_s),
            us(self.p99_s),
            us(self.max_s),
            self.count
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_contiguous_and_cover_u64() {
        let mut next = 0u64;
        for i in 0..BUCKETS {
            let (lo, w) = bucket_range(i);
            assert_eq!(lo, next, "bucket {i}");
            assert_eq!(bucket(lo), i);
            assert_eq!(bucket(lo + (w - 1)), i);
            next = lo.wrapping_add(w);
        }
        assert_eq!(next, 0, "the last bucket ends at u64::MAX");
        assert_eq!(bucket(u64::MAX), BUCKETS - 1);
    }

    #[test]
    fn quantiles_within_the_bucket_resolution() {
        let mut h = LatencyHistogram::new();
        assert_eq!(h.quantile_s(0.5), None);
        // 1..=10000 us: median 5000 us, p99 9900 us.
        for us in 1..=10_000u64 {
            h.record(Duration::from_micros(us));
        }
        let med = h.quantile_s(0.5).unwrap();
        let p99 = h.quantile_s(0.99).unwrap();
        assert!((med / 5000e-6 - 1.0).abs() < 1.0 / 16.0, "{med}");
        assert!((p99 / 9900e-6 - 1.0).abs() < 1.0 / 16.0, "{p99}");
        assert_eq!(h.max_s(), Some(0.01));
        assert_eq!(h.count(), 10_000);
        let mut g = LatencyHistogram::new();
        g.merge(&h);
        assert_eq!(g.summary(), h.summary());
    }
}
