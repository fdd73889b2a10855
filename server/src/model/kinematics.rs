//! Forward and closed-form inverse kinematics of the arm (paper Sec. 2.1, Fig. 1).
//!
//! Torso frame: origin at the shoulder centre, X forward, Y left (medial), Z up. Bone
//! frames: x along the bone, y medial, z anterior (assets/model/README.md). Joints:
//!
//! - `shoulder_z` (q1) about torso Z;
//! - `shoulder_y` (q2) about the lateral axis carried by q1 (positive: flexion);
//! - `elbow` (q3) about the humerus's lateral axis -y (positive: flexion).
//!
//! Humerus orientation `R_h = Rz(q1) Ry(-q2) B0` with `B0 = Ry(+90 deg)` (bone x = torso
//! -Z for the hanging arm); forearm `R_f = R_h Ry(-q3)`.

use super::arm::ArmModel;
use super::N_JOINTS;
use crate::math::{rot_y, rot_z, Mat3, Vec3};

/// Bone frame of the hanging arm relative to the torso: Ry(+90 deg).
pub fn hanging_bone_frame() -> Mat3 {
    Mat3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0)
}

/// Every frame, joint axis and joint centre of one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmFrames {
    /// Joint angles, chain order (rad).
    pub q: [f64; N_JOINTS],
    /// Humerus orientation (bone frame to torso frame).
    pub humerus: Mat3,
    /// Forearm orientation.
    pub forearm: Mat3,
    /// Joint axes in the torso frame, chain order.
    pub axes: [Vec3; N_JOINTS],
    /// Elbow centre.
    pub elbow: Vec3,
    /// Wrist centre (distal end of the forearm).
    pub wrist: Vec3,
}

impl ArmFrames {
    /// The frames of the pose `q` (rad, chain order).
    pub fn new(arm: &ArmModel, q: [f64; N_JOINTS]) -> Self {
        let r1 = rot_z(q[0]);
        let humerus = r1 * rot_y(-q[1]) * hanging_bone_frame();
        let forearm = humerus * rot_y(-q[2]);
        let lateral = Vec3::new(0.0, -1.0, 0.0);
        let axes = [Vec3::z(), r1 * lateral, humerus * lateral];
        let elbow = humerus * Vec3::new(arm.upper_length_m(), 0.0, 0.0);
        let wrist = elbow + forearm * Vec3::new(arm.forearm_length_m(), 0.0, 0.0);
        Self {
            q,
            humerus,
            forearm,
            axes,
            elbow,
            wrist,
        }
    }

    /// Centre of joint `j` (the shoulder centre is the origin).
    pub fn joint_centre(&self, j: usize) -> Vec3 {
        if j == 2 {
            self.elbow
        } else {
            Vec3::zeros()
        }
    }

    /// Jacobian of the wrist centre with respect to q: column j is `a_j x (w - o_j)`.
    pub fn wrist_jacobian(&self) -> Mat3 {
        let mut jac = Mat3::zeros();
        for j in 0..N_JOINTS {
            let col = self.axes[j].cross(&(self.wrist - self.joint_centre(j)));
            jac.set_column(j, &col);
        }
        jac
    }
}

/// Why a wrist position cannot be reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkFailure {
    /// Farther than the arm's length, or nearer than |L1 - L2|.
    OutOfReach {
        /// Distance from the shoulder centre to the wrist's target (m).
        distance_m: f64,
    },
    /// Straight above or below the shoulder, where shoulder_z is undefined.
    Singular,
}

impl std::fmt::Display for IkFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IkFailure::OutOfReach { distance_m } => write!(
                f,
                "the wrist cannot reach the grip point ({:.1} mm from the shoulder)",
                distance_m * 1e3
            ),
            IkFailure::Singular => write!(f, "the grip point is straight above the shoulder"),
        }
    }
}

/// Closed-form inverse kinematics: joint angles that put the wrist centre at `p`.
///
/// The shoulder-to-wrist distance fixes the elbow (law of cosines); the universal
/// shoulder has no internal rotation, so the whole arm lies in the vertical plane through
/// the shoulder and the wrist, whose azimuth is `shoulder_z`; `shoulder_y` then turns the
/// shoulder-wrist line onto `p`. Branch: `elbow` in [0, pi] (flexion, the elbow below the
/// shoulder-wrist line) and the arm in front (`shoulder_z` in (-pi/2, pi/2] for p_x > 0).
pub fn inverse_kinematics(arm: &ArmModel, p: Vec3) -> Result<[f64; N_JOINTS], IkFailure> {
    let l1 = arm.upper_length_m();
    let l2 = arm.forearm_length_m();
    let d2 = p.norm_squared();
    let d = d2.sqrt();
    let cos_elbow = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if !(-1.0..=1.0).contains(&cos_elbow) || !cos_elbow.is_finite() {
        return Err(IkFailure::OutOfReach { distance_m: d });
    }
    let q3 = cos_elbow.acos();
    let rho = p.x.hypot(p.y);
    if rho < 1e-9 * (l1 + l2) {
        return Err(IkFailure::Singular);
    }
    let q1 = p.y.atan2(p.x);
    // The wrist in the plane of the arm before shoulder_y: (a, -b) = (L2 sin q3, -(L1 + L2 cos q3)).
    let a = l2 * q3.sin();
    let b = l1 + l2 * q3.cos();
    let q2 = p.z.atan2(rho) - (-b).atan2(a);
    Ok([q1, wrap_angle(q2), q3])
}

/// Angle in (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = a % two_pi;
    if x > std::f64::consts::PI {
        x -= two_pi;
    } else if x <= -std::f64::consts::PI {
        x += two_pi;
    }
    x
}
