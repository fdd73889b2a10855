//! Arm kinematics: closed-form inverse kinematics lands the wrist on the grip point, the
//! physiological branch is taken, and the Jacobians match central differences.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix notation of the checks

use handwheel::model::closed_chain::ChainKinematics;
use handwheel::model::kinematics::{inverse_kinematics, ArmFrames};
use handwheel::model::Model;

fn model() -> Model {
    Model::paper().expect("the embedded model data parse")
}

/// Grips whose whole +-90 deg range of wheel angle the arm reaches.
const GRIPS_DEG: [f64; 4] = [45.0, 60.0, 75.0, 90.0];

#[test]
fn wrist_lands_on_the_grip_point_over_plus_minus_90_deg() {
    let m = model();
    let mut worst: f64 = 0.0;
    for grip in GRIPS_DEG {
        for k in -180..=180 {
            let theta = (k as f64 * 0.5).to_radians();
            let p = m.wheel.grip_point(grip.to_radians(), theta).position;
            let q =
                inverse_kinematics(&m.arm, p).unwrap_or_else(|e| panic!("grip {grip}, theta {theta}: {e}"));
            let frames = ArmFrames::new(&m.arm, q);
            worst = worst.max((frames.wrist - p).norm());
            // Physiological branch: the elbow flexed, below the shoulder-wrist line.
            assert!(q[2] > 0.0 && q[2] < std::f64::consts::PI, "elbow {q:?}");
            let line = p.normalize();
            let off_line = frames.elbow - line * frames.elbow.dot(&line);
            assert!(
                off_line.z < 0.0,
                "elbow below the shoulder-wrist line at grip {grip}, theta {theta}"
            );
        }
    }
    assert!(worst < 1e-9, "worst wrist miss {worst:e} m");
}

#[test]
fn unreachable_points_are_reported_not_nan() {
    let m = model();
    let reach = m.arm.upper_length_m() + m.arm.forearm_length_m();
    let far = handwheel::math::Vec3::new(reach * 1.01, 0.0, 0.0);
    assert!(inverse_kinematics(&m.arm, far).is_err());
    let near = handwheel::math::Vec3::new(1e-3, 0.0, 0.0);
    assert!(inverse_kinematics(&m.arm, near).is_err());
}

#[test]
fn wrist_jacobian_matches_central_differences() {
    let m = model();
    let h = 1e-6;
    for q in [[0.1, 0.3, 1.4], [-0.3, 0.9, 0.6], [0.5, -0.2, 2.0]] {
        let jac = ArmFrames::new(&m.arm, q).wrist_jacobian();
        for j in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let fd = (ArmFrames::new(&m.arm, qp).wrist - ArmFrames::new(&m.arm, qm).wrist) / (2.0 * h);
            let err = (fd - jac.column(j)).norm();
            assert!(err < 1e-8, "column {j} at {q:?}: error {err:e}");
        }
    }
}

#[test]
fn joint_rates_and_accelerations_match_differences_of_the_inverse_kinematics() {
    let m = model();
    let grip = 90f64.to_radians();
    let h = 1e-4;
    let q_of = |theta: f64| ChainKinematics::new(&m, grip, theta, 0.0).unwrap().frames.q;
    for theta_deg in [-40.0, -10.0, 0.0, 25.0, 40.0] {
        let theta = f64::to_radians(theta_deg);
        let state = handwheel::model::closed_chain::ChainState::new(&m, grip, theta, 0.7).unwrap();
        let (qp, q0, qm) = (q_of(theta + h), q_of(theta), q_of(theta - h));
        for j in 0..3 {
            let g_fd = (qp[j] - qm[j]) / (2.0 * h);
            let h_fd = (qp[j] - 2.0 * q0[j] + qm[j]) / (h * h);
            assert!(
                (state.g[j] - g_fd).abs() < 1e-7,
                "dq/dtheta[{j}] at {theta_deg}: {} vs {g_fd}",
                state.g[j]
            );
            assert!(
                (state.h[j] - h_fd).abs() < 1e-4,
                "d2q/dtheta2[{j}] at {theta_deg}: {} vs {h_fd}",
                state.h[j]
            );
            assert!((state.qd[j] - 0.7 * state.g[j]).abs() < 1e-15);
        }
    }
}
