//! Dynamics of arm + hand + wheel: the mass matrix is the kinetic energy's, an unforced,
//! undamped closed chain conserves energy, and inverse then forward dynamics round-trips.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix notation of the checks

use handwheel::math::Vec3;
use handwheel::model::arm_dynamics::{kinetic_energy, mass_matrix};
use handwheel::model::closed_chain::ChainState;
use handwheel::model::kinematics::ArmFrames;
use handwheel::model::Model;
use handwheel::numerics::rk4;

fn model() -> Model {
    Model::paper().expect("the embedded model data parse")
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_gives_the_kinetic_energy() {
    let m = model();
    for q in [[0.02, 0.3, 1.43], [0.4, -0.2, 0.7], [-0.3, 1.0, 2.0]] {
        let frames = ArmFrames::new(&m.arm, q);
        let mm = mass_matrix(&m.arm, &frames);
        assert!((mm - mm.transpose()).abs().max() < 1e-14);
        assert!(mm.symmetric_eigenvalues().min() > 0.0);
        let qd = [0.7, -1.3, 2.1];
        let v = Vec3::from(qd);
        let ke = kinetic_energy(&m.arm, &frames, &qd);
        assert!(
            (0.5 * v.dot(&(mm * v)) - ke).abs() < 1e-14,
            "{} vs {ke}",
            0.5 * v.dot(&(mm * v))
        );
    }
}

/// The unforced (no muscles, no car) and undamped chain swinging in gravity around its
/// equilibrium: energy drift relative to the energy exchanged stays below 1e-6 over 10 s
/// of RK4 at the simulation's own step.
#[test]
fn unforced_undamped_chain_conserves_energy() {
    let m = model();
    let grip = m.wheel.grip_rad;
    let bias = |theta: f64| ChainState::new(&m, grip, theta, 0.0).unwrap().bias_nm;
    // Equilibrium: gravity's torque about the wheel axis vanishes (bisection).
    let (mut lo, mut hi) = (-80f64.to_radians(), 40f64.to_radians());
    assert!(bias(lo) * bias(hi) < 0.0, "an equilibrium inside the range");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if bias(mid) * bias(lo) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta_eq = 0.5 * (lo + hi);
    let h = m.control.timing.integration_step_s;
    let zero = [0.0; 3];
    let accel = |_: f64, th: f64, thd: f64| -> Result<f64, String> {
        let s = ChainState::new(&m, grip, th, thd).map_err(|e| e.to_string())?;
        Ok(s.theta_ddot(&zero, 0.0))
    };
    let (mut theta, mut theta_dot) = (theta_eq + 25f64.to_radians(), 0.0);
    let e0 = ChainState::new(&m, grip, theta, theta_dot).unwrap().energy(&m);
    let (mut max_drift, mut max_ke, mut min_theta, mut max_theta) = (0.0_f64, 0.0_f64, theta, theta);
    let steps = (10.0 / h).round() as usize;
    for _ in 0..steps {
        [theta, theta_dot] = rk4(&[theta, theta_dot], h, |t, y| {
            Ok::<_, String>([y[1], accel(t, y[0], y[1])?])
        })
        .unwrap();
        let s = ChainState::new(&m, grip, theta, theta_dot).unwrap();
        max_drift = max_drift.max((s.energy(&m) - e0).abs());
        max_ke = max_ke.max(0.5 * s.m_eff * theta_dot * theta_dot);
        min_theta = min_theta.min(theta);
        max_theta = max_theta.max(theta);
    }
    // It really swings, through the equilibrium and back.
    assert!(min_theta < theta_eq - 20f64.to_radians() && max_theta > theta_eq + 20f64.to_radians());
    println!(
        "equilibrium {:.2} deg, max kinetic energy {max_ke:.4} J, max drift {max_drift:.3e} J",
        theta_eq.to_degrees()
    );
    assert!(
        max_drift / max_ke < 1e-6,
        "relative drift {:e}",
        max_drift / max_ke
    );
}

/// Kinetic energy from the reduced model equals the bodies' (the closed chain's
/// effective inertia is consistent with the joint-space mass matrix and the wheel).
#[test]
fn effective_inertia_gives_the_bodies_kinetic_energy() {
    let m = model();
    let s = ChainState::new(&m, m.wheel.grip_rad, 0.2, 1.5).unwrap();
    let bodies =
        kinetic_energy(&m.arm, &s.frames, &s.qd) + 0.5 * m.wheel.inertia_with_hand_kg_m2() * 1.5 * 1.5;
    assert!((0.5 * s.m_eff * 1.5 * 1.5 - bodies).abs() < 1e-14);
}

#[test]
fn inverse_then_forward_dynamics_round_trips() {
    let m = model();
    for (theta, theta_dot, tau, t_ext) in [
        (0.0, 0.0, [0.5, 3.0, 1.4], 0.0),
        (0.4, -1.2, [-2.0, 5.0, -1.0], 2.5),
        (-0.6, 2.0, [4.0, -3.0, 6.0], -4.0),
    ] {
        let s = ChainState::new(&m, m.wheel.grip_rad, theta, theta_dot).unwrap();
        // Forward: the torques give an acceleration and a wrist force.
        let thdd = s.theta_ddot(&tau, t_ext);
        let f = s.wrist_force(&tau, thdd);
        // The wheel's own equation holds with that force.
        assert!(s.wheel_residual_nm(&m, thdd, &f, t_ext).abs() < 1e-12);
        // Inverse: that motion with that wrist force needs exactly the torques.
        let back = s.joint_torques(thdd, &f);
        for j in 0..3 {
            assert!((back[j] - tau[j]).abs() < 1e-12, "{back:?} vs {tau:?}");
        }
        // And the arm's Newton-Euler inverse dynamics agrees with the reduced model.
        let qdd: [f64; 3] = s.qdd(thdd).into();
        let direct =
            handwheel::model::arm_dynamics::inverse_dynamics(&m.arm, &s.frames, &s.qd, &qdd, &f, true);
        for j in 0..3 {
            assert!((direct[j] - tau[j]).abs() < 1e-12);
        }
    }
}
