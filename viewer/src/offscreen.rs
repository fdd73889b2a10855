//! Native offscreen rendering: a device without a surface (Vulkan; Mesa's lavapipe where
//! there is no GPU), a frame rendered into a texture, read back and written as PNG.

use std::path::Path;

use crate::renderer::{RenderContext, TargetSpec};
use crate::viewer::Viewer;
use crate::ViewerError;

/// The offscreen colour format: sRGB, so the GPU encodes and the PNG holds sRGB.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The largest side [`parse_size`] accepts (px).
pub const MAX_SIDE_PX: u32 = 8192;
/// The smallest side [`parse_size`] accepts (px).
pub const MIN_SIDE_PX: u32 = 16;

/// A headless device on the first adapter Vulkan offers (lavapipe on this machine), and a
/// line naming it.
pub fn headless_context() -> Result<(RenderContext, String), ViewerError> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::default(),
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
    .map_err(|e| {
        ViewerError::Gpu(format!(
            "no Vulkan adapter ({e}); without a GPU install Mesa's software driver: apt-get install mesa-vulkan-drivers"
        ))
    })?;
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("handwheel-viewer"),
        required_features: wgpu::Features::empty(),
        required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
        ..Default::default()
    }))
    .map_err(|e| ViewerError::Gpu(format!("device on {}: {e}", info.name)))?;
    let target = TargetSpec::for_adapter(&adapter, FORMAT);
    let name = format!(
        "{} ({:?}, {:?}), {}x MSAA",
        info.name, info.backend, info.device_type, target.sample_count
    );
    Ok((RenderContext::new(device, queue, target), name))
}

/// Check a size given as `WIDTHxHEIGHT`.
pub fn parse_size(text: &str) -> Result<(u32, u32), ViewerError> {
    let bad = || {
        ViewerError::invalid(
            "size",
            format!("{text:?} is not WIDTHxHEIGHT with each side {MIN_SIDE_PX}-{MAX_SIDE_PX} px"),
        )
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&w) || !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// A texture to render into and a buffer to read it back through, for one size.
pub struct Canvas {
    /// The texture's width (px).
    pub width: u32,
    /// The texture's height (px).
    pub height: u32,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row_bytes: u32,
}

impl Canvas {
    /// The texture ([`FORMAT`], single-sampled) and read-back buffer for `width` x `height` px.
    pub fn new(ctx: &RenderContext, width: u32, height: u32) -> Self {
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let padded_row_bytes =
            (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: padded_row_bytes as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            width,
            height,
            texture,
            view,
            readback,
            padded_row_bytes,
        }
    }

    /// Render the viewer's current frame and return RGBA8 (sRGB) rows, top row first.
    pub fn render(&self, viewer: &mut Viewer, rgba: &mut Vec<u8>) -> Result<(), ViewerError> {
        viewer.render(&self.view, self.width, self.height);
        let ctx = &viewer.ctx;
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row_bytes),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([encoder.finish()]);
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| ViewerError::Gpu(format!("waiting for the frame: {e}")))?;
        rx.recv()
            .map_err(|e| ViewerError::Gpu(format!("read-back never answered: {e}")))?
            .map_err(|e| ViewerError::Gpu(format!("read-back: {e}")))?;
        rgba.clear();
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| ViewerError::Gpu(format!("read-back mapping: {e}")))?;
            for row in data.chunks_exact(self.padded_row_bytes as usize) {
                rgba.extend_from_slice(&row[..4 * self.width as usize]);
            }
        }
        self.readback.unmap();
        Ok(())
    }
}

/// Write RGBA8 rows as a PNG.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), ViewerError> {
    let io = |e: std::io::Error| ViewerError::Io(format!("{}: {e}", path.display()));
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = path.with_extension("png.tmp");
    {
        let file = std::fs::File::create(&tmp).map_err(io)?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder
            .write_header()
            .map_err(|e| ViewerError::Io(format!("{}: {e}", path.display())))?;
        writer
            .write_image_data(rgba)
            .map_err(|e| ViewerError::Io(format!("{}: {e}", path.display())))?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}

/// Read a PNG as RGBA8 (the goldens and what the tests compare).
pub fn read_png(path: &Path) -> Result<(u32, u32, Vec<u8>), ViewerError> {
    let bad = |e: String| ViewerError::Io(format!("{}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = decoder.read_info().map_err(|e| bad(e.to_string()))?;
    let mut buf = vec![
        0;
        reader
            .output_buffer_size()
            .ok_or_else(|| bad("too large".into()))?
    ];
    let info = reader.next_frame(&mut buf).map_err(|e| bad(e.to_string()))?;
    buf.truncate(info.buffer_size());
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return Err(bad(format!(
            "{:?} {:?}, not 8-bit RGBA",
            info.color_type, info.bit_depth
        )));
    }
    Ok((info.width, info.height, buf))
}
