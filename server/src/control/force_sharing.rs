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

// Index loops mirror the matrix notation of the KKT systems.
#![allow(clippy::needless_range_loop)]

use super::active_set::solve_box_dual;
use super::qp::{DenseQp, QpFailure};
use crate::model::muscle_geometry::{MuscleGeometry, MAX_MUSCLES};
use crate::model::{Model, N_JOINTS};
use crate::numerics::settings::{ForceSharingSettings, SolverSettings};
use crate::numerics::Bound;

/// The solver's tolerances and limits.
const SETTINGS: ForceSharingSettings = SolverSettings::DEFAULT.force_sharing;

/// What force sharing (Eq. 6-8) needs of the model: the muscles' strengths and the
/// reserve actuators' scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSharingConfig {
    /// Each muscle's maximal isometric force Fmax (N, Table 1); zero past `n_muscles`.
    pub fmax_n: [f64; MAX_MUSCLES],
    /// How many muscles the set has.
    pub n_muscles: usize,
    /// The reserve actuators' optimal torque (N m): the scale of their penalty, as OpenSim's.
    pub reserve_optimal_torque_nm: f64,
}

/// The shared forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceShare {
    /// Each muscle's force (N), in Table 1's order.
    pub forces_n: [f64; MAX_MUSCLES],
    /// The reserve actuators' torques (N m) where the muscles cannot make the joint torques.
    pub reserve_nm: [f64; N_JOINTS],
    /// Multipliers of `R f + tau_res = T` in the scaled problem (KKT checks).
    pub equality_multipliers: [f64; N_JOINTS],
    /// Multipliers of `-a <= 0`.
    pub lower_multipliers: [f64; MAX_MUSCLES],
    /// Multipliers of `a <= 1`.
    pub upper_multipliers: [f64; MAX_MUSCLES],
}

impl ForceSharingConfig {
    /// The model's muscles and reserve settings.
    pub fn from_model(model: &Model) -> Self {
        Self {
            fmax_n: model.muscles.fmax(),
            n_muscles: model.muscles.len(),
            reserve_optimal_torque_nm: model.control.force_sharing.reserve_optimal_torque_nm,
        }
    }
}

crate::choice_enum! {
    /// Which solver shares the forces. Both solve the same problems (the refining second
    /// solve included); `tests/sharing.rs` holds them to the same answer.
    pub enum SharingSolver {
        /// The specialised active-set solver ([`super::active_set`]), warm-started from the
        /// previous solve; falls back to clarabel if it ever runs out of iterations.
        ActiveSet = "active-set",
        /// clarabel's interior-point method: the reference.
        Clarabel = "clarabel",
    }
}

/// Force sharing (Eq. 6-8): the joint torques shared among the muscles, built once per
/// run, warm-started from the previous solve.
pub struct ForceSharing {
    config: ForceSharingConfig,
    qp: DenseQp,
    solver: SharingSolver,
    /// `A = R diag(Fmax)` of the current solve.
    a: [[f64; MAX_MUSCLES]; N_JOINTS],
    /// Warm starts of the first and the refining solve.
    lambda: [f64; N_JOINTS],
    lambda_refine: [f64; N_JOINTS],
    /// Solves the active-set method handed to clarabel.
    pub fallbacks: usize,
}

impl ForceSharing {
    /// The solver for `config`, with the active-set solver.
    pub fn new(config: ForceSharingConfig) -> Self {
        // P = I (diagonal), c = 0; rows: R Fmax a + r_opt rho = T (dense in a), then the
        // bounds -a <= 0 and a <= 1 (one entry each). Variables: the set's n activations,
        // then the reserves.
        let n = config.n_muscles;
        let a_pattern = |row: usize, col: usize| {
            if row < N_JOINTS {
                col < n || col == n + row
            } else {
                col == (row - N_JOINTS) % n
            }
        };
        let mut qp = DenseQp::with_pattern(n + N_JOINTS, N_JOINTS, 2 * n, |_, _| false, a_pattern);
        for i in 0..n {
            qp.set_a(N_JOINTS + i, i, -1.0);
            qp.set_b(N_JOINTS + i, 0.0);
            qp.set_a(N_JOINTS + n + i, i, 1.0);
            qp.set_b(N_JOINTS + n + i, 1.0);
        }
        for j in 0..N_JOINTS {
            qp.set_a(j, n + j, config.reserve_optimal_torque_nm);
        }
        Self {
            config,
            qp,
            solver: SharingSolver::ActiveSet,
            a: [[0.0; MAX_MUSCLES]; N_JOINTS],
            lambda: [0.0; N_JOINTS],
            lambda_refine: [0.0; N_JOINTS],
            fallbacks: 0,
        }
    }

    /// The same sharing with another solver (builder).
    pub fn with_solver(mut self, solver: SharingSolver) -> Self {
        self.solver = solver;
        self
    }

    /// Which solver shares the forces.
    pub fn solver(&self) -> SharingSolver {
        self.solver
    }

    /// What it was built with.
    pub fn config(&self) -> &ForceSharingConfig {
        &self.config
    }

    /// Share the joint torques `tau` (N m) among the muscles at the pose of `geometry`.
    pub fn solve(
        &mut self,
        geometry: &MuscleGeometry,
        tau: &[f64; N_JOINTS],
    ) -> Result<ForceShare, QpFailure> {
        if self.solver == SharingSolver::ActiveSet {
            if let Some(share) = self.solve_active_set(geometry, tau) {
                return Ok(share);
            }
            self.fallbacks += 1;
        }
        self.solve_clarabel(geometry, tau)
    }

    fn solve_active_set(&mut self, geometry: &MuscleGeometry, tau: &[f64; N_JOINTS]) -> Option<ForceShare> {
        for j in 0..N_JOINTS {
            for i in 0..MAX_MUSCLES {
                self.a[j][i] = geometry.moment_arms[j][i] * self.config.fmax_n[i];
            }
        }
        let r_opt = self.config.reserve_optimal_torque_nm;
        let r2 = r_opt * r_opt;
        // Warm start from the previous solve; from zero if that start leads nowhere.
        let warm_or_cold = |t: &[f64; N_JOINTS], lambda: [f64; N_JOINTS]| {
            solve_box_dual(&self.a, t, r2, lambda).or_else(|| solve_box_dual(&self.a, t, r2, [0.0; N_JOINTS]))
        };
        let first = warm_or_cold(tau, self.lambda)?;
        self.lambda = first.lambda;
        let mut reserve_nm = first.reserve_nm;
        let mut last = first;
        if reserve_nm.iter().any(|r| r.abs() > SETTINGS.refine_above_nm) {
            let rest: [f64; N_JOINTS] = std::array::from_fn(|j| tau[j] - reserve_nm[j]);
            let second = warm_or_cold(&rest, self.lambda_refine)?;
            self.lambda_refine = second.lambda;
            for (r, extra) in reserve_nm.iter_mut().zip(&second.reserve_nm) {
                *r += extra;
            }
            last = second;
        }
        Some(ForceShare {
            forces_n: std::array::from_fn(|i| last.activations[i] * self.config.fmax_n[i]),
            reserve_nm,
            // clarabel's sign: stationarity reads a + A^T z - lower + upper = 0.
            equality_multipliers: std::array::from_fn(|j| -last.lambda[j]),
            lower_multipliers: last.lower,
            upper_multipliers: last.upper,
        })
    }

    /// clarabel's solution, polished (as OSQP polishes): the active set read off the
    /// interior-point solution (a bound is active where its multiplier exceeds its slack),
    /// then that active set's KKT system solved exactly. Kept only if the polished point
    /// satisfies every KKT condition; otherwise clarabel's own answer stands. Returns
    /// (activations, scaled reserves, equality multipliers, lower, upper multipliers).
    fn clarabel_polished(&mut self, tau: &[f64; N_JOINTS]) -> Result<Polished, QpFailure> {
        for j in 0..N_JOINTS {
            self.qp.set_b(j, tau[j]);
        }
        self.qp.solve()?;
        let (x, z) = self.qp.last_solution();
        let r_opt = self.config.reserve_optimal_torque_nm;
        let n = self.config.n_muscles;
        let of_set = |i: usize, v: f64| if i < n { v } else { 0.0 };
        let raw = Polished {
            activations: std::array::from_fn(|i| of_set(i, x[i.min(n)].clamp(0.0, 1.0))),
            reserve_nm: std::array::from_fn(|j| x[n + j] * r_opt),
            equality: std::array::from_fn(|j| z[j]),
            lower: std::array::from_fn(|i| of_set(i, z[N_JOINTS + i.min(n)])),
            upper: std::array::from_fn(|i| of_set(i, z[N_JOINTS + n + i.min(n - 1)])),
        };
        let mut state: [Bound; MAX_MUSCLES] = std::array::from_fn(|i| {
            if i >= n || raw.lower[i] > x[i] {
                Bound::Lower
            } else if raw.upper[i] > 1.0 - x[i] {
                Bound::Upper
            } else {
                Bound::Free
            }
        });
        // Up to ten passes: a weakly active bound misread from the interior point (whose
        // activations sit ~1e-6 inside their bounds on tiny torques) is corrected by the
        // previous pass's multipliers.
        let mut out = raw;
        let mut lambda = nalgebra::Vector3::zeros();
        let mut consistent = false;
        for _ in 0..SETTINGS.polish_passes {
            let mut m = nalgebra::Matrix3::<f64>::identity() * (r_opt * r_opt);
            let mut rhs = nalgebra::Vector3::from(*tau);
            for i in 0..MAX_MUSCLES {
                let col = nalgebra::Vector3::new(self.a[0][i], self.a[1][i], self.a[2][i]);
                match state[i] {
                    Bound::Free => m += col * col.transpose(),
                    Bound::Upper => rhs -= col,
                    Bound::Lower => {}
                }
            }
            let Some(chol) = m.cholesky() else {
                return Ok(raw);
            };
            lambda = chol.solve(&rhs);
            // Two steps of iterative refinement: the reserve directions weigh r^2 only.
            for _ in 0..SETTINGS.refinement_steps {
                let mut residual = rhs - m * lambda;
                if !residual.iter().all(|v| v.is_finite()) {
                    residual = nalgebra::Vector3::zeros();
                }
                lambda += chol.solve(&residual);
            }
            let s: [f64; MAX_MUSCLES] = std::array::from_fn(|i| {
                self.a[0][i] * lambda[0] + self.a[1][i] * lambda[1] + self.a[2][i] * lambda[2]
            });
            let next: [Bound; MAX_MUSCLES] = std::array::from_fn(|i| Bound::of_unit(s[i]));
            let agrees = (0..MAX_MUSCLES)
                .all(|i| next[i] == state[i] || (state[i] == Bound::Free && (s[i] == 0.0 || s[i] == 1.0)));
            if agrees {
                for i in 0..MAX_MUSCLES {
                    out.activations[i] = s[i].clamp(0.0, 1.0);
                    out.lower[i] = if state[i] == Bound::Lower { -s[i] } else { 0.0 };
                    out.upper[i] = if state[i] == Bound::Upper { s[i] - 1.0 } else { 0.0 };
                }
                consistent = true;
                break;
            }
            state = next;
        }
        if !consistent {
            return Ok(raw);
        }
        out.reserve_nm = std::array::from_fn(|j| r_opt * r_opt * lambda[j]);
        out.equality = std::array::from_fn(|j| -lambda[j]);
        Ok(out)
    }

    fn solve_clarabel(
        &mut self,
        geometry: &MuscleGeometry,
        tau: &[f64; N_JOINTS],
    ) -> Result<ForceShare, QpFailure> {
        let n = self.config.n_muscles;
        for (j, arms) in geometry.moment_arms.iter().enumerate() {
            for (i, (r, fmax)) in arms.iter().zip(&self.config.fmax_n).enumerate() {
                self.a[j][i] = r * fmax;
                if i < n {
                    self.qp.set_a(j, i, r * fmax);
                }
            }
        }
        let first = self.clarabel_polished(tau)?;
        let mut reserve_nm = first.reserve_nm;
        let mut last = first;
        if reserve_nm.iter().any(|r| r.abs() > SETTINGS.refine_above_nm) {
            let rest: [f64; N_JOINTS] = std::array::from_fn(|j| tau[j] - reserve_nm[j]);
            let second = self.clarabel_polished(&rest)?;
            for (r, extra) in reserve_nm.iter_mut().zip(&second.reserve_nm) {
                *r += extra;
            }
            last = second;
        }
        Ok(ForceShare {
            forces_n: std::array::from_fn(|i| last.activations[i] * self.config.fmax_n[i]),
            reserve_nm,
            equality_multipliers: last.equality,
            lower_multipliers: last.lower,
            upper_multipliers: last.upper,
        })
    }
}

/// One polished clarabel solve.
#[derive(Debug, Clone, Copy)]
struct Polished {
    activations: [f64; MAX_MUSCLES],
    reserve_nm: [f64; N_JOINTS],
    equality: [f64; N_JOINTS],
    lower: [f64; MAX_MUSCLES],
    upper: [f64; MAX_MUSCLES],
}
