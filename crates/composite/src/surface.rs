//! The surface pass: scene meshes lit by each light, shadowed, attenuated by the medium (the first term of eq. 1).

use crate::targets::{DEPTH_FORMAT, FrameTargets};
use crate::uniforms::{FrameBinding, LightBinding, SharedLayouts};
use glam::Mat4;
use shafts_gpu::{GpuMesh, MeshVertex};
use shafts_model::SurfaceMaterial;
use shafts_shadow::{ShadowMap, ShadowPass};
use wgpu::util::DeviceExt;

const SHADER: &str = include_str!("surface.wgsl");

/// The WGSL of the pass, as compiled (model + visibility + surface).
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::MODEL_WGSL, shafts_shadow::VISIBILITY_WGSL, SHADER])
}

/// `Instance` in `surface.wgsl`: 144 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct InstanceUniform {
    model: [f32; 16],
    normal: [f32; 16],
    base_color: [f32; 4],
    surface: [f32; 4],
    emissive: [f32; 4],
}

/// An sRGB RGBA8 texture of a mesh's material: its base colour or its emission.
#[derive(Clone, Debug)]
pub struct SurfaceTexture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// sRGB-encoded RGBA8 texels, row by row (glTF base-colour textures are sRGB).
    pub rgba8_srgb: Vec<u8>,
}

/// A mesh to place in the scene with its material ([`SurfacePass::create_instances`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InstanceDesc {
    /// Index of the mesh in the slice given to [`SurfacePass::record`].
    pub mesh: usize,
    /// Local-to-world transform.
    pub transform: Mat4,
    /// Base colour factor, metallic, roughness and emission ([`shafts_model::surface`]).
    pub material: SurfaceMaterial,
    /// Index of its base-colour texture in the slice given to [`SurfacePass::create_instances`].
    pub texture: Option<usize>,
    /// Index of its emissive texture in the same slice.
    pub emissive_texture: Option<usize>,
}

/// The scene's mesh instances, ready to draw: their transforms and materials in one storage buffer indexed by the
/// draw's instance index, and one bind group per pair of base-colour and emissive textures, the draws sorted by
/// it. Switching bind
/// groups per draw costs about 2 ms a draw on lavapipe; drawing with another instance index costs nearly nothing.
#[derive(Debug, Default)]
pub struct SurfaceInstances {
    /// One per pair of textures in use (the first for untextured instances).
    groups: Vec<wgpu::BindGroup>,
    /// (mesh, bind group, instance index), sorted by bind group.
    draws: Vec<(usize, usize, u32)>,
}

impl SurfaceInstances {
    /// How many instances there are.
    pub fn len(&self) -> usize {
        self.draws.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.draws.is_empty()
    }
}

impl InstanceUniform {
    fn new(desc: &InstanceDesc, textured: bool, emissive_textured: bool) -> Self {
        let m = &desc.material;
        let [r, g, b] = m.base_color;
        let [er, eg, eb] = m.emissive;
        Self {
            model: desc.transform.to_cols_array(),
            normal: desc.transform.inverse().transpose().to_cols_array(),
            base_color: [r, g, b, f32::from(u8::from(textured))],
            surface: [m.metallic, m.roughness, f32::from(u8::from(emissive_textured)), 0.0],
            emissive: [er, eg, eb, 0.0],
        }
    }
}

/// The PCF radii (0, 1, …) whose surface pipelines have the radius as a constant, so that the filter's loops unroll
/// (`PCF_RADIUS` in the visibility WGSL); a larger radius is read from the map.
pub const FIXED_PCF_RADII: usize = 4;

/// Draws lit surfaces into [`FrameTargets::surface`] and [`FrameTargets::depth`].
#[derive(Debug)]
pub struct SurfacePass {
    /// Depth only: the nearest surface's depth, before any light is shaded.
    depth_pipeline: wgpu::RenderPipeline,
    /// Indexed by whether the draws may have textures (the untextured instances' sample none), then by 4 × (a spot
    /// 0, a point light 1, a directional light 2) + 2 × (first light) + (map bound), then by the shadow map's PCF
    /// radius up to [`FIXED_PCF_RADII`] − 1 (the last slot for any larger, read from the map); each compiled on
    /// first use. The spot's and the directional light's know their map has one layer. The number of fog volumes
    /// stays a uniform here: as a constant (`FOG_VOLUMES`) it made these passes slower on lavapipe, though their
    /// instructions were fewer (`docs/benchmarks.md`, "Observations").
    pipelines: [[[std::sync::OnceLock<wgpu::RenderPipeline>; FIXED_PCF_RADII + 1]; 12]; 2],
    device: wgpu::Device,
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    hdr: wgpu::TextureFormat,
    map_filtering: (&'static str, f64),
    instance_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    white: wgpu::TextureView,
}

/// The blend of every light's pass after the first: it adds the light's colour times the target's alpha, which the
/// first light's pass set to the surface's β(T) (surface.wgsl), and keeps that alpha.
const LATER_LIGHT_BLEND: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::DstAlpha,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::Zero,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
};

impl SurfacePass {
    /// The pipelines (for the first light or a later one; a spot, a point light or a directional light; with and
    /// without an illumination map) for `hdr` targets.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &SharedLayouts,
        shadow: &ShadowPass,
        hdr: wgpu::TextureFormat,
    ) -> Self {
        let texture_entry = |binding| shafts_gpu::filterable_texture_entry(binding, wgpu::ShaderStages::FRAGMENT);
        let instance_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("surface instance"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<InstanceUniform>() as u64),
                    },
                    count: None,
                },
                texture_entry(1),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                texture_entry(3),
            ],
        });
        let module = crate::pipeline::module(device, "surface", source());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("surface"),
            bind_group_layouts: &[
                Some(&layouts.frame),
                Some(&layouts.light),
                Some(shadow.lookup_layout()),
                Some(&instance_layout),
            ],
            immediate_size: 0,
        });
        let depth_pipeline = depth_pipeline(device, layouts, &instance_layout, &module);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base colour"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let white = SurfaceTexture { width: 1, height: 1, rgba8_srgb: vec![255; 4] };
        let white = upload_texture(device, queue, "white", &white);
        Self {
            depth_pipeline,
            pipelines: Default::default(),
            device: device.clone(),
            module,
            layout,
            hdr,
            map_filtering: layouts.map_filtering_constant(),
            instance_layout,
            sampler,
            white,
        }
    }

    /// The light pass's pipeline of `index` and PCF radius `pcf_radius`, for textured draws or not (see
    /// [`Self::pipelines`]), compiled on first use.
    fn pipeline(&self, index: usize, pcf_radius: u32, textured: bool) -> &wgpu::RenderPipeline {
        let slot = (pcf_radius as usize).min(FIXED_PCF_RADII);
        self.pipelines[usize::from(textured)][index][slot].get_or_init(|| {
            let (kind, first, use_map) = (index / 4, index % 4 >= 2, index % 2 == 1);
            let fixed_radius = if slot < FIXED_PCF_RADII { slot as f64 } else { -1.0 };
            let constants = [
                ("DIRECTIONAL", f64::from(u8::from(kind == 2))),
                ("LIGHT_KIND", kind as f64),
                ("SHADOW_ONE_LAYER", f64::from(u8::from(kind != 1))),
                ("PCF_RADIUS", fixed_radius),
                ("USE_MAP", f64::from(u8::from(use_map))),
                self.map_filtering,
                ("FIRST_LIGHT", f64::from(u8::from(first))),
                ("TEXTURED", f64::from(u8::from(textured))),
                ("AMBIENT", f64::from(shafts_model::surface::AMBIENT)),
            ];
            crate::pipeline::render_pipeline(
                &self.device,
                &crate::pipeline::PipelineSpec {
                    label: "surface",
                    layout: &self.layout,
                    module: &self.module,
                    vertex: "vs_main",
                    fragment: "fs_main",
                    buffers: &[Some(MeshVertex::LAYOUT)],
                    // The depth pass has drawn the nearest surface's depth: each light shades that surface only,
                    // once a pixel (its clip position is `@invariant`, so the depths agree exactly).
                    depth: Some(wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(false),
                        depth_compare: Some(wgpu::CompareFunction::LessEqual),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    format: self.hdr,
                    blend: (!first).then_some(LATER_LIGHT_BLEND),
                    constants: &constants,
                },
            )
        })
    }

    /// The instances `descs`, whose textures index `textures`; an index past its end draws untextured.
    pub fn create_instances(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        descs: &[InstanceDesc],
        textures: &[SurfaceTexture],
    ) -> SurfaceInstances {
        let valid = |t: Option<usize>| t.filter(|&t| t < textures.len());
        let data: Vec<InstanceUniform> = descs
            .iter()
            .map(|d| InstanceUniform::new(d, valid(d.texture).is_some(), valid(d.emissive_texture).is_some()))
            .collect();
        let buffer = (!data.is_empty()).then(|| {
            shafts_gpu::buffer_with_data(
                device,
                queue,
                "surface instances",
                bytemuck::cast_slice(&data),
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            )
        });
        // One bind group per pair of textures in use; group 0 is the untextured one.
        let mut pairs: Vec<(Option<usize>, Option<usize>)> = vec![(None, None)];
        let group_of: Vec<usize> = descs
            .iter()
            .map(|d| {
                let pair = (valid(d.texture), valid(d.emissive_texture));
                pairs.iter().position(|&p| p == pair).unwrap_or_else(|| {
                    pairs.push(pair);
                    pairs.len() - 1
                })
            })
            .collect();
        let mut views: Vec<Option<wgpu::TextureView>> = (0..textures.len()).map(|_| None).collect();
        for &(base, emissive) in &pairs {
            for t in [base, emissive].into_iter().flatten() {
                if views[t].is_none() {
                    views[t] = Some(upload_texture(device, queue, "surface texture", &textures[t]));
                }
            }
        }
        let view = |t: Option<usize>| t.and_then(|t| views[t].as_ref()).unwrap_or(&self.white);
        let groups = match &buffer {
            None => Vec::new(),
            Some(buffer) => pairs
                .iter()
                .map(|&(base, emissive)| {
                    device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("surface instances"),
                        layout: &self.instance_layout,
                        entries: &[
                            wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: wgpu::BindingResource::TextureView(view(base)),
                            },
                            wgpu::BindGroupEntry {
                                binding: 2,
                                resource: wgpu::BindingResource::Sampler(&self.sampler),
                            },
                            wgpu::BindGroupEntry {
                                binding: 3,
                                resource: wgpu::BindingResource::TextureView(view(emissive)),
                            },
                        ],
                    })
                })
                .collect(),
        };
        let mut draws: Vec<(usize, usize, u32)> =
            descs.iter().zip(&group_of).enumerate().map(|(i, (d, &g))| (d.mesh, g, i as u32)).collect();
        draws.sort_by_key(|&(_, group, index)| (group, index));
        // The bind groups keep the buffer alive.
        SurfaceInstances { groups, draws }
    }

    /// Records the depth pass, which clears the depth and draws the nearest surface's, then one pass per light
    /// (the first clears the colour) adding that light's contribution to the nearest surface alone: the costly
    /// shading runs once a pixel and light, whatever the overdraw. With no lights it still clears, so both
    /// targets are valid. Returns the number of draws.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        frame: &FrameBinding,
        lights: &[(&LightBinding, &ShadowMap)],
        meshes: &[GpuMesh],
        instances: &SurfaceInstances,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> u32 {
        // The timestamps span every pass: the start of the depth pass to the end of the last light's.
        let (start, end) = match timestamps {
            Some(t) => (
                Some(wgpu::RenderPassTimestampWrites {
                    query_set: t.query_set,
                    beginning_of_pass_write_index: t.beginning_of_pass_write_index,
                    end_of_pass_write_index: None,
                }),
                Some(wgpu::RenderPassTimestampWrites {
                    query_set: t.query_set,
                    beginning_of_pass_write_index: None,
                    end_of_pass_write_index: t.end_of_pass_write_index,
                }),
            ),
            None => (None, None),
        };
        let mut draws = 0;
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("surface depth"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth.view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: start,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.depth_pipeline);
            pass.set_bind_group(0, &frame.bind_group, &[]);
            draws += self.draw_instances(&mut pass, meshes, instances, None);
        }
        let passes = lights.len().max(1);
        let mut end = end;
        for i in 0..passes {
            let first = i == 0;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("surfaces"),
                color_attachments: &[crate::pipeline::color_attachment(
                    &targets.surface.view,
                    first.then_some(wgpu::Color::BLACK),
                )],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth.view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: if i + 1 == passes { end.take() } else { None },
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let Some((light, shadow)) = lights.get(i) else {
                continue;
            };
            let kind = if light.is_directional() { 2 } else { usize::from(shadow.layers() != 1) };
            let index = 4 * kind + 2 * usize::from(first) + usize::from(light.has_map());
            pass.set_bind_group(0, &frame.bind_group, &[]);
            pass.set_bind_group(1, &light.bind_group, &[]);
            pass.set_bind_group(2, shadow.bind_group(), &[]);
            draws += self.draw_instances(&mut pass, meshes, instances, Some((index, shadow.settings().pcf_radius)));
        }
        draws
    }

    /// Draws every instance into `pass`, groups 0–2 already set; returns the number of draws. `light`: a light
    /// pass's pipeline index and PCF radius, whose pipeline is set with each instance group's textures, the
    /// untextured group's sampling none; `None`: the pipeline is already set.
    fn draw_instances(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        meshes: &[GpuMesh],
        instances: &SurfaceInstances,
        light: Option<(usize, u32)>,
    ) -> u32 {
        let mut draws = 0;
        let mut bound = None;
        for &(mesh, group, index) in &instances.draws {
            let (Some(mesh), Some(bind_group)) = (meshes.get(mesh), instances.groups.get(group)) else {
                continue;
            };
            if mesh.index_count == 0 {
                continue;
            }
            if bound != Some(group) {
                let textured = group != 0;
                if let Some((index, pcf_radius)) = light
                    && bound.is_none_or(|b| (b != 0) != textured)
                {
                    pass.set_pipeline(self.pipeline(index, pcf_radius, textured));
                }
                pass.set_bind_group(3, bind_group, &[]);
                bound = Some(group);
            }
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, index..index + 1);
            draws += 1;
        }
        draws
    }
}

/// The depth pass's pipeline: `vs_main` alone, with the frame in group 0 and the instances in group 3.
fn depth_pipeline(
    device: &wgpu::Device,
    layouts: &SharedLayouts,
    instance_layout: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("surface depth"),
        bind_group_layouts: &[Some(&layouts.frame), None, None, Some(instance_layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("surface depth"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(MeshVertex::LAYOUT)],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

/// A base-colour texture on the GPU, sRGB RGBA8 without mips, and its view.
fn upload_texture(device: &wgpu::Device, queue: &wgpu::Queue, label: &str, t: &SurfaceTexture) -> wgpu::TextureView {
    device
        .create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: t.width, height: t.height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &t.rgba8_srgb,
        )
        .create_view(&Default::default())
}
