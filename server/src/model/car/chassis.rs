//! The car's equations of motion. States (body frame x forward, y left, z up; ISO 8855):
//!
//! `[X, Y, psi, u, v, r, phi, phidot, theta, thetadot, z, zdot, omega_1..4,
//!   tan(alpha)_1..4, kappa_1..4, speed-error integral]`, corners FL, FR, RL, RR.
//!
//! - planar: `m (udot - v r) = sum Fx - drag`, `m (vdot + u r) = sum Fy`,
//!   `Iz rdot = sum (x_i Fy_i - y_i Fx_i) + sum Mz_i`;
//! - roll (left side up positive) and pitch (nose down positive) of the sprung mass
//!   about the roll axis, heave: `Ixx phidd = m_s h' a_y + m_s g h' phi + sum y_i Fs_i`,
//!   `Iyy thetadd = -m_s h a_x - sum x_i Fs_i`, `m_s zdd = sum Fs_i`;
//! - suspension force at each corner from spring, damper and anti-roll bar on the
//!   corner's compression `c_i = -(z + y_i phi - x_i theta)`;
//! - vertical load `Fz_i = static + Fs_i + geometric transfer` (the axle's lateral force
//!   through its roll centre, `Fy_axle h_rc / track`): load transfer is physical;
//! - each wheel spins under drive torque, the tyre's Fx and rolling resistance; front
//!   drive, a PI on the speed error holds the set speed;
//! - slips lag with the tyre's relaxation lengths; steer angles come from the K&C table
//!   at each corner's travel and the rack's travel.

use super::kc_table::CornerKinematics;
use super::steering::{column_torque, front_corner, kingpin_moment, kingpin_rate, mirror};
use super::CarModel;
use crate::math::Vec3;

/// Number of states of the car (the module's list).
pub const N_STATE: usize = 25;
/// Index of X, the centre of gravity's position along the road (m).
pub const X: usize = 0;
/// Index of Y, the centre of gravity's lateral position on the road (m).
pub const Y: usize = 1;
/// Index of psi, the yaw angle (rad).
pub const PSI: usize = 2;
/// Index of u, the longitudinal velocity in the body frame (m/s).
pub const U: usize = 3;
/// Index of v, the lateral velocity in the body frame (m/s).
pub const V: usize = 4;
/// Index of r, the yaw rate (rad/s).
pub const R: usize = 5;
/// Index of phi, the sprung mass's roll angle, left side up positive (rad).
pub const PHI: usize = 6;
/// Index of phidot, the roll rate (rad/s).
pub const PHI_D: usize = 7;
/// Index of theta, the sprung mass's pitch angle, nose down positive (rad).
pub const PITCH: usize = 8;
/// Index of thetadot, the pitch rate (rad/s).
pub const PITCH_D: usize = 9;
/// Index of z, the sprung mass's heave, up positive (m).
pub const HEAVE: usize = 10;
/// Index of zdot, the heave rate (m/s).
pub const HEAVE_D: usize = 11;
/// Index of the first of the wheel spin rates omega_1..4, FL, FR, RL, RR (rad/s).
pub const OMEGA: usize = 12;
/// Index of the first of the lagged slips tan(alpha)_1..4, FL, FR, RL, RR (dimensionless).
pub const TAN_ALPHA: usize = 16;
/// Index of the first of the lagged longitudinal slips kappa_1..4, FL, FR, RL, RR
/// (dimensionless).
pub const KAPPA: usize = 20;
/// Index of the integral of the speed error, set speed minus u (m).
pub const SPEED_INTEGRAL: usize = 24;

/// The car's state, indexed by the constants above.
pub type CarState = [f64; N_STATE];

/// What one corner does at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Corner {
    /// The corner's K&C values at its travel and the rack's travel.
    pub kinematics: CornerKinematics,
    /// sin and cos of the steer angle.
    pub steer_sin: f64,
    /// Cosine of the steer angle.
    pub steer_cos: f64,
    /// Compression of the corner's suspension (m, bump positive).
    pub travel_m: f64,
    /// Vertical load (N): static load, suspension force and geometric transfer, not below
    /// zero.
    pub fz_n: f64,
    /// Tyre forces in the wheel frame and aligning moment.
    pub fx_n: f64,
    /// Lateral tyre force in the wheel frame (N).
    pub fy_n: f64,
    /// Aligning moment of the tyre (N m).
    pub mz_nm: f64,
    /// The same force in the body frame.
    pub body_force_n: [f64; 2],
}

/// Everything the equations give at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarEval {
    /// Time derivative of the state.
    pub derivative: CarState,
    /// What each corner does, FL, FR, RL, RR.
    pub corners: [Corner; 4],
    /// Torque on the steering wheel from tyres and column (N m).
    pub steer_torque_nm: f64,
    /// Lateral acceleration, the sum of the lateral tyre forces in the body frame over the
    /// mass (m/s^2).
    pub lateral_acceleration_m_s2: f64,
}

/// Corner positions (x, y) in the body frame, FL, FR, RL, RR.
pub fn corner_positions(car: &CarModel) -> [(f64, f64); 4] {
    let c = &car.chassis;
    let (tf, tr) = (0.5 * c.front_track_m, 0.5 * c.rear_track_m);
    [(c.lf_m, tf), (c.lf_m, -tf), (-c.lr_m, tr), (-c.lr_m, -tr)]
}

/// The sprung mass (kg).
pub fn sprung_mass(car: &CarModel) -> f64 {
    car.chassis.mass_kg - 4.0 * car.chassis.unsprung_mass_per_corner_kg
}

/// Static vertical loads FL, FR, RL, RR (N).
pub fn static_loads(car: &CarModel, g: f64) -> [f64; 4] {
    let c = &car.chassis;
    let l = c.lf_m + c.lr_m;
    let front = 0.5 * c.mass_kg * g * c.lr_m / l;
    let rear = 0.5 * c.mass_kg * g * c.lf_m / l;
    [front, front, rear, rear]
}

/// The state of the car driving straight at `speed` (m/s), at rest in roll, pitch, heave.
pub fn straight_running(car: &CarModel, speed_m_s: f64) -> CarState {
    let mut s = [0.0; N_STATE];
    s[U] = speed_m_s;
    for i in 0..4 {
        s[OMEGA + i] = speed_m_s / car.tyre.rolling_radius_m;
    }
    s
}

/// Compression of each corner (bump positive, m), its rate, and the suspension force
/// (spring, damper, anti-roll bar; N).
fn suspension(car: &CarModel, state: &CarState) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let ch = &car.chassis;
    let su = &car.suspension;
    let pos = corner_positions(car);
    let mut travel = [0.0; 4];
    let mut travel_rate = [0.0; 4];
    for i in 0..4 {
        let (x, y) = pos[i];
        travel[i] = -(state[HEAVE] + y * state[PHI] - x * state[PITCH]);
        travel_rate[i] = -(state[HEAVE_D] + y * state[PHI_D] - x * state[PITCH_D]);
    }
    let spring = [
        su.front_spring_n_per_m,
        su.front_spring_n_per_m,
        su.rear_spring_n_per_m,
        su.rear_spring_n_per_m,
    ];
    let damper = [
        su.front_damper_n_s_per_m,
        su.front_damper_n_s_per_m,
        su.rear_damper_n_s_per_m,
        su.rear_damper_n_s_per_m,
    ];
    let arb_f =
        su.front_antiroll_nm_per_rad / (ch.front_track_m * ch.front_track_m) * (travel[0] - travel[1]);
    let arb_r = su.rear_antiroll_nm_per_rad / (ch.rear_track_m * ch.rear_track_m) * (travel[2] - travel[3]);
    let arb = [arb_f, -arb_f, arb_r, -arb_r];
    let force: [f64; 4] =
        std::array::from_fn(|i| spring[i] * travel[i] + damper[i] * travel_rate[i] + arb[i]);
    (travel, travel_rate, force)
}

/// The two corners of one axle (0: front, 1: rear): kinematics from the K&C tables, loads
/// with the axle's geometric transfer (its lateral force through its roll centre, which
/// needs that force: two passes), tyre forces.
fn axle_corners(
    car: &CarModel,
    state: &CarState,
    axle: usize,
    travel: &[f64; 4],
    suspension: &[f64; 4],
    rack: f64,
    g: f64,
) -> [Corner; 2] {
    let ch = &car.chassis;
    let kc: [CornerKinematics; 2] = if axle == 0 {
        [
            front_corner(car, false, travel[0], rack),
            front_corner(car, true, travel[1], rack),
        ]
    } else {
        [
            car.rear_table.at(travel[2], 0.0),
            mirror(&car.rear_table.at(travel[3], 0.0)),
        ]
    };
    let statics = static_loads(car, g);
    let tyre = if axle == 0 {
        &car.front_tyre
    } else {
        &car.rear_tyre
    };
    let track = if axle == 0 {
        ch.front_track_m
    } else {
        ch.rear_track_m
    };
    let mut corners = [Corner::default(); 2];
    let steer = [kc[0].steer_rad.sin_cos(), kc[1].steer_rad.sin_cos()];
    let mut axle_fy = 0.0;
    for _pass in 0..2 {
        for k in 0..2 {
            let i = 2 * axle + k;
            let side = if i % 2 == 0 { -1.0 } else { 1.0 }; // a left force loads the right wheel
            let geometric = side * axle_fy * kc[k].roll_centre_height_m / track;
            let fz = (statics[i] + suspension[i] + geometric).max(0.0);
            let (sd, cd) = steer[k];
            let f = tyre.forces_at_tan(fz, state[KAPPA + i], state[TAN_ALPHA + i]);
            corners[k] = Corner {
                kinematics: kc[k],
                steer_sin: sd,
                steer_cos: cd,
                travel_m: travel[i],
                fz_n: fz,
                fx_n: f.fx_n,
                fy_n: f.fy_n,
                mz_nm: f.mz_nm,
                body_force_n: [f.fx_n * cd - f.fy_n * sd, f.fx_n * sd + f.fy_n * cd],
            };
        }
        axle_fy = corners[0].body_force_n[1] + corners[1].body_force_n[1];
    }
    corners
}

/// Torque on the steering wheel (N m): the front tyres' moments about the kingpins by
/// virtual work, plus the column's friction and damping.
fn steer_torque(car: &CarModel, front: &[Corner; 2], travel: &[f64; 4], rack: f64, theta_sw_dot: f64) -> f64 {
    let mut steer_torque_nm = column_torque(car, theta_sw_dot);
    for (i, c) in front.iter().enumerate() {
        let (sd, cd) = (c.steer_sin, c.steer_cos);
        let heading = Vec3::new(cd, sd, 0.0);
        let left = Vec3::new(-sd, cd, 0.0);
        let force = heading * c.fx_n + left * c.fy_n + Vec3::z() * c.fz_n;
        let moment = kingpin_moment(&c.kinematics, &force, c.mz_nm);
        steer_torque_nm += moment * kingpin_rate(car, i == 1, travel[i], rack);
    }
    steer_torque_nm
}

/// Only the torque on the steering wheel at `state` with the wheel at `theta_sw` turning at
/// `theta_sw_dot`: the front axle's part of [`evaluate`], the same numbers.
pub fn steer_torque_only(car: &CarModel, state: &CarState, theta_sw: f64, theta_sw_dot: f64, g: f64) -> f64 {
    let rack = car.rack_m_per_rad * theta_sw;
    let (travel, _, suspension) = suspension(car, state);
    let front = axle_corners(car, state, 0, &travel, &suspension, rack, g);
    steer_torque(car, &front, &travel, rack, theta_sw_dot)
}

/// The equations of motion at `state` with the steering wheel at `theta_sw` (rad) turning
/// at `theta_sw_dot`, the set speed `speed_set` and gravity `g`.
pub fn evaluate(
    car: &CarModel,
    state: &CarState,
    theta_sw: f64,
    theta_sw_dot: f64,
    speed_set: f64,
    g: f64,
) -> CarEval {
    let pos = corner_positions(car);
    let rack = car.rack_m_per_rad * theta_sw;
    let (travel, _, suspension) = suspension(car, state);
    let front = axle_corners(car, state, 0, &travel, &suspension, rack, g);
    let rear = axle_corners(car, state, 1, &travel, &suspension, rack, g);
    let corners = [front[0], front[1], rear[0], rear[1]];
    let mut d = [0.0; N_STATE];
    let (a_x, a_y) = planar_motion(car, state, &pos, &corners, &mut d);
    sprung_mass_motion(car, state, &pos, &corners, &suspension, (a_x, a_y), g, &mut d);
    wheels_and_slips(car, state, &pos, &corners, speed_set, &mut d);
    let steer_torque_nm = steer_torque(car, &front, &travel, rack, theta_sw_dot);
    CarEval {
        derivative: d,
        corners,
        steer_torque_nm,
        lateral_acceleration_m_s2: a_y,
    }
}

/// The planar motion (x, y, yaw, u, v, r) under the tyres' forces and the drag; returns
/// the body's accelerations `(a_x, a_y)` (m/s^2).
#[inline]
fn planar_motion(
    car: &CarModel,
    state: &CarState,
    pos: &[(f64, f64); 4],
    corners: &[Corner; 4],
    d: &mut CarState,
) -> (f64, f64) {
    let ch = &car.chassis;
    let (u, v, r) = (state[U], state[V], state[R]);
    let drag = 0.5 * ch.air_density_kg_m3 * ch.drag_area_m2 * u * u.abs();
    let (mut fx, mut fy, mut mz) = (0.0, 0.0, 0.0);
    for (i, c) in corners.iter().enumerate() {
        let (x, y) = pos[i];
        fx += c.body_force_n[0];
        fy += c.body_force_n[1];
        mz += x * c.body_force_n[1] - y * c.body_force_n[0] + c.mz_nm;
    }
    let a_x = (fx - drag) / ch.mass_kg;
    let a_y = fy / ch.mass_kg;
    d[U] = a_x + v * r;
    d[V] = a_y - u * r;
    d[R] = mz / ch.yaw_inertia_kg_m2;
    let (sp, cp) = state[PSI].sin_cos();
    d[X] = u * cp - v * sp;
    d[Y] = u * sp + v * cp;
    d[PSI] = r;
    (a_x, a_y)
}

/// Roll, pitch and heave of the sprung mass under the suspension's forces and the body's
/// accelerations `(a_x, a_y)`.
#[inline]
#[allow(clippy::too_many_arguments)] // the stage's inputs, each named as in evaluate
fn sprung_mass_motion(
    car: &CarModel,
    state: &CarState,
    pos: &[(f64, f64); 4],
    corners: &[Corner; 4],
    suspension: &[f64; 4],
    (a_x, a_y): (f64, f64),
    g: f64,
    d: &mut CarState,
) {
    let ch = &car.chassis;
    let m_s = sprung_mass(car);
    let l = ch.lf_m + ch.lr_m;
    let roll_axis_height = (corners[0].kinematics.roll_centre_height_m * ch.lr_m
        + corners[2].kinematics.roll_centre_height_m * ch.lf_m)
        / l;
    let h_roll = ch.cg_height_m - roll_axis_height;
    let roll_moment: f64 = (0..4).map(|i| pos[i].1 * suspension[i]).sum();
    let pitch_moment: f64 = (0..4).map(|i| pos[i].0 * suspension[i]).sum();
    d[PHI] = state[PHI_D];
    d[PHI_D] = (m_s * h_roll * a_y + m_s * g * h_roll * state[PHI] + roll_moment) / ch.roll_inertia_kg_m2;
    d[PITCH] = state[PITCH_D];
    d[PITCH_D] = (-m_s * ch.cg_height_m * a_x - pitch_moment) / ch.pitch_inertia_kg_m2;
    d[HEAVE] = state[HEAVE_D];
    d[HEAVE_D] = suspension.iter().sum::<f64>() / m_s;
}

/// The wheels' spin under the speed control's drive torque, and the tyres' relaxing
/// slips.
#[inline]
fn wheels_and_slips(
    car: &CarModel,
    state: &CarState,
    pos: &[(f64, f64); 4],
    corners: &[Corner; 4],
    speed_set: f64,
    d: &mut CarState,
) {
    let ch = &car.chassis;
    let (u, v, r) = (state[U], state[V], state[R]);
    let radius = car.tyre.rolling_radius_m;
    let tyres = [&car.front_tyre, &car.front_tyre, &car.rear_tyre, &car.rear_tyre];
    let error = speed_set - u;
    let drive = (ch.speed_kp_nm_per_m_s * error + ch.speed_ki_nm_per_m * state[SPEED_INTEGRAL])
        .clamp(-ch.drive_torque_limit_nm, ch.drive_torque_limit_nm);
    d[SPEED_INTEGRAL] = error;
    for (i, c) in corners.iter().enumerate() {
        let (x, y) = pos[i];
        let (sd, cd) = (c.steer_sin, c.steer_cos);
        let (vcx, vcy) = (u - r * y, v + r * x);
        let vx = cd * vcx + sd * vcy;
        let vy = -sd * vcx + cd * vcy;
        let omega = state[OMEGA + i];
        let v_sx = vx - omega * radius;
        let tyre = tyres[i];
        d[TAN_ALPHA + i] = (vy - vx.abs() * state[TAN_ALPHA + i]) / tyre.relaxation_length_y_m;
        d[KAPPA + i] = (-v_sx - vx.abs() * state[KAPPA + i]) / tyre.relaxation_length_x_m;
        let torque = if i < 2 { 0.5 * drive } else { 0.0 };
        let resistance = car.tyre.rolling_resistance * c.fz_n * radius * (omega / 0.5).tanh();
        d[OMEGA + i] = (torque - c.fx_n * radius - resistance) / car.tyre.spin_inertia_kg_m2;
    }
}
