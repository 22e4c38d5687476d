//! The passes that make a shafts frame, each a module with its WGSL beside it:
//!
//! - [`surface`]: scene meshes lit by each light, shadowed, masked by its illumination map and attenuated by the
//!   medium — the first term of eq. (1), I_o β(T).
//! - [`scatter`]: the paper's sampling planes (`shafts-planes`), drawn additively into the in-scattering target (or onto
//!   and depth-tested against the scene, with per-vertex or per-fragment ξ — the second term, I_s.
//! - [`raymarch`]: the per-pixel ray march of I_s, the baseline.
//! - [`downsample`] and [`upsample`]: in-scattering at a reduced resolution — the scene depth reduced to the
//!   nearest depth per texel before, nearest-depth upsampling onto the full-resolution target after.
//! - [`bloom`] and [`tonemap`]: the optional bloom chain, the tone curve and sRGB output.
//!
//! Every pass shares `model.wgsl` ([`MODEL_WGSL`]), a line-for-line port of `shafts-model`'s f32 functions,
//! and the shadow lookup of `shafts-shadow`. Bind groups: 0 = frame ([`uniforms::FrameUniform`]), 1 = light and
//! map ([`uniforms::LightUniform`]), 2 = shadow map, 3 = the pass's own.
//!
//! ```no_run
//! use shafts_composite::{targets::{hdr_format, FrameTargets}, uniforms::SharedLayouts};
//! let gpu = shafts_gpu::GpuContext::headless()?;
//! let layouts = SharedLayouts::new(&gpu.device);
//! let shadow = shafts_shadow::ShadowPass::new(&gpu.device);
//! let raymarch = shafts_composite::raymarch::RaymarchPass::new(&gpu.device, &layouts, &shadow, hdr_format(&gpu.device));
//! let targets = FrameTargets::new(&gpu.device, 128, 128, hdr_format(&gpu.device), true);
//! let _depth = raymarch.depth_bind_group(&gpu.device, &targets.depth.view);
//! # Ok::<(), shafts_gpu::GpuError>(())
//! ```
//!
//! # Conventions
//!
//! HDR targets hold exposed linear radiance: each pass multiplies by the frame's exposure before writing, so that
//! values stay inside f16 range; divide by it to get scene-referred values. Depth is WebGPU's 0..1, less is
//! nearer. Colours are linear RGB until the tone-mapping pass.

pub mod bloom;
pub mod downsample;
mod pipeline;
pub mod raymarch;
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
    ]
}
