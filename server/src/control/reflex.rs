//! The stretch reflex, paper Fig. 5 and Table 3: a PD law per muscle on the deviation of
//! its length from the desired one,
//!
//! `dF_i = Kp (l_i - l_i_des) + Kd (ldot_i - ldot_i_des)`,
//!
//! added to the reference force from force sharing and clamped to `[0, Fmax_i]`. The same
//! gains for every muscle; the desired lengths are those of the MPC's desired pose.

use crate::model::muscle_geometry::MAX_MUSCLES;

/// The stretch reflex's gains (Fig. 5, Table 3), the same for every muscle, in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReflexGains {
    /// N per m of length error.
    pub kp_n_per_m: f64,
    /// N s per m of lengthening-velocity error.
    pub kd_n_s_per_m: f64,
}

impl ReflexGains {
    /// The reflex's fastest rate on the wheel (1/s), for muscles with moment arms
    /// `wheel_moment_arms_m` about the wheel axis and the chain's effective inertia
    /// `m_eff_kg_m2`: the damping rate `Kd sum m_i^2 / m_eff` plus the stiffness's natural
    /// frequency `sqrt(Kp sum m_i^2 / m_eff)`, an upper bound on the linearised wheel's
    /// |eigenvalue| (the clamp to [0, Fmax] only removes muscles).
    pub fn fastest_rate_1_s(&self, wheel_moment_arms_m: &[f64; MAX_MUSCLES], m_eff_kg_m2: f64) -> f64 {
        let sum_m2: f64 = wheel_moment_arms_m.iter().map(|m| m * m).sum();
        self.kd_n_s_per_m * sum_m2 / m_eff_kg_m2 + (self.kp_n_per_m * sum_m2 / m_eff_kg_m2).sqrt()
    }
}

/// Final muscle forces: reference + reflex, clamped to `[0, Fmax]`.
#[allow(clippy::too_many_arguments)]
pub fn apply_reflex(
    gains: &ReflexGains,
    fmax_n: &[f64; MAX_MUSCLES],
    reference_n: &[f64; MAX_MUSCLES],
    length_m: &[f64; MAX_MUSCLES],
    length_des_m: &[f64; MAX_MUSCLES],
    velocity_m_s: &[f64; MAX_MUSCLES],
    velocity_des_m_s: &[f64; MAX_MUSCLES],
    out_n: &mut [f64; MAX_MUSCLES],
) {
    for i in 0..MAX_MUSCLES {
        let df = gains.kp_n_per_m * (length_m[i] - length_des_m[i])
            + gains.kd_n_s_per_m * (velocity_m_s[i] - velocity_des_m_s[i]);
        out_n[i] = (reference_n[i] + df).clamp(0.0, fmax_n[i]);
    }
}
