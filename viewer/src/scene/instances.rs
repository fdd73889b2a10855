//! A scene is a list of instances of three unit shapes (a cylinder, a sphere and a cube),
//! each with its model matrix, normal matrix and colour. An instance whose colour's alpha
//! is below 1 is translucent: it is kept apart and drawn after the opaque ones, blended
//! over them (the bones, so that the muscles inside stay visible). The lists are kept
//! between frames and cleared, so a frame allocates nothing once they have grown.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3};

/// The unit shapes (see `renderer::geometry`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Radius 1, from z = 0 to z = 1, with caps.
    Cylinder = 0,
    /// Radius 1 about the origin.
    Sphere = 1,
    /// [-1, 1]^3.
    Cube = 2,
}

/// How many [`Shape`]s there are.
pub const N_SHAPES: usize = 3;

/// One instance as the vertex shader reads it (`shaders/mesh.wgsl`, locations 2-9).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Instance {
    /// The model matrix (unit shape to world, m), as four columns.
    pub model: [[f32; 4]; 4],
    /// The inverse transpose of the model's 3x3 part, as three padded columns.
    pub normal: [[f32; 4]; 3],
    /// Linear-light colour.
    pub colour: [f32; 4],
}

impl Instance {
    /// An instance of `model`, with its normal matrix, in `colour` (linear light, RGBA).
    pub fn new(model: Mat4, colour: [f32; 4]) -> Self {
        let n = Mat3::from_mat4(model).inverse().transpose();
        let col = |v: Vec3| [v.x, v.y, v.z, 0.0];
        Self {
            model: model.to_cols_array_2d(),
            normal: [col(n.x_axis), col(n.y_axis), col(n.z_axis)],
            colour,
        }
    }
}

/// The instances of a scene, grouped by shape, the opaque apart from the translucent.
#[derive(Debug, Default, Clone)]
pub struct InstanceList {
    /// The opaque instances of each shape, in [`Shape`] order.
    pub by_shape: [Vec<Instance>; N_SHAPES],
    /// The translucent instances (alpha below 1) of each shape, in [`Shape`] order.
    pub translucent: [Vec<Instance>; N_SHAPES],
}

/// Two unit vectors perpendicular to `d` (unit) and to each other.
pub fn perpendiculars(d: Vec3) -> (Vec3, Vec3) {
    let helper = if d.z.abs() < 0.9 { Vec3::Z } else { Vec3::X };
    let a = d.cross(helper).normalize();
    (a, d.cross(a))
}

impl InstanceList {
    /// Empty every list, keeping its allocation.
    pub fn clear(&mut self) {
        for v in self.by_shape.iter_mut().chain(&mut self.translucent) {
            v.clear();
        }
    }

    /// How many instances there are, of every shape, opaque and translucent.
    pub fn len(&self) -> usize {
        self.by_shape.iter().chain(&self.translucent).map(Vec::len).sum()
    }

    /// Keep `instance` of `shape` with the opaque or the translucent ones, by its alpha.
    fn push(&mut self, shape: Shape, instance: Instance) {
        let list = if instance.colour[3] < 1.0 {
            &mut self.translucent
        } else {
            &mut self.by_shape
        };
        list[shape as usize].push(instance);
    }

    /// Whether there are no instances.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A cylinder of radius `r` from `a` to `b` (nothing if they coincide).
    pub fn cylinder(&mut self, a: Vec3, b: Vec3, r: f32, colour: [f32; 4]) {
        let d = b - a;
        let length = d.length();
        if length < 1e-9 {
            return;
        }
        let (u, v) = perpendiculars(d / length);
        let model = Mat4::from_cols(
            (u * r).extend(0.0),
            (v * r).extend(0.0),
            d.extend(0.0),
            a.extend(1.0),
        );
        self.push(Shape::Cylinder, Instance::new(model, colour));
    }

    /// A polyline of cylinders, with spheres at the inner corners so the joins are round.
    pub fn tube(&mut self, points: impl IntoIterator<Item = Vec3>, r: f32, colour: [f32; 4]) {
        let mut last: Option<Vec3> = None;
        let mut corner = false;
        for p in points {
            if let Some(a) = last {
                if corner {
                    self.sphere(a, r, colour);
                }
                self.cylinder(a, p, r, colour);
                corner = true;
            }
            last = Some(p);
        }
    }

    /// A sphere of radius `r` (m) about `centre`.
    pub fn sphere(&mut self, centre: Vec3, r: f32, colour: [f32; 4]) {
        let model = Mat4::from_scale_rotation_translation(Vec3::splat(r), glam::Quat::IDENTITY, centre);
        self.push(Shape::Sphere, Instance::new(model, colour));
    }

    /// A box with half sizes `half` along the axes turned by `yaw` (rad) about Z.
    pub fn cuboid(&mut self, centre: Vec3, half: Vec3, yaw: f32, colour: [f32; 4]) {
        let model = Mat4::from_scale_rotation_translation(half, glam::Quat::from_rotation_z(yaw), centre);
        self.push(Shape::Cube, Instance::new(model, colour));
    }

    /// A flat strip on the plane z = `z`, `width` wide, along a polyline in x, y.
    pub fn strip(
        &mut self,
        points: impl IntoIterator<Item = [f32; 2]>,
        width: f32,
        z: f32,
        colour: [f32; 4],
    ) {
        let mut last: Option<[f32; 2]> = None;
        for p in points {
            if let Some(a) = last {
                let (dx, dy) = (p[0] - a[0], p[1] - a[1]);
                let length = (dx * dx + dy * dy).sqrt();
                if length > 1e-6 {
                    let centre = Vec3::new(0.5 * (a[0] + p[0]), 0.5 * (a[1] + p[1]), z);
                    // A little longer than the segment so that joins have no gaps.
                    let half = Vec3::new(0.5 * length + 0.5 * width, 0.5 * width, 0.005);
                    self.cuboid(centre, half, dy.atan2(dx), colour);
                }
            }
            last = Some(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cylinder_maps_its_unit_axis_onto_the_segment() {
        let mut list = InstanceList::default();
        let (a, b) = (Vec3::new(0.1, -0.2, 0.3), Vec3::new(-0.4, 0.5, 0.25));
        list.cylinder(a, b, 0.02, [1.0; 4]);
        let m = Mat4::from_cols_array_2d(&list.by_shape[0][0].model);
        assert!((m.transform_point3(Vec3::ZERO) - a).length() < 1e-6);
        assert!((m.transform_point3(Vec3::Z) - b).length() < 1e-6);
        // A point on the unit rim is at distance r from the axis.
        let rim = m.transform_point3(Vec3::X);
        let d = (b - a).normalize();
        let off = (rim - a) - d * (rim - a).dot(d);
        assert!((off.length() - 0.02).abs() < 1e-6);
    }

    #[test]
    fn a_translucent_colour_is_kept_apart_from_the_opaque() {
        let mut list = InstanceList::default();
        list.sphere(Vec3::ZERO, 0.1, [1.0, 1.0, 1.0, 1.0]);
        list.sphere(Vec3::ZERO, 0.1, [1.0, 1.0, 1.0, 0.4]);
        list.cylinder(Vec3::ZERO, Vec3::X, 0.1, [1.0, 1.0, 1.0, 0.4]);
        assert_eq!(list.by_shape.each_ref().map(|v| v.len()), [0, 1, 0]);
        assert_eq!(list.translucent.each_ref().map(|v| v.len()), [1, 1, 0]);
        assert_eq!(list.len(), 3);
        list.clear();
        assert!(list.is_empty());
    }

    #[test]
    fn normals_stay_perpendicular_under_non_uniform_scale() {
        // A cylinder 1 m long and 1 cm thick: the side normal must stay radial.
        let mut list = InstanceList::default();
        list.cylinder(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), 0.01, [1.0; 4]);
        let inst = list.by_shape[0][0];
        let n = Mat3::from_cols(
            Vec3::from_slice(&inst.normal[0][..3]),
            Vec3::from_slice(&inst.normal[1][..3]),
            Vec3::from_slice(&inst.normal[2][..3]),
        );
        let m = Mat4::from_cols_array_2d(&inst.model);
        for k in 0..8 {
            let a = k as f32 * 0.785;
            let normal = Vec3::new(a.cos(), a.sin(), 0.0);
            let world_n = (n * normal).normalize();
            let tangent = m.transform_vector3(Vec3::Z);
            assert!(world_n.dot(tangent.normalize()).abs() < 1e-5);
        }
    }
}
