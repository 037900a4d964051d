//! Vicon Plug-in Gait markers to Kinect v2 joint centres, by marker name: one mapping for every
//! reader of optical mocap with this marker set (UI-PRMD's Vicon text files, C3D files).
//!
//! Per frame, from the markers present (metres, the lab's frame; a joint is left not tracked
//! when a marker it needs is missing):
//! - HipLeft/Right: the lab's own hip joint centre (`LHJC`/`RHJC`, virtual points Vicon Nexus
//!   writes from its calibrated model) when the file has them, else Harrington et al.'s regression
//!   (J. Biomech. 40, 2007) from pelvis width and depth (`LASI`, `RASI`, `LPSI`, `RPSI`);
//!   SpineBase their midpoint;
//! - SpineMid = (`T10` + `STRN`) / 2; SpineShoulder = (`C7` + `CLAV`) / 2;
//! - Head = the centroid of `LFHD`, `RFHD`, `LBHD`, `RBHD`; Neck 35% of the way from
//!   SpineShoulder to Head;
//! - Shoulder = `SHO` 50 mm down the thorax (SpineShoulder to SpineMid); Elbow = `ELB` 40 mm
//!   medial along the thorax's left-right axis (`LSHO` - `RSHO`); Wrist = (`WRA` + `WRB`) / 2;
//! - Knee = `KJC` when the file has it, else `KNE` 55 mm medial along the pelvis's left-right axis,
//!   else the femoral condyles' midpoint (`LFC`, `MFC`, as in Vicon's FULLBODY sets);
//! - Ankle = `AJC` when the file has it, else `ANK` 40 mm medial, else the malleoli's midpoint (`LMAL`,
//!   `MMAL`);
//! - Foot = `TOE` (Plug-in Gait puts it on the second metatarsal head), else `MT2`.
//!
//! Marker names are matched case-insensitively, left and right by the `L`/`R` prefix
//! (`LKNE`, `RLFC`). The lab's virtual joint centres are preferred because its model was
//! calibrated on the subject, which the regressions here are not; the choice is made once per
//! file ([`Sources::of`]), not per frame, so a frame where the virtual point is missing leaves
//! the joint untracked instead of switching to an estimate a centimetre or two away (a bone
//! length jumping between the two).

use crate::math::Vec3;
use crate::skeleton::{Frame, JointId, TrackingState};

/// Which joint centres a file's marker set gives directly (the lab's virtual points).
#[derive(Clone, Copy, Debug, Default)]
pub struct Sources {
    pub hips: bool,
    pub knees: bool,
    pub ankles: bool,
}

impl Sources {
    /// From the file's marker names: a virtual centre counts when both sides are labelled.
    pub fn of(names: &[&str]) -> Sources {
        let has = |n: &str| names.iter().any(|m| m.eq_ignore_ascii_case(n));
        let both = |m: &str| has(&format!("L{m}")) && has(&format!("R{m}"));
        Sources {
            hips: both("HJC"),
            knees: both("KJC"),
            ankles: both("AJC"),
        }
    }
}

/// Joint centres of one frame into `out` from `marker(name)`: the named marker's position,
/// metres, or `None` where it is missing in this frame; `sources` says which centres the file
/// gives as virtual points (used alone when it does).
pub fn joint_centres(marker: &dyn Fn(&str) -> Option<Vec3>, sources: Sources, out: &mut Frame) {
    use JointId::*;
    let mk = |n: &str| marker(n);
    let mut put = |j: JointId, p: Option<Vec3>| {
        if let Some(p) = p {
            out.set(j, p, TrackingState::Tracked);
        }
    };
    // Pelvis frame and hip joint centres.
    let pelvis = (|| {
        let (la, ra, lp, rp) = (mk("LASI")?, mk("RASI")?, mk("LPSI")?, mk("RPSI")?);
        let o = (la + ra) * 0.5;
        let back = (lp + rp) * 0.5;
        let left = (la - ra).normalized();
        let up = (o - back).cross(left).normalized();
        let fwd = left.cross(up).normalized();
        let pw = (la - ra).norm() * 1000.0;
        let pd = (o - back).norm() * 1000.0;
        // Harrington 2007, mm from the ASIS midpoint: x anterior, y lateral, z superior.
        let hx = -0.24 * pd - 9.9;
        let hy = 0.33 * pw + 7.3;
        let hz = -0.30 * pw - 10.9;
        let hjc = |side: f64| o + (fwd * hx + left * (side * hy) + up * hz) * 0.001;
        Some((hjc(1.0), hjc(-1.0), left))
    })();
    let (reg_l, reg_r, pelvis_left) = match pelvis {
        Some((l, r, a)) => (Some(l), Some(r), Some(a)),
        None => (None, None, None),
    };
    let (hip_l, hip_r) = match sources.hips {
        true => (mk("LHJC"), mk("RHJC")),
        false => (reg_l, reg_r),
    };
    // Without the pelvis markers, the lab's hip centres still give the left-right axis.
    let pelvis_left = pelvis_left.or_else(|| hip_l.zip(hip_r).map(|(l, r)| (l - r).normalized()));
    put(HipLeft, hip_l);
    put(HipRight, hip_r);
    put(SpineBase, hip_l.zip(hip_r).map(|(l, r)| (l + r) * 0.5));
    let spine_mid = mk("T10").zip(mk("STRN")).map(|(a, b)| (a + b) * 0.5);
    let spine_sh = mk("C7").zip(mk("CLAV")).map(|(a, b)| (a + b) * 0.5);
    put(SpineMid, spine_mid);
    put(SpineShoulder, spine_sh);
    let head = (|| Some((mk("LFHD")? + mk("RFHD")? + mk("LBHD")? + mk("RBHD")?) * 0.25))();
    put(Head, head);
    put(Neck, spine_sh.zip(head).map(|(s, h)| s + (h - s) * 0.35));
    let down = spine_sh.zip(spine_mid).map(|(s, m)| (m - s).normalized());
    let thorax_left = mk("LSHO")
        .zip(mk("RSHO"))
        .map(|(l, r)| (l - r).normalized());
    let mid = |a: &str, b: &str| mk(a).zip(mk(b)).map(|(a, b)| (a + b) * 0.5);
    for (side, s, js) in [
        (
            1.0,
            "L",
            [
                ShoulderLeft,
                ElbowLeft,
                WristLeft,
                KneeLeft,
                AnkleLeft,
                FootLeft,
            ],
        ),
        (
            -1.0,
            "R",
            [
                ShoulderRight,
                ElbowRight,
                WristRight,
                KneeRight,
                AnkleRight,
                FootRight,
            ],
        ),
    ] {
        let n = |m: &str| format!("{s}{m}");
        put(js[0], mk(&n("SHO")).zip(down).map(|(s, d)| s + d * 0.050));
        put(
            js[1],
            mk(&n("ELB"))
                .zip(thorax_left)
                .map(|(e, l)| e - l * (side * 0.040)),
        );
        put(js[2], mid(&n("WRA"), &n("WRB")));
        let knee = match sources.knees {
            true => mk(&n("KJC")),
            false => mk(&n("KNE"))
                .zip(pelvis_left)
                .map(|(k, l)| k - l * (side * 0.055))
                .or_else(|| mid(&n("LFC"), &n("MFC"))),
        };
        put(js[3], knee);
        let ankle = match sources.ankles {
            true => mk(&n("AJC")),
            false => mk(&n("ANK"))
                .zip(pelvis_left)
                .map(|(a, l)| a - l * (side * 0.040))
                .or_else(|| mid(&n("LMAL"), &n("MMAL"))),
        };
        put(js[4], ankle);
        put(js[5], mk(&n("TOE")).or_else(|| mk(&n("MT2"))));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A standing body in a z-up lab frame facing +x, marker positions in metres.
    fn standing(name: &str) -> Option<Vec3> {
        let (y, z, x) = match name {
            "LASI" => (0.12, 1.0, 0.1),
            "RASI" => (-0.12, 1.0, 0.1),
            "LPSI" => (0.05, 1.02, -0.08),
            "RPSI" => (-0.05, 1.02, -0.08),
            "LLFC" => (0.14, 0.5, 0.0),
            "LMFC" => (0.04, 0.5, 0.0),
            "RLFC" => (-0.14, 0.5, 0.0),
            "RMFC" => (-0.04, 0.5, 0.0),
            "LKNE" => (0.14, 0.5, 0.0),
            "RKNE" => (-0.14, 0.5, 0.0),
            _ => return None,
        };
        Some(Vec3::new(x, y, z))
    }

    #[test]
    fn knee_from_kne_or_the_condyles_and_hips_by_regression() {
        let mut f = Frame::at(0.0);
        joint_centres(&standing, Sources::default(), &mut f);
        // KNE 55 mm medial: 0.14 - 0.055 along +y for the left knee.
        let k = f.position(JointId::KneeLeft);
        assert!((k - Vec3::new(0.0, 0.085, 0.5)).norm() < 1e-9, "{k:?}");
        let without_kne = |n: &str| {
            if n.ends_with("KNE") {
                None
            } else {
                standing(n)
            }
        };
        let mut g = Frame::at(0.0);
        joint_centres(&without_kne, Sources::default(), &mut g);
        let k = g.position(JointId::KneeRight);
        assert!((k - Vec3::new(0.0, -0.09, 0.5)).norm() < 1e-9, "{k:?}");
        // Harrington's hips: below the ASIS, between them, symmetric.
        let (l, r) = (f.position(JointId::HipLeft), f.position(JointId::HipRight));
        assert!(l.z < 1.0 && r.z < 1.0 && l.y > 0.0 && r.y < 0.0);
        assert!((l.y + r.y).abs() < 1e-9 && (l.z - r.z).abs() < 1e-9);
        // A file with virtual hip centres uses them alone: a frame missing one leaves that
        // hip untracked rather than switching to the regression.
        let with_hjc = |n: &str| match n {
            "LHJC" => Some(Vec3::new(0.0, 0.08, 0.9)),
            _ => standing(n),
        };
        let sources = Sources::of(&["LASI", "LHJC", "RHJC"]);
        assert!(sources.hips && !sources.knees);
        let mut h = Frame::at(0.0);
        joint_centres(&with_hjc, sources, &mut h);
        assert_eq!(h.position(JointId::HipLeft), Vec3::new(0.0, 0.08, 0.9));
        assert!(h.get(JointId::HipRight).is_none() && h.get(JointId::SpineBase).is_none());
        // No head, arm or spine markers: those joints stay not tracked.
        for j in [
            JointId::Head,
            JointId::Neck,
            JointId::ElbowLeft,
            JointId::SpineMid,
        ] {
            assert!(f.get(j).is_none(), "{j:?}");
        }
    }
}
