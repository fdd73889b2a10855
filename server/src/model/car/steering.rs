//! Rack-and-pinion steering through the linkage (paper Sec. 2.2). The steering wheel
//! turns the pinion; the rack moves `rack_m_per_rad` per radian; each front upright turns
//! about its kingpin axis as the tie rod and the K&C table say. The torque the car puts
//! on the steering wheel follows by virtual work from the moments of the tyre's ground
//! forces about the kingpin axes (trail, scrub, caster and inclination from the
//! geometry), plus the column's friction and damping:
//!
//! `T_sw = sum_front M_kingpin,i dgamma_i/dtheta_sw - T_c tanh(thetadot / w_s) - c thetadot`.

use super::kc_table::CornerKinematics;
use super::CarModel;
use crate::math::Vec3;

/// Moment (N m) of the ground's force `force` (corner frame: x forward, y left, z up)
/// and aligning moment `mz_nm` on the wheel, about the kingpin axis of `kc`.
pub fn kingpin_moment(kc: &CornerKinematics, force: &Vec3, mz_nm: f64) -> f64 {
    let k = Vec3::from(kc.kingpin_axis);
    let arm = Vec3::from(kc.contact) - Vec3::from(kc.kingpin_ground);
    k.dot(&arm.cross(force)) + k.z * mz_nm
}

/// The column's friction and viscous torque on the steering wheel (N m).
pub fn column_torque(car: &CarModel, theta_dot: f64) -> f64 {
    let s = &car.steering;
    -s.column_coulomb_friction_nm * (theta_dot / s.column_friction_smoothing_rad_s).tanh()
        - s.column_viscous_nm_s_per_rad * theta_dot
}

/// The left corner's kinematics at travel `travel_m` and rack `rack_m`; the right corner
/// is the mirror image of the left at `-rack_m`.
pub fn front_corner(car: &CarModel, right: bool, travel_m: f64, rack_m: f64) -> CornerKinematics {
    if !right {
        return car.front_table.at(travel_m, rack_m);
    }
    mirror(&car.front_table.at(travel_m, -rack_m))
}

/// The mirror image (y -> -y) of a corner: angles about vertical and longitudinal axes
/// change sign; a right-handed rotation about the kingpin becomes a left-handed one.
pub fn mirror(kc: &CornerKinematics) -> CornerKinematics {
    let m = |a: [f64; 3]| [a[0], -a[1], a[2]];
    CornerKinematics {
        steer_rad: -kc.steer_rad,
        camber_rad: kc.camber_rad,
        contact_y_m: -kc.contact_y_m,
        contact: m(kc.contact),
        kingpin_axis: m(kc.kingpin_axis),
        kingpin_ground: m(kc.kingpin_ground),
        kingpin_rotation_rad: -kc.kingpin_rotation_rad,
        roll_centre_height_m: kc.roll_centre_height_m,
        closure_residual_m: kc.closure_residual_m,
    }
}

/// d(kingpin rotation)/d(steering-wheel angle) of a front corner (rad/rad).
pub fn kingpin_rate(car: &CarModel, right: bool, travel_m: f64, rack_m: f64) -> f64 {
    let h = 2e-4;
    // The right corner is the left one's mirror at -rack, its rotation negated.
    let rotation = |rack: f64| {
        if right {
            -car.front_table.kingpin_rotation_at(travel_m, -rack)
        } else {
            car.front_table.kingpin_rotation_at(travel_m, rack)
        }
    };
    let up = rotation(rack_m + h);
    let down = rotation(rack_m - h);
    (up - down) / (2.0 * h) * car.rack_m_per_rad
}
