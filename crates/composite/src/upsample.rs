//! In-scattering rendered at a reduced resolution ([`ReducedTargets`]), brought back to full resolution by
//! nearest-depth upsampling: by this pass into the full-resolution scatter target when I_s is kept apart (or
//! bloom needs it), and otherwise inline by the tone-mapping pass.
//!
//! Per full-resolution pixel p of an image `full` pixels wide, with q = (p + ½) · reduced / full − ½ in reduced
//! texels: those of the four reduced texels around q whose view depths are within [`DEPTH_TOLERANCE`]
//! (relative) of the pixel's are blended with their bilinear weights (all four where the surface is smooth), and
//! with none agreeing the pixel takes the texel whose depth is nearest its own, so that a shaft does not bleed
//! across a silhouette. The checkerboard of nearest and farthest depths ([`crate::downsample`]) puts both sides of
//! a silhouette among any four texels.
//! [`upsample_pixel`] is the CPU twin of `nearest_depth_upsample` (`nearest_depth.wgsl`), which both passes share.

use crate::targets::{FrameTargets, ReducedTargets, ScatterOutput};
use crate::uniforms::{FrameBinding, SharedLayouts};

const SHADER: &str = include_str!("upsample.wgsl");

/// The WGSL functions of nearest-depth upsampling, as functions of the textures they read: the upsample pass and
/// the tone-mapping pass (which upsamples inline when I_s is not kept apart) both include them.
pub const NEAREST_DEPTH_WGSL: &str = include_str!("nearest_depth.wgsl");

/// Relative view-depth difference up to which the four reduced texels are blended bilinearly.
pub const DEPTH_TOLERANCE: f32 = 0.1;

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::MODEL_WGSL, crate::FULLSCREEN_WGSL, NEAREST_DEPTH_WGSL, SHADER])
}

/// View depth (along the camera's forward axis) of a WebGPU depth-buffer value, for a projection whose
/// `P[2][2]` and `P[3][2]` are `depth_from_ndc`; `far` where nothing was drawn. The twin of `linear_view_depth`
/// in `nearest_depth.wgsl`.
pub fn view_depth(depth: f32, depth_from_ndc: [f32; 2], far: f32) -> f32 {
    let denominator = depth + depth_from_ndc[0];
    if depth < 1.0 && denominator < 0.0 { (depth_from_ndc[1] / denominator).min(far) } else { far }
}

/// The reduced image an upsample reads: colour and depth, row by row.
#[derive(Clone, Copy, Debug)]
pub struct ReducedImage<'a> {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Linear RGB per texel.
    pub color: &'a [[f32; 3]],
    /// Depth-buffer values per texel.
    pub depth: &'a [f32],
}

/// The upsampled value of pixel (`x`, `y`) of a `full`-sized image (width, height) whose depth-buffer value is
/// `depth`: the CPU twin of `nearest_depth_upsample` in `nearest_depth.wgsl`.
#[allow(clippy::too_many_arguments)]
pub fn upsample_pixel(
    reduced: &ReducedImage<'_>,
    full: [u32; 2],
    x: u32,
    y: u32,
    depth: f32,
    depth_from_ndc: [f32; 2],
    far: f32,
) -> [f32; 3] {
    let scale = [reduced.width as f32 / full[0] as f32, reduced.height as f32 / full[1] as f32];
    let q = [(x as f32 + 0.5) * scale[0] - 0.5, (y as f32 + 0.5) * scale[1] - 0.5];
    let q0 = [q[0].floor(), q[1].floor()];
    let f = [q[0] - q0[0], q[1] - q0[1]];
    let z = view_depth(depth, depth_from_ndc, far);
    let tolerance = DEPTH_TOLERANCE * z;
    let weights = [(1.0 - f[0]) * (1.0 - f[1]), f[0] * (1.0 - f[1]), (1.0 - f[0]) * f[1], f[0] * f[1]];
    let (mut matched, mut matched_weight, mut nearest, mut nearest_gap) = ([0.0f32; 3], 0.0f32, [0.0f32; 3], f32::MAX);
    for (k, w) in weights.iter().enumerate() {
        let tx = (q0[0] as i32 + (k as i32 & 1)).clamp(0, reduced.width as i32 - 1) as usize;
        let ty = (q0[1] as i32 + (k as i32 >> 1)).clamp(0, reduced.height as i32 - 1) as usize;
        let i = ty * reduced.width as usize + tx;
        let c = reduced.color[i];
        let gap = (view_depth(reduced.depth[i], depth_from_ndc, far) - z).abs();
        if gap <= tolerance {
            for (m, v) in matched.iter_mut().zip(c) {
                *m += w * v;
            }
            matched_weight += w;
        }
        if gap < nearest_gap {
            nearest_gap = gap;
            nearest = c;
        }
    }
    if matched_weight > 0.0 { matched.map(|m| m / matched_weight) } else { nearest }
}

/// Writes the reduced in-scattering, upsampled, into the full-resolution scatter target (which it clears).
#[derive(Debug)]
pub struct UpsamplePass {
    /// Plain, and refining: the second leaves the pixels that [`crate::refine::needs_refinement`] says are unsure at
    /// zero.
    pipelines: [wgpu::RenderPipeline; 2],
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

impl UpsamplePass {
    /// The pipeline for `hdr` targets.
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts, hdr: wgpu::TextureFormat) -> Self {
        use crate::pipeline::{depth_texture_entry, float_texture_entry};
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("upsample"),
            entries: &[
                depth_texture_entry(0),
                depth_texture_entry(1),
                float_texture_entry(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    count: None,
                },
            ],
        });
        let module = crate::pipeline::module(device, "upsample", source());
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("upsample"),
            bind_group_layouts: &[Some(&layouts.frame), None, None, Some(&layout)],
            immediate_size: 0,
        });
        let pipelines = [false, true].map(|refine| {
            crate::pipeline::render_pipeline(
                device,
                &crate::pipeline::PipelineSpec {
                    label: "upsample",
                    layout: &pipeline_layout,
                    module: &module,
                    vertex: "vs_fullscreen",
                    fragment: "fs_upsample",
                    buffers: &[],
                    depth: None,
                    format: hdr,
                    blend: None,
                    constants: &[("REFINE", f64::from(u8::from(refine)))],
                },
            )
        });
        // nearest_depth_upsample gathers the reduced texels through it.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("upsample gather"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            ..Default::default()
        });
        Self { pipelines, layout, sampler }
    }

    /// The layout of [`Self::bind_group`], which the refine mask ([`crate::refine::RefineMaskPass`]) reads too.
    pub fn layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    /// The bind group reading `reduced` and the full-resolution depth of `targets`.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        targets: &FrameTargets,
        reduced: &ReducedTargets,
    ) -> wgpu::BindGroup {
        let view = wgpu::BindingResource::TextureView;
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("upsample"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: view(&targets.depth.view) },
                wgpu::BindGroupEntry { binding: 1, resource: view(&reduced.depth.view) },
                wgpu::BindGroupEntry { binding: 2, resource: view(&reduced.color.view) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        })
    }

    /// Records the pass, writing `output` (the full-resolution scatter target, kept apart) whole; with `refine`,
    /// zero where [`crate::refine::needs_refinement`].
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        output: ScatterOutput<'_>,
        frame: &FrameBinding,
        group: &wgpu::BindGroup,
        refine: bool,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("upsample"),
            color_attachments: &[crate::pipeline::color_attachment(output.color, Some(wgpu::Color::TRANSPARENT))],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipelines[usize::from(refine)]);
        pass.set_bind_group(0, &frame.bind_group, &[]);
        pass.set_bind_group(3, group, &[]);
        pass.draw(0..3, 0..1);
    }
}
