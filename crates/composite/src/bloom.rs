//! Bloom, optional per scene: a downsample chain of the HDR image and a tent-filtered upsample back up it.

use crate::targets::FrameTargets;

const SHADER: &str = include_str!("bloom.wgsl");

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::FULLSCREEN_WGSL, SHADER])
}

/// The bloom chain's format.
pub const BLOOM_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The most levels the chain has (each half the size of the last, the first half the frame's).
pub const MAX_LEVELS: u32 = 6;

/// Pipelines of the bloom chain.
#[derive(Debug)]
pub struct BloomPass {
    downsample: wgpu::RenderPipeline,
    upsample: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

/// The chain's textures and bind groups for one frame size.
#[derive(Debug)]
pub struct BloomChain {
    texture: wgpu::Texture,
    views: Vec<wgpu::TextureView>,
    down_groups: Vec<wgpu::BindGroup>,
    up_groups: Vec<wgpu::BindGroup>,
    _buffers: Vec<wgpu::Buffer>,
}

impl BloomChain {
    /// The first (half-resolution) level, which holds the result.
    pub fn result(&self) -> &wgpu::TextureView {
        &self.views[0]
    }

    /// How many levels.
    pub fn levels(&self) -> u32 {
        self.views.len() as u32
    }

    /// Bytes of GPU memory held.
    pub fn memory_bytes(&self) -> u64 {
        (0..self.texture.mip_level_count())
            .map(|mip| {
                let w = (self.texture.width() >> mip).max(1);
                let h = (self.texture.height() >> mip).max(1);
                u64::from(w) * u64::from(h) * 8
            })
            .sum()
    }
}

impl BloomPass {
    /// The pipelines.
    pub fn new(device: &wgpu::Device) -> Self {
        let texture_entry = |binding| shafts_gpu::unfilterable_texture_entry(binding, wgpu::ShaderStages::FRAGMENT);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(16),
                    },
                    count: None,
                },
                texture_entry(1),
                texture_entry(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    count: None,
                },
            ],
        });
        let module = crate::pipeline::module(device, "bloom", source());
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("bloom"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let make = |entry: &str, blend: Option<wgpu::BlendState>| {
            crate::pipeline::render_pipeline(
                device,
                &crate::pipeline::PipelineSpec {
                    label: entry,
                    layout: &pipeline_layout,
                    module: &module,
                    vertex: "vs_fullscreen",
                    fragment: entry,
                    buffers: &[],
                    depth: None,
                    format: BLOOM_FORMAT,
                    blend,
                    constants: &[],
                },
            )
        };
        // Filtering is done by explicit tap positions on a nearest sampler, so Rgba32Float sources need no
        // filterable-float feature.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("bloom"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            ..Default::default()
        });
        Self {
            downsample: make("fs_downsample", None),
            upsample: make("fs_upsample", Some(crate::ADDITIVE)),
            layout,
            sampler,
        }
    }

    /// The chain for `targets`' size.
    pub fn create_chain(&self, device: &wgpu::Device, queue: &wgpu::Queue, targets: &FrameTargets) -> BloomChain {
        let (w, h) = ((targets.width / 2).max(1), (targets.height / 2).max(1));
        let levels = (w.min(h).max(1).ilog2() + 1).clamp(1, MAX_LEVELS);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("bloom"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: BLOOM_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let views: Vec<wgpu::TextureView> = (0..levels)
            .map(|mip| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    base_mip_level: mip,
                    mip_level_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let mut buffers = Vec::new();
        let mut group = |a: &wgpu::TextureView, b: &wgpu::TextureView, texel: [f32; 2], two: bool| {
            let buffer = shafts_gpu::buffer_with_data(
                device,
                queue,
                "bloom params",
                bytemuck::cast_slice(&[texel[0], texel[1], f32::from(u8::from(two)), 0.0]),
                wgpu::BufferUsages::UNIFORM,
            );
            let g = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("bloom"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(a) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(b) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                ],
            });
            buffers.push(buffer);
            g
        };
        let texel = |width: u32, height: u32| [1.0 / width as f32, 1.0 / height as f32];
        let mut down_groups = vec![group(
            &targets.surface.view,
            &targets.scatter_target().view,
            texel(targets.width, targets.height),
            targets.scatter.is_some(),
        )];
        for mip in 1..levels as usize {
            let (sw, sh) = ((w >> (mip - 1)).max(1), (h >> (mip - 1)).max(1));
            down_groups.push(group(&views[mip - 1], &views[mip - 1], texel(sw, sh), false));
        }
        let mut up_groups = Vec::new();
        for (mip, view) in views.iter().enumerate().skip(1) {
            let (sw, sh) = ((w >> mip).max(1), (h >> mip).max(1));
            up_groups.push(group(view, view, texel(sw, sh), false));
        }
        BloomChain { texture, views, down_groups, up_groups, _buffers: buffers }
    }

    /// Records the chain: down from the HDR targets, then back up into [`BloomChain::result`].
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, chain: &BloomChain) -> u32 {
        let mut draws = 0;
        let mut draw = |pipeline: &wgpu::RenderPipeline,
                        target: &wgpu::TextureView,
                        group: &wgpu::BindGroup,
                        clear: bool| {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("bloom"),
                color_attachments: &[crate::pipeline::color_attachment(target, clear.then_some(wgpu::Color::BLACK))],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
            draws += 1;
        };
        for (mip, group) in chain.down_groups.iter().enumerate() {
            draw(&self.downsample, &chain.views[mip], group, true);
        }
        for mip in (1..chain.views.len()).rev() {
            draw(&self.upsample, &chain.views[mip - 1], &chain.up_groups[mip - 1], false);
        }
        draws
    }
}
