//! The high-fidelity car of paper Sec. 2.2 (assets/model/car.toml): a body with
//! longitudinal, lateral, yaw, roll, pitch and heave motion and four wheel spins; a front
//! double wishbone and a rear semi-trailing arm solved from hardpoints into K&C tables;
//! rack-and-pinion steering through the linkage; Fiala tyres.
//!
//! - [`double_wishbone`], [`semi_trailing_arm`]: the linkages;
//! - [`kc_table`]: the linkages solved on a grid and interpolated;
//! - [`steering`]: rack, kingpin moments, column, the torque on the steering wheel;
//! - [`chassis`]: the equations of motion;
//! - [`vehicle_plant`]: the car as a [`crate::model::plant::Plant`].

pub mod chassis;
pub mod double_wishbone;
pub mod kc_table;
pub mod semi_trailing_arm;
pub mod steering;
pub mod vehicle_plant;

use serde::Deserialize;

use super::assets;
use super::fiala_tyre::FialaParams;
use crate::math::Vec3;
use crate::HandwheelError;
use double_wishbone::WishboneHardpoints;
use kc_table::{Grid, KcTable};
use semi_trailing_arm::SemiTrailingHardpoints;

pub const CAR_TOML: &str = include_str!("../../../../assets/model/car.toml");

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChassisFile {
    pub mass_kg: f64,
    pub yaw_inertia_kg_m2: f64,
    pub lf_m: f64,
    pub lr_m: f64,
    pub cg_height_m: f64,
    pub unsprung_mass_per_corner_kg: f64,
    pub roll_inertia_kg_m2: f64,
    pub pitch_inertia_kg_m2: f64,
    pub front_track_m: f64,
    pub rear_track_m: f64,
    pub drag_area_m2: f64,
    pub air_density_kg_m3: f64,
    pub speed_kp_nm_per_m_s: f64,
    pub speed_ki_nm_per_m: f64,
    pub drive_torque_limit_nm: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionFile {
    pub front_spring_n_per_m: f64,
    pub rear_spring_n_per_m: f64,
    pub front_damper_n_s_per_m: f64,
    pub rear_damper_n_s_per_m: f64,
    pub front_antiroll_nm_per_rad: f64,
    pub rear_antiroll_nm_per_rad: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WishboneFile {
    pub wheel_centre: [f64; 3],
    pub lower_pivot_front: [f64; 3],
    pub lower_pivot_rear: [f64; 3],
    pub lower_ball_joint: [f64; 3],
    pub upper_pivot_front: [f64; 3],
    pub upper_pivot_rear: [f64; 3],
    pub upper_ball_joint: [f64; 3],
    pub tie_rod_outer: [f64; 3],
    pub tie_rod_inner: [f64; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SemiTrailingFile {
    pub wheel_centre: [f64; 3],
    pub pivot_inner: [f64; 3],
    pub pivot_outer: [f64; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringFile {
    pub rack_travel_per_rev_m: f64,
    pub column_inertia_kg_m2: f64,
    pub column_coulomb_friction_nm: f64,
    pub column_friction_smoothing_rad_s: f64,
    pub column_viscous_nm_s_per_rad: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreFile {
    pub rolling_radius_m: f64,
    pub spin_inertia_kg_m2: f64,
    pub front_cornering_stiffness_n_per_rad: f64,
    pub rear_cornering_stiffness_n_per_rad: f64,
    pub longitudinal_stiffness_n: f64,
    pub mu_max: f64,
    pub mu_min: f64,
    pub contact_width_m: f64,
    pub relaxation_length_x_m: f64,
    pub relaxation_length_y_m: f64,
    pub rolling_resistance: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarFile {
    pub chassis: ChassisFile,
    pub suspension: SuspensionFile,
    pub front_double_wishbone: WishboneFile,
    pub rear_semi_trailing_arm: SemiTrailingFile,
    pub steering: SteeringFile,
    pub tyre: TyreFile,
}

/// The car with its linkages solved into tables.
#[derive(Debug, Clone)]
pub struct CarModel {
    pub chassis: ChassisFile,
    pub suspension: SuspensionFile,
    pub steering: SteeringFile,
    pub tyre: TyreFile,
    pub front_hardpoints: WishboneHardpoints,
    pub rear_hardpoints: SemiTrailingHardpoints,
    pub front_table: KcTable,
    pub rear_table: KcTable,
    pub front_tyre: FialaParams,
    pub rear_tyre: FialaParams,
    /// Rack travel (m, +y) per steering-wheel angle (rad): negative, a left turn moves
    /// the rack to the right with steering arms behind the axle.
    pub rack_m_per_rad: f64,
}

/// The grids of the K&C tables: +-80 mm of wheel travel, +-40 mm of rack travel.
pub const TRAVEL_GRID: Grid = Grid {
    min: -0.08,
    step: 0.005,
    count: 33,
};
pub const RACK_GRID: Grid = Grid {
    min: -0.04,
    step: 0.002,
    count: 41,
};

impl CarModel {
    pub fn from_file(f: &CarFile) -> Result<Self, HandwheelError> {
        let v = |a: [f64; 3]| Vec3::from(a);
        let w = &f.front_double_wishbone;
        let front_hardpoints = WishboneHardpoints {
            wheel_centre: v(w.wheel_centre),
            lower_pivot_front: v(w.lower_pivot_front),
            lower_pivot_rear: v(w.lower_pivot_rear),
            lower_ball_joint: v(w.lower_ball_joint),
            upper_pivot_front: v(w.upper_pivot_front),
            upper_pivot_rear: v(w.upper_pivot_rear),
            upper_ball_joint: v(w.upper_ball_joint),
            tie_rod_outer: v(w.tie_rod_outer),
            tie_rod_inner: v(w.tie_rod_inner),
        };
        let s = &f.rear_semi_trailing_arm;
        let rear_hardpoints = SemiTrailingHardpoints {
            wheel_centre: v(s.wheel_centre),
            pivot_inner: v(s.pivot_inner),
            pivot_outer: v(s.pivot_outer),
        };
        let t = &f.tyre;
        let radius = super::positive("car.toml", "tyre.rolling_radius_m", t.rolling_radius_m)?;
        let front_table = KcTable::double_wishbone(&front_hardpoints, radius, TRAVEL_GRID, RACK_GRID)?;
        let rear_table = KcTable::semi_trailing(&rear_hardpoints, radius, TRAVEL_GRID)?;
        let tyre = |c: f64| FialaParams {
            cornering_stiffness_n_per_rad: c,
            longitudinal_stiffness_n: t.longitudinal_stiffness_n,
            mu_max: t.mu_max,
            mu_min: t.mu_min,
            contact_width_m: t.contact_width_m,
            relaxation_length_x_m: t.relaxation_length_x_m,
            relaxation_length_y_m: t.relaxation_length_y_m,
        };
        let rack = super::positive(
            "car.toml",
            "steering.rack_travel_per_rev_m",
            f.steering.rack_travel_per_rev_m,
        )?;
        // Sign: which way the rack must move to steer left.
        let d = front_table.at(0.0, 1e-3).steer_rad - front_table.at(0.0, -1e-3).steer_rad;
        let rack_m_per_rad = d.signum() * rack / std::f64::consts::TAU;
        Ok(Self {
            chassis: f.chassis.clone(),
            suspension: f.suspension.clone(),
            steering: f.steering.clone(),
            tyre: f.tyre.clone(),
            front_hardpoints,
            rear_hardpoints,
            front_table,
            rear_table,
            front_tyre: tyre(t.front_cornering_stiffness_n_per_rad),
            rear_tyre: tyre(t.rear_cornering_stiffness_n_per_rad),
            rack_m_per_rad,
        })
    }

    pub fn paper() -> Result<Self, HandwheelError> {
        Self::from_file(&assets::parse("car.toml", CAR_TOML)?)
    }

    pub fn wheelbase_m(&self) -> f64 {
        self.chassis.lf_m + self.chassis.lr_m
    }

    /// Left and right road-wheel angles (rad) at zero travel for a steering-wheel angle.
    pub fn road_wheel_angles(&self, theta_sw: f64) -> (f64, f64) {
        let x = self.rack_m_per_rad * theta_sw;
        let left = self.front_table.at(0.0, x).steer_rad;
        // Mirror: the right corner at rack x is the left corner at -x, reflected.
        let right = -self.front_table.at(0.0, -x).steer_rad;
        (left, right)
    }

    /// Overall steering ratio at centre: steering-wheel angle over mean road-wheel angle.
    pub fn steering_ratio_at_centre(&self) -> f64 {
        let h = 1e-3;
        let (l, r) = self.road_wheel_angles(h);
        let (l0, r0) = self.road_wheel_angles(-h);
        2.0 * h / (0.5 * ((l - l0) + (r - r0)))
    }
}
