//! The high-fidelity car: linkage closure and known cases, the steering system, and the
//! physics checks of the car issue (straight running, steady circle, saturation, the
//! torque the driver feels).

use handwheel::math::Vec3;
use handwheel::model::car::chassis::{evaluate, straight_running, PSI, R, U, V, Y};
use handwheel::model::car::double_wishbone::WishboneHardpoints;
use handwheel::model::car::kc_table::front_corner;
use handwheel::model::car::vehicle_plant::VehiclePlant;
use handwheel::model::plant::Plant;
use handwheel::model::Model;

fn model() -> Model {
    Model::paper().expect("the embedded model data parse")
}

#[test]
fn linkages_close_to_machine_precision() {
    let m = model();
    let front = m.car.front_table.max_closure_residual_m();
    let rear = m.car.rear_table.max_closure_residual_m();
    println!("closure residual: front {front:e} m, rear {rear:e} m");
    assert!(front < 1e-9 && rear.abs() < 1e-9);
}

/// Equal, parallel arms make a parallelogram in front view: the upright translates and
/// the camber does not change over the whole travel.
#[test]
fn equal_parallel_arms_give_no_camber_change() {
    let hp = WishboneHardpoints {
        wheel_centre: Vec3::new(0.0, 0.70, 0.29),
        lower_pivot_front: Vec3::new(0.15, 0.30, 0.15),
        lower_pivot_rear: Vec3::new(-0.15, 0.30, 0.15),
        lower_ball_joint: Vec3::new(0.0, 0.65, 0.15),
        upper_pivot_front: Vec3::new(0.15, 0.30, 0.45),
        upper_pivot_rear: Vec3::new(-0.15, 0.30, 0.45),
        upper_ball_joint: Vec3::new(0.0, 0.65, 0.45),
        tie_rod_outer: Vec3::new(-0.11, 0.62, 0.30),
        tie_rod_inner: Vec3::new(-0.11, 0.27, 0.30),
    };
    for k in -8..=8 {
        let travel = 0.01 * k as f64;
        let c = front_corner(&hp, 0.29, travel, 0.0).unwrap();
        assert!(
            c.camber_rad.abs() < 1e-9,
            "camber {} at travel {travel}",
            c.camber_rad
        );
        // The parallel tie rod keeps the toe too.
        assert!(c.steer_rad.abs() < 1e-9, "toe {} at travel {travel}", c.steer_rad);
    }
    // The real SLA front gains negative camber in bump, the semi-trailing rear too.
    let m = model();
    assert!(m.car.front_table.at(0.05, 0.0).camber_rad < -0.01);
    assert!(m.car.rear_table.at(0.05, 0.0).camber_rad < -0.01);
}

#[test]
fn steering_ratio_and_ackermann_from_the_geometry() {
    let m = model();
    let ratio = m.car.steering_ratio_at_centre();
    println!("overall ratio at centre {ratio:.3} (Table 4: 10.5)");
    assert!((ratio - m.bicycle.steering_ratio).abs() / m.bicycle.steering_ratio < 0.01);
    // A left turn steers the inner (left) wheel more than the outer: Ackermann.
    let (left, right) = m.car.road_wheel_angles(90f64.to_radians());
    assert!(left > right && right > 0.0, "left {left}, right {right}");
    let (l2, r2) = m.car.road_wheel_angles(-90f64.to_radians());
    assert!(
        (l2 + right).abs() < 1e-12 && (r2 + left).abs() < 1e-12,
        "mirror symmetry"
    );
    // Kingpin geometry: inclination, caster, trail and scrub of a small car.
    let k = m.car.front_table.at(0.0, 0.0);
    let axis = Vec3::from(k.kingpin_axis);
    let kpi = (-axis.y).atan2(axis.z).to_degrees();
    let caster = (-axis.x).atan2(axis.z).to_degrees();
    let trail = k.kingpin_ground[0] - k.contact[0];
    let scrub = k.contact[1] - k.kingpin_ground[1];
    println!(
        "KPI {kpi:.1} deg, caster {caster:.1} deg, trail {:.1} mm, scrub {:.1} mm",
        trail * 1e3,
        scrub * 1e3
    );
    assert!((5.0..15.0).contains(&kpi) && (1.0..7.0).contains(&caster));
    assert!(trail > 0.0 && scrub > 0.0);
}

/// A symmetric car rolled either way, or turned either way, gives mirror-image loads.
#[test]
fn symmetric_car_gives_symmetric_responses() {
    let m = model();
    let g = m.arm.gravity_m_s2;
    let mut s = straight_running(&m.car, 10.0);
    s[handwheel::model::car::chassis::PHI] = 0.02;
    let a = evaluate(&m.car, &s, 0.3, 0.0, 10.0, g);
    s[handwheel::model::car::chassis::PHI] = -0.02;
    let b = evaluate(&m.car, &s, -0.3, 0.0, 10.0, g);
    for (i, j) in [(0, 1), (2, 3)] {
        assert!((a.corners[i].fz_n - b.corners[j].fz_n).abs() < 1e-9);
        assert!((a.corners[i].kinematics.steer_rad + b.corners[j].kinematics.steer_rad).abs() < 1e-12);
    }
    assert!((a.steer_torque_nm + b.steer_torque_nm).abs() < 1e-9);
}

fn drive(m: &Model, speed: f64, seconds: f64, theta: impl Fn(f64) -> f64) -> (VehiclePlant, Vec<f64>) {
    let mut car = VehiclePlant::new(&m.car, speed, m.arm.gravity_m_s2);
    let dt = m.control.timing.integration_step_s;
    let mut lateral = Vec::new();
    for k in 0..(seconds / dt).round() as usize {
        let t = k as f64 * dt;
        car.advance(dt, theta(t), theta(t + dt));
        lateral.push(car.evaluate(theta(t + dt), 0.0).lateral_acceleration_m_s2);
    }
    (car, lateral)
}

#[test]
fn straight_running_drifts_less_than_a_centimetre() {
    let m = model();
    let (car, _) = drive(&m, 10.0, 10.0, |_| 0.0);
    let s = car.state();
    println!(
        "after 10 s: y {:.2e} m, yaw {:.2e} rad, speed {:.4} m/s",
        s[Y], s[PSI], s[U]
    );
    assert!(s[Y].abs() < 0.01);
    assert!((s[U] - 10.0).abs() < 0.01, "speed control holds the set speed");
}

/// Steady circles at small wheel angles: `delta = L / R + K a_y` with the car's own
/// steering ratio gives an understeer gradient K that agrees with the one implied by the
/// bicycle identified from the same car.
#[test]
fn steady_circle_understeer_gradient_matches_the_identified_bicycle() {
    let m = model();
    let speed = 10.0;
    let mut points = Vec::new();
    for deg in [10.0f64, 20.0] {
        let theta = deg.to_radians();
        let (car, _) = drive(&m, speed, 12.0, move |t| theta * (t / 2.0).min(1.0));
        let s = car.state();
        let a_y = s[U] * s[R];
        let delta = theta / m.bicycle.steering_ratio;
        points.push((a_y, delta - m.car.wheelbase_m() * s[R] / s[U]));
        assert!(s[V].is_finite());
    }
    let k_car = (points[1].1 - points[0].1) / (points[1].0 - points[0].0);
    let id = handwheel::sim::identify::identify(&m, speed).unwrap();
    let bicycle = handwheel::model::BicycleParams {
        cf_n_per_rad: id.cf_n_per_rad,
        cr_n_per_rad: id.cr_n_per_rad,
        ..m.bicycle
    };
    let k_bicycle = bicycle.understeer_gradient_rad_per_m_s2();
    println!(
        "understeer gradient: car {:.3} deg/g, identified bicycle {:.3} deg/g",
        (k_car * 9.81).to_degrees(),
        (k_bicycle * 9.81).to_degrees()
    );
    assert!(k_car > 0.0, "the car understeers");
    assert!((k_car - k_bicycle).abs() < 0.25 * k_bicycle);
}

/// A slow ramp of the wheel to 360 deg at 15 m/s: the lateral acceleration levels off
/// near the tyres' friction. This car understeers strongly (Table 4's rear axle is much
/// stiffer than its front), so the front axle saturates first and the plateau sits below
/// mu_max g: its load transfer and the fall of friction toward mu_min in sliding.
#[test]
fn lateral_acceleration_saturates_near_mu_g() {
    let m = model();
    let seconds = 8.0;
    let (_, lateral) = drive(&m, 15.0, seconds, move |t| (t / seconds) * std::f64::consts::TAU);
    let peak = lateral.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    let half = lateral[lateral.len() / 2].abs();
    let mu_g = m.car.tyre.mu_max * m.arm.gravity_m_s2;
    println!(
        "lateral acceleration: {half:.2} m/s^2 at 180 deg, peak {peak:.2} m/s^2 = {:.2} mu_max g = {:.2} mu_min g",
        peak / mu_g,
        peak / (m.car.tyre.mu_min * m.arm.gravity_m_s2)
    );
    assert!(peak > 0.75 * mu_g && peak < 1.02 * mu_g);
    // Saturated: doubling the wheel angle from 180 to 360 deg adds under 20 % (not 100 %).
    assert!(peak < 1.2 * half);
}

#[test]
fn identification_is_close_to_table_4_and_predicts_the_lane_change() {
    let m = model();
    let id = handwheel::sim::identify::identify(&m, 10.0).unwrap();
    println!(
        "Cf {:.0} (Table 4 {:.0}), Cr {:.0} (Table 4 {:.0}) N/rad; lane change rms {:.3} m (Table 4's bicycle {:.3} m)",
        id.cf_n_per_rad, id.table4_cf_n_per_rad, id.cr_n_per_rad, id.table4_cr_n_per_rad,
        id.lane_change_rms_error_m, id.lane_change_rms_error_table4_m
    );
    assert!((id.cf_n_per_rad - id.table4_cf_n_per_rad).abs() < 0.15 * id.table4_cf_n_per_rad);
    assert!((id.cr_n_per_rad - id.table4_cr_n_per_rad).abs() < 0.15 * id.table4_cr_n_per_rad);
    assert!(id.lane_change_rms_error_m < 0.05);
}
