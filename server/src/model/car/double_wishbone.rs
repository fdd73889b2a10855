//! Front double-wishbone kinematics from hardpoints (left corner; the right is its mirror).
//!
//! The lower arm turns about its inner pivot axis by `lower_angle`; the upper arm's
//! angle closes `|UBJ - LBJ| = const`; the upright then turns about the kingpin axis
//! (LBJ-UBJ) until the tie rod closes `|TRO - TRI(rack)| = const`. Two one-dimensional
//! Newton solves, each to machine precision.

use crate::math::{Mat3, Vec3};
use crate::numerics::{newton, NewtonFailure, NewtonSettings};

/// Hardpoints of the left corner, in the axle frame (x forward, y left, z up, origin on
/// the ground at the axle's centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WishboneHardpoints {
    /// Wheel centre (m).
    pub wheel_centre: Vec3,
    /// Front inner pivot of the lower arm on the body (m).
    pub lower_pivot_front: Vec3,
    /// Rear inner pivot of the lower arm on the body (m).
    pub lower_pivot_rear: Vec3,
    /// Lower ball joint, lower arm to upright (m).
    pub lower_ball_joint: Vec3,
    /// Front inner pivot of the upper arm on the body (m).
    pub upper_pivot_front: Vec3,
    /// Rear inner pivot of the upper arm on the body (m).
    pub upper_pivot_rear: Vec3,
    /// Upper ball joint, upper arm to upright (m).
    pub upper_ball_joint: Vec3,
    /// Outer tie-rod joint on the steering arm (m).
    pub tie_rod_outer: Vec3,
    /// At rack travel zero; the rack moves it along y.
    pub tie_rod_inner: Vec3,
}

/// The solved pose of the corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WishbonePose {
    /// Lower ball joint, axle frame (m).
    pub lower_ball_joint: Vec3,
    /// Upper ball joint, axle frame (m).
    pub upper_ball_joint: Vec3,
    /// Outer tie-rod joint, axle frame (m).
    pub tie_rod_outer: Vec3,
    /// Inner tie-rod joint, moved along y by the rack's travel, axle frame (m).
    pub tie_rod_inner: Vec3,
    /// Wheel centre, axle frame (m).
    pub wheel_centre: Vec3,
    /// Unit spin axis (pointing outboard, +y at design).
    pub spin_axis: Vec3,
    /// Upright orientation relative to design.
    pub upright: Mat3,
    /// Rotation of the upright about the kingpin axis (rad), relative to the pose that
    /// only follows the ball joints.
    pub kingpin_rotation_rad: f64,
    /// Residuals of the two closure equations (m).
    pub closure_residual_m: [f64; 2],
}

/// Rotation by `angle` about the unit axis `k` (Rodrigues).
pub fn axis_rotation(k: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let kx = Mat3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Mat3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// The smallest rotation taking unit vector `a` onto unit vector `b`.
pub fn align(a: &Vec3, b: &Vec3) -> Mat3 {
    let axis = a.cross(b);
    let s = axis.norm();
    let c = a.dot(b);
    if s < 1e-15 {
        return Mat3::identity();
    }
    axis_rotation(&(axis / s), s.atan2(c))
}

fn rotate_about(p: &Vec3, origin: &Vec3, axis: &Vec3, angle: f64) -> Vec3 {
    origin + axis_rotation(axis, angle) * (p - origin)
}

impl WishboneHardpoints {
    /// Solve the corner for the lower arm's rotation and the rack's travel (m, +y).
    pub fn solve(&self, lower_angle: f64, rack_m: f64) -> Result<WishbonePose, NewtonFailure> {
        let settings = NewtonSettings::default();
        let lower_axis = (self.lower_pivot_rear - self.lower_pivot_front).normalize();
        let upper_axis = (self.upper_pivot_rear - self.upper_pivot_front).normalize();
        let lbj = rotate_about(
            &self.lower_ball_joint,
            &self.lower_pivot_front,
            &lower_axis,
            lower_angle,
        );
        let d_lu = (self.upper_ball_joint - self.lower_ball_joint).norm();
        let ubj_at = |a: f64| rotate_about(&self.upper_ball_joint, &self.upper_pivot_front, &upper_axis, a);
        let upper_angle = newton(lower_angle * 0.5, 0.0, &settings, |a| {
            (ubj_at(a) - lbj).norm() - d_lu
        })?;
        let ubj = ubj_at(upper_angle);
        let k0 = (self.upper_ball_joint - self.lower_ball_joint).normalize();
        let k = (ubj - lbj).normalize();
        let base = align(&k0, &k);
        let tri = self.tie_rod_inner + Vec3::new(0.0, rack_m, 0.0);
        let d_tie = (self.tie_rod_outer - self.tie_rod_inner).norm();
        let tro_at =
            |g: f64| lbj + axis_rotation(&k, g) * base * (self.tie_rod_outer - self.lower_ball_joint);
        let gamma = newton(0.0, 0.0, &settings, |g| (tro_at(g) - tri).norm() - d_tie)?;
        let upright = axis_rotation(&k, gamma) * base;
        let tro = tro_at(gamma);
        Ok(WishbonePose {
            lower_ball_joint: lbj,
            upper_ball_joint: ubj,
            tie_rod_outer: tro,
            tie_rod_inner: tri,
            wheel_centre: lbj + upright * (self.wheel_centre - self.lower_ball_joint),
            spin_axis: upright * Vec3::y(),
            upright,
            kingpin_rotation_rad: gamma,
            closure_residual_m: [(ubj - lbj).norm() - d_lu, (tro - tri).norm() - d_tie],
        })
    }

    /// Front-view instant centre (y, z) of the upright at `pose`: where the lines of the
    /// two arms meet in the plane x = 0.
    pub fn instant_centre(&self, pose: &WishbonePose) -> Option<(f64, f64)> {
        let project = |front: &Vec3, rear: &Vec3, joint: &Vec3| {
            // The arm's pivot axis at the joint's x, then the line to the joint (y-z).
            let t = (joint.x - front.x) / (rear.x - front.x);
            let p = front + (rear - front) * t;
            ((p.y, p.z), (joint.y, joint.z))
        };
        let (l0, l1) = project(
            &self.lower_pivot_front,
            &self.lower_pivot_rear,
            &pose.lower_ball_joint,
        );
        let (u0, u1) = project(
            &self.upper_pivot_front,
            &self.upper_pivot_rear,
            &pose.upper_ball_joint,
        );
        line_intersection(l0, l1, u0, u1)
    }
}

/// Intersection of the line through a0, a1 with the line through b0, b1 (2D).
pub fn line_intersection(
    a0: (f64, f64),
    a1: (f64, f64),
    b0: (f64, f64),
    b1: (f64, f64),
) -> Option<(f64, f64)> {
    let (dax, day) = (a1.0 - a0.0, a1.1 - a0.1);
    let (dbx, dby) = (b1.0 - b0.0, b1.1 - b0.1);
    let den = dax * dby - day * dbx;
    if den.abs() < 1e-12 {
        return None; // parallel arms: the instant centre is at infinity
    }
    let t = ((b0.0 - a0.0) * dby - (b0.1 - a0.1) * dbx) / den;
    Some((a0.0 + t * dax, a0.1 + t * day))
}
