//! The uniform blocks shared by every pass (`Frame` and `Light` in `model.wgsl`), and the bind groups that hold
//! them.

use glam::{Mat4, Vec3};
use shafts_model::{Light, Medium, Phase};

/// The camera of one frame, as the passes see it: a [`shafts_model::Camera`]'s matrices (`From`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameCamera {
    /// World-to-view transform (right-handed, looking down −Z).
    pub view: Mat4,
    /// View-to-clip projection, WebGPU depth 0..1.
    pub projection: Mat4,
    /// Camera position, world space.
    pub position: Vec3,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl From<&shafts_model::Camera> for FrameCamera {
    fn from(camera: &shafts_model::Camera) -> Self {
        Self {
            view: camera.view_matrix(),
            projection: camera.projection_matrix(),
            position: camera.position,
            near: camera.near,
            far: camera.far,
        }
    }
}

/// Per-frame values that are not the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameParams {
    /// The medium.
    pub medium: Medium,
    /// The phase function.
    pub phase: Phase,
    /// Linear exposure factor applied before writing HDR targets, so that values stay inside f16 range.
    pub exposure: f32,
    /// Whether the ray march jitters its start per pixel and frame.
    pub march_jitter: bool,
    /// Frame counter, for the jitter.
    pub frame_index: u32,
    /// The in-scattering is drawn at 1/`scatter_divisor` of the image's width and height (1: full resolution;
    /// [`crate::targets::ReducedTargets`]).
    pub scatter_divisor: u32,
}

impl Default for FrameParams {
    fn default() -> Self {
        Self {
            medium: Medium::default(),
            phase: Phase::default(),
            exposure: 1.0,
            march_jitter: false,
            frame_index: 0,
            scatter_divisor: 1,
        }
    }
}

/// `Frame` in `model.wgsl`: 736 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    view_proj: [f32; 16],
    ray_centre: [f32; 4],
    ray_x: [f32; 4],
    ray_y: [f32; 4],
    depth_from_ndc: [f32; 4],
    camera: [f32; 4],
    medium: [f32; 4],
    viewport: [f32; 4],
    march: [f32; 4],
    forward: [f32; 4],
    fog: [f32; 4],
    volumes: [FogVolumeUniform; shafts_model::MAX_FOG_VOLUMES],
}

/// `FogVolume` in `model.wgsl`: a box as the passes test it, 64 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FogVolumeUniform {
    /// xyz: centre; w: density.
    center: [f32; 4],
    /// Rows of the world-to-box rotation divided by the half-extents, so that the box is [−1, 1]³.
    to_unit: [[f32; 4]; 3],
}

impl FogVolumeUniform {
    fn new(volume: &shafts_model::FogVolume) -> Self {
        let rotation = glam::Mat3::from_quat(volume.orientation.normalize().inverse());
        let c = volume.center;
        Self {
            center: [c.x, c.y, c.z, volume.density],
            to_unit: std::array::from_fn(|i| {
                let r = rotation.row(i) / volume.half_extents[i];
                [r.x, r.y, r.z, 0.0]
            }),
        }
    }
}

impl FrameUniform {
    /// The block for `camera` and `params` on a `width`×`height` target.
    pub fn new(camera: &FrameCamera, params: &FrameParams, width: u32, height: u32) -> Self {
        let view_proj = camera.projection * camera.view;
        let (kind, parameter) = match params.phase {
            Phase::Nishita { k } => (0.0, k),
            Phase::Isotropic => (1.0, 0.0),
            Phase::HenyeyGreenstein { g } => (2.0, g),
        };
        // View rays without inverting view_proj, which loses f32 precision when far/near is beyond ~1e7: the
        // unnormalised direction through NDC (x, y) is ray_centre + x ray_x + y ray_y, one unit deep along the
        // camera's forward axis.
        let p = camera.projection;
        let to_world = camera.view.inverse();
        let (right, up, forward) = (
            to_world.transform_vector3(Vec3::X).normalize_or_zero(),
            to_world.transform_vector3(Vec3::Y).normalize_or_zero(),
            to_world.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
        );
        let (sx, sy) = (1.0 / p.x_axis.x, 1.0 / p.y_axis.y);
        let centre = forward + right * (p.z_axis.x * sx) + up * (p.z_axis.y * sy);
        let ray_x = right * sx;
        let ray_y = up * sy;
        Self {
            view_proj: view_proj.to_cols_array(),
            ray_centre: [centre.x, centre.y, centre.z, 0.0],
            ray_x: [ray_x.x, ray_x.y, ray_x.z, 0.0],
            ray_y: [ray_y.x, ray_y.y, ray_y.z, 0.0],
            depth_from_ndc: [p.z_axis.z, p.w_axis.z, 0.0, 0.0],
            camera: [camera.position.x, camera.position.y, camera.position.z, params.exposure],
            medium: [params.medium.extinction, params.medium.scattering, kind, parameter],
            viewport: [width as f32, height as f32, camera.near, camera.far],
            march: [
                0.0,
                f32::from(u8::from(params.march_jitter)),
                params.frame_index as f32,
                params.scatter_divisor.max(1) as f32,
            ],
            forward: [forward.x, forward.y, forward.z, 0.0],
            fog: [params.medium.volumes.as_slice().len() as f32, 0.0, 0.0, 0.0],
            volumes: std::array::from_fn(|i| {
                params.medium.volumes.as_slice().get(i).map(FogVolumeUniform::new).unwrap_or_default()
            }),
        }
    }
}

/// How a light takes part in a frame, beyond the model's description of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightParams {
    /// Multiplier on the light's in-scattered contribution only.
    pub volumetric_multiplier: f32,
    /// Whether the light's shadow map cuts shadow volumes into its beam.
    pub volumetric_shadows: bool,
    /// Distance beyond which the light contributes nothing (its range or intensity cut-off); 0 for unbounded.
    pub bound: f32,
    /// The planes' minimum ray distance for the slab geometry factor
    /// ([`shafts_planes::FragmentStage::min_ray_distance`]).
    pub min_ray_distance: f32,
    /// Steps per pixel when the light is ray-marched.
    pub raymarch_steps: u32,
    /// The most texels of the light's map one sub-piece of the planes' cone-edge integration spans
    /// ([`shafts_planes::eval::edge_piece_texels`]).
    pub edge_piece_texels: f32,
    /// The widest piece of the planes' integration over a stretch under a map's epipolar table
    /// ([`shafts_planes::FragmentStage::piece_angle`]), radians.
    pub stretch_piece_angle: f32,
    /// Whether the medium is bounded by one fog volume and the light is inside it: the way from any point of the
    /// volume to the light then lies in it, and the ray march skips the slab method towards the light
    /// (`shafts_model::FogVolumes::only_one_holds`).
    pub held_by_only_fog_volume: bool,
}

impl Default for LightParams {
    fn default() -> Self {
        Self {
            volumetric_multiplier: 1.0,
            volumetric_shadows: true,
            bound: 0.0,
            min_ray_distance: 1e-4,
            raymarch_steps: 64,
            edge_piece_texels: shafts_planes::eval::EDGE_PIECE_TEXELS,
            stretch_piece_angle: shafts_planes::eval::stretch_piece_angle(1),
            held_by_only_fog_volume: false,
        }
    }
}

/// `Light` in `model.wgsl`: 128 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightUniform {
    position: [f32; 4],
    to_local_x: [f32; 4],
    to_local_y: [f32; 4],
    to_local_z: [f32; 4],
    emission: [f32; 4],
    cone: [f32; 4],
    extra: [f32; 4],
    planes: [f32; 4],
}

impl LightUniform {
    /// The block for `light`, with a map bound or not.
    pub fn new(light: &Light, params: &LightParams, has_map: bool) -> Self {
        let p = light.position().unwrap_or(Vec3::ZERO);
        let to_local = glam::Mat3::from_quat(light.orientation().inverse());
        let row = |i: usize, w: f32| {
            let r = to_local.row(i);
            [r.x, r.y, r.z, w]
        };
        let e = light.emission();
        let (omc_inner, omc_outer, tan_outer) = match light {
            Light::Spot(s) => (
                2.0 * (0.5 * s.inner_angle).sin().powi(2),
                2.0 * (0.5 * s.outer_angle).sin().powi(2),
                s.outer_angle.tan(),
            ),
            Light::Point(_) | Light::Directional(_) => (0.0, 2.0, 0.0),
        };
        let kind = f32::from(light_kind(light));
        Self {
            position: [p.x, p.y, p.z, kind],
            to_local_x: row(0, params.edge_piece_texels),
            to_local_y: row(1, params.min_ray_distance),
            to_local_z: row(2, params.raymarch_steps.max(1) as f32),
            emission: [e.x, e.y, e.z, params.volumetric_multiplier],
            cone: [omc_inner, omc_outer, tan_outer, f32::from(u8::from(has_map))],
            extra: [
                light.range().unwrap_or(0.0),
                light.radius() * light.radius(),
                f32::from(u8::from(params.volumetric_shadows)),
                params.bound,
            ],
            planes: [params.stretch_piece_angle, 0.0, 0.0, 0.0],
        }
    }
}

/// The bind group layouts of groups 0 (frame) and 1 (light and map) of `model.wgsl`.
#[derive(Debug)]
pub struct SharedLayouts {
    /// Group 0: the `Frame` uniform.
    pub frame: wgpu::BindGroupLayout,
    /// Group 1: the `Light` uniform, its map texture, the map's sampler, and the map's epipolar table
    /// ([`LightBinding::write_epipolar`]), which shares the sampler.
    pub light: wgpu::BindGroupLayout,
    /// Group 3 of the ray march and the planes: the scene depth at the target's resolution
    /// ([`Self::scene_depth_bind_group`]).
    pub scene_depth: wgpu::BindGroupLayout,
    filtered_maps: bool,
}

impl SharedLayouts {
    /// Creates the layouts, with [`Self::filtered_maps`] wherever the device can filter `Rgba32Float`
    /// ([`wgpu::Features::FLOAT32_FILTERABLE`]).
    pub fn new(device: &wgpu::Device) -> Self {
        Self::with_map_filtering(device, true)
    }

    /// Creates the layouts, with [`Self::filtered_maps`] if `filtered` is asked for and the device can filter
    /// `Rgba32Float`.
    pub fn with_map_filtering(device: &wgpu::Device, filtered: bool) -> Self {
        let filtered_maps = filtered && device.features().contains(wgpu::Features::FLOAT32_FILTERABLE);
        let uniform = |binding, size: usize| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(size as u64),
            },
            count: None,
        };
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[uniform(0, std::mem::size_of::<FrameUniform>())],
        });
        let light = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("light"),
            entries: &[
                uniform(0, LIGHT_BUFFER_BYTES as usize),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: filtered_maps },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Sampler(if filtered_maps {
                        wgpu::SamplerBindingType::Filtering
                    } else {
                        wgpu::SamplerBindingType::NonFiltering
                    }),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: filtered_maps },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let scene_depth = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene depth"),
            entries: &[crate::pipeline::depth_texture_entry(0)],
        });
        Self { frame, light, scene_depth, filtered_maps }
    }

    /// The bind group that gives the ray march and the planes the scene depth: the full-resolution depth, or the
    /// reduced one ([`crate::targets::ReducedTargets::depth`]) when the in-scattering is drawn at a reduced
    /// resolution.
    pub fn scene_depth_bind_group(&self, device: &wgpu::Device, depth: &wgpu::TextureView) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene depth"),
            layout: &self.scene_depth,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(depth) }],
        })
    }

    /// Whether illumination maps are looked up by the sampler, one trilinear `textureSampleLevel` a lookup, or
    /// else by four `textureLoad`s a pyramid level. Both compute [`shafts_model::IlluminationMap::sample_lod`].
    pub fn filtered_maps(&self) -> bool {
        self.filtered_maps
    }

    /// The `FILTERED_MAP` override of `model.wgsl` that matches [`Self::filtered_maps`], for every pipeline
    /// whose shader looks a map up.
    pub fn map_filtering_constant(&self) -> (&'static str, f64) {
        ("FILTERED_MAP", f64::from(u8::from(self.filtered_maps)))
    }
}

/// A light's kind as `Light.position.w` holds it: 0 a spot, 1 a point light, 2 a directional light.
fn light_kind(light: &Light) -> u8 {
    match light {
        Light::Spot(_) => 0,
        Light::Point(_) => 1,
        Light::Directional(_) => 2,
    }
}

/// The frame uniform's buffer and bind group.
#[derive(Debug)]
pub struct FrameBinding {
    buffer: wgpu::Buffer,
    /// The last frame's fog volumes (none: the medium fills space).
    fog_volumes: std::sync::atomic::AtomicU32,
    /// The last frame's phase function kind (`Frame.medium.z`: 0 Nishita, 1 isotropic, 2 Henyey–Greenstein).
    phase: std::sync::atomic::AtomicU8,
    /// Group 0.
    pub bind_group: wgpu::BindGroup,
}

impl FrameBinding {
    /// Allocates the buffer.
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &layouts.frame,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
        });
        Self { buffer, fog_volumes: 0.into(), phase: 0.into(), bind_group }
    }

    /// Uploads this frame's values.
    pub fn write(&self, queue: &wgpu::Queue, uniform: &FrameUniform) {
        self.fog_volumes.store(uniform.fog[0] as u32, std::sync::atomic::Ordering::Relaxed);
        self.phase.store(uniform.medium[2] as u8, std::sync::atomic::Ordering::Relaxed);
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(uniform));
    }

    /// Whether the frame last written has its medium bounded by fog volumes.
    pub fn is_bounded(&self) -> bool {
        self.fog_volume_count() > 0
    }

    /// The fog volumes of the frame last written.
    pub fn fog_volume_count(&self) -> u32 {
        self.fog_volumes.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The phase function kind of the frame last written (`PHASE_KIND` in `model.wgsl`): 0 Nishita, 1 isotropic,
    /// 2 Henyey–Greenstein.
    pub fn phase_kind(&self) -> u8 {
        self.phase.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// The light's uniform buffer: [`LightUniform`], then the epipole of its map's table (`Light.epipole` in
/// `model.wgsl`), which [`LightBinding::write_epipolar`] writes.
const LIGHT_BUFFER_BYTES: u64 = std::mem::size_of::<LightUniform>() as u64 + 16;

/// A light's uniform buffer, its illumination map texture, the map's epipolar table and their bind group.
#[derive(Debug)]
pub struct LightBinding {
    buffer: wgpu::Buffer,
    map: wgpu::Texture,
    epipolar: wgpu::Texture,
    has_map: bool,
    has_epipolar: std::sync::atomic::AtomicBool,
    /// The light last written: 0 a spot, 1 a point light, 2 a directional light (`Light.position.w`).
    kind: std::sync::atomic::AtomicU8,
    held_by_only_fog_volume: std::sync::atomic::AtomicBool,
    /// Group 1.
    pub bind_group: wgpu::BindGroup,
}

impl LightBinding {
    /// A light with `map` (linear RGB, stored as `Rgba32Float` with its mip pyramid), or none. A constant map is folded into the
    /// emission by the caller and needs no texture: pass `None`, which binds a 1×1 texel and skips the fetch.
    /// `spot` makes room, without a map, for the table of the spot's falloff
    /// ([`shafts_model::EpipolarTable::falloff_map`]).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &SharedLayouts,
        map: Option<&shafts_model::IlluminationMap>,
        spot: bool,
    ) -> Self {
        let (width, height) = map.map_or((1, 1), |m| (m.width(), m.height()));
        let levels = map.map_or(1, |m| m.level_count());
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("illumination map"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        // The map and its mip pyramid, for the prefiltered lookups of `sample_map_lod`.
        for level in 0..levels {
            let (texels, w, h): (Vec<[f32; 4]>, u32, u32) = match map {
                Some(m) => {
                    let l = m.level(level);
                    (l.texels().iter().map(|[r, g, b]| [*r, *g, *b, 1.0]).collect(), l.width(), l.height())
                }
                None => (vec![[1.0; 4]], 1, 1),
            };
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: level,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(&texels),
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(16 * w), rows_per_image: Some(h) },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        }
        let buffer = shafts_gpu::buffer_with_data(
            device,
            queue,
            "light",
            &[0; LIGHT_BUFFER_BYTES as usize],
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let view = texture.create_view(&Default::default());
        // Room for the table of a spot light with this map, or of a spot's falloff ([`Self::write_epipolar`]): a
        // line a texel row, its samples along it, with the last line again before the first and the first after the
        // last, so that the clamping sampler wraps round the perimeter; one texel for other lights without a map.
        let table_map = map.or(spot.then(shafts_model::EpipolarTable::falloff_map));
        let (rows, columns) = table_map.map_or((1, 1), shafts_model::EpipolarTable::dimensions);
        let epipolar = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("epipolar table"),
            size: wgpu::Extent3d { width: columns, height: rows + 2, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let epipolar_view = epipolar.create_view(&Default::default());
        // Trilinear and clamped to the edges, as `IlluminationMap::sample_lod`; nearest where the layout cannot
        // filter (the shader then filters by loads and never samples).
        let filter = if layouts.filtered_maps() { wgpu::FilterMode::Linear } else { wgpu::FilterMode::Nearest };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("illumination map"),
            mag_filter: filter,
            min_filter: filter,
            mipmap_filter: if layouts.filtered_maps() {
                wgpu::MipmapFilterMode::Linear
            } else {
                wgpu::MipmapFilterMode::Nearest
            },
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("light"),
            layout: &layouts.light,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&sampler) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&epipolar_view) },
            ],
        });
        let has_epipolar = false.into();
        Self {
            buffer,
            map: texture,
            epipolar,
            has_map: map.is_some(),
            has_epipolar,
            kind: 0.into(),
            held_by_only_fog_volume: false.into(),
            bind_group,
        }
    }

    /// Whether a map texture is bound (and fetched).
    pub fn has_map(&self) -> bool {
        self.has_map
    }

    /// Whether the last [`Self::write_epipolar`] uploaded a table, which the planes then look the map up by.
    pub fn has_epipolar(&self) -> bool {
        self.has_epipolar.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Whether the light last written ([`Self::write`]) is a directional one.
    pub fn is_directional(&self) -> bool {
        self.kind() == 2
    }

    /// The kind of the light last written: 0 a spot, 1 a point light, 2 a directional light (`LIGHT_KIND` in
    /// `model.wgsl`).
    pub fn kind(&self) -> u8 {
        self.kind.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Whether the light last written is inside the only fog volume ([`LightParams::held_by_only_fog_volume`]).
    pub fn is_held_by_only_fog_volume(&self) -> bool {
        self.held_by_only_fog_volume.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Uploads the light's values.
    pub fn write(&self, queue: &wgpu::Queue, light: &Light, params: &LightParams) {
        self.kind.store(light_kind(light), std::sync::atomic::Ordering::Relaxed);
        self.held_by_only_fog_volume.store(params.held_by_only_fog_volume, std::sync::atomic::Ordering::Relaxed);
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&LightUniform::new(light, params, self.has_map)));
    }

    /// Uploads the epipolar table of this light's map (or a spot's falloff) for this frame's camera, or marks it
    /// absent, when the planes look the map up without one. A table of another size than the binding's room is
    /// not uploaded (marked absent).
    pub fn write_epipolar(&self, queue: &wgpu::Queue, table: Option<&shafts_model::EpipolarTable>) {
        let fits = |t: &&shafts_model::EpipolarTable| {
            (t.columns(), t.rows() + 2) == (self.epipolar.width(), self.epipolar.height())
        };
        let table = table.filter(fits);
        self.has_epipolar.store(table.is_some(), std::sync::atomic::Ordering::Relaxed);
        let Some(table) = table else {
            return;
        };
        let e = table.epipole();
        let (rows, columns) = (table.rows() as usize, table.columns() as usize);
        let values = table.values();
        let mut texels = Vec::with_capacity((rows + 2) * columns);
        texels.extend_from_slice(&values[(rows - 1) * columns..]);
        texels.extend_from_slice(values);
        texels.extend_from_slice(&values[..columns]);
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.epipolar,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&texels),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(16 * table.columns()),
                rows_per_image: Some(table.rows() + 2),
            },
            wgpu::Extent3d { width: table.columns(), height: table.rows() + 2, depth_or_array_layers: 1 },
        );
        let epipole_offset = std::mem::size_of::<LightUniform>() as u64;
        queue.write_buffer(&self.buffer, epipole_offset, bytemuck::cast_slice(&[e.x, e.y, e.z, 0.0]));
    }

    /// Bytes of GPU memory held.
    pub fn memory_bytes(&self) -> u64 {
        let texels: u64 = (0..self.map.mip_level_count())
            .map(|l| u64::from((self.map.width() >> l).max(1)) * u64::from((self.map.height() >> l).max(1)))
            .sum();
        let table = u64::from(self.epipolar.width()) * u64::from(self.epipolar.height());
        (texels + table) * 16 + self.buffer.size()
    }
}
