//! Rear semi-trailing-arm kinematics from hardpoints (left corner; the right is its
//! mirror). The wheel carrier is rigid on the arm, which turns about the axis through
//! its two body pivots: the wheel centre and spin axis follow by one rotation.

use super::double_wishbone::axis_rotation;
use crate::math::{Mat3, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SemiTrailingHardpoints {
    pub wheel_centre: Vec3,
    pub pivot_inner: Vec3,
    pub pivot_outer: Vec3,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SemiTrailingPose {
    pub wheel_centre: Vec3,
    pub spin_axis: Vec3,
    pub carrier: Mat3,
}

impl SemiTrailingHardpoints {
    pub fn axis(&self) -> Vec3 {
        (self.pivot_outer - self.pivot_inner).normalize()
    }

    /// The corner with the arm turned by `angle` (rad) about its pivot axis.
    pub fn solve(&self, angle: f64) -> SemiTrailingPose {
        let carrier = axis_rotation(&self.axis(), angle);
        SemiTrailingPose {
            wheel_centre: self.pivot_inner + carrier * (self.wheel_centre - self.pivot_inner),
            spin_axis: carrier * Vec3::y(),
            carrier,
        }
    }

    /// Front-view instant centre (y, z): where the pivot axis pierces the plane of the
    /// wheel centre's x.
    pub fn instant_centre(&self, pose: &SemiTrailingPose) -> Option<(f64, f64)> {
        let a = self.axis();
        if a.x.abs() < 1e-12 {
            return None; // a pure trailing arm: the instant centre is at infinity
        }
        let t = (pose.wheel_centre.x - self.pivot_inner.x) / a.x;
        let p = self.pivot_inner + a * t;
        Some((p.y, p.z))
    }
}
