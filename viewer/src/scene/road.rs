//! The road in its own frame (m): X along the road, Y left, Z up. Grass, the asphalt with
//! solid edge lines and a dashed centre line one lane width apart (the lane change's
//! offset), the desired path (blue), the path driven so far (orange) and the car.

use glam::Vec3;

use super::colormap::rgb;
use super::input::{SceneFrame, SceneMeta};
use super::instances::InstanceList;

/// At most this many segments of the driven path are drawn (older frames are skipped
/// evenly).
const MAX_DRIVEN_SEGMENTS: usize = 400;
const LINE_WIDTH_M: f32 = 0.15;
const DASH_M: f32 = 3.0;
const DASH_PERIOD_M: f32 = 12.0;

/// Append the road scene at frame `current` of `frames` to `out`.
pub fn build(meta: &SceneMeta, frames: &[SceneFrame], current: usize, out: &mut InstanceList) {
    let w = meta.lane_width_m as f32;
    let length = meta.desired_path.last().map_or(100.0, |p| p[0] as f32);
    let (x0, x1) = (-30.0f32, length + 30.0);
    out.cuboid(
        Vec3::new(0.5 * (x0 + x1), 0.5 * w, -0.06),
        Vec3::new(0.5 * (x1 - x0) + 200.0, 80.0, 0.05),
        0.0,
        rgb(104, 140, 84),
    );
    out.cuboid(
        Vec3::new(0.5 * (x0 + x1), 0.5 * w, -0.01),
        Vec3::new(0.5 * (x1 - x0), w + 1.2, 0.01),
        0.0,
        rgb(72, 74, 78),
    );
    let white = rgb(236, 236, 236);
    for y in [-0.5 * w, 1.5 * w] {
        out.strip([[x0, y], [x1, y]], LINE_WIDTH_M, 0.002, white);
    }
    let mut x = x0;
    while x < x1 {
        out.strip([[x, 0.5 * w], [x + DASH_M, 0.5 * w]], LINE_WIDTH_M, 0.002, white);
        x += DASH_PERIOD_M;
    }
    out.strip(
        meta.desired_path.iter().map(|p| [p[0] as f32, p[1] as f32]),
        0.12,
        0.004,
        rgb(40, 120, 255),
    );
    let Some(now) = frames.get(current.min(frames.len().saturating_sub(1))) else {
        return;
    };
    let stride = (current / MAX_DRIVEN_SEGMENTS).max(1);
    let driven = frames[..=current.min(frames.len() - 1)]
        .iter()
        .step_by(stride)
        .chain(std::iter::once(now))
        .map(|f| [f.car[0] as f32, f.car[1] as f32]);
    out.strip(driven, 0.12, 0.006, rgb(255, 140, 0));
    car(now.car, out);
}

/// The car at (x, y, yaw): body, cabin and four wheels; its reference point is the CG.
fn car(pose: [f64; 3], out: &mut InstanceList) {
    let (x, y, yaw) = (pose[0] as f32, pose[1] as f32, pose[2] as f32);
    let heading = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
    let left = Vec3::new(-yaw.sin(), yaw.cos(), 0.0);
    let at = |fwd: f32, side: f32, z: f32| Vec3::new(x, y, z) + heading * fwd + left * side;
    out.cuboid(
        at(0.2, 0.0, 0.55),
        Vec3::new(2.0, 0.85, 0.3),
        yaw,
        rgb(200, 56, 56),
    );
    out.cuboid(
        at(-0.2, 0.0, 1.1),
        Vec3::new(1.1, 0.76, 0.26),
        yaw,
        rgb(70, 90, 120),
    );
    for (fwd, side) in [(1.4, 0.8), (1.4, -0.8), (-1.2, 0.8), (-1.2, -0.8)] {
        out.cylinder(
            at(fwd, side - 0.12, 0.32),
            at(fwd, side + 0.12, 0.32),
            0.32,
            rgb(30, 30, 30),
        );
    }
}
