//! The anatomical arm's passive joint moments and range-of-motion limits: MoBL-ARMS's
//! `CoordinateLimitForce`s (the ligaments and joint damping of the .osim), as OpenSim
//! defines that force:
//!
//! `tau = -K_up(q) (q - q_up) + K_low(q) (q_low - q) - c (K_up(q)/K_up + K_low(q)/K_low) qdot`,
//!
//! where `K_up(q)` rises from 0 to `K_up` over `[q_up, q_up + w]` and `K_low(q)` falls from
//! `K_low` to 0 over `[q_low - w, q_low]`, both by Simbody's smooth step
//! `s(x) = 10 x^3 - 15 x^4 + 6 x^5` (`w` the transition). The .osim states stiffness per
//! degree and limits in degrees; they are converted once here. Only the free coordinates'
//! limits act: a fixed coordinate's moment is carried by its constraint.

use super::data::{invalid, MoblFile};
use super::COORDINATES;
use crate::model::N_JOINTS;
use crate::HandwheelError;

/// One `CoordinateLimitForce`, in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// The coordinate it acts on (chain order).
    pub coordinate: usize,
    /// Upper stiffness (N m/rad).
    pub k_up_nm_per_rad: f64,
    /// Upper limit (rad).
    pub q_up_rad: f64,
    /// Lower stiffness (N m/rad).
    pub k_low_nm_per_rad: f64,
    /// Lower limit (rad).
    pub q_low_rad: f64,
    /// Damping (N m s/rad).
    pub damping_nm_s_per_rad: f64,
    /// Transition width (rad).
    pub transition_rad: f64,
}

/// Simbody's smooth step from 0 at `x = 0` to 1 at `x = 1`.
fn step(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
}

impl JointLimit {
    /// The moment (N m) at coordinate value `q` (rad) and rate `qd` (rad/s).
    pub fn moment(&self, q: f64, qd: f64) -> f64 {
        let up = step((q - self.q_up_rad) / self.transition_rad);
        let low = 1.0 - step((q - (self.q_low_rad - self.transition_rad)) / self.transition_rad);
        -self.k_up_nm_per_rad * up * (q - self.q_up_rad) + self.k_low_nm_per_rad * low * (self.q_low_rad - q)
            - self.damping_nm_s_per_rad * (up + low) * qd
    }
}

/// Every limit on the free coordinates.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PassiveJoints {
    /// The limits.
    pub limits: Vec<JointLimit>,
}

impl PassiveJoints {
    /// The file's limits on the free coordinates.
    pub(crate) fn from_file(file: &MoblFile) -> Result<Self, HandwheelError> {
        let mut limits = Vec::new();
        for f in &file.coordinate_limit_force {
            let Some(coordinate) = COORDINATES.iter().position(|c| *c == f.coordinate) else {
                continue;
            };
            let deg = std::f64::consts::PI / 180.0;
            if f.transition_deg.is_nan() || f.transition_deg <= 0.0 {
                return Err(invalid(format!(
                    "coordinate_limit_force {}: transition must be positive",
                    f.name
                )));
            }
            limits.push(JointLimit {
                coordinate,
                k_up_nm_per_rad: f.upper_stiffness_nm_per_deg / deg,
                q_up_rad: f.upper_limit_deg * deg,
                k_low_nm_per_rad: f.lower_stiffness_nm_per_deg / deg,
                q_low_rad: f.lower_limit_deg * deg,
                damping_nm_s_per_rad: f.damping_nm_per_deg_per_s / deg,
                transition_rad: f.transition_deg * deg,
            });
        }
        Ok(Self { limits })
    }

    /// The passive moment about each coordinate (N m, chain order) at `q`, `qd`.
    pub fn moments(&self, q: &[f64; N_JOINTS], qd: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
        let mut tau = [0.0; N_JOINTS];
        for l in &self.limits {
            tau[l.coordinate] += l.moment(q[l.coordinate], qd[l.coordinate]);
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limit() -> JointLimit {
        JointLimit {
            coordinate: 0,
            k_up_nm_per_rad: 100.0,
            q_up_rad: 1.0,
            k_low_nm_per_rad: 50.0,
            q_low_rad: 0.2,
            damping_nm_s_per_rad: 0.3,
            transition_rad: 0.1,
        }
    }

    #[test]
    fn inside_the_limits_there_is_no_moment_and_past_them_the_full_stiffness() {
        let l = limit();
        assert_eq!(l.moment(0.6, 0.0), 0.0);
        assert_eq!(l.moment(0.6, 2.0), 0.0);
        // Past the transition: the whole stiffness and the whole damping.
        assert!((l.moment(1.3, 0.0) + 100.0 * 0.3).abs() < 1e-12);
        assert!((l.moment(0.0, 0.0) - 50.0 * 0.2).abs() < 1e-12);
        assert!((l.moment(0.0, 1.0) - (50.0 * 0.2 - 0.3)).abs() < 1e-12);
        // Half-way through the transition, the step is one half.
        assert!((l.moment(1.05, 0.0) + 0.5 * 100.0 * 0.05).abs() < 1e-12);
        assert!((l.moment(0.15, 0.0) - 0.5 * 50.0 * 0.05).abs() < 1e-12);
    }
}
