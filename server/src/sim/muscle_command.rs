//! The muscles' command over one control interval (paper Fig. 4 and 5): the reference
//! forces and reserve torques from force sharing, the desired lengths of the MPC's pose
//! moving at its rate, and the stretch reflex around them at every integration stage.

use crate::control::reflex::{apply_reflex, ReflexGains};
use crate::model::chain_table::ReducedChain;
use crate::model::closed_chain::ChainState;
use crate::model::muscle_geometry::{MuscleGeometry, MuscleSet};
use crate::model::{MAX_MUSCLES, N_JOINTS};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleCommand {
    pub reflex: ReflexGains,
    pub fmax_n: [f64; MAX_MUSCLES],
    /// Reference muscle forces and reserve torques of the interval (Eq. 6-8).
    pub forces_ref_n: [f64; MAX_MUSCLES],
    pub reserve_nm: [f64; N_JOINTS],
    /// Desired muscle lengths at the start of the interval and their rates (the pose of
    /// the MPC's command, moving at the command's rate).
    pub length_des_m: [f64; MAX_MUSCLES],
    pub velocity_des_m_s: [f64; MAX_MUSCLES],
}

/// Muscle forces and joint torques acting at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub forces_n: [f64; MAX_MUSCLES],
    pub tau_nm: [f64; N_JOINTS],
}

impl MuscleCommand {
    pub fn new(reflex: ReflexGains, fmax_n: [f64; MAX_MUSCLES]) -> Self {
        Self {
            reflex,
            fmax_n,
            forces_ref_n: [0.0; MAX_MUSCLES],
            reserve_nm: [0.0; N_JOINTS],
            length_des_m: [0.0; MAX_MUSCLES],
            velocity_des_m_s: [0.0; MAX_MUSCLES],
        }
    }

    /// Final muscle forces (reference + reflex, clamped) at the muscles' lengths and
    /// lengthening velocities, `dt` after the start of the interval: the desired lengths
    /// move linearly from their value at the start at the desired rate.
    pub fn forces(
        &self,
        lengths_m: &[f64; MAX_MUSCLES],
        velocities_m_s: &[f64; MAX_MUSCLES],
        dt: f64,
    ) -> [f64; MAX_MUSCLES] {
        let length_des: [f64; MAX_MUSCLES] =
            std::array::from_fn(|i| self.length_des_m[i] + self.velocity_des_m_s[i] * dt);
        let mut forces_n = [0.0; MAX_MUSCLES];
        apply_reflex(
            &self.reflex,
            &self.fmax_n,
            &self.forces_ref_n,
            lengths_m,
            &length_des,
            velocities_m_s,
            &self.velocity_des_m_s,
            &mut forces_n,
        );
        forces_n
    }

    /// Forces and joint torques (muscles + reserves) at the full model's `chain` and its
    /// muscle `geometry`.
    pub fn drive(&self, chain: &ChainState, geometry: &MuscleGeometry, dt: f64) -> Drive {
        let forces_n = self.forces(
            &geometry.lengths(),
            &geometry.lengthening_velocities(&chain.qd),
            dt,
        );
        let muscle_tau = geometry.joint_torques(&forces_n);
        Drive {
            forces_n,
            tau_nm: std::array::from_fn(|j| muscle_tau[j] + self.reserve_nm[j]),
        }
    }

    /// The wheel's acceleration at the full model's state `chain`.
    pub fn theta_ddot_full(
        &self,
        muscles: &MuscleSet,
        elbow_wrap: bool,
        chain: &ChainState,
        dt: f64,
        external_torque_nm: f64,
    ) -> f64 {
        let geometry = MuscleGeometry::new(muscles, &chain.frames, elbow_wrap);
        let drive = self.drive(chain, &geometry, dt);
        chain.theta_ddot(&drive.tau_nm, external_torque_nm)
    }

    /// The wheel's acceleration from the tabulated chain `r` at wheel rate `theta_dot`:
    /// the same equation as [`Self::theta_ddot_full`] (see [`ReducedChain`]).
    pub fn theta_ddot_reduced(
        &self,
        r: &ReducedChain,
        theta_dot: f64,
        dt: f64,
        external_torque_nm: f64,
    ) -> f64 {
        let forces_n = self.forces(&r.lengths_m, &r.lengthening_velocities(theta_dot), dt);
        r.theta_ddot(theta_dot, &forces_n, &self.reserve_nm, external_torque_nm)
    }
}
