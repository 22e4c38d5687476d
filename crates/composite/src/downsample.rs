//! The scene depth at a reduced resolution, for in-scattering rendered at a fraction of the image's size
//! ([`crate::targets::ReducedTargets`]): each reduced texel holds the nearest depth of the full-resolution pixels
//! in its footprint, or the farthest on the odd squares of a checkerboard ((x + y) odd), so that any 2×2 reduced
//! texels hold both sides of a silhouette for the nearest-depth upsample ([`crate::upsample`]). The divisor is
//! the frame uniform's (`FrameParams::scatter_divisor`).

use crate::targets::{DEPTH_FORMAT, FrameTargets, ReducedTargets};
use crate::uniforms::{FrameBinding, SharedLayouts};

const SHADER: &str = include_str!("downsample.wgsl");

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::MODEL_WGSL, crate::FULLSCREEN_WGSL, SHADER])
}

/// The first full-resolution pixel (per axis) of reduced texel `texel`'s footprint, for an image of `full`
/// pixels reduced to `reduced` texels: the footprint of texel i is [footprint_start(i), footprint_start(i + 1)).
pub fn footprint_start(texel: u32, full: u32, reduced: u32) -> u32 {
    (texel * full / reduced).min(full)
}

/// The depth reduced texel (`x`, `y`) holds for `full` (row by row, `width`×`height`) reduced by `divisor`: the
/// nearest of its footprint, or the farthest where x + y is odd. The CPU twin of `fs_downsample_depth`.
pub fn footprint_depth(full: &[f32], width: u32, height: u32, divisor: u32, x: u32, y: u32) -> f32 {
    let (rw, rh) = (width.div_ceil(divisor), height.div_ceil(divisor));
    let (mut nearest, mut farthest) = (1.0f32, 0.0f32);
    for py in footprint_start(y, height, rh)..footprint_start(y + 1, height, rh) {
        for px in footprint_start(x, width, rw)..footprint_start(x + 1, width, rw) {
            let d = full[(py * width + px) as usize];
            nearest = nearest.min(d);
            farthest = farthest.max(d);
        }
    }
    if (x + y) % 2 == 1 { farthest } else { nearest }
}

/// Writes [`ReducedTargets::depth`] from the full-resolution scene depth.
#[derive(Debug)]
pub struct DepthDownsamplePass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl DepthDownsamplePass {
    /// The pipeline.
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth downsample"),
            entries: &[crate::pipeline::depth_texture_entry(0)],
        });
        let module = crate::pipeline::module(device, "depth downsample", source());
        let pipeline = crate::pipeline::depth_only_pipeline(
            device,
            "depth downsample",
            &layouts.frame,
            &layout,
            &module,
            "fs_downsample_depth",
            DEPTH_FORMAT,
        );
        Self { pipeline, layout }
    }

    /// The bind group reading the full-resolution depth of `targets`.
    pub fn bind_group(&self, device: &wgpu::Device, targets: &FrameTargets) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("depth downsample"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&targets.depth.view),
            }],
        })
    }

    /// Records the pass into `reduced.depth`.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        reduced: &ReducedTargets,
        frame: &FrameBinding,
        group: &wgpu::BindGroup,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        crate::pipeline::record_depth_only(
            encoder,
            "depth downsample",
            &reduced.depth.view,
            &self.pipeline,
            frame,
            group,
            timestamps,
        );
    }
}
