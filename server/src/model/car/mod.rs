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
pub(crate) mod semi_trailing_arm;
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

/// The text of assets/model/car.toml, embedded at compile time.
pub const CAR_TOML: &str = include_str!("../../../../assets/model/car.toml");

/// The `[chassis]` table of car.toml: mass properties, dimensions, drag and speed control.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChassisFile {
    /// Total vehicle mass (kg), Table 4.
    pub mass_kg: f64,
    /// Yaw moment of inertia about the centre of gravity (kg m^2), Table 4.
    pub yaw_inertia_kg_m2: f64,
    /// Distance from the centre of gravity to the front axle (m), Table 4.
    pub lf_m: f64,
    /// Distance from the centre of gravity to the rear axle (m), Table 4.
    pub lr_m: f64,
    /// Height of the centre of gravity above the ground (m).
    pub cg_height_m: f64,
    /// Unsprung mass of each corner: wheel, tyre, brake, upright, half the links (kg).
    pub unsprung_mass_per_corner_kg: f64,
    /// Roll moment of inertia of the sprung mass about its centre of gravity (kg m^2).
    pub roll_inertia_kg_m2: f64,
    /// Pitch moment of inertia of the sprung mass about its centre of gravity (kg m^2).
    pub pitch_inertia_kg_m2: f64,
    /// Front track width (m).
    pub front_track_m: f64,
    /// Rear track width (m).
    pub rear_track_m: f64,
    /// Drag coefficient times frontal area, Cd A (m^2).
    pub drag_area_m2: f64,
    /// Air density (kg/m^3).
    pub air_density_kg_m3: f64,
    /// Speed controller's proportional gain: drive torque per speed error (N m per m/s).
    pub speed_kp_nm_per_m_s: f64,
    /// Speed controller's integral gain: drive torque per integrated speed error (N m per m).
    pub speed_ki_nm_per_m: f64,
    /// Largest drive torque at the front axle, both wheels together (N m).
    pub drive_torque_limit_nm: f64,
}

/// The `[suspension]` table of car.toml: springs, dampers and anti-roll bars, as rates at
/// the wheel.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionFile {
    /// Front spring rate at the wheel (N/m).
    pub front_spring_n_per_m: f64,
    /// Rear spring rate at the wheel (N/m).
    pub rear_spring_n_per_m: f64,
    /// Front damping coefficient at the wheel (N s/m).
    pub front_damper_n_s_per_m: f64,
    /// Rear damping coefficient at the wheel (N s/m).
    pub rear_damper_n_s_per_m: f64,
    /// Front anti-roll bar stiffness per radian of axle roll (N m/rad).
    pub front_antiroll_nm_per_rad: f64,
    /// Rear anti-roll bar stiffness per radian of axle roll (N m/rad).
    pub rear_antiroll_nm_per_rad: f64,
}

/// The `[front_double_wishbone]` table of car.toml: hardpoints of the left front corner
/// (m), axle frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WishboneFile {
    /// Wheel centre (m).
    pub wheel_centre: [f64; 3],
    /// Front inner pivot of the lower arm on the body (m).
    pub lower_pivot_front: [f64; 3],
    /// Rear inner pivot of the lower arm on the body (m).
    pub lower_pivot_rear: [f64; 3],
    /// Lower ball joint, lower arm to upright (m).
    pub lower_ball_joint: [f64; 3],
    /// Front inner pivot of the upper arm on the body (m).
    pub upper_pivot_front: [f64; 3],
    /// Rear inner pivot of the upper arm on the body (m).
    pub upper_pivot_rear: [f64; 3],
    /// Upper ball joint, upper arm to upright (m).
    pub upper_ball_joint: [f64; 3],
    /// Outer tie-rod joint on the steering arm (m).
    pub tie_rod_outer: [f64; 3],
    /// Inner tie-rod joint on the rack, at rack travel zero (m).
    pub tie_rod_inner: [f64; 3],
}

/// The `[rear_semi_trailing_arm]` table of car.toml: hardpoints of the left rear corner
/// (m), axle frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SemiTrailingFile {
    /// Wheel centre (m).
    pub wheel_centre: [f64; 3],
    /// Inner pivot of the trailing arm on the body (m).
    pub pivot_inner: [f64; 3],
    /// Outer pivot of the trailing arm on the body (m); with the inner one it sets the
    /// pivot axis.
    pub pivot_outer: [f64; 3],
}

/// The `[steering]` table of car.toml: the rack's ratio and the column's inertia and
/// friction.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringFile {
    /// Rack travel per turn of the pinion, the c-factor (m per revolution).
    pub rack_travel_per_rev_m: f64,
    /// Inertia of column, intermediate shaft, pinion and rack, reflected to the steering
    /// wheel (kg m^2).
    pub column_inertia_kg_m2: f64,
    /// Coulomb friction torque of the column at the steering wheel (N m).
    pub column_coulomb_friction_nm: f64,
    /// Wheel rate over which the Coulomb friction is smoothed by a tanh (rad/s).
    pub column_friction_smoothing_rad_s: f64,
    /// Viscous damping of the column at the steering wheel (N m s/rad).
    pub column_viscous_nm_s_per_rad: f64,
}

/// The `[tyre]` table of car.toml: Fiala parameters per tyre, the same front and rear but
/// for the cornering stiffness.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreFile {
    /// Rolling radius of the tyre (m).
    pub rolling_radius_m: f64,
    /// Spin inertia of one wheel about its axle (kg m^2).
    pub spin_inertia_kg_m2: f64,
    /// Cornering stiffness of one front tyre (N/rad).
    pub front_cornering_stiffness_n_per_rad: f64,
    /// Cornering stiffness of one rear tyre (N/rad).
    pub rear_cornering_stiffness_n_per_rad: f64,
    /// Longitudinal slip stiffness of one tyre (N per unit slip).
    pub longitudinal_stiffness_n: f64,
    /// Friction coefficient at zero combined slip (dimensionless).
    pub mu_max: f64,
    /// Friction coefficient at full combined slip (dimensionless).
    pub mu_min: f64,
    /// Contact width w of Adams' aligning-moment formula (m); the pneumatic trail at small
    /// slip is w/3.
    pub contact_width_m: f64,
    /// Longitudinal relaxation length (m).
    pub relaxation_length_x_m: f64,
    /// Lateral relaxation length (m).
    pub relaxation_length_y_m: f64,
    /// Rolling-resistance coefficient: resisting torque over wheel load times rolling
    /// radius (dimensionless).
    pub rolling_resistance: f64,
}

/// The whole of car.toml.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarFile {
    /// The `[chassis]` table.
    pub chassis: ChassisFile,
    /// The `[suspension]` table.
    pub suspension: SuspensionFile,
    /// The `[front_double_wishbone]` table.
    pub front_double_wishbone: WishboneFile,
    /// The `[rear_semi_trailing_arm]` table.
    pub rear_semi_trailing_arm: SemiTrailingFile,
    /// The `[steering]` table.
    pub steering: SteeringFile,
    /// The `[tyre]` table.
    pub tyre: TyreFile,
}

/// The car with its linkages solved into tables.
#[derive(Debug, Clone)]
pub struct CarModel {
    /// Mass properties, dimensions, drag and speed control, as in car.toml.
    pub chassis: ChassisFile,
    /// Springs, dampers and anti-roll bars at the wheel, as in car.toml.
    pub suspension: SuspensionFile,
    /// Rack ratio and column, as in car.toml.
    pub steering: SteeringFile,
    /// Tyre data as in car.toml, from which `front_tyre` and `rear_tyre` are built.
    pub tyre: TyreFile,
    /// Hardpoints of the left front double wishbone, axle frame (m).
    pub front_hardpoints: WishboneHardpoints,
    /// Hardpoints of the left rear semi-trailing arm, axle frame (m).
    pub rear_hardpoints: SemiTrailingHardpoints,
    /// K&C table of the left front corner over wheel travel and rack travel.
    pub front_table: KcTable,
    /// K&C table of the left rear corner over wheel travel.
    pub rear_table: KcTable,
    /// Fiala parameters of each front tyre.
    pub front_tyre: FialaParams,
    /// Fiala parameters of each rear tyre.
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
/// Rack-travel grid of the front K&C table (m).
pub const RACK_GRID: Grid = Grid {
    min: -0.04,
    step: 0.002,
    count: 41,
};

impl CarModel {
    /// The car of `f`: linkages solved into K&C tables, tyres built, the rack's sign found.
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

    /// The car of the embedded car.toml.
    pub fn paper() -> Result<Self, HandwheelError> {
        Self::from_file(&assets::parse("car.toml", CAR_TOML)?)
    }

    /// Wheelbase, lf + lr (m).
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
