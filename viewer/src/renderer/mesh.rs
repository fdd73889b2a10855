//! Instanced unit shapes, lit (`shaders/mesh.wgsl`). The instance buffer is allocated once
//! with room for [`MAX_INSTANCES`]; each frame writes the instances of every view into
//! it, view after view, the opaque then the translucent, shape after shape. A view draws
//! its opaque instances, then its translucent ones blended over them (a second pipeline:
//! depth tested, not written, so the order among translucent instances does not hide any).

use wgpu::util::DeviceExt;

use super::context::{Layer, RenderContext};
use super::geometry::{UnitShapes, Vertex};
use crate::scene::instances::{Instance, InstanceList, N_SHAPES};

/// Room for the arm (~250 instances) and the road with a long driven path (~700).
pub const MAX_INSTANCES: usize = 8192;
/// The views a frame may hold (arm, road).
pub const MAX_VIEWS: usize = 2;

/// The lists of a view: its opaque instances, then its translucent ones.
const N_LISTS: usize = 2 * N_SHAPES;

/// The lit, instanced unit shapes: their buffers, the instance buffer and each view's instance ranges.
pub struct MeshRenderer {
    opaque: wgpu::RenderPipeline,
    translucent: wgpu::RenderPipeline,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    instances: wgpu::Buffer,
    shapes: [super::geometry::ShapeRange; N_SHAPES],
    /// For each view, its opaque shapes then its translucent shapes: the first instance
    /// and how many.
    ranges: [[(u32, u32); N_LISTS]; MAX_VIEWS],
}

impl MeshRenderer {
    /// The pipeline, the unit shapes' buffers and an instance buffer with room for [`MAX_INSTANCES`].
    pub fn new(ctx: &RenderContext) -> Self {
        let device = &ctx.device;
        let module = crate::shaders::module(device, "mesh", crate::shaders::MESH);
        let vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attributes = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
            6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4
        ];
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let opaque = ctx.pipeline("mesh", &module, &buffers, Layer::Opaque);
        let translucent = ctx.pipeline("mesh, translucent", &module, &buffers, Layer::Translucent);
        let shapes = UnitShapes::new();
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("unit shapes"),
            contents: bytemuck::cast_slice(&shapes.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("unit shape indices"),
            contents: bytemuck::cast_slice(&shapes.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let instances = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances"),
            size: (MAX_INSTANCES * std::mem::size_of::<Instance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            opaque,
            translucent,
            vertices,
            indices,
            instances,
            shapes: shapes.ranges,
            ranges: [[(0, 0); N_LISTS]; MAX_VIEWS],
        }
    }

    /// Write the instances of each view (`views[k]` is view slot k); past
    /// [`MAX_INSTANCES`] the rest are not drawn.
    pub fn upload(&mut self, ctx: &RenderContext, views: &[InstanceList; MAX_VIEWS]) {
        let stride = std::mem::size_of::<Instance>() as u64;
        let mut next = 0usize;
        for (view, list) in views.iter().enumerate() {
            for (k, instances) in list.by_shape.iter().chain(&list.translucent).enumerate() {
                let room = MAX_INSTANCES - next;
                let n = instances.len().min(room);
                if n > 0 {
                    ctx.queue.write_buffer(
                        &self.instances,
                        next as u64 * stride,
                        bytemuck::cast_slice(&instances[..n]),
                    );
                }
                self.ranges[view][k] = (next as u32, n as u32);
                next += n;
            }
        }
    }

    /// Draw view slot `view` (its camera bound by the caller): the opaque, then the
    /// translucent.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, view: usize) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, self.instances.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (k, &(first, count)) in self.ranges[view].iter().enumerate() {
            if k % N_SHAPES == 0 {
                pass.set_pipeline(if k < N_SHAPES {
                    &self.opaque
                } else {
                    &self.translucent
                });
            }
            if count == 0 {
                continue;
            }
            let r = self.shapes[k % N_SHAPES];
            pass.draw_indexed(
                r.first_index..r.first_index + r.index_count,
                0,
                first..first + count,
            );
        }
    }
}
