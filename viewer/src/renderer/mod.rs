//! The GPU side. Each renderer is `NAME.rs` beside `shaders/NAME.wgsl`; they share the
//! camera uniform of [`context`].

pub mod context;
pub mod geometry;
pub mod legend;
pub mod mesh;

pub use context::{RenderContext, TargetSpec};
