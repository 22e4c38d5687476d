//! The output pass: surfaces plus in-scattering, optional bloom, tone curve, sRGB for display.

use crate::bloom::BloomChain;
use crate::targets::{FrameTargets, ReducedTargets};

const SHADER: &str = include_str!("tonemap.wgsl");

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::FULLSCREEN_WGSL, crate::upsample::NEAREST_DEPTH_WGSL, SHADER])
}

/// How the HDR image becomes a display image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToneSettings {
    /// Bloom mix, 0 (off) to 1. Default 0.
    pub bloom: f32,
    /// Apply the ACES filmic curve (default) or just clamp.
    pub filmic: bool,
}

impl Default for ToneSettings {
    fn default() -> Self {
        Self { bloom: 0.0, filmic: true }
    }
}

/// Where the tone-mapping pass finds the in-scattering I_s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScatterInput {
    /// The scattering passes added it to the surfaces.
    AddedToSurfaces,
    /// In the full-resolution scatter target, kept apart.
    Separate,
    /// In the reduced targets, to be upsampled here by nearest depth ([`crate::upsample`]), for a projection whose
    /// `P[2][2]` and `P[3][2]` are `depth_from_ndc` and whose far plane is `far`.
    Reduced {
        /// The projection's `P[2][2]` and `P[3][2]`.
        depth_from_ndc: [f32; 2],
        /// The far plane's distance.
        far: f32,
        /// Whether the pixels whose upsample is unsure ([`crate::refine::needs_refinement`]) were drawn again
        /// at full resolution into the surfaces: they take nothing from the reduced targets.
        refined: bool,
    },
}

/// Draws the display image into any colour target.
#[derive(Debug)]
pub struct TonemapPass {
    /// Indexed by [`variant`]: one per place I_s is in and with or without bloom, each compiled on first use. A
    /// variant does not carry the code it does not run, which on lavapipe costs even where a branch is not taken
    /// (at 512², 2–4 ms a frame for the refinement's test when it was computed here, and about 1 ms for the rest:
    /// `docs/benchmarks.md`); the refined variant reads the refinement mask instead.
    pipelines: [std::sync::OnceLock<wgpu::RenderPipeline>; 8],
    device: wgpu::Device,
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    output: wgpu::TextureFormat,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    params: wgpu::Buffer,
    encode_srgb: bool,
}

impl TonemapPass {
    /// A pipeline writing `output` (an sRGB format is encoded by the hardware; otherwise the shader encodes).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, output: wgpu::TextureFormat) -> Self {
        use crate::pipeline::{depth_texture_entry as depth, float_texture_entry as texture};
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(32),
                    },
                    count: None,
                },
                texture(1),
                texture(2),
                texture(3),
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    count: None,
                },
                depth(5),
                depth(6),
                texture(7),
                depth(8),
            ],
        });
        let module = crate::pipeline::module(device, "tonemap", source());
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tonemap"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("tonemap"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            ..Default::default()
        });
        let params = shafts_gpu::buffer_with_data(
            device,
            queue,
            "tonemap params",
            &[0; 32],
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        Self {
            pipelines: Default::default(),
            device: device.clone(),
            module,
            pipeline_layout,
            output,
            layout,
            sampler,
            params,
            encode_srgb: !output.is_srgb(),
        }
    }

    /// The pipeline of `variant`'s index, compiled on first use.
    fn pipeline(&self, index: usize) -> &wgpu::RenderPipeline {
        self.pipelines[index].get_or_init(|| {
            let flag = |on: bool| f64::from(u8::from(on));
            let input = index / 2;
            crate::pipeline::render_pipeline(
                &self.device,
                &crate::pipeline::PipelineSpec {
                    label: "tonemap",
                    layout: &self.pipeline_layout,
                    module: &self.module,
                    vertex: "vs_fullscreen",
                    fragment: "fs_tonemap",
                    buffers: &[],
                    depth: None,
                    format: self.output,
                    blend: None,
                    constants: &[
                        ("SEPARATE_SCATTER", flag(input == 1)),
                        ("INLINE_UPSAMPLE", flag(input >= 2)),
                        ("REFINED_UPSAMPLE", flag(input == 3)),
                        ("BLOOM", flag(index % 2 == 1)),
                        ("ENCODE_SRGB", flag(self.encode_srgb)),
                    ],
                },
            )
        })
    }

    /// The bind group reading `targets`, `bloom` and, when the in-scattering is drawn at a reduced resolution,
    /// `reduced` (upsampled here unless I_s is kept apart).
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        targets: &FrameTargets,
        bloom: &BloomChain,
        reduced: Option<&ReducedTargets>,
    ) -> wgpu::BindGroup {
        // Without reduced targets the shader reads none of these: any views of the right kinds will do.
        let (reduced_depth, reduced_color) =
            reduced.map_or((&targets.depth.view, &targets.surface.view), |r| (&r.depth.view, &r.color.view));
        let refine_mask = reduced.and_then(|r| r.refine_mask.as_ref()).map_or(&targets.depth.view, |m| &m.view);
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.params.as_entire_binding() },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&targets.surface.view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&targets.scatter_target().view),
                },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(bloom.result()) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&targets.depth.view) },
                wgpu::BindGroupEntry { binding: 6, resource: wgpu::BindingResource::TextureView(reduced_depth) },
                wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::TextureView(reduced_color) },
                wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::TextureView(refine_mask) },
            ],
        })
    }

    /// Uploads the settings, for a frame whose I_s is where `scatter` says.
    pub fn prepare(&self, queue: &wgpu::Queue, settings: &ToneSettings, bloom_levels: u32, scatter: ScatterInput) {
        let depth = match scatter {
            ScatterInput::AddedToSurfaces | ScatterInput::Separate => [0.0; 3],
            ScatterInput::Reduced { depth_from_ndc, far, .. } => [depth_from_ndc[0], depth_from_ndc[1], far],
        };
        let values = [
            settings.bloom.clamp(0.0, 1.0),
            1.0 / bloom_levels.max(1) as f32,
            0.0,
            f32::from(u8::from(!settings.filmic)),
            depth[0],
            depth[1],
            depth[2],
            0.0,
        ];
        queue.write_buffer(&self.params, 0, bytemuck::cast_slice(&values));
    }

    /// Records the pass into `output`, for a frame whose I_s is where `scatter` says, with `settings` (as given to
    /// [`Self::prepare`]).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        group: &wgpu::BindGroup,
        output: &wgpu::TextureView,
        settings: &ToneSettings,
        scatter: ScatterInput,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("tonemap"),
            color_attachments: &[crate::pipeline::color_attachment(output, Some(wgpu::Color::BLACK))],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(self.pipeline(variant(settings, scatter)));
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// The pipeline variant for a frame whose I_s is where `scatter` says, with `settings`: 2 × (I_s added to the
/// surfaces 0, kept apart 1, reduced 2, reduced with the refined pixels left out 3) + (bloom on).
fn variant(settings: &ToneSettings, scatter: ScatterInput) -> usize {
    let input = match scatter {
        ScatterInput::AddedToSurfaces => 0,
        ScatterInput::Separate => 1,
        ScatterInput::Reduced { refined, .. } => 2 + usize::from(refined),
    };
    2 * input + usize::from(settings.bloom > 0.0)
}
