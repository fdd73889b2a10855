//! The unit shapes every solid is an instance of, in one vertex and one index buffer:
//! a capped cylinder (radius 1, z from 0 to 1), a UV sphere (radius 1) and a cube
//! ([-1, 1]^3), each with outward normals.

use bytemuck::{Pod, Zeroable};

use crate::scene::instances::N_SHAPES;

/// One vertex of a unit shape (`shaders/mesh.wgsl`, locations 0-1).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Vertex {
    /// Position in the unit shape's own coordinates.
    pub position: [f32; 3],
    /// Outward unit normal.
    pub normal: [f32; 3],
}

/// Where each shape lies in the buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ShapeRange {
    /// The shape's first index in the index buffer.
    pub first_index: u32,
    /// How many indices it has.
    pub index_count: u32,
}

/// The vertices and indices of the three unit shapes, ready to upload.
pub struct UnitShapes {
    /// Every shape's vertices, shape after shape.
    pub vertices: Vec<Vertex>,
    /// Triangle-list indices into `vertices` (each shape's offset already added).
    pub indices: Vec<u32>,
    /// In `Shape` order.
    pub ranges: [ShapeRange; N_SHAPES],
}

/// Appends one shape's vertices and indices.
type ShapeBuilder = fn(&mut Vec<Vertex>, &mut Vec<u32>);

const CYLINDER_SIDES: u32 = 20;
const SPHERE_RINGS: u32 = 12;
const SPHERE_SEGMENTS: u32 = 20;

fn cylinder(v: &mut Vec<Vertex>, i: &mut Vec<u32>) {
    let n = CYLINDER_SIDES;
    for k in 0..n {
        let a = k as f32 / n as f32 * std::f32::consts::TAU;
        let (s, c) = a.sin_cos();
        v.push(Vertex {
            position: [c, s, 0.0],
            normal: [c, s, 0.0],
        });
        v.push(Vertex {
            position: [c, s, 1.0],
            normal: [c, s, 0.0],
        });
    }
    for k in 0..n {
        let (a0, a1) = (2 * k, 2 * k + 1);
        let (b0, b1) = (2 * ((k + 1) % n), 2 * ((k + 1) % n) + 1);
        i.extend_from_slice(&[a0, b0, b1, a0, b1, a1]);
    }
    // Caps: a centre and a ring each, with axial normals.
    for (z, nz) in [(0.0f32, -1.0f32), (1.0, 1.0)] {
        let centre = v.len() as u32;
        v.push(Vertex {
            position: [0.0, 0.0, z],
            normal: [0.0, 0.0, nz],
        });
        for k in 0..n {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            let (s, c) = a.sin_cos();
            v.push(Vertex {
                position: [c, s, z],
                normal: [0.0, 0.0, nz],
            });
        }
        for k in 0..n {
            let (p, q) = (centre + 1 + k, centre + 1 + (k + 1) % n);
            if nz > 0.0 {
                i.extend_from_slice(&[centre, p, q]);
            } else {
                i.extend_from_slice(&[centre, q, p]);
            }
        }
    }
}

fn sphere(v: &mut Vec<Vertex>, i: &mut Vec<u32>) {
    let (rings, segs) = (SPHERE_RINGS, SPHERE_SEGMENTS);
    for r in 0..=rings {
        let polar = r as f32 / rings as f32 * std::f32::consts::PI;
        let (sp, cp) = polar.sin_cos();
        for s in 0..=segs {
            let a = s as f32 / segs as f32 * std::f32::consts::TAU;
            let (sa, ca) = a.sin_cos();
            let p = [sp * ca, sp * sa, cp];
            v.push(Vertex {
                position: p,
                normal: p,
            });
        }
    }
    for r in 0..rings {
        for s in 0..segs {
            let a = r * (segs + 1) + s;
            let b = a + segs + 1;
            i.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
}

fn cube(v: &mut Vec<Vertex>, i: &mut Vec<u32>) {
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let base = v.len() as u32;
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            for (a, b) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                let mut n = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[w] = b;
                n[axis] = sign;
                v.push(Vertex {
                    position: p,
                    normal: n,
                });
            }
            if sign > 0.0 {
                i.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            } else {
                i.extend_from_slice(&[base, base + 2, base + 1, base, base + 3, base + 2]);
            }
        }
    }
}

impl UnitShapes {
    /// Build the cylinder, the sphere and the cube.
    pub fn new() -> Self {
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        let mut ranges = [ShapeRange::default(); N_SHAPES];
        let builders: [ShapeBuilder; N_SHAPES] = [cylinder, sphere, cube];
        for (range, build) in ranges.iter_mut().zip(builders) {
            let (mut v, mut i) = (Vec::new(), Vec::new());
            build(&mut v, &mut i);
            // The indices carry the shape's offset: WebGL2 has no base vertex.
            let base = vertices.len() as u32;
            *range = ShapeRange {
                first_index: indices.len() as u32,
                index_count: i.len() as u32,
            };
            vertices.extend(v);
            indices.extend(i.into_iter().map(|k| k + base));
        }
        Self {
            vertices,
            indices,
            ranges,
        }
    }
}

impl Default for UnitShapes {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle winds counter-clockwise seen from outside (its geometric normal
    /// agrees with the vertex normals), and the closed shapes' signed volumes are those
    /// of the unit cylinder, sphere and cube.
    #[test]
    fn shapes_are_closed_outward_and_of_the_right_volume() {
        let shapes = UnitShapes::new();
        let expected = [std::f64::consts::PI, 4.0 / 3.0 * std::f64::consts::PI, 8.0];
        let tolerance = [0.02, 0.04, 1e-9];
        for (k, range) in shapes.ranges.iter().enumerate() {
            let idx =
                &shapes.indices[range.first_index as usize..(range.first_index + range.index_count) as usize];
            let mut volume = 0.0f64;
            for t in idx.chunks(3) {
                let p: Vec<glam::DVec3> = t
                    .iter()
                    .map(|&i| glam::Vec3::from(shapes.vertices[i as usize].position).as_dvec3())
                    .collect();
                volume += p[0].dot(p[1].cross(p[2])) / 6.0;
                let geometric = (p[1] - p[0]).cross(p[2] - p[0]);
                if geometric.length() > 1e-6 {
                    let n: glam::DVec3 = t
                        .iter()
                        .map(|&i| glam::Vec3::from(shapes.vertices[i as usize].normal).as_dvec3())
                        .sum();
                    assert!(
                        geometric.dot(n) > 0.0,
                        "shape {k}: a triangle winds inward: {p:?} {n}"
                    );
                }
            }
            let rel = (volume - expected[k]).abs() / expected[k];
            assert!(
                rel < tolerance[k],
                "shape {k}: volume {volume} vs {}",
                expected[k]
            );
        }
    }
}
