//! The Hampel outlier filter: a sample further than `n_sigma` robust standard deviations from
//! the median of the centred window around it is replaced by that median. The robust standard
//! deviation is 1.4826 times the window's median absolute deviation (MAD), the factor that
//! makes it the standard deviation for normal noise. Windows are clipped at a run's ends (a
//! window of fewer than 3 samples is left alone), and a window with MAD 0 flags nothing.

use crate::math::median;

/// The MAD-to-standard-deviation factor for normal noise, `1 / Phi^-1(3/4)`.
const MAD_TO_SIGMA: f64 = 1.4826;

/// Hampel settings: `half_window` samples each side (the window is `2 half_window + 1`),
/// threshold `n_sigma`. Defaults: window 7, 3 sigma.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hampel {
    pub half_window: usize,
    pub n_sigma: f64,
}

impl Default for Hampel {
    fn default() -> Self {
        Hampel {
            half_window: 3,
            n_sigma: 3.0,
        }
    }
}

impl Hampel {
    /// Filters `x` in place (every window reads the input, not the corrected samples); returns
    /// how many samples were replaced.
    pub fn apply(&self, x: &mut [f64]) -> usize {
        let input = x.to_vec();
        let mut window = Vec::with_capacity(2 * self.half_window + 1);
        let mut dev = Vec::with_capacity(window.capacity());
        let mut replaced = 0;
        for (t, y) in x.iter_mut().enumerate() {
            let lo = t.saturating_sub(self.half_window);
            let hi = (t + self.half_window + 1).min(input.len());
            if hi - lo < 3 {
                continue;
            }
            window.clear();
            window.extend_from_slice(&input[lo..hi]);
            let Some(med) = median(&mut window) else {
                continue;
            };
            dev.clear();
            dev.extend(input[lo..hi].iter().map(|v| (v - med).abs()));
            let mad = median(&mut dev).unwrap_or(0.0);
            if mad > 0.0 && (input[t] - med).abs() > self.n_sigma * MAD_TO_SIGMA * mad {
                *y = med;
                replaced += 1;
            }
        }
        replaced
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lone spike on a noisy ramp is replaced by its window's median; the noise is not.
    #[test]
    fn replaces_a_spike_and_keeps_the_noise() {
        let mut rng = crate::rng::Rng::new(4);
        let clean: Vec<f64> = (0..60)
            .map(|t| 0.01 * t as f64 + 0.002 * rng.normal())
            .collect();
        let mut x = clean.clone();
        x[30] += 0.5;
        let n = Hampel::default().apply(&mut x);
        assert_eq!(n, 1, "{x:?}");
        let mut w = clean[27..34].to_vec();
        w[3] += 0.5;
        assert_eq!(x[30], median(&mut w).unwrap());
        for t in (0..60).filter(|t| *t != 30) {
            assert_eq!(x[t], clean[t], "sample {t}");
        }
    }

    /// A step (a real fast move) is not an outlier: nothing changes.
    #[test]
    fn keeps_a_step() {
        let mut x: Vec<f64> = (0..40).map(|t| if t < 20 { 0.0 } else { 0.3 }).collect();
        let before = x.clone();
        assert_eq!(Hampel::default().apply(&mut x), 0);
        assert_eq!(x, before);
    }
}
