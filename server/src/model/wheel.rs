//! The steering wheel and the hand on its rim (paper Sec. 2.1: "the hand is firmly
//! attached to the steering wheel"; the wheel's geometry is not printed, see
//! assets/model/wheel.toml).
//!
//! The wheel turns about its axis `n` (pointing back at the driver, tilted up by the
//! column angle). In the wheel's plane, `e_up` points to 12 o'clock and `e_right` to
//! 3 o'clock. The grip angle `phi_g` is measured from 12 o'clock, clockwise as the driver
//! sees it; a positive wheel angle theta turns the wheel anticlockwise (a left turn,
//! ISO 8855), so the grip point is at `phi = phi_g - theta`:
//!
//! `p(theta) = c + r (cos(phi) e_up + sin(phi) e_right)`.

use super::assets::{SegmentFile, WheelFile};
use super::positive;
use crate::math::Vec3;
use crate::HandwheelError;

/// The steering wheel in the torso frame, and the hand riding on its rim.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelModel {
    /// Rim radius, from the centre to the grip (m).
    pub radius_m: f64,
    /// Wheel centre in the torso frame (m).
    pub centre_m: Vec3,
    /// Steering column inclination from the horizontal (rad); the axis points back at the
    /// driver and up by this angle.
    pub column_tilt_rad: f64,
    /// Wheel alone, about its axis.
    pub inertia_kg_m2: f64,
    /// Default grip angle.
    pub grip_rad: f64,
    /// The hand riding on the rim: mass at the grip point, inertia about the axis.
    pub hand_mass_kg: f64,
    /// The hand's inertia about the wheel axis, its Table 2 transverse inertia zz (kg m^2).
    pub hand_inertia_kg_m2: f64,
}

/// The grip point and its first two derivatives with respect to the wheel angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripPoint {
    /// The grip point in the torso frame (m).
    pub position: Vec3,
    /// dp/dtheta (m/rad): the rim's tangent, times the radius.
    pub tangent: Vec3,
    /// d2p/dtheta2 (m/rad^2): toward the centre.
    pub curvature: Vec3,
}

impl WheelModel {
    /// The wheel of wheel.toml (mm and degrees converted to m and rad) with the hand of
    /// arm.toml, its inertia in `inertia_unit_kg_m2`.
    pub fn from_file(
        f: &WheelFile,
        hand: &SegmentFile,
        inertia_unit_kg_m2: f64,
    ) -> Result<Self, HandwheelError> {
        let file = "wheel.toml";
        let tilt = f.column_tilt_deg.to_radians();
        if !(0.0..90.0).contains(&f.column_tilt_deg) {
            return Err(HandwheelError::Asset {
                file: file.into(),
                message: "`column_tilt_deg` must be in [0, 90)".into(),
            });
        }
        Ok(Self {
            radius_m: positive(file, "radius_mm", f.radius_mm)? * 1e-3,
            centre_m: Vec3::from(f.centre_mm) * 1e-3,
            column_tilt_rad: tilt,
            inertia_kg_m2: positive(file, "inertia_kg_m2", f.inertia_kg_m2)?,
            grip_rad: f.grip_deg.to_radians(),
            hand_mass_kg: hand.mass_kg,
            hand_inertia_kg_m2: hand.inertia_xx_yy_zz[2] * inertia_unit_kg_m2,
        })
    }

    /// The wheel's axis, pointing back at the driver.
    pub fn axis(&self) -> Vec3 {
        let (s, c) = self.column_tilt_rad.sin_cos();
        Vec3::new(-c, 0.0, s)
    }

    /// 12 o'clock in the wheel's plane.
    pub fn e_up(&self) -> Vec3 {
        let (s, c) = self.column_tilt_rad.sin_cos();
        Vec3::new(s, 0.0, c)
    }

    /// 3 o'clock in the wheel's plane (the driver's right).
    pub fn e_right(&self) -> Vec3 {
        Vec3::new(0.0, -1.0, 0.0)
    }

    /// Inertia of wheel + hand about the wheel's axis.
    pub fn inertia_with_hand_kg_m2(&self) -> f64 {
        self.inertia_with_hand_and_column_kg_m2(0.0)
    }

    /// Inertia of wheel + hand + whatever the plant's steering column adds (`column_kg_m2`,
    /// reflected to the wheel) about the wheel's axis.
    pub fn inertia_with_hand_and_column_kg_m2(&self, column_kg_m2: f64) -> f64 {
        (self.inertia_kg_m2 + column_kg_m2)
            + self.hand_mass_kg * self.radius_m * self.radius_m
            + self.hand_inertia_kg_m2
    }

    /// The grip point at wheel angle `theta` for grip angle `grip_rad`.
    pub fn grip_point(&self, grip_rad: f64, theta: f64) -> GripPoint {
        let (s, c) = (grip_rad - theta).sin_cos();
        let radial = self.e_up() * c + self.e_right() * s;
        let tangent = (self.e_up() * s - self.e_right() * c) * self.radius_m;
        GripPoint {
            position: self.centre_m + radial * self.radius_m,
            tangent,
            curvature: -radial * self.radius_m,
        }
    }

    /// Axial, radial and tangential unit vectors at the grip (Fig. 8's Fx, Fy, Fz):
    /// axial along the axis toward the driver, radial outward, tangential in the
    /// direction of a positive wheel angle.
    pub fn grip_directions(&self, grip_rad: f64, theta: f64) -> [Vec3; 3] {
        let g = self.grip_point(grip_rad, theta);
        [
            self.axis(),
            (g.position - self.centre_m) / self.radius_m,
            g.tangent / self.radius_m,
        ]
    }
}
