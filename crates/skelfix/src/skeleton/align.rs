//! Rigid (and similarity) alignment of point sets: Horn's closed-form absolute orientation with
//! unit quaternions (J. Opt. Soc. Am. A 4(4), 1987), which gives the same optimum as
//! Kabsch/Umeyama's SVD and can never return a reflection.

use crate::math::{symmetric_eigen4, Mat3, Vec3};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// `p -> scale * rotation * p + translation`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidTransform {
    pub rotation: Mat3,
    pub translation: Vec3,
    pub scale: f64,
}

impl Default for RigidTransform {
    fn default() -> Self {
        RigidTransform {
            rotation: Mat3::IDENTITY,
            translation: Vec3::ZERO,
            scale: 1.0,
        }
    }
}

impl RigidTransform {
    pub fn apply(&self, p: Vec3) -> Vec3 {
        self.rotation.mul_vec(p) * self.scale + self.translation
    }
    /// The inverse map.
    pub fn inverse(&self) -> RigidTransform {
        let rt = self.rotation.transpose();
        let inv_s = 1.0 / self.scale;
        RigidTransform {
            rotation: rt,
            translation: rt.mul_vec(-self.translation) * inv_s,
            scale: inv_s,
        }
    }
}

/// Least-squares fit of `dst ≈ s R src + t` (s = 1 unless `with_scale`), optionally weighted.
/// Needs at least three non-collinear pairs.
pub fn fit_rigid(
    src: &[Vec3],
    dst: &[Vec3],
    weights: Option<&[f64]>,
    with_scale: bool,
) -> Result<RigidTransform> {
    if src.len() != dst.len() {
        return Err(Error::Degenerate {
            context: "rigid fit",
            message: format!("{} source points but {} targets", src.len(), dst.len()),
        });
    }
    if src.len() < 3 {
        return Err(Error::too_few("point pairs for a rigid fit", src.len(), 3));
    }
    let w = |i: usize| weights.map_or(1.0, |w| w[i]);
    let wsum: f64 = (0..src.len()).map(w).sum();
    if wsum.is_nan() || wsum <= 0.0 {
        return Err(Error::Degenerate {
            context: "rigid fit",
            message: "weights sum to zero".into(),
        });
    }
    let mut ca = Vec3::ZERO;
    let mut cb = Vec3::ZERO;
    for i in 0..src.len() {
        ca += src[i] * w(i);
        cb += dst[i] * w(i);
    }
    ca = ca * (1.0 / wsum);
    cb = cb * (1.0 / wsum);
    // Cross-covariance S[a][b] = sum w (src'_a)(dst'_b).
    let mut s = [[0.0; 3]; 3];
    let mut var_a = 0.0;
    for i in 0..src.len() {
        let a = src[i] - ca;
        let b = dst[i] - cb;
        let (aa, bb) = (a.to_array(), b.to_array());
        for r in 0..3 {
            for c in 0..3 {
                s[r][c] += w(i) * aa[r] * bb[c];
            }
        }
        var_a += w(i) * a.dot(a);
    }
    if var_a < 1e-18 {
        return Err(Error::Degenerate {
            context: "rigid fit",
            message: "source points all coincide".into(),
        });
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let n = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let (vals, vecs) = symmetric_eigen4(n);
    let best = (0..4)
        .max_by(|&a, &b| vals[a].total_cmp(&vals[b]))
        .unwrap_or(0);
    let q = [vecs[0][best], vecs[1][best], vecs[2][best], vecs[3][best]];
    let rotation = Mat3::from_quaternion(q);
    let scale = if with_scale {
        let mut num = 0.0;
        for i in 0..src.len() {
            num += w(i) * (dst[i] - cb).dot(rotation.mul_vec(src[i] - ca));
        }
        num / var_a
    } else {
        1.0
    };
    let translation = cb - rotation.mul_vec(ca) * scale;
    Ok(RigidTransform {
        rotation,
        translation,
        scale,
    })
}

/// Rigid fit that ignores outliers: fit, drop the worst `1 - keep` share of pairs by residual,
/// refit, a few times. Kinect glitches (a joint snapping by 30 cm) would otherwise tilt the fit.
pub fn fit_rigid_trimmed(
    src: &[Vec3],
    dst: &[Vec3],
    keep: f64,
    with_scale: bool,
) -> Result<RigidTransform> {
    let mut t = fit_rigid(src, dst, None, with_scale)?;
    let mut weights = vec![1.0; src.len()];
    for _ in 0..3 {
        let mut res: Vec<f64> = src
            .iter()
            .zip(dst)
            .map(|(a, b)| (t.apply(*a) - *b).norm())
            .collect();
        let mut sorted = res.clone();
        let cut = crate::math::percentile(&mut sorted, keep.clamp(0.05, 1.0) * 100.0)
            .unwrap_or(f64::INFINITY);
        for (w, r) in weights.iter_mut().zip(res.iter_mut()) {
            *w = if *r <= cut { 1.0 } else { 0.0 };
        }
        t = fit_rigid(src, dst, Some(&weights), with_scale)?;
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn random_rotation(rng: &mut Rng) -> Mat3 {
        Mat3::from_quaternion([rng.normal(), rng.normal(), rng.normal(), rng.normal()])
    }

    #[test]
    fn recovers_random_rigid_and_similarity_transforms() {
        let mut rng = Rng::new(42);
        for with_scale in [false, true] {
            for _ in 0..50 {
                let truth = RigidTransform {
                    rotation: random_rotation(&mut rng),
                    translation: Vec3::new(rng.normal(), rng.normal(), rng.normal()),
                    scale: if with_scale { rng.range(0.5, 2.0) } else { 1.0 },
                };
                let src: Vec<Vec3> = (0..20)
                    .map(|_| Vec3::new(rng.normal(), rng.normal(), rng.normal()))
                    .collect();
                let dst: Vec<Vec3> = src.iter().map(|p| truth.apply(*p)).collect();
                let fit = fit_rigid(&src, &dst, None, with_scale).unwrap();
                for (a, b) in src.iter().zip(&dst) {
                    assert!((fit.apply(*a) - *b).norm() < 1e-9);
                }
                assert!((fit.rotation.det() - 1.0).abs() < 1e-9, "a proper rotation");
                let back = fit.inverse();
                assert!((back.apply(dst[0]) - src[0]).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn trimmed_fit_ignores_outliers() {
        let mut rng = Rng::new(3);
        let truth = RigidTransform {
            rotation: Mat3::rot_y(70.0),
            translation: Vec3::new(0.3, -1.0, 2.0),
            scale: 1.0,
        };
        let src: Vec<Vec3> = (0..100)
            .map(|_| Vec3::new(rng.normal(), rng.normal(), rng.normal()))
            .collect();
        let mut dst: Vec<Vec3> = src.iter().map(|p| truth.apply(*p)).collect();
        for d in dst.iter_mut().take(5) {
            *d += Vec3::new(0.5, 0.5, 0.0);
        }
        let fit = fit_rigid_trimmed(&src, &dst, 0.9, false).unwrap();
        assert!((fit.apply(src[50]) - truth.apply(src[50])).norm() < 1e-9);
    }

    #[test]
    fn too_few_points_is_an_error() {
        assert!(fit_rigid(&[Vec3::ZERO; 2], &[Vec3::ZERO; 2], None, false).is_err());
    }
}
