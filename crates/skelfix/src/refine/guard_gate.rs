//! A joint's state in the guard ([`super::guarded`]): the third differences its jerk
//! confidence reads, the correction as applied, and the safe output's averaged speeds.

use crate::Vec3;

/// The last four values of a joint's trajectory, for the third difference.
#[derive(Clone, Copy, Default)]
pub(super) struct History {
    x: [Vec3; 4],
    n: usize,
}

impl History {
    pub(super) fn push(&mut self, p: Vec3) -> Option<f64> {
        self.x = [self.x[1], self.x[2], self.x[3], p];
        self.n = (self.n + 1).min(4);
        (self.n == 4).then(|| {
            let [a, b, c, d] = self.x;
            (d - c * 3.0 + b * 3.0 - a).norm()
        })
    }
}

#[derive(Clone, Copy)]
pub(super) struct JointGate {
    pub(super) learned: History,
    pub(super) safe: History,
    pub(super) energy_learned: f64,
    pub(super) energy_safe: f64,
    pub(super) confidence: f64,
    pub(super) size_confidence: f64,
    /// The blended correction `w (L - S)` as applied (m), the safe output a frame ago, and the
    /// safe output's averaged speed (m/s).
    pub(super) correction: Option<Vec3>,
    pub(super) prev_safe: Option<Vec3>,
    pub(super) speed: f64,
    /// The safe output's velocity averaged over `follow_velocity_time_s` (m/s).
    pub(super) velocity: Vec3,
    /// The safe output's velocity averaged over `gate_time_s` (m/s).
    pub(super) mean_velocity: Vec3,
    pub(super) mobility: f64,
    /// Whether the energies and the confidence have their first value yet.
    pub(super) started: bool,
}

impl Default for JointGate {
    fn default() -> Self {
        JointGate {
            learned: History::default(),
            safe: History::default(),
            energy_learned: 0.0,
            energy_safe: 0.0,
            confidence: 1.0,
            size_confidence: 1.0,
            correction: None,
            prev_safe: None,
            speed: 0.0,
            velocity: Vec3::ZERO,
            mean_velocity: Vec3::ZERO,
            mobility: 0.0,
            started: false,
        }
    }
}

impl JointGate {
    /// Takes the safe output `s` of this step (`step`: its interval and the averages' gains):
    /// updates the averaged speeds and returns the speed the follow bound reads (m/s; 0 on the
    /// first step): the norm of the velocity averaged over `follow_velocity_time_s` while the
    /// averaged speed is below `step.averaged_below`, this step's speed otherwise. The
    /// stillness test's averaged speed is the norm of the averaged velocity (jitter cancels)
    /// with `step.mean_velocity`, else the average of the speeds (a noisy still joint looks
    /// like a moving one).
    pub(super) fn track_speed(&mut self, s: Vec3, step: &SpeedStep) -> f64 {
        let SpeedStep {
            dt,
            gain,
            velocity_gain,
            mean_velocity,
            averaged_below,
        } = *step;
        let v = self.prev_safe.map_or(Vec3::ZERO, |p| (s - p) * (1.0 / dt));
        self.prev_safe = Some(s);
        self.mean_velocity = self.mean_velocity + (v - self.mean_velocity) * gain;
        self.speed = if mean_velocity {
            self.mean_velocity.norm()
        } else {
            self.speed + gain * (v.norm() - self.speed)
        };
        self.velocity = self.velocity + (v - self.velocity) * velocity_gain;
        if self.speed < averaged_below {
            self.velocity.norm()
        } else {
            v.norm()
        }
    }
}

/// One step's interval and the gains of the averaged speeds, the same for every joint.
#[derive(Clone, Copy, Debug)]
pub(super) struct SpeedStep {
    /// Seconds since the last step.
    pub dt: f64,
    /// The step of averages over `gate_time_s`.
    pub gain: f64,
    /// The step of the velocity averaged over `follow_velocity_time_s` (1: none).
    pub velocity_gain: f64,
    /// `still_from_mean_velocity`.
    pub mean_velocity: bool,
    /// `follow_velocity_below_m_per_s` (infinite when unset).
    pub averaged_below: f64,
}
