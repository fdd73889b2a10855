//! The linear single-track ("bicycle") model of Appendix B, Table 4, with the printed
//! typos corrected (docs/model-notes.md; Rajamani, Vehicle Dynamics and Control, ch. 2).
//!
//! States `x = [v, r, y, psi]` (lateral velocity, yaw rate, lateral position, yaw
//! angle), input the steering-wheel angle (road-wheel angle = input / Gr), output y.

use nalgebra::{SMatrix, SVector};

use super::positive;
use crate::HandwheelError;

/// A 4x4 matrix on the state `[v, r, y, psi]` (the system matrix A).
pub type Mat4 = SMatrix<f64, 4, 4>;
/// A 4-vector on the state `[v, r, y, psi]` (the state, or the input column B).
pub type Vec4 = SVector<f64, 4>;

/// Parameters of the linear single-track model (Appendix B, Table 4) in SI units, as
/// bicycle.toml writes them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BicycleParams {
    /// Front cornering stiffness Cf, per tyre (N/rad); the axle has twice this.
    pub cf_n_per_rad: f64,
    /// Rear cornering stiffness Cr, per tyre (N/rad); the axle has twice this.
    pub cr_n_per_rad: f64,
    /// Vehicle mass M (kg).
    pub mass_kg: f64,
    /// Yaw moment of inertia Iz about the centre of gravity (kg m^2).
    pub yaw_inertia_kg_m2: f64,
    /// Distance lf from the centre of gravity to the front axle (m).
    pub lf_m: f64,
    /// Distance lr from the centre of gravity to the rear axle (m).
    pub lr_m: f64,
    /// Steering ratio Gr: steering-wheel angle over road-wheel angle (dimensionless).
    pub steering_ratio: f64,
    /// Forward speed U the model is built for (m/s); Table 4's U0 unless [`Self::at_speed`]
    /// changes it.
    pub speed_m_s: f64,
}

impl BicycleParams {
    /// These parameters, every one checked to be positive (bicycle.toml names the field).
    pub fn validated(self) -> Result<Self, HandwheelError> {
        for (name, value) in [
            ("cf_n_per_rad", self.cf_n_per_rad),
            ("cr_n_per_rad", self.cr_n_per_rad),
            ("mass_kg", self.mass_kg),
            ("yaw_inertia_kg_m2", self.yaw_inertia_kg_m2),
            ("lf_m", self.lf_m),
            ("lr_m", self.lr_m),
            ("steering_ratio", self.steering_ratio),
            ("speed_m_s", self.speed_m_s),
        ] {
            positive("bicycle.toml", name, value)?;
        }
        Ok(self)
    }

    /// The same car at another speed.
    pub fn at_speed(mut self, speed_m_s: f64) -> Self {
        self.speed_m_s = speed_m_s;
        self
    }

    /// Continuous-time `(A, B)` of Eq. B1, corrected.
    pub fn continuous(&self) -> (Mat4, Vec4) {
        let (cf, cr) = (2.0 * self.cf_n_per_rad, 2.0 * self.cr_n_per_rad);
        let (m, iz, lf, lr, u, gr) = (
            self.mass_kg,
            self.yaw_inertia_kg_m2,
            self.lf_m,
            self.lr_m,
            self.speed_m_s,
            self.steering_ratio,
        );
        #[rustfmt::skip]
        let a = Mat4::new(
            -(cf + cr) / (m * u),           -(u + (lf * cf - lr * cr) / (m * u)),   0.0, 0.0,
            -(lf * cf - lr * cr) / (iz * u), -(lf * lf * cf + lr * lr * cr) / (iz * u), 0.0, 0.0,
            1.0,                             0.0,                                   0.0, u,
            0.0,                             1.0,                                   0.0, 0.0,
        );
        let b = Vec4::new(cf / (m * gr), lf * cf / (iz * gr), 0.0, 0.0);
        (a, b)
    }

    /// Zero-order-hold discretisation over `dt`: `x+ = Ad x + Bd u`.
    pub fn discrete(&self, dt: f64) -> (Mat4, Vec4) {
        let (a, b) = self.continuous();
        zoh(&a, &b, dt)
    }

    /// Understeer gradient K (rad per m/s^2 of lateral acceleration, road wheel):
    /// `delta = L/R + K a_y`, `K = m (lr Cr' - lf Cf') / (L Cf' Cr')` with axle stiffnesses.
    pub fn understeer_gradient_rad_per_m_s2(&self) -> f64 {
        let (cf, cr) = (2.0 * self.cf_n_per_rad, 2.0 * self.cr_n_per_rad);
        let l = self.lf_m + self.lr_m;
        self.mass_kg * (self.lr_m * cr - self.lf_m * cf) / (l * cf * cr)
    }
}

/// Exact zero-order hold: `exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, 1]]`, by scaling and
/// squaring of the Taylor series.
pub fn zoh(a: &Mat4, b: &Vec4, dt: f64) -> (Mat4, Vec4) {
    let mut m = SMatrix::<f64, 5, 5>::zeros();
    m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * dt));
    m.fixed_view_mut::<4, 1>(0, 4).copy_from(&(b * dt));
    let e = expm5(&m);
    (
        e.fixed_view::<4, 4>(0, 0).into(),
        e.fixed_view::<4, 1>(0, 4).into(),
    )
}

fn expm5(m: &SMatrix<f64, 5, 5>) -> SMatrix<f64, 5, 5> {
    let norm = m.abs().row_sum().max();
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scaled = m / 2f64.powi(squarings);
    let mut term = SMatrix::<f64, 5, 5>::identity();
    let mut sum = term;
    for k in 1..=20 {
        term = term * scaled / k as f64;
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}
