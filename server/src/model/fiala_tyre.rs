//! The Fiala tyre (as in MSC Adams' Fiala model and Project Chrono's `ChFialaTire`),
//! a building block of the high-fidelity car (paper Sec. 2.2: "a Fiala tire model is used
//! to simulate the road/tire interaction").
//!
//! In the contact frame (x forward, y left, z up; ISO slip angle `alpha = atan(v_sy/|v_x|)`,
//! longitudinal slip `kappa = -v_sx/|v_x|`), with a parabolic pressure distribution:
//!
//! - friction falls from `mu_max` to `mu_min` with the combined slip
//!   `s = min(1, sqrt(kappa^2 + tan^2 alpha))`: `mu = mu_max - (mu_max - mu_min) s`;
//! - longitudinal: `Fx = C_kappa kappa` below `kappa_c = mu Fz / (2 C_kappa)`, else
//!   `sign(kappa) (mu Fz - (mu Fz)^2 / (4 |kappa| C_kappa))`;
//! - lateral: with `H = 1 - C_alpha |tan alpha| / (3 mu Fz)`, below
//!   `alpha_c = atan(3 mu Fz / C_alpha)`: `Fy = -mu Fz (1 - H^3) sign(alpha)`, and the
//!   aligning moment `Mz = mu Fz w (1 - H) H^3 sign(alpha)`; beyond it full sliding:
//!   `Fy = -mu Fz sign(alpha)`, `Mz = 0`;
//! - beyond Adams' model, which computes Fx and Fy independently and so lets their sum
//!   exceed the friction available in combined slip, the force is kept inside the friction
//!   circle `|(Fx, Fy)| <= mu Fz` by scaling both (a no-op in pure slip);
//! - the slips lag the kinematic ones through first-order relaxation lengths.

/// Fiala parameters of one tyre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FialaParams {
    /// Cornering stiffness C_alpha (N/rad).
    pub cornering_stiffness_n_per_rad: f64,
    /// Longitudinal slip stiffness C_kappa (N per unit slip).
    pub longitudinal_stiffness_n: f64,
    /// Friction coefficient at zero combined slip (dimensionless).
    pub mu_max: f64,
    /// Friction coefficient at full combined slip, `s = 1` (dimensionless).
    pub mu_min: f64,
    /// The width in Adams' aligning-moment formula (m).
    pub contact_width_m: f64,
    /// Relaxation lengths (m).
    pub relaxation_length_x_m: f64,
    /// Lateral relaxation length sigma_y (m); the one above is the longitudinal sigma_x.
    pub relaxation_length_y_m: f64,
}

/// Forces and aligning moment in the contact frame (N, N, N m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreForces {
    /// Longitudinal force (N).
    pub fx_n: f64,
    /// Lateral force (N).
    pub fy_n: f64,
    /// Aligning moment (N m).
    pub mz_nm: f64,
}

impl FialaParams {
    /// Steady forces at slips `kappa` and `alpha` (rad) under the vertical load `fz_n`.
    pub fn forces(&self, fz_n: f64, kappa: f64, alpha: f64) -> TyreForces {
        self.forces_at_tan(fz_n, kappa, alpha.tan())
    }

    /// [`Self::forces`] at `tan(alpha)`, the slip state the car integrates (|alpha| < 90
    /// deg, so `sign(alpha) = sign(tan alpha)`).
    pub fn forces_at_tan(&self, fz_n: f64, kappa: f64, tan_a: f64) -> TyreForces {
        if fz_n <= 0.0 {
            return TyreForces {
                fx_n: 0.0,
                fy_n: 0.0,
                mz_nm: 0.0,
            };
        }
        let combined = (kappa * kappa + tan_a * tan_a).sqrt().min(1.0);
        let mu = self.mu_max - (self.mu_max - self.mu_min) * combined;
        let grip = mu * fz_n;
        let c_k = self.longitudinal_stiffness_n;
        let kappa_c = grip / (2.0 * c_k);
        let fx_n = if kappa.abs() < kappa_c {
            c_k * kappa
        } else {
            kappa.signum() * (grip - grip * grip / (4.0 * kappa.abs() * c_k))
        };
        let c_a = self.cornering_stiffness_n_per_rad;
        let (fy_n, mz_nm) = if tan_a.abs() < 3.0 * grip / c_a {
            let h = 1.0 - c_a * tan_a.abs() / (3.0 * grip);
            (
                -grip * (1.0 - h * h * h) * tan_a.signum(),
                grip * self.contact_width_m * (1.0 - h) * h * h * h * tan_a.signum(),
            )
        } else {
            (-grip * tan_a.signum(), 0.0)
        };
        let total2 = fx_n * fx_n + fy_n * fy_n;
        let scale = if total2 > grip * grip {
            grip / total2.sqrt()
        } else {
            1.0
        };
        TyreForces {
            fx_n: fx_n * scale,
            fy_n: fy_n * scale,
            mz_nm: mz_nm * scale,
        }
    }

    /// Advance the lagged slips by `dt` (exact for constant velocities over the step):
    /// `sigma_y d(tan alpha)/dt = v_sy - |v_x| tan alpha`,
    /// `sigma_x d(kappa)/dt = -v_sx - |v_x| kappa`.
    pub fn relax(&self, slip: &mut LaggedSlip, v_x: f64, v_sx: f64, v_sy: f64, dt: f64) {
        let u = v_x.abs();
        let step = |value: f64, target_rate: f64, sigma: f64| {
            if u < 1e-9 {
                value + target_rate * dt / sigma
            } else {
                let target = target_rate / u;
                target + (value - target) * (-u * dt / sigma).exp()
            }
        };
        slip.kappa = step(slip.kappa, -v_sx, self.relaxation_length_x_m).clamp(-1.0, 1.0);
        slip.tan_alpha = step(slip.tan_alpha, v_sy, self.relaxation_length_y_m);
    }
}

/// The slips of the contact patch, lagging the kinematic ones.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaggedSlip {
    /// Lagged longitudinal slip kappa (dimensionless).
    pub kappa: f64,
    /// Tangent of the lagged slip angle (dimensionless).
    pub tan_alpha: f64,
}

impl LaggedSlip {
    /// The lagged slip angle (rad).
    pub fn alpha(&self) -> f64 {
        self.tan_alpha.atan()
    }
}
