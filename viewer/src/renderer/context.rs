//! Device, queue and what the render target is: its format, the multisample count the
//! adapter allows for it, and whether the shaders must encode sRGB themselves. Also the
//! camera uniform every renderer binds (group 0, one 256-byte slot per view).

use bytemuck::{Pod, Zeroable};

use crate::scene::camera::CameraSetup;

/// What a pipeline draws, and so how it meets what is drawn before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// Solids: depth tested and written, not blended.
    Opaque,
    /// Translucent solids, drawn after the opaque: depth tested against them but not
    /// written, blended over them by their alpha (`src a + dst (1 - a)`).
    Translucent,
    /// On top of everything (the legend): not depth tested, not blended.
    Overlay,
}

/// The colour target and its multisampling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TargetSpec {
    /// The colour target's texture format.
    pub format: wgpu::TextureFormat,
    /// 4 where the adapter can render and resolve the format at 4x, else 1.
    pub sample_count: u32,
}

impl TargetSpec {
    /// For `format` on `adapter`: 4x MSAA where it can be rendered and resolved.
    pub fn for_adapter(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> Self {
        let flags = adapter.get_texture_format_features(format).flags;
        let msaa = flags.sample_count_supported(4)
            && flags.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE);
        Self {
            format,
            sample_count: if msaa { 4 } else { 1 },
        }
    }

    /// The shaders write linear light to sRGB formats (the GPU encodes) and encode
    /// themselves otherwise.
    pub fn shader_encodes_srgb(&self) -> bool {
        !self.format.is_srgb()
    }
}

/// The depth attachment's format, shared by every pipeline.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// One slot per view in the camera buffer (the uniform offset alignment of every adapter).
pub const CAMERA_SLOT_BYTES: u64 = 256;
/// View slots in the camera buffer (arm, road).
pub const N_CAMERA_SLOTS: u64 = 2;

/// `Camera` of `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CameraUniform {
    /// Projection times view: world (m) to clip space, as four columns.
    pub view_proj: [[f32; 4]; 4],
    /// World position of the eye (m); w unused.
    pub eye: [f32; 4],
    /// Unit vector toward the light; w unused.
    pub light_dir: [f32; 4],
    /// x: 1 when the target is not an sRGB format and the shader must encode, else 0; y, z, w unused.
    pub params: [f32; 4],
}

impl CameraUniform {
    /// The uniform of `camera` for `target` (whether the shaders must encode sRGB).
    pub fn new(camera: &CameraSetup, target: &TargetSpec) -> Self {
        Self {
            view_proj: camera.view_proj.to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
            light_dir: camera.light_dir.extend(0.0).to_array(),
            params: [
                if target.shader_encodes_srgb() { 1.0 } else { 0.0 },
                0.0,
                0.0,
                0.0,
            ],
        }
    }
}

/// What every renderer needs.
pub struct RenderContext {
    /// The GPU device.
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
    /// The colour target every pipeline renders to.
    pub target: TargetSpec,
    /// Layout of the camera group (group 0: a uniform with a dynamic offset).
    pub camera_layout: wgpu::BindGroupLayout,
    /// The cameras, one [`CAMERA_SLOT_BYTES`] slot per view.
    pub camera_buffer: wgpu::Buffer,
    /// The camera group, bound at a view's [`RenderContext::camera_offset`].
    pub camera_group: wgpu::BindGroup,
}

impl RenderContext {
    /// A context on `device` for `target`, with the camera buffer and its group.
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, target: TargetSpec) -> Self {
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                },
                count: None,
            }],
        });
        let camera_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cameras"),
            size: CAMERA_SLOT_BYTES * N_CAMERA_SLOTS,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let camera_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cameras"),
            layout: &camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &camera_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                }),
            }],
        });
        Self {
            device,
            queue,
            target,
            camera_layout,
            camera_buffer,
            camera_group,
        }
    }

    /// Write the camera of view slot `slot`.
    pub fn write_camera(&self, slot: u32, camera: &CameraSetup) {
        let uniform = CameraUniform::new(camera, &self.target);
        self.queue.write_buffer(
            &self.camera_buffer,
            slot as u64 * CAMERA_SLOT_BYTES,
            bytemuck::bytes_of(&uniform),
        );
    }

    /// The dynamic offset of view slot `slot`.
    pub fn camera_offset(slot: u32) -> u32 {
        slot * CAMERA_SLOT_BYTES as u32
    }

    /// A pipeline layout with the camera at group 0.
    pub fn pipeline_layout(&self, label: &str) -> wgpu::PipelineLayout {
        self.device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(&self.camera_layout)],
                immediate_size: 0,
            })
    }

    /// The depth state of a pipeline drawing `layer`.
    pub fn depth_state(&self, layer: Layer) -> wgpu::DepthStencilState {
        let (write, compare) = match layer {
            Layer::Opaque => (true, wgpu::CompareFunction::Less),
            Layer::Translucent => (false, wgpu::CompareFunction::Less),
            Layer::Overlay => (false, wgpu::CompareFunction::Always),
        };
        wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil: Default::default(),
            bias: Default::default(),
        }
    }

    /// A triangle-list pipeline of `module`'s `vs_main` and `fs_main` on the target, with
    /// the camera at group 0, nothing culled (the mesh shader lights both sides), drawing
    /// `layer`.
    pub fn pipeline(
        &self,
        label: &str,
        module: &wgpu::ShaderModule,
        buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
        layer: Layer,
    ) -> wgpu::RenderPipeline {
        let layout = self.pipeline_layout(label);
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(self.depth_state(layer)),
                multisample: self.multisample(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.target.format,
                        blend: (layer == Layer::Translucent).then_some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    /// The multisample state every pipeline shares: the target's sample count, all samples.
    pub fn multisample(&self) -> wgpu::MultisampleState {
        wgpu::MultisampleState {
            count: self.target.sample_count,
            mask: !0,
            alpha_to_coverage_enabled: false,
        }
    }
}
