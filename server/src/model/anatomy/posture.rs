//! The anatomical arm's driver posture (`assets/model/anatomical/posture.toml`): the seat's
//! recline, the steering wheel's place in the car, and the fixed coordinates. The torso
//! frame leans back with the seat by the recline `beta`, so the car frame's vectors map to
//! it by a rotation about Y: `x_t = (cos b, 0, sin b)`, `z_t = (-sin b, 0, cos b)` in car
//! coordinates. Gravity in the torso frame is then `g (-sin b, 0, -cos b)`, and a column at
//! `alpha` from the car's horizontal is at `alpha + beta` from the torso's.

use serde::Deserialize;

use super::FixedCoordinates;
use crate::math::Vec3;
use crate::model::assets;
use crate::model::wheel::WheelModel;
use crate::HandwheelError;

pub(crate) const FILE: &str = "anatomical/posture.toml";
pub(crate) const TEXT: &str = include_str!("../../../../assets/model/anatomical/posture.toml");

/// posture.toml, as written (mm, deg).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PostureFile {
    /// Seat-back recline from the vertical (deg).
    pub seat_recline_deg: f64,
    /// Wheel centre ahead of the right shoulder, car frame (mm).
    pub wheel_forward_mm: f64,
    /// Wheel centre left of the right shoulder (mm).
    pub wheel_left_mm: f64,
    /// Wheel centre above the right shoulder (mm; negative: below).
    pub wheel_height_mm: f64,
    /// Column inclination from the car's horizontal (deg).
    pub column_angle_deg: f64,
    /// Rim radius (mm).
    pub wheel_radius_mm: f64,
    /// The wheel's inertia about its axis (kg m^2).
    pub wheel_inertia_kg_m2: f64,
    /// Default grip angle (deg).
    pub grip_deg: f64,
    /// `shoulder_rot` (deg).
    pub shoulder_rot_deg: f64,
    /// `pro_sup` (deg).
    pub pro_sup_deg: f64,
}

/// The posture in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// Seat-back recline (rad).
    pub recline_rad: f64,
    /// Wheel centre from the right shoulder, car frame (m).
    pub wheel_centre_car_m: Vec3,
    /// Column inclination from the car's horizontal (rad).
    pub column_rad: f64,
    /// Rim radius (m).
    pub wheel_radius_m: f64,
    /// The wheel's inertia (kg m^2).
    pub wheel_inertia_kg_m2: f64,
    /// Default grip (rad).
    pub grip_rad: f64,
    /// The fixed coordinates.
    pub fixed: FixedCoordinates,
}

impl Posture {
    /// The default posture of posture.toml.
    pub fn read() -> Result<Self, HandwheelError> {
        let f: PostureFile = assets::parse(FILE, TEXT)?;
        Self::from_file(&f)
    }

    /// The posture of `f`, checked.
    pub fn from_file(f: &PostureFile) -> Result<Self, HandwheelError> {
        let check = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(HandwheelError::Asset {
                    file: FILE.into(),
                    message: format!("`{name}` must be in [{lo}, {hi}], got {v}"),
                })
            }
        };
        Ok(Self {
            recline_rad: check("seat_recline_deg", f.seat_recline_deg, 0.0, 45.0)?.to_radians(),
            wheel_centre_car_m: Vec3::new(f.wheel_forward_mm, f.wheel_left_mm, f.wheel_height_mm) * 1e-3,
            column_rad: check("column_angle_deg", f.column_angle_deg, 0.0, 80.0)?.to_radians(),
            wheel_radius_m: check("wheel_radius_mm", f.wheel_radius_mm, 100.0, 300.0)? * 1e-3,
            wheel_inertia_kg_m2: check("wheel_inertia_kg_m2", f.wheel_inertia_kg_m2, 1e-4, 1.0)?,
            grip_rad: check("grip_deg", f.grip_deg, 0.0, 180.0)?.to_radians(),
            fixed: FixedCoordinates {
                shoulder_rot_rad: check("shoulder_rot_deg", f.shoulder_rot_deg, -90.0, 120.0)?.to_radians(),
                pro_sup_rad: check("pro_sup_deg", f.pro_sup_deg, -90.0, 90.0)?.to_radians(),
            },
        })
    }

    /// A car-frame vector in the reclined torso frame.
    pub fn car_to_torso(&self, v: &Vec3) -> Vec3 {
        let (s, c) = self.recline_rad.sin_cos();
        Vec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
    }

    /// Gravity in the torso frame for gravitational acceleration `g` (m/s^2).
    pub fn gravity_torso(&self, g: f64) -> Vec3 {
        self.car_to_torso(&Vec3::new(0.0, 0.0, -g))
    }

    /// The steering wheel in the torso frame, with the anatomical hand on its rim.
    pub fn wheel(&self, hand_mass_kg: f64, hand_inertia_kg_m2: f64) -> WheelModel {
        WheelModel {
            radius_m: self.wheel_radius_m,
            centre_m: self.car_to_torso(&self.wheel_centre_car_m),
            column_tilt_rad: self.column_rad + self.recline_rad,
            inertia_kg_m2: self.wheel_inertia_kg_m2,
            grip_rad: self.grip_rad,
            hand_mass_kg,
            hand_inertia_kg_m2,
        }
    }
}
