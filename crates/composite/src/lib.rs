#![doc = include_str!("../README.md")]

pub mod bloom;
pub mod downsample;
mod pipeline;
pub mod raymarch;
pub mod refine;
pub mod scatter;
pub mod surface;
pub mod targets;
pub mod tonemap;
pub mod uniforms;
pub mod upsample;

/// The WGSL port of the shading model shared by every pass (groups 0 and 1).
pub const MODEL_WGSL: &str = include_str!("model.wgsl");

/// The full-screen triangle vertex shader.
pub const FULLSCREEN_WGSL: &str = include_str!("fullscreen.wgsl");

/// Additive blending: the planes and lights sum into the colour buffer (eq. 6).
pub const ADDITIVE: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Max,
    },
};

/// Every WGSL module the crate compiles, by name, for validation.
pub fn shader_sources() -> Vec<(&'static str, String)> {
    vec![
        ("surface", surface::source()),
        ("raymarch", raymarch::source()),
        ("scatter", scatter::source()),
        ("bloom", bloom::source()),
        ("tonemap", tonemap::source()),
        ("downsample", downsample::source()),
        ("upsample", upsample::source()),
        ("refine mask", refine::source()),
    ]
}
