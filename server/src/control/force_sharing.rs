//! Muscle-force sharing, paper Eq. 6-8: static optimisation at each step,
//!
//! `min sum_i (f_i / Fmax_i)^2  s.t.  R(q) f + tau_res = T,  0 <= f_i <= Fmax_i`,
//!
//! with OpenSim's reserve actuators: one ideal torque actuator per coordinate, always in
//! the problem, costing `(tau_res_j / optimal_torque)^2`. With a small optimal torque they
//! carry nothing measurable while the muscles can balance T, and exactly the shortfall
//! when they cannot, so the problem is feasible for every T and never returns NaN.
//!
//! Solved in activations `a = f / Fmax` and scaled reserves `rho = tau_res / optimal`, so
//! the Hessian is the identity: `min 1/2 |[a; rho]|^2` (the same minimiser).
//!
//! When the reserves do work, their cost dwarfs the muscles' (by ~1e9) and the muscle
//! split is only as good as the solver's relative tolerance. A second solve on what the
//! first left, `T - tau_res`, fixes that: its shortfall is tiny, so it is well scaled, and
//! the result is lexicographic: the least reserve first, then the least muscle effort.

use super::qp::{DenseQp, QpFailure};
use crate::model::muscle_geometry::{MuscleGeometry, N_MUSCLES};
use crate::model::{Model, N_JOINTS};

const N_VARS: usize = N_MUSCLES + N_JOINTS;
/// Reserves above this (N m) trigger the second, well-scaled solve.
const REFINE_ABOVE_NM: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSharingConfig {
    pub fmax_n: [f64; N_MUSCLES],
    pub reserve_optimal_torque_nm: f64,
}

/// The shared forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceShare {
    pub forces_n: [f64; N_MUSCLES],
    pub reserve_nm: [f64; N_JOINTS],
    /// Multipliers of `R f + tau_res = T` in the scaled problem (KKT checks).
    pub equality_multipliers: [f64; N_JOINTS],
    /// Multipliers of `-a <= 0` and `a <= 1`.
    pub lower_multipliers: [f64; N_MUSCLES],
    pub upper_multipliers: [f64; N_MUSCLES],
}

impl ForceSharingConfig {
    /// The model's muscles and reserve settings.
    pub fn from_model(model: &Model) -> Self {
        Self {
            fmax_n: model.muscles.fmax(),
            reserve_optimal_torque_nm: model.control.force_sharing.reserve_optimal_torque_nm,
        }
    }
}

pub struct ForceSharing {
    config: ForceSharingConfig,
    qp: DenseQp,
}

impl ForceSharing {
    pub fn new(config: ForceSharingConfig) -> Self {
        // P = I (diagonal), c = 0; rows: R Fmax a + r_opt rho = T (dense in a), then the
        // bounds -a <= 0 and a <= 1 (one entry each).
        let a_pattern = |row: usize, col: usize| {
            if row < N_JOINTS {
                col < N_MUSCLES || col == N_MUSCLES + row
            } else {
                col == (row - N_JOINTS) % N_MUSCLES
            }
        };
        let mut qp = DenseQp::with_pattern(N_VARS, N_JOINTS, 2 * N_MUSCLES, |_, _| false, a_pattern);
        for i in 0..N_MUSCLES {
            qp.set_a(N_JOINTS + i, i, -1.0);
            qp.set_b(N_JOINTS + i, 0.0);
            qp.set_a(N_JOINTS + N_MUSCLES + i, i, 1.0);
            qp.set_b(N_JOINTS + N_MUSCLES + i, 1.0);
        }
        for j in 0..N_JOINTS {
            qp.set_a(j, N_MUSCLES + j, config.reserve_optimal_torque_nm);
        }
        Self { config, qp }
    }

    pub fn config(&self) -> &ForceSharingConfig {
        &self.config
    }

    /// Share the joint torques `tau` (N m) among the muscles at the pose of `geometry`.
    pub fn solve(
        &mut self,
        geometry: &MuscleGeometry,
        tau: &[f64; N_JOINTS],
    ) -> Result<ForceShare, QpFailure> {
        for (j, (arms, t)) in geometry.moment_arms.iter().zip(tau).enumerate() {
            for (i, (r, fmax)) in arms.iter().zip(&self.config.fmax_n).enumerate() {
                self.qp.set_a(j, i, r * fmax);
            }
            self.qp.set_b(j, *t);
        }
        let r_opt = self.config.reserve_optimal_torque_nm;
        let (x, _) = self.qp.solve()?;
        let mut reserve_nm: [f64; N_JOINTS] = std::array::from_fn(|j| x[N_MUSCLES + j] * r_opt);
        if reserve_nm.iter().any(|r| r.abs() > REFINE_ABOVE_NM) {
            for (j, r) in reserve_nm.iter().enumerate() {
                self.qp.set_b(j, tau[j] - r);
            }
            let (x2, _) = self.qp.solve()?;
            for (j, r) in reserve_nm.iter_mut().enumerate() {
                *r += x2[N_MUSCLES + j] * r_opt;
            }
        }
        let (x, z) = self.qp.last_solution();
        let forces_n = std::array::from_fn(|i| x[i].clamp(0.0, 1.0) * self.config.fmax_n[i]);
        Ok(ForceShare {
            forces_n,
            reserve_nm,
            equality_multipliers: std::array::from_fn(|j| z[j]),
            lower_multipliers: std::array::from_fn(|i| z[N_JOINTS + i]),
            upper_multipliers: std::array::from_fn(|i| z[N_JOINTS + N_MUSCLES + i]),
        })
    }
}
