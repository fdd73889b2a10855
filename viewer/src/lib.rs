//! handwheel's viewer: one wgpu renderer for the studio page (WASM, WebGPU or WebGL2) and
//! for offscreen snapshots (native, Vulkan; Mesa's lavapipe where there is no GPU).
//!
//! Layout, after Rerun's `re_renderer`:
//! - [`scene`]: what is drawn, from the server's protocol messages (`Meta`, `Frame`, the
//!   same JSON in both builds): the arm, its muscles and the wheel ([`scene::arm`]), the
//!   road and the car ([`scene::road`]), the cameras ([`scene::camera`]);
//! - [`renderer`]: the GPU side, each renderer in `src/renderer/NAME.rs` beside
//!   the top-level `shaders/NAME.wgsl`, the shared WGSL in `shaders/common.wgsl`
//!   ([`shaders`]);
//! - [`viewer::Viewer`]: one frame is a short pipeline: build the instances, upload, draw
//!   each view into its viewport, resolve;
//! - the edges: [`offscreen`] (PNG snapshots of a recording, native) and `web`
//!   (wasm-bindgen API for the page).

#![warn(missing_docs)]

pub mod renderer;
pub mod scene;
pub mod shaders;
pub mod viewer;

#[cfg(not(target_arch = "wasm32"))]
pub mod offscreen;
#[cfg(not(target_arch = "wasm32"))]
pub mod recording;
#[cfg(target_arch = "wasm32")]
pub mod web;

/// Everything that can go wrong, with the field or stage it concerns.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// Bad input from a user or a message: the field and what is allowed.
    #[error("{field}: {message}")]
    Invalid {
        /// The field at fault.
        field: String,
        /// What is wrong with it and what is allowed.
        message: String,
    },
    /// No adapter, device or surface.
    #[error("graphics: {0}")]
    Gpu(String),
    /// Files.
    #[error("{0}")]
    Io(String),
}

impl ViewerError {
    /// A [`ViewerError::Invalid`] about `field`.
    pub fn invalid(field: &str, message: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.to_string(),
            message: message.into(),
        }
    }
}
