//! The zero-phase Butterworth low-pass filter as Pose2Sim applies it to 3D keypoints (its
//! `filtering.py`, `butterworth_filter_1d`, default `order = 4`, `cut_off_frequency = 6`):
//!
//! - the design is `scipy.signal.butter(order / 2, cutoff / (rate / 2), 'low')`, a 2nd-order
//!   digital Butterworth (bilinear transform with pre-warping), run forward and backward by
//!   `scipy.signal.filtfilt`, so the magnitude response is squared (4th order in total) and
//!   the phase is zero;
//! - filtfilt's defaults: odd extension of `padlen = 3 max(len(a), len(b)) = 9` samples at
//!   each end (scipy's default; `3 (max - 1)` is MATLAB's, which scipy's output disproves, see
//!   the test against it), initial states `lfilter_zi` scaled by the first sample of each
//!   pass;
//! - each coordinate of each joint is filtered on its runs without missing samples (NaN or
//!   exactly 0 in Pose2Sim); a run of `3 max(len(a), len(b)) = 9` samples or fewer is left
//!   unfiltered, as Pose2Sim's `len(seq) > padlen` test does.
//!
//! The rate is the working rate (30 Hz). With the Hampel pre-pass (window 7, 3 sigma, MAD;
//! [`super::hampel`]) it is `hampel-butterworth`.

use super::hampel::Hampel;
use super::WholeRecording;
use crate::refine::baselines::check;
use crate::refine::baselines::knobs::{Family, FilterParams, Knob, Scale};
use crate::refine::{Refiner, WORKING_RATE_HZ};
use crate::Result;
use serde::{Deserialize, Serialize};

/// A 2nd-order section: `b` (numerator) and `a` (denominator, `a[0] = 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    pub b: [f64; 3],
    pub a: [f64; 3],
}

impl Biquad {
    /// `scipy.signal.butter(2, cutoff_hz / (rate_hz / 2), 'low')`: the analog prototype's
    /// poles at 135 and 225 degrees, pre-warped, through the bilinear transform.
    pub fn butterworth_low_pass(cutoff_hz: f64, rate_hz: f64) -> Biquad {
        let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        let s2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + s2 * k + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [
                1.0,
                2.0 * (k * k - 1.0) * norm,
                (1.0 - s2 * k + k * k) * norm,
            ],
        }
    }

    /// `scipy.signal.lfilter_zi`: the transposed direct form II states of a unit step in
    /// steady state (output `sum(b) / sum(a)`).
    pub fn step_state(&self) -> [f64; 2] {
        let (b, a) = (self.b, self.a);
        let g = b.iter().sum::<f64>() / a.iter().sum::<f64>();
        let z1 = b[2] - a[2] * g;
        [b[1] - a[1] * g + z1, z1]
    }

    /// `scipy.signal.lfilter` with initial state `zi`, in place.
    fn run(&self, x: &mut [f64], zi: [f64; 2]) {
        let (b, a) = (self.b, self.a);
        let [mut z0, mut z1] = zi;
        for v in x.iter_mut() {
            let y = b[0] * *v + z0;
            z0 = b[1] * *v - a[1] * y + z1;
            z1 = b[2] * *v - a[2] * y;
            *v = y;
        }
    }

    /// filtfilt's default edge padding: `3 max(len(a), len(b))`.
    pub const PADLEN: usize = 9;

    /// `scipy.signal.filtfilt(b, a, x)` (odd extension, default padlen), in place. Needs
    /// `x.len() > PADLEN`; shorter input is left unchanged.
    pub fn filtfilt(&self, x: &mut [f64]) {
        let (n, pad) = (x.len(), Self::PADLEN);
        if n <= pad {
            return;
        }
        let mut ext = Vec::with_capacity(n + 2 * pad);
        ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        let zi = self.step_state();
        let x0 = ext[0];
        self.run(&mut ext, [zi[0] * x0, zi[1] * x0]);
        ext.reverse();
        let y0 = ext[0];
        self.run(&mut ext, [zi[0] * y0, zi[1] * y0]);
        ext.reverse();
        x.copy_from_slice(&ext[pad..pad + n]);
    }
}

/// Runs shorter than this stay unfiltered: Pose2Sim filters a run when `len(seq) > padlen`
/// with its `padlen = 3 max(len(a), len(b))`, which filtfilt also needs.
pub const POSE2SIM_MIN_RUN: usize = Biquad::PADLEN + 1;

/// Butterworth parameters: cut-off (Hz) at the working rate. Default: Pose2Sim's 6 Hz.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ButterworthParams {
    pub cutoff_hz: f64,
}

impl Default for ButterworthParams {
    fn default() -> Self {
        ButterworthParams { cutoff_hz: 6.0 }
    }
}

fn check_cutoff(cutoff_hz: f64) -> Result<()> {
    check(
        "cutoff_hz",
        cutoff_hz,
        cutoff_hz > 0.0 && cutoff_hz < WORKING_RATE_HZ / 2.0,
        "cut-off frequency (Hz), between 0 and half the working rate (15 Hz)",
    )
}

/// The per-run filter: an optional Hampel pass, then filtfilt.
fn zero_phase(id: &str, cutoff_hz: f64, hampel: Option<Hampel>) -> Box<dyn Refiner> {
    let biquad = Biquad::butterworth_low_pass(cutoff_hz, WORKING_RATE_HZ);
    Box::new(WholeRecording::new(
        id,
        POSE2SIM_MIN_RUN,
        Box::new(move |x: &mut [f64]| {
            if let Some(h) = hampel {
                h.apply(x);
            }
            biquad.filtfilt(x);
        }),
    ))
}

impl FilterParams for ButterworthParams {
    const FILTER: &'static str = "butterworth";
    const KNOBS: &'static [Knob] = &[Knob {
        name: "cutoff_hz",
        scale: Scale::log(0.5, 14.0),
    }];
    fn values(&self) -> Vec<f64> {
        vec![self.cutoff_hz]
    }
    fn from_values(v: &[f64]) -> Self {
        ButterworthParams { cutoff_hz: v[0] }
    }
    fn refiner(&self, id: &str) -> Result<Box<dyn Refiner>> {
        check_cutoff(self.cutoff_hz)?;
        Ok(zero_phase(id, self.cutoff_hz, None))
    }
}

/// Hampel then Butterworth: cut-off (Hz), Hampel half-window (samples each side) and
/// threshold (robust standard deviations). Defaults: 6 Hz, window 7, 3 sigma.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HampelButterworthParams {
    pub cutoff_hz: f64,
    pub half_window: usize,
    pub n_sigma: f64,
}

impl Default for HampelButterworthParams {
    fn default() -> Self {
        let h = Hampel::default();
        HampelButterworthParams {
            cutoff_hz: 6.0,
            half_window: h.half_window,
            n_sigma: h.n_sigma,
        }
    }
}

impl FilterParams for HampelButterworthParams {
    const FILTER: &'static str = "hampel_butterworth";
    const KNOBS: &'static [Knob] = &[
        Knob {
            name: "cutoff_hz",
            scale: Scale::log(0.5, 14.0),
        },
        Knob {
            name: "half_window",
            scale: Scale::Int(1, 15),
        },
        Knob {
            name: "n_sigma",
            scale: Scale::Lin(1.0, 6.0),
        },
    ];
    fn values(&self) -> Vec<f64> {
        vec![self.cutoff_hz, self.half_window as f64, self.n_sigma]
    }
    fn from_values(v: &[f64]) -> Self {
        HampelButterworthParams {
            cutoff_hz: v[0],
            half_window: v[1].round().max(0.0) as usize,
            n_sigma: v[2],
        }
    }
    fn refiner(&self, id: &str) -> Result<Box<dyn Refiner>> {
        check_cutoff(self.cutoff_hz)?;
        check(
            "half_window",
            self.half_window as f64,
            self.half_window >= 1,
            "samples each side of the Hampel window, >= 1",
        )?;
        check("n_sigma", self.n_sigma, self.n_sigma > 0.0, "> 0")?;
        let hampel = Hampel {
            half_window: self.half_window,
            n_sigma: self.n_sigma,
        };
        Ok(zero_phase(id, self.cutoff_hz, Some(hampel)))
    }
}

/// The Butterworth family (`butterworth`).
pub static FAMILY: Family = Family::of::<ButterworthParams>();
/// Hampel then Butterworth (`hampel-butterworth`).
pub static HAMPEL_FAMILY: Family = Family::of::<HampelButterworthParams>();

#[cfg(test)]
mod tests {
    use super::*;

    /// The design against scipy 1.17.1; the constants below were written by
    /// `python3 -c "from scipy.signal import butter, lfilter_zi; b, a = butter(2, 6/15); print([float(v) for v in b], [float(v) for v in a], [float(v) for v in lfilter_zi(b, a)])"`.
    #[test]
    fn coefficients_match_scipy() {
        let q = Biquad::butterworth_low_pass(6.0, 30.0);
        let want_b = SCIPY_B;
        let want_a = SCIPY_A;
        for i in 0..3 {
            assert!((q.b[i] - want_b[i]).abs() < 1e-12, "b{i} {}", q.b[i]);
            assert!((q.a[i] - want_a[i]).abs() < 1e-12, "a{i} {}", q.a[i]);
        }
        let zi = q.step_state();
        for i in 0..2 {
            assert!((zi[i] - SCIPY_ZI[i]).abs() < 1e-12, "zi{i} {}", zi[i]);
        }
    }

    /// filtfilt of a fixed series against scipy 1.17.1 ([`SCIPY_FILTFILT`] was written by
    /// `python3 -c "import numpy as np; from scipy.signal import butter, filtfilt;
    /// t = np.arange(24.0); x = 0.1*t + np.sin(1.3*t) + (t == 11)*0.8; b, a = butter(2, 6/15);
    /// print([float(v) for v in filtfilt(b, a, x)])"`).
    #[test]
    fn filtfilt_matches_scipy() {
        let mut x = filtfilt_input();
        Biquad::butterworth_low_pass(6.0, 30.0).filtfilt(&mut x);
        assert_eq!(x.len(), SCIPY_FILTFILT.len());
        for (i, (y, w)) in x.iter().zip(SCIPY_FILTFILT).enumerate() {
            assert!((y - w).abs() < 1e-12, "sample {i}: {y} vs {w}");
        }
    }

    /// Zero phase: constants pass unchanged, a straight line within 0.05% of its slope per
    /// sample at the ends (the initial states assume a constant, so a ramp leaves a small
    /// transient) and within 1e-7 m in the middle, and a 1 Hz sine keeps its phase.
    #[test]
    fn keeps_constants_lines_and_phase() {
        let q = Biquad::butterworth_low_pass(6.0, 30.0);
        let mut c = vec![0.7; 40];
        q.filtfilt(&mut c);
        assert!(c.iter().all(|v| (v - 0.7).abs() < 1e-12), "{c:?}");
        let mut line: Vec<f64> = (0..40).map(|t| 0.3 + 0.02 * t as f64).collect();
        q.filtfilt(&mut line);
        for (t, v) in line.iter().enumerate() {
            let tol = if (10..30).contains(&t) { 1e-7 } else { 1e-5 };
            assert!((v - (0.3 + 0.02 * t as f64)).abs() < tol, "{t}: {v}");
        }
        let sine = |t: usize| (2.0 * std::f64::consts::PI * t as f64 / 30.0).sin();
        let mut s: Vec<f64> = (0..300).map(sine).collect();
        q.filtfilt(&mut s);
        for t in 30..270 {
            assert!(
                (s[t] - sine(t)).abs() < 2e-3,
                "{t}: {} vs {}",
                s[t],
                sine(t)
            );
        }
    }

    pub(crate) fn filtfilt_input() -> Vec<f64> {
        (0..24)
            .map(|t| {
                let t = t as f64;
                0.1 * t + (1.3 * t).sin() + if t == 11.0 { 0.8 } else { 0.0 }
            })
            .collect()
    }

    const SCIPY_B: [f64; 3] = [
        0.20657208382614792,
        0.41314416765229584,
        0.20657208382614792,
    ];
    const SCIPY_A: [f64; 3] = [1.0, -0.3695273773512414, 0.19581571265583306];
    const SCIPY_ZI: [f64; 2] = [0.793427916173852, 0.01075637117031485];
    const SCIPY_FILTFILT: [f64; 24] = [
        -8.476833184167809e-05,
        0.5382515845913864,
        0.4342231332466532,
        -0.012814277458042339,
        -0.0002804614517133439,
        0.600756611561868,
        1.0517343331396538,
        0.8256409168944248,
        0.3991294867063898,
        0.6070435529495726,
        1.4166320705986755,
        1.874922733973251,
        1.4744471606013367,
        0.9308250481022243,
        1.1005534512652215,
        1.7569061617336021,
        2.0218758342878376,
        1.6520130612713473,
        1.340329254951464,
        1.6935915068913008,
        2.3799957758780184,
        2.6193684065879315,
        2.1538194366662795,
        1.3020872930229244,
    ];
}
