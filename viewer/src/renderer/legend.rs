//! The activation legend: a viridis bar from f/Fmax = 0 (left) to 1 (right) with a dark
//! frame and tick marks at 0, 0.25, 0.5, 0.75 and 1, in the arm view's lower left corner
//! (`shaders/legend.wgsl`). The page writes the numbers beside it in HTML.

use wgpu::util::DeviceExt;

use super::context::{Layer, RenderContext};
use crate::scene::colormap::{srgb_to_linear, viridis_srgb};

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LegendVertex {
    position: [f32; 2],
    colour: [f32; 3],
}

/// The bar's corners in the viewport's normalised coordinates.
pub const BAR_LEFT: f32 = -0.94;
/// The bar's right edge (NDC of the viewport).
pub const BAR_RIGHT: f32 = -0.44;
/// The bar's bottom edge (NDC of the viewport).
pub const BAR_BOTTOM: f32 = -0.93;
/// The bar's top edge (NDC of the viewport).
pub const BAR_TOP: f32 = -0.87;
const STEPS: usize = 64;

fn quad(out: &mut Vec<LegendVertex>, x0: f32, y0: f32, x1: f32, y1: f32, c0: [f32; 3], c1: [f32; 3]) {
    let v = |x, y, colour| LegendVertex {
        position: [x, y],
        colour,
    };
    out.extend_from_slice(&[
        v(x0, y0, c0),
        v(x1, y0, c1),
        v(x1, y1, c1),
        v(x0, y0, c0),
        v(x1, y1, c1),
        v(x0, y1, c0),
    ]);
}

fn vertices() -> Vec<LegendVertex> {
    let mut out = Vec::new();
    let frame = srgb_to_linear([0.12, 0.12, 0.14]);
    let (px, py) = (0.006, 0.01);
    quad(
        &mut out,
        BAR_LEFT - px,
        BAR_BOTTOM - py,
        BAR_RIGHT + px,
        BAR_TOP + py,
        frame,
        frame,
    );
    for k in 0..STEPS {
        let (a, b) = (k as f32 / STEPS as f32, (k + 1) as f32 / STEPS as f32);
        let x = |t: f32| BAR_LEFT + t * (BAR_RIGHT - BAR_LEFT);
        let c = |t: f32| srgb_to_linear(viridis_srgb(t as f64));
        quad(&mut out, x(a), BAR_BOTTOM, x(b), BAR_TOP, c(a), c(b));
    }
    for k in 0..=4 {
        let x = BAR_LEFT + k as f32 / 4.0 * (BAR_RIGHT - BAR_LEFT);
        quad(
            &mut out,
            x - 0.002,
            BAR_TOP,
            x + 0.002,
            BAR_TOP + 0.025,
            frame,
            frame,
        );
    }
    out
}

/// The activation legend: its pipeline and its quads.
pub struct LegendRenderer {
    pipeline: wgpu::RenderPipeline,
    buffer: wgpu::Buffer,
    n_vertices: u32,
}

impl LegendRenderer {
    /// The pipeline, and the legend's quads uploaded once.
    pub fn new(ctx: &RenderContext) -> Self {
        let device = &ctx.device;
        let module = crate::shaders::module(device, "legend", crate::shaders::LEGEND);
        let attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x3];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LegendVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let pipeline = ctx.pipeline("legend", &module, &buffers, Layer::Overlay);
        let data = vertices();
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("legend"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::VERTEX,
        });
        Self {
            pipeline,
            buffer,
            n_vertices: data.len() as u32,
        }
    }

    /// Draw in the current viewport (the camera group must be bound: the shader reads the
    /// output encoding from it).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, self.buffer.slice(..));
        pass.draw(0..self.n_vertices, 0..1);
    }
}
