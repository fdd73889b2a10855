//! Muscle geometry: moment arms equal minus the length derivatives (central
//! differences), do virtual work (T = R f equals the joint torques of the muscles'
//! forces applied at their attachment points), and the sign table over the steering
//! range shows what docs/model-notes.md warns of.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix notation of the checks

use handwheel::math::Vec3;
use handwheel::model::closed_chain::ChainKinematics;
use handwheel::model::kinematics::ArmFrames;
use handwheel::model::muscle_geometry::{MuscleGeometry, MAX_MUSCLES, PAPER_MUSCLES};
use handwheel::model::Model;

fn model() -> Model {
    Model::paper().expect("the embedded model data parse")
}

const POSES: [[f64; 3]; 4] = [
    [0.02, 0.30, 1.43],
    [0.17, 0.17, 1.14],
    [0.13, 0.60, 1.46],
    [-0.2, 0.4, 0.3],
];

/// Each muscle's moment arm about joint `j` at `q`, `-dl/dq_j` by central differences
/// of the lengths (step 1e-6 rad).
fn fd_moment_arms(m: &Model, q: [f64; 3], wrap: bool, j: usize) -> [f64; MAX_MUSCLES] {
    let h = 1e-6;
    let (mut qp, mut qm) = (q, q);
    qp[j] += h;
    qm[j] -= h;
    let lp = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, qp), wrap).lengths();
    let lm = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, qm), wrap).lengths();
    std::array::from_fn(|i| -(lp[i] - lm[i]) / (2.0 * h))
}

#[test]
fn moment_arms_are_minus_length_derivatives() {
    let m = model();
    for wrap in [false, true] {
        for q in POSES {
            let g = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, q), wrap);
            for j in 0..3 {
                let arms = fd_moment_arms(&m, q, wrap, j);
                for i in 0..PAPER_MUSCLES {
                    let fd = arms[i];
                    let err = (fd - g.moment_arms[j][i]).abs();
                    assert!(
                        err < 1e-8,
                        "wrap {wrap}, {} about joint {j} at {q:?}: {} vs {fd}",
                        m.muscles.muscles[i].name,
                        g.moment_arms[j][i]
                    );
                }
            }
        }
    }
}

#[test]
fn lengthening_velocity_is_the_time_derivative_of_length() {
    let m = model();
    let q = POSES[0];
    let qd = [0.3, -0.5, 0.8];
    let dt = 1e-6;
    let step = |s: f64| std::array::from_fn::<f64, 3, _>(|j| q[j] + s * qd[j]);
    for wrap in [false, true] {
        let g = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, q), wrap);
        let v = g.lengthening_velocities(&qd);
        let lp = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, step(dt)), wrap).lengths();
        let lm = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, step(-dt)), wrap).lengths();
        for i in 0..PAPER_MUSCLES {
            assert!((v[i] - (lp[i] - lm[i]) / (2.0 * dt)).abs() < 1e-8);
        }
    }
}

/// Joint torques of straight muscles from statics alone: each muscle pulls its two
/// attachment points toward each other; the torque about joint j is the moment, about
/// the joint axis, of the forces on the bodies distal to it.
#[test]
fn virtual_work_straight_lines() {
    let m = model();
    for q in POSES {
        let frames = ArmFrames::new(&m.arm, q);
        let g = MuscleGeometry::new(&m.muscles, &frames, false);
        let forces: [f64; MAX_MUSCLES] = std::array::from_fn(|i| 10.0 + 7.0 * i as f64);
        let tau = g.joint_torques(&forces);
        let mut tau_statics = [0.0; 3];
        for (i, mu) in m.muscles.muscles.iter().enumerate() {
            let a = mu.origin_body.to_world(&frames, &mu.origin_m);
            let b = mu.insertion_body.to_world(&frames, &mu.insertion_m);
            let u = (b - a).normalize();
            // Force on the insertion's body: toward the origin; on the origin's body: toward the insertion.
            for (j, t) in tau_statics.iter_mut().enumerate() {
                let o = frames.joint_centre(j);
                let axis = frames.axes[j];
                let moment = |p: Vec3, f: Vec3| axis.dot(&(p - o).cross(&f));
                if mu.insertion_body.moving_joints().contains(&j) {
                    *t += moment(b, -u * forces[i]);
                }
                if mu.origin_body.moving_joints().contains(&j) {
                    *t += moment(a, u * forces[i]);
                }
            }
        }
        for j in 0..3 {
            assert!(
                (tau[j] - tau_statics[j]).abs() < 1e-10,
                "joint {j}: {} vs {}",
                tau[j],
                tau_statics[j]
            );
        }
    }
}

/// Power balance for the wrapped paths: sum_i f_i ldot_i = -tau . qdot for any motion.
#[test]
fn virtual_work_wrapped_paths() {
    let m = model();
    let forces: [f64; MAX_MUSCLES] = std::array::from_fn(|i| 5.0 + 3.0 * i as f64);
    for q in POSES {
        let g = MuscleGeometry::new(&m.muscles, &ArmFrames::new(&m.arm, q), true);
        let qd = [0.2, 0.7, -1.1];
        let v = g.lengthening_velocities(&qd);
        let tau = g.joint_torques(&forces);
        let muscle_power: f64 = (0..PAPER_MUSCLES).map(|i| forces[i] * v[i]).sum();
        let joint_power: f64 = (0..3).map(|j| tau[j] * qd[j]).sum();
        assert!((muscle_power + joint_power).abs() < 1e-12);
    }
}

/// docs/model-notes.md: with the straight lines of Table 1, the triceps heads become elbow
/// flexors inside the steering range; the elbow wrap keeps them extensors. The table
/// printed here is the sign of every moment arm over +-40 deg of wheel angle.
#[test]
fn moment_arm_signs_over_the_steering_range() {
    let m = model();
    let grip = m.wheel.grip_rad;
    let tri = [
        m.muscles.index_of("TRIlong").unwrap(),
        m.muscles.index_of("TRImed").unwrap(),
    ];
    for wrap in [false, true] {
        let table = handwheel::edges::tables::moment_arm_sign_table(&m, grip, wrap, 40.0, 10.0).unwrap();
        println!("elbow wrap {wrap}:\n{table}");
        let mut flexor_somewhere = false;
        for k in -4..=4 {
            let theta = (k as f64 * 10.0).to_radians();
            let frames = ChainKinematics::new(&m, grip, theta, 0.0).unwrap().frames;
            let g = MuscleGeometry::new(&m.muscles, &frames, wrap);
            for &i in &tri {
                flexor_somewhere |= g.moment_arms[2][i] > 0.0;
                if wrap {
                    // An extensor, with about the cylinder's radius as moment arm.
                    let r = -g.moment_arms[2][i];
                    assert!(
                        r > 0.5 * m.muscles.elbow_wrap_radius_m && r < 1.01 * m.muscles.elbow_wrap_radius_m,
                        "{r}"
                    );
                }
            }
        }
        assert_eq!(
            flexor_somewhere, !wrap,
            "triceps turn flexor with straight lines only"
        );
    }
}

#[test]
fn strength_is_the_virtual_work_of_every_muscle_that_pulls_that_way_at_full_force() {
    use handwheel::model::strength::Strength;
    let m = model();
    let fmax = m.muscles.fmax();
    for wrap in [false, true] {
        for q in POSES {
            let s = Strength::at(&m.muscles, &ArmFrames::new(&m.arm, q), wrap);
            for j in 0..3 {
                // Independently: each muscle's moment arm from its length by central
                // differences, then the muscles that pull each way at Fmax.
                let arms = fd_moment_arms(&m, q, wrap, j);
                let (mut pos, mut neg) = (0.0, 0.0);
                for i in 0..PAPER_MUSCLES {
                    let r = arms[i];
                    if r > 0.0 {
                        pos += r * fmax[i];
                    } else {
                        neg -= r * fmax[i];
                    }
                }
                assert!(
                    (pos - s.positive_nm[j]).abs() < 1e-5,
                    "q {q:?} j {j}: {pos} vs {}",
                    s.positive_nm[j]
                );
                assert!(
                    (neg - s.negative_nm[j]).abs() < 1e-5,
                    "q {q:?} j {j}: {neg} vs {}",
                    s.negative_nm[j]
                );
                assert!(s.positive_nm[j] >= 0.0 && s.negative_nm[j] >= 0.0);
            }
        }
    }
}

#[test]
fn a_posture_is_read_over_the_default_or_refused_naming_posture() {
    use handwheel::model::strength::parse_posture;
    let base = [0.1, 0.2, 0.3];
    let q = parse_posture("elbow=90, shoulder_y=-40", handwheel::model::JOINT_NAMES, base).unwrap();
    assert_eq!(q[0], 0.1);
    assert!((q[1] + 40f64.to_radians()).abs() < 1e-15 && (q[2] - 90f64.to_radians()).abs() < 1e-15);
    for bad in ["elbow", "wrist=10", "elbow=x", "elbow=181", "elbow=nan"] {
        let e = parse_posture(bad, handwheel::model::JOINT_NAMES, base).unwrap_err();
        assert!(
            matches!(e, handwheel::HandwheelError::InvalidParameter { ref field, .. } if field == "posture"),
            "{bad}: {e}"
        );
    }
}
