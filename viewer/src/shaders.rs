//! The WGSL of every renderer, in the top-level `shaders/`, compiled into both builds. WGSL has
//! no include: each shader is `common.wgsl` followed by its own file.

/// (name, full source) of every shader, as the renderers create them.
pub const ALL: [(&str, &str); 2] = [("mesh", MESH), ("legend", LEGEND)];

/// The mesh shader: `common.wgsl` followed by `mesh.wgsl`.
pub const MESH: &str = concat!(
    include_str!("../../shaders/common.wgsl"),
    include_str!("../../shaders/mesh.wgsl")
);
/// The legend shader: `common.wgsl` followed by `legend.wgsl`.
pub const LEGEND: &str = concat!(
    include_str!("../../shaders/common.wgsl"),
    include_str!("../../shaders/legend.wgsl")
);

/// A shader module from one of [`ALL`].
pub fn module(device: &wgpu::Device, name: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}
