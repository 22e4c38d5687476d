#![doc = include_str!("../README.md")]

use glam::{Mat4, Vec3, Vec4};
use shafts_gpu::{GpuMesh, MeshBounds, MeshVertex};
use shafts_model::Light;
use std::hash::{Hash, Hasher};

mod fit;
pub mod lookup;
pub mod range;
pub mod raster;
pub use fit::{OrientedBox, directional_view_projection, frustum_box_intersection};
pub use range::{DepthRange, DepthRangePass, depth_range_pyramid};
pub use raster::{CpuShadowMap, rasterize_layer};

/// The visibility lookup, to include in passes that evaluate H. Its bindings live in group 2:
/// 0 = `ShadowData` uniform, 1 = `texture_depth_2d_array`, 2 = `sampler_comparison`, 3 = a directional light's depth
/// range pyramid, `texture_2d<f32>` ([`range`]) ([`ShadowPass::lookup_layout`]).
pub const VISIBILITY_WGSL: &str = include_str!("visibility.wgsl");

/// The bind group index [`VISIBILITY_WGSL`] expects.
pub const VISIBILITY_GROUP: u32 = 2;

/// Constant depth bias of the caster pass, in depth-buffer units.
pub const DEPTH_BIAS: i32 = 2;

/// Slope-scaled depth bias of the caster pass.
pub const SLOPE_BIAS: f32 = 2.0;

const FACE_STRIDE: u64 = 256;

/// Shadow-map quality settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Width and height of each layer, texels. Default 1024.
    pub resolution: u32,
    /// PCF radius r, texels: (2r + 1)² filtered taps. Default 1.
    pub pcf_radius: u32,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self { resolution: 1024, pcf_radius: 1 }
    }
}

/// A mesh that casts shadows, placed in the world.
#[derive(Clone, Copy, Debug)]
pub struct ShadowCaster<'a> {
    /// The mesh.
    pub mesh: &'a GpuMesh,
    /// Mesh-to-world transform.
    pub transform: Mat4,
    /// A stable identity for the mesh, so that a map can be reused while nothing changes.
    pub id: u64,
}

/// What [`ShadowPass::prepare`] decided for this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowPlan {
    /// The map must be drawn this frame.
    pub render: bool,
    /// The map from an earlier frame is still right and was kept.
    pub reused: bool,
    /// No caster meets the light's volume: no map, every point lit.
    pub no_casters: bool,
    /// Caster draws the pass will make (per layer, summed).
    pub draws: u32,
}

/// A light's shadow map and the bindings that sample it.
#[derive(Debug)]
pub struct ShadowMap {
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    faces: wgpu::Buffer,
    models: wgpu::Buffer,
    models_capacity: usize,
    data: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    render_group: wgpu::BindGroup,
    settings: ShadowSettings,
    layers: u32,
    rendered_key: Option<u64>,
    view_projs: [Mat4; 6],
    depth_range: (f32, f32),
    directional: bool,
    range: DepthRange,
}

impl ShadowMap {
    /// The bind group for [`VISIBILITY_WGSL`] (group [`VISIBILITY_GROUP`]).
    pub fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// The depth texture (layers × resolution²).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }

    /// Its settings.
    pub fn settings(&self) -> ShadowSettings {
        self.settings
    }

    /// Its layers: 1 (a spot's or a directional light's map; a pipeline that looks it up may set
    /// `SHADOW_ONE_LAYER`, [`VISIBILITY_WGSL`]) or 6 (a point light's).
    pub fn layers(&self) -> u32 {
        self.layers
    }

    /// The light's view-projection for each layer.
    pub fn view_projections(&self) -> &[Mat4] {
        &self.view_projs[..self.layers as usize]
    }

    /// The depth range pyramid of a directional light's map (a 1×1 stand-in for other lights'), drawn with the map.
    pub fn depth_range(&self) -> &DepthRange {
        &self.range
    }

    /// Bytes of GPU memory the map holds, its depth range pyramid included.
    pub fn memory_bytes(&self) -> u64 {
        u64::from(self.settings.resolution).pow(2) * 4 * u64::from(self.layers)
            + if self.directional { DepthRange::memory_bytes(self.settings.resolution) } else { 8 }
            + self.faces.size()
            + self.models.size()
            + self.data.size()
    }

    /// Whether this map fits `light` (a spot needs one layer, a point light six, a directional light one and its
    /// depth range pyramid) and `settings`.
    pub fn fits(&self, light: &Light, settings: ShadowSettings) -> bool {
        self.layers == layers_for(light) && self.directional == light.is_directional() && self.settings == settings
    }
}

/// The `ShadowData` uniform of [`VISIBILITY_WGSL`]: 6 matrices, then light and params; 416 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct ShadowData {
    view_proj: [[f32; 16]; 6],
    light: [f32; 4],
    params: [f32; 4],
}

/// Draws shadow maps; owns the pipeline and layouts, shared by every light.
#[derive(Debug)]
pub struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    render_layout: wgpu::BindGroupLayout,
    lookup_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    range_pass: DepthRangePass,
}

fn layers_for(light: &Light) -> u32 {
    match light {
        Light::Spot(_) | Light::Directional(_) => 1,
        Light::Point(_) => 6,
    }
}

impl ShadowPass {
    /// The pipeline and layouts.
    pub fn new(device: &wgpu::Device) -> Self {
        let render_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow render"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(64),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(64),
                    },
                    count: None,
                },
            ],
        });
        let lookup_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow lookup"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::all(),
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<ShadowData>() as u64),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::all(),
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::all(),
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                shafts_gpu::unfilterable_texture_entry(3, wgpu::ShaderStages::all()),
            ],
        });
        let shader = device.create_shader_module(wgpu::include_wgsl!("depth.wgsl"));
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&render_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(MeshVertex::LAYOUT)],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState { constant: DEPTH_BIAS, slope_scale: SLOPE_BIAS, clamp: 0.0 },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow compare"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        Self { pipeline, render_layout, lookup_layout, sampler, range_pass: DepthRangePass::new(device) }
    }

    /// The layout of [`ShadowMap::bind_group`], for the pipelines that include [`VISIBILITY_WGSL`].
    pub fn lookup_layout(&self) -> &wgpu::BindGroupLayout {
        &self.lookup_layout
    }

    /// A map for `light`, with no contents yet (every point lit until it is rendered).
    pub fn create_map(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        light: &Light,
        settings: ShadowSettings,
    ) -> ShadowMap {
        let layers = layers_for(light);
        let resolution = settings.resolution.clamp(1, device.limits().max_texture_dimension_2d);
        let settings = ShadowSettings { resolution, ..settings };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d { width: resolution, height: resolution, depth_or_array_layers: layers },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let layer_views = (0..layers)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let data = shafts_gpu::buffer_with_data(
            device,
            queue,
            "shadow data",
            bytemuck::bytes_of(&ShadowData::zeroed_with(settings)),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let faces = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow faces"),
            size: FACE_STRIDE * 6,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (models, models_capacity) = Self::models_buffer(device, 16);
        let render_group = self.render_group(device, &faces, &models);
        let directional = light.is_directional();
        let range = self.range_pass.create(device, directional.then_some(&array_view), resolution);
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow lookup"),
            layout: &self.lookup_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: data.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&array_view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&range.view) },
            ],
        });
        ShadowMap {
            texture,
            layer_views,
            faces,
            models,
            models_capacity,
            data,
            bind_group,
            render_group,
            settings,
            layers,
            rendered_key: None,
            view_projs: [Mat4::IDENTITY; 6],
            depth_range: (1.0, 2.0),
            directional,
            range,
        }
    }

    fn models_buffer(device: &wgpu::Device, capacity: usize) -> (wgpu::Buffer, usize) {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow models"),
            size: 64 * capacity as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        (buffer, capacity)
    }

    fn render_group(&self, device: &wgpu::Device, faces: &wgpu::Buffer, models: &wgpu::Buffer) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow render"),
            layout: &self.render_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: faces,
                        offset: 0,
                        size: wgpu::BufferSize::new(64),
                    }),
                },
                wgpu::BindGroupEntry { binding: 1, resource: models.as_entire_binding() },
            ],
        })
    }

    /// Decides whether the map must be drawn this frame, and uploads what drawing it needs. `focus` bounds where a
    /// directional light's map is read this frame ([`frustum_box_intersection`] of the view with the fog volumes
    /// and the receivers); empty, or for other lights, it is ignored.
    pub fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        map: &mut ShadowMap,
        light: &Light,
        casters: &[ShadowCaster<'_>],
        focus: &[Vec3],
    ) -> ShadowPlan {
        let relevant: Vec<&ShadowCaster<'_>> =
            casters.iter().filter(|c| c.mesh.index_count > 0 && caster_meets_light(c, light)).collect();
        let bounds: Vec<CasterBounds> = relevant.iter().map(|c| CasterBounds::of(c)).collect();
        let Some(projection) = map_projection(light, &bounds, focus, map.settings.resolution) else {
            if map.rendered_key.is_some() {
                queue.write_buffer(&map.data, 0, bytemuck::bytes_of(&ShadowData::zeroed_with(map.settings)));
            }
            map.rendered_key = None;
            return ShadowPlan { no_casters: true, ..Default::default() };
        };
        let fitted = light.is_directional().then_some(projection.view_projs[0]);
        let key = frame_key(light, map.settings, casters, fitted);
        if map.rendered_key == Some(key) {
            return ShadowPlan { reused: true, ..Default::default() };
        }
        map.view_projs = projection.view_projs;
        let (near, far) = projection.depth_range;
        map.depth_range = (near, far);
        if map.models_capacity < casters.len() {
            let (buffer, capacity) = Self::models_buffer(device, casters.len().next_power_of_two());
            map.models = buffer;
            map.models_capacity = capacity;
            map.render_group = self.render_group(device, &map.faces, &map.models);
        }
        let models: Vec<[f32; 16]> = casters.iter().map(|c| c.transform.to_cols_array()).collect();
        queue.write_buffer(&map.models, 0, bytemuck::cast_slice(&models));
        for (i, vp) in map.view_projs.iter().enumerate().take(map.layers as usize) {
            queue.write_buffer(&map.faces, i as u64 * FACE_STRIDE, bytemuck::cast_slice(&vp.to_cols_array()));
        }
        let kind = if map.layers == 6 { 2.0 } else { 1.0 };
        let position = light.position().unwrap_or(Vec3::ZERO);
        let data = ShadowData {
            view_proj: map.view_projs.map(|m| m.to_cols_array()),
            light: [position.x, position.y, position.z, kind],
            params: [1.0 / map.settings.resolution as f32, map.settings.pcf_radius as f32, near, far],
        };
        queue.write_buffer(&map.data, 0, bytemuck::bytes_of(&data));
        map.rendered_key = Some(key);
        ShadowPlan { render: true, draws: relevant.len() as u32 * map.layers, ..Default::default() }
    }

    /// Records the map's drawing, and its depth range pyramid's, if `plan` says it is needed. `timestamps` times the
    /// first layer's pass.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        map: &ShadowMap,
        casters: &[ShadowCaster<'_>],
        plan: &ShadowPlan,
        mut timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        if !plan.render {
            return;
        }
        for layer in 0..map.layers {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow map"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &map.layer_views[layer as usize],
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: timestamps.take(),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &map.render_group, &[(u64::from(layer) * FACE_STRIDE) as u32]);
            for (i, caster) in casters.iter().enumerate() {
                if caster.mesh.index_count == 0 {
                    continue;
                }
                let (center, radius) = caster.mesh.world_bounds(&caster.transform);
                if !sphere_in_frustum(center, radius, &map.view_projs[layer as usize]) {
                    continue;
                }
                pass.set_vertex_buffer(0, caster.mesh.vertices.slice(..));
                pass.set_index_buffer(caster.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..caster.mesh.index_count, 0, i as u32..i as u32 + 1);
            }
        }
        self.range_pass.record(encoder, &map.range);
    }
}

impl ShadowData {
    fn zeroed_with(settings: ShadowSettings) -> Self {
        Self {
            view_proj: [Mat4::IDENTITY.to_cols_array(); 6],
            light: [0.0; 4],
            params: [1.0 / settings.resolution.max(1) as f32, settings.pcf_radius as f32, 0.0, 0.0],
        }
    }
}

fn frame_key(light: &Light, settings: ShadowSettings, casters: &[ShadowCaster<'_>], fitted: Option<Mat4>) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    let bits = |v: &[f32], h: &mut std::hash::DefaultHasher| v.iter().for_each(|x| x.to_bits().hash(h));
    if let Some(view_proj) = fitted {
        bits(&view_proj.to_cols_array(), &mut h);
    }
    bits(&light.position().unwrap_or(Vec3::ZERO).to_array(), &mut h);
    light.is_directional().hash(&mut h);
    bits(&light.orientation().to_array(), &mut h);
    if let Light::Spot(s) = light {
        bits(&[s.outer_angle], &mut h);
    }
    light.range().map(f32::to_bits).hash(&mut h);
    (settings.resolution, settings.pcf_radius).hash(&mut h);
    for c in casters {
        c.id.hash(&mut h);
        bits(&c.transform.to_cols_array(), &mut h);
    }
    h.finish()
}

/// A caster's bounds in world space: what a map's projection is fitted to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CasterBounds {
    /// The bounding sphere's centre.
    pub center: Vec3,
    /// The bounding sphere's radius.
    pub radius: f32,
    /// The bounding box's eight corners.
    pub corners: [Vec3; 8],
}

impl CasterBounds {
    /// A mesh's bounds placed by `transform`.
    pub fn new(bounds: &MeshBounds, transform: &Mat4) -> Self {
        let (center, radius) = bounds.world_sphere(transform);
        Self { center, radius, corners: bounds.world_corners(transform) }
    }

    /// A caster's.
    pub fn of(caster: &ShadowCaster<'_>) -> Self {
        Self::new(&caster.mesh.bounds, &caster.transform)
    }
}

/// How a light's map is projected: each layer's view-projection and the depth range (near, far) it spans, metres
/// from the light; for a directional light, (the map's width in metres, 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapProjection {
    /// The view-projection per layer (one for a spot or directional light, six for a point light).
    pub view_projs: [Mat4; 6],
    /// Near and far, or a directional light's width.
    pub depth_range: (f32, f32),
}

/// The projection [`ShadowPass::prepare`] draws `light`'s map with, for the casters that meet the light
/// ([`bounds_meet_light`]) and, for a directional light, the points where the map is read (`focus`, see
/// [`directional_view_projection`]); `None` when no caster meets the light (no map: every point lit).
///
/// A spot or point light's depth range spans the casters' bounding spheres, 5% wider, so that depth precision
/// goes where the shadows are.
pub fn map_projection(
    light: &Light,
    casters: &[CasterBounds],
    focus: &[Vec3],
    resolution: u32,
) -> Option<MapProjection> {
    let relevant: Vec<&CasterBounds> = casters.iter().filter(|c| bounds_meet_light(c, light)).collect();
    if relevant.is_empty() {
        return None;
    }
    Some(match light.position() {
        Some(position) => {
            let (mut near, mut far) = (f32::MAX, 0.0f32);
            for c in &relevant {
                let d = (c.center - position).length();
                near = near.min(d - c.radius);
                far = far.max(d + c.radius);
            }
            let far = (far * 1.05).max(1e-3);
            let near = (near * 0.95).max(far * 1e-4).max(1e-4);
            MapProjection { view_projs: light_view_projections(light, near, far), depth_range: (near, far) }
        }
        // The lookup's params.z carries the map's width in metres for a directional light (surfaces offset their
        // lookup by a few texels of it).
        None => {
            let corners: Vec<Vec3> = relevant.iter().flat_map(|c| c.corners).collect();
            let (view_proj, width) = directional_view_projection(light.orientation(), &corners, focus, resolution);
            MapProjection { view_projs: [view_proj; 6], depth_range: (width, 0.0) }
        }
    })
}

/// The light's view-projection per layer: for a spot, a square perspective whose field of view covers the outer
/// cone; for a point light, the six 90° cube faces. WebGPU depth 0..1. A directional light's depends on its
/// casters and on where it is read ([`directional_view_projection`]); here it is the identity.
pub fn light_view_projections(light: &Light, near: f32, far: f32) -> [Mat4; 6] {
    let Some(position) = light.position() else {
        return [Mat4::IDENTITY; 6];
    };
    let orientation = light.orientation();
    match light {
        Light::Directional(_) => [Mat4::IDENTITY; 6],
        Light::Spot(spot) => {
            let forward = orientation * Vec3::NEG_Z;
            let up = orientation * Vec3::Y;
            // The map's square circumscribes the cone: half-angle outer along both axes, plus one texel's margin.
            let fov = 2.0 * (spot.outer_angle.tan() * 1.02).atan();
            let view = Mat4::look_to_rh(position, forward, up);
            [Mat4::perspective_rh(fov.min(3.1), 1.0, near, far) * view; 6]
        }
        Light::Point(_) => {
            let proj = Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, near, far);
            let faces = [
                (Vec3::X, Vec3::NEG_Y),
                (Vec3::NEG_X, Vec3::NEG_Y),
                (Vec3::Y, Vec3::Z),
                (Vec3::NEG_Y, Vec3::NEG_Z),
                (Vec3::Z, Vec3::NEG_Y),
                (Vec3::NEG_Z, Vec3::NEG_Y),
            ];
            faces.map(|(dir, up)| proj * Mat4::look_to_rh(position, dir, up))
        }
    }
}

/// The distance from a spot light beyond which all of its cone is blocked by the casters in `map`, or `None`
/// when some direction inside the cone reaches no caster (or the light is not a spot). Reads the map back, so it
/// waits for the GPU: call it once after the map is drawn, not every frame.
///
/// Texels within two texels of the cone's circle are examined; each one's stored depth becomes a distance along
/// its own direction (so a biased depth errs outwards), and the farthest, plus 2%, is the bound.
pub fn occlusion_radius(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    map: &ShadowMap,
    light: &Light,
) -> Result<Option<f32>, shafts_gpu::GpuError> {
    let Light::Spot(spot) = light else {
        return Ok(None);
    };
    if map.layers != 1 || map.rendered_key.is_none() {
        return Ok(None);
    }
    let depths = shafts_gpu::read_depth32(device, queue, &map.texture)?;
    let (near, far) = map.depth_range;
    let res = map.settings.resolution as usize;
    // The projection's half-extent at unit depth is tan(half fov) = 1.02 tan(outer) (see light_view_projections).
    let tan_half = spot.outer_angle.tan() * 1.02;
    let cone = 1.0 / 1.02 + 2.0 * 2.0 / res as f32;
    let mut farthest = 0.0f32;
    for y in 0..res {
        for x in 0..res {
            let ndc_x = (x as f32 + 0.5) / res as f32 * 2.0 - 1.0;
            let ndc_y = 1.0 - (y as f32 + 0.5) / res as f32 * 2.0;
            if ndc_x * ndc_x + ndc_y * ndc_y > cone * cone {
                continue;
            }
            let d = depths[y * res + x];
            if d >= 1.0 {
                return Ok(None);
            }
            let z = far * near / (far - d * (far - near));
            let stretch = (1.0 + (ndc_x * ndc_x + ndc_y * ndc_y) * tan_half * tan_half).sqrt();
            farthest = farthest.max(z * stretch);
        }
    }
    Ok((farthest > 0.0).then_some(farthest * 1.02))
}

/// Whether a caster can block any of `light`'s light: its bounding sphere meets the light's volume
/// ([`sphere_meets_light`]) and, for a spot, its bounding box is not wholly behind the light.
pub fn caster_meets_light(caster: &ShadowCaster<'_>, light: &Light) -> bool {
    bounds_meet_light(&CasterBounds::of(caster), light)
}

/// [`caster_meets_light`] for a caster's bounds.
pub fn bounds_meet_light(caster: &CasterBounds, light: &Light) -> bool {
    if !sphere_meets_light(caster.center, caster.radius, light) {
        return false;
    }
    match light {
        Light::Point(_) | Light::Directional(_) => true,
        Light::Spot(spot) => {
            let axis = light.orientation() * Vec3::NEG_Z;
            let apex = spot.position;
            caster.corners.iter().any(|c| (*c - apex).dot(axis) > 0.0)
        }
    }
}

/// Whether a sphere can receive or block any of `light`'s light: inside its range and, for a spot, its cone
/// (a conservative sphere-against-cone test).
pub fn sphere_meets_light(center: Vec3, radius: f32, light: &Light) -> bool {
    let Some(position) = light.position() else {
        return true;
    };
    let v = center - position;
    if let Some(range) = light.range()
        && v.length() - radius > range
    {
        return false;
    }
    match light {
        Light::Point(_) | Light::Directional(_) => true,
        Light::Spot(spot) => {
            let axis = light.orientation() * Vec3::NEG_Z;
            let along = v.dot(axis);
            let across = (v.length_squared() - along * along).max(0.0).sqrt();
            let (sin, cos) = spot.outer_angle.sin_cos();
            let distance_to_cone = cos * across - along * sin;
            distance_to_cone <= radius && along >= -radius
        }
    }
}

fn sphere_in_frustum(center: Vec3, radius: f32, view_proj: &Mat4) -> bool {
    // Gribb–Hartmann planes from the matrix rows; WebGPU depth 0..1.
    let m = view_proj.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2];
    planes.iter().all(|p: &Vec4| {
        let n = p.truncate();
        let len = n.length();
        len == 0.0 || (n.dot(center) + p.w) / len >= -radius
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shafts_model::{PointLight, SpotLight};

    #[test]
    fn cone_test_is_conservative() {
        let spot = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 0.5));
        assert!(sphere_meets_light(Vec3::new(0.0, 2.5, 0.0), 0.5, &spot));
        // Just outside the cone at y = 0: |x| = 5 tan 0.5 ≈ 2.73.
        assert!(!sphere_meets_light(Vec3::new(4.0, 0.0, 0.0), 0.5, &spot));
        assert!(sphere_meets_light(Vec3::new(3.0, 0.0, 0.0), 0.5, &spot));
        // Behind the light.
        assert!(!sphere_meets_light(Vec3::new(0.0, 7.0, 0.0), 0.5, &spot));
        let point = Light::Point(PointLight { range: Some(2.0), ..PointLight::default() });
        assert!(!sphere_meets_light(Vec3::new(0.0, 10.0, 0.0), 0.5, &point));
    }

    #[test]
    fn spot_projection_covers_the_cone() {
        let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 0.5));
        let vp = light_view_projections(&light, 0.1, 10.0)[0];
        // A point on the cone's edge lands inside the map, near its border.
        let edge = Vec3::new(5.0 * 0.5f32.tan(), 0.0, 0.0);
        let ndc = vp.project_point3(edge);
        assert!(ndc.x.abs() < 1.0 && ndc.x.abs() > 0.95, "{ndc}");
        assert!((0.0..=1.0).contains(&ndc.z));
    }
}
