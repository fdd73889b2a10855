//! Torque sharing (Eq. 3-5) and force sharing (Eq. 6-8): optimality (KKT), constraint
//! satisfaction, reserves when infeasible, never NaN.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix notation of the checks

use handwheel::control::{Criterion, ForceSharing, ForceSharingConfig, TorqueSharing, TorqueSharingConfig};
use handwheel::model::closed_chain::ChainState;
use handwheel::model::kinematics::ArmFrames;
use handwheel::model::muscle_geometry::{MuscleGeometry, MAX_MUSCLES, PAPER_MUSCLES};
use handwheel::model::Model;

fn model() -> Model {
    Model::paper().expect("the embedded model data parse")
}

mod common;
use common::Lcg;

fn force_sharing(m: &Model) -> ForceSharing {
    ForceSharing::new(ForceSharingConfig::from_model(m))
}

/// KKT of the scaled problem `min 1/2 |[a; rho]|^2, E [a; rho] = T, 0 <= a <= 1`.
/// Residuals are relative to the size of the terms: when reserves work, the multipliers
/// grow as 1/optimal_torque^2; the interior-point solution puts activations and scaled
/// multipliers on their bounds to 1e-5. With reserves working, the multipliers are those
/// of the second (refining) solve, in which the muscles are optimal for `T - tau_res`.
fn assert_kkt(m: &Model, g: &MuscleGeometry, tau: &[f64; 3], share: &handwheel::control::ForceShare) {
    let reserves_idle = share.reserve_nm.iter().all(|r| r.abs() < 1e-6);
    let fmax = m.muscles.fmax();
    let r_opt = m.control.force_sharing.reserve_optimal_torque_nm;
    let z = share.equality_multipliers;
    for i in 0..PAPER_MUSCLES {
        let a = share.forces_n[i] / fmax[i];
        let (lo, hi) = (share.lower_multipliers[i], share.upper_multipliers[i]);
        let grad: f64 = (0..3).map(|j| g.moment_arms[j][i] * fmax[i] * z[j]).sum();
        // Relative to the size of the terms (the multipliers grow as 1/optimal_torque^2 when reserves work).
        let scale = 1.0 + grad.abs() + lo.abs() + hi.abs();
        assert!(
            (a + grad - lo + hi).abs() < 1e-6 * scale,
            "stationarity, muscle {i}: {}",
            a + grad - lo + hi
        );
        assert!(lo >= -1e-9 * scale && hi >= -1e-9 * scale, "dual feasibility");
        // Complementarity, scaled: a muscle is on its bound or that bound's multiplier vanishes.
        let tol = 1e-5;
        assert!(
            a.min(lo / scale) < tol && (1.0 - a).min(hi / scale) < tol,
            "complementarity: a {a}, lo {lo}, hi {hi}"
        );
        assert!((-1e-9..=1.0 + 1e-9).contains(&a));
    }
    for j in 0..3 {
        if reserves_idle {
            let rho = share.reserve_nm[j] / r_opt;
            assert!((rho + r_opt * z[j]).abs() < 1e-6, "stationarity, reserve {j}");
        } // else: the reserves are the least shortfall, checked by the caller

        let muscle: f64 = (0..PAPER_MUSCLES)
            .map(|i| g.moment_arms[j][i] * share.forces_n[i])
            .sum();
        let residual = muscle + share.reserve_nm[j] - tau[j];
        let tau_scale = tau.iter().fold(1.0_f64, |m, t| m.max(t.abs()));
        let tol = if reserves_idle { 1e-6 } else { 1e-6 * tau_scale };
        assert!(
            residual.abs() < tol,
            "R f + reserve = T: residual {residual:e} at joint {j}"
        );
    }
}

#[test]
fn feasible_torques_are_met_by_muscles_alone() {
    let m = model();
    let mut fs = force_sharing(&m);
    let mut rng = Lcg(7);
    let fmax = m.muscles.fmax();
    for wrap in [false, true] {
        for q in [[0.02, 0.3, 1.43], [0.17, 0.17, 1.14], [0.13, 0.6, 1.46]] {
            let g = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, q), wrap);
            for _ in 0..20 {
                let f_true: [f64; MAX_MUSCLES] = std::array::from_fn(|i| {
                    if i < PAPER_MUSCLES {
                        (0.05 + 0.5 * rng.next()) * fmax[i]
                    } else {
                        0.0
                    }
                });
                let tau = g.joint_torques(&f_true);
                let share = fs.solve(&g, &tau).unwrap();
                assert_kkt(&m, &g, &tau, &share);
                let achieved = g.joint_torques(&share.forces_n);
                for j in 0..3 {
                    assert!(
                        (achieved[j] - tau[j]).abs() < 1e-6,
                        "R f = T to 1e-6 N m: {} vs {}",
                        achieved[j],
                        tau[j]
                    );
                    assert!(share.reserve_nm[j].abs() < 1e-6);
                }
                // Optimal: no more costly than the forces that generated T.
                let cost = |f: &[f64; MAX_MUSCLES]| {
                    (0..PAPER_MUSCLES).map(|i| (f[i] / fmax[i]).powi(2)).sum::<f64>()
                };
                assert!(cost(&share.forces_n) <= cost(&f_true) + 1e-9);
            }
        }
    }
}

#[test]
fn infeasible_torques_use_reserves_and_stay_finite() {
    let m = model();
    let mut fs = force_sharing(&m);
    let g = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, [0.02, 0.3, 1.43]), false);
    let fmax = m.muscles.fmax();
    for tau in [[0.0, 60.0, 0.0], [-30.0, 0.0, -20.0], [50.0, -50.0, 50.0]] {
        let share = fs.solve(&g, &tau).unwrap();
        assert!(share
            .forces_n
            .iter()
            .chain(&share.reserve_nm)
            .all(|v| v.is_finite()));
        assert!(
            share.reserve_nm.iter().any(|r| r.abs() > 1.0),
            "reserves carry the shortfall: {:?}",
            share.reserve_nm
        );
        assert!((0..PAPER_MUSCLES).all(|i| share.forces_n[i] >= 0.0 && share.forces_n[i] <= fmax[i]));
        assert_kkt(&m, &g, &tau, &share);
        // The reserves are the least shortfall: an independent QP that minimises only
        // |tau_res|^2 over every admissible muscle force gives the same reserves.
        let least_all = common::least_shortfall(
            &g.moment_arms,
            PAPER_MUSCLES,
            &[0.0; PAPER_MUSCLES],
            &fmax[..PAPER_MUSCLES],
            &tau,
        );
        for j in 0..3 {
            let least = least_all[j];
            // They differ by optimal_torque^2 times the muscles' marginal cost (~1e-6 x 50 here).
            assert!(
                (share.reserve_nm[j] - least).abs() < 1e-4 + 1e-5 * least.abs(),
                "reserve {j}: {} vs least {least}",
                share.reserve_nm[j]
            );
        }
    }
}

fn torque_sharing(m: &Model, criterion: Criterion) -> TorqueSharing {
    let ts = &m.control.torque_sharing;
    TorqueSharing::new(TorqueSharingConfig::from_model(m, criterion, ts.w1, ts.w2))
}

/// Eq. 3 evaluated directly through the forward dynamics, independent of the QP's matrices.
fn objective(
    m: &Model,
    s: &ChainState,
    criterion: Criterion,
    tau: &[f64; 3],
    theta_des: f64,
    rate: f64,
) -> f64 {
    let ts = &m.control.torque_sharing;
    let sw = &m.control.steering_internal_model;
    let h = ts.prediction_horizon_s;
    let t_ext = -(sw.k_sw_nm_per_rad * s.theta + sw.c_sw_nm_s_per_rad * s.theta_dot);
    let thdd = s.theta_ddot(tau, t_ext);
    let e = s.theta + h * s.theta_dot + 0.5 * h * h * thdd - (theta_des + h * rate);
    let effort = match criterion {
        Criterion::Reaction => s.wrist_force(tau, thdd).norm_squared() / ts.reaction_unit_n.powi(2),
        Criterion::Torque => tau.iter().map(|t| t * t).sum::<f64>() / ts.torque_unit_nm.powi(2),
    };
    ts.w1 * (e / ts.tracking_unit_rad).powi(2) + ts.w2 * effort
}

#[test]
fn torque_sharing_minimises_eq_3() {
    let m = model();
    for criterion in [Criterion::Reaction, Criterion::Torque] {
        let mut ts = torque_sharing(&m, criterion);
        for (theta, theta_dot, theta_des, rate) in [
            (0.0, 0.0, 0.05, 0.3),
            (0.3, 0.5, 0.25, -0.2),
            (-0.4, -1.0, -0.5, 0.0),
        ] {
            let s = ChainState::new(&m, m.wheel.grip_rad, theta, theta_dot).unwrap();
            let plan = ts.solve(&s, theta_des, rate).unwrap();
            let j0 = objective(&m, &s, criterion, &plan.tau_nm, theta_des, rate);
            // No limit is active here, so the gradient vanishes and every nearby point is worse.
            for j in 0..3 {
                for d in [1e-3, -1e-3] {
                    let mut t = plan.tau_nm;
                    t[j] += d;
                    assert!(
                        objective(&m, &s, criterion, &t, theta_des, rate) > j0,
                        "{criterion:?}: not a minimum along {j}"
                    );
                }
                let h = 1e-4;
                let (mut tp, mut tm) = (plan.tau_nm, plan.tau_nm);
                tp[j] += h;
                tm[j] -= h;
                let grad = (objective(&m, &s, criterion, &tp, theta_des, rate)
                    - objective(&m, &s, criterion, &tm, theta_des, rate))
                    / (2.0 * h);
                let curvature = (objective(&m, &s, criterion, &tp, theta_des, rate)
                    + objective(&m, &s, criterion, &tm, theta_des, rate)
                    - 2.0 * j0)
                    / (h * h);
                assert!(
                    grad.abs() < 1e-4 * curvature.max(1.0),
                    "{criterion:?}: gradient {grad} (curvature {curvature})"
                );
            }
            // The plan's predictions are those of the forward dynamics.
            let t_ext = -(m.control.steering_internal_model.k_sw_nm_per_rad * theta
                + m.control.steering_internal_model.c_sw_nm_s_per_rad * theta_dot);
            assert!((s.theta_ddot(&plan.tau_nm, t_ext) - plan.theta_ddot).abs() < 1e-9);
        }
    }
}

#[test]
fn the_two_criteria_share_the_load_differently() {
    let m = model();
    let s = ChainState::new(&m, m.wheel.grip_rad, 0.2, 0.3).unwrap();
    let reaction = torque_sharing(&m, Criterion::Reaction)
        .solve(&s, 0.22, 0.3)
        .unwrap();
    let torque = torque_sharing(&m, Criterion::Torque)
        .solve(&s, 0.22, 0.3)
        .unwrap();
    let norm = |t: &[f64; 3]| t.iter().map(|v| v * v).sum::<f64>().sqrt();
    // Minimising the wrist force: the arm holds itself; minimising torques: the wheel takes weight.
    assert!(reaction.wrist_force_n.norm() < torque.wrist_force_n.norm());
    assert!(norm(&reaction.tau_nm) > norm(&torque.tau_nm));
    // Both track: the predicted error is under a milliradian.
    assert!(reaction.tracking_error_rad.abs() < 1e-3 && torque.tracking_error_rad.abs() < 1e-3);
}

#[test]
fn torque_limits_hold() {
    let m = model();
    let mut ts = torque_sharing(&m, Criterion::Torque);
    let s = ChainState::new(&m, m.wheel.grip_rad, 0.0, 0.0).unwrap();
    // Ask for an impossible jump: the QP stays feasible and within the limits.
    let plan = ts.solve(&s, 1.5, 50.0).unwrap();
    let lim = &m.control.torque_sharing;
    let limits = [
        lim.torque_limit_shoulder_z_nm,
        lim.torque_limit_shoulder_y_nm,
        lim.torque_limit_elbow_nm,
    ];
    assert!(plan
        .tau_nm
        .iter()
        .zip(&limits)
        .all(|(t, l)| t.abs() <= l * (1.0 + 1e-7)));
    assert!(
        plan.tau_nm.iter().zip(&limits).any(|(t, l)| t.abs() > 0.99 * l),
        "a limit is active"
    );
}
