#![doc = include_str!("../README.md")]

pub mod auto;
mod options;

pub use auto::{QualityPlan, scene_options};
pub use options::{FrameOptions, LightQuality, Method, ScatterResolution};
pub use shafts_composite::targets::hdr_format;
pub use shafts_gpu::{GpuContext, GpuError, PassTiming};

use glam::{Mat4, Vec3};
use shafts_composite::bloom::{BloomChain, BloomPass};
use shafts_composite::downsample::DepthDownsamplePass;
use shafts_composite::raymarch::RaymarchPass;
use shafts_composite::refine::RefineMaskPass;
use shafts_composite::scatter::{PlaneBuffers, PlaneDraw, ScatterPass};
use shafts_composite::surface::{InstanceDesc, SurfaceInstances, SurfacePass, SurfaceTexture};
use shafts_composite::targets::{FrameTargets, ReducedTargets, ScatterOutput};
use shafts_composite::tonemap::{ScatterInput, ToneSettings, TonemapPass};
use shafts_composite::uniforms::{
    FrameBinding, FrameCamera, FrameParams, FrameUniform, LightBinding, LightParams, SharedLayouts,
};
use shafts_composite::upsample::UpsamplePass;
use shafts_gpu::{GpuMesh, MeshVertex, PassTimer};
use shafts_model::reference::LitMedium;
use shafts_model::{IlluminationMap, Light, Medium, Phase, SurfaceMaterial};
pub use shafts_planes::Camera;
use shafts_scene::{LoadedLight, LoadedScene};
use shafts_shadow::{
    CasterBounds, OrientedBox, ShadowCaster, ShadowMap, ShadowPass, ShadowSettings, frustum_box_intersection,
};
use std::time::Instant;

/// Errors from rendering; none of them panics.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The GPU failed or refused a request.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The camera or plane settings are unusable.
    #[error("bad camera or plane settings: {0}")]
    Planes(#[from] shafts_planes::PlanesError),
    /// `render` was called before `set_scene`.
    #[error("no scene has been set")]
    NoScene,
    /// A zero-sized image.
    #[error("the image size {width}×{height} is empty")]
    EmptyImage {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// Nothing has been rendered yet.
    #[error("nothing has been rendered yet")]
    NothingRendered,
    /// I_s alone was asked for, but the last frame added it to the surfaces.
    #[error("the last frame did not keep the in-scattering apart: render with FrameOptions::separate_scatter")]
    ScatterNotKept,
}

/// What the frame did and skipped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Lights in the scene.
    pub lights: u32,
    /// Shadow maps drawn this frame.
    pub shadow_maps_rendered: u32,
    /// Shadow maps kept from an earlier frame because nothing moved.
    pub shadow_maps_reused: u32,
    /// Lights whose shadow pass was skipped because no caster meets their volume.
    pub shadow_maps_skipped: u32,
    /// Caster draws in shadow passes.
    pub shadow_draws: u32,
    /// Surface draws: the depth pass's and each light's.
    pub surface_draws: u32,
    /// Lights whose illumination map is fetched (the others use the shader variant without a fetch).
    pub map_fetches: u32,
    /// In-scattering draws (one per light with planes, or per ray-marched light).
    pub scatter_draws: u32,
    /// Lights whose in-scattering was skipped: volume out of view, no scattering medium, or no emission.
    pub scatter_skipped: u32,
    /// Whether the whole in-scattering pass was skipped.
    pub scatter_pass_skipped: bool,
    /// Sampling planes drawn, over all lights.
    pub planes_drawn: u32,
    /// Lattice planes skipped because they miss the light's volume.
    pub planes_skipped: u32,
    /// Plane quads drawn.
    pub quads_drawn: u32,
    /// Plane quads culled (wholly outside the cone).
    pub quads_culled: u32,
    /// Plane vertices uploaded.
    pub plane_vertices: u32,
}

/// Timings and statistics of one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameReport {
    /// Wall time from the start of `render` until the GPU finished (when measured) or until submission, ms.
    pub cpu_ms: f64,
    /// CPU time spent generating plane geometry, ms.
    pub plane_generation_ms: f64,
    /// GPU time of each pass, where the adapter has timestamps and [`FrameOptions::measure`] is set.
    pub passes: Vec<PassTiming>,
    /// What was drawn and skipped.
    pub stats: FrameStats,
}

impl FrameReport {
    /// The frame's GPU time: the sum of the timed passes, or `None` without timestamps.
    pub fn gpu_ms(&self) -> Option<f64> {
        (!self.passes.is_empty()).then(|| self.passes.iter().map(|p| p.milliseconds).sum())
    }
}

/// A frame's reduced-resolution in-scattering, read back ([`Renderer::read_reduced`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ReducedImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// The in-scattering, exposed (multiplied by the frame's exposure), linear RGB, row by row.
    pub exposed: Vec<[f32; 3]>,
    /// The reduced depth: each texel's nearest full-resolution depth.
    pub depth: Vec<f32>,
}

struct GpuLight {
    loaded: LoadedLight,
    /// The light with a uniform map folded into its colour.
    light: Light,
    /// The map, when it is not uniform.
    map: Option<IlluminationMap>,
    binding: LightBinding,
    shadow: ShadowMap,
    planes: PlaneBuffers,
    /// The last planes generated, regenerated in place each frame (their epipolar table kept while its inputs are).
    mesh: shafts_planes::PlaneMesh,
    /// How the last uploaded planes store their weights.
    stage: Option<shafts_planes::FragmentStage>,
    /// The epipolar table of a ray-marched spot's map, kept while the spot, its map and the camera stay still.
    march_table: Option<shafts_model::EpipolarTable>,
    /// Whose table the binding holds.
    table_in_binding: TableSource,
    /// Distance beyond which the casters block the whole cone (from the shadow map), for culling.
    occlusion: Option<f32>,
}

/// Which epipolar table a light's binding holds: none, its planes' ([`shafts_planes::PlaneMesh::epipolar`]) or its
/// ray march's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TableSource {
    None,
    Planes,
    March,
}

/// `loaded`'s light, a uniform map folded into its colour: such a map needs no texture and no fetch.
fn folded_light(loaded: &LoadedLight) -> Light {
    let mut light = loaded.light;
    if let Some(map) = loaded.map.as_ref().filter(|m| m.is_constant()) {
        let [r, g, b] = map.texels()[0];
        match &mut light {
            Light::Spot(s) => s.color *= Vec3::new(r, g, b),
            Light::Point(p) => p.color *= Vec3::new(r, g, b),
            Light::Directional(d) => d.color *= Vec3::new(r, g, b),
        }
    }
    light
}

impl GpuLight {
    /// This light, kept on the GPU, for `loaded`, whose map equals its own.
    fn updated(self, loaded: &LoadedLight) -> Self {
        Self { loaded: loaded.clone(), light: folded_light(loaded), ..self }
    }
}

struct GpuScene {
    meshes: Vec<GpuMesh>,
    instances: SurfaceInstances,
    casters: Vec<(usize, Mat4)>,
    lights: Vec<GpuLight>,
    medium: Medium,
    phase: Phase,
    geometry_key: u64,
}

/// The targets of one image size, and the bind groups that read them.
struct SizedTargets {
    targets: FrameTargets,
    bloom: BloomChain,
    tonemap: wgpu::BindGroup,
    /// The ray march's scene depth at full resolution.
    depth: wgpu::BindGroup,
    reduced: Option<ReducedScatter>,
}

/// The in-scattering's reduced targets and the bind groups of the passes around them.
struct ReducedScatter {
    targets: ReducedTargets,
    downsample: wgpu::BindGroup,
    upsample: wgpu::BindGroup,
    /// The ray march's scene depth at the reduced resolution.
    depth: wgpu::BindGroup,
}

/// How the tone mapping upsampled the last frame's reduced I_s: the projection's depth terms and far plane, and
/// whether the refined pixels were left out.
#[derive(Clone, Copy, Debug)]
struct InlineUpsample {
    depth_from_ndc: [f32; 2],
    far: f32,
    refined: bool,
}

/// Renders scenes on a device it shares with its caller.
pub struct Renderer {
    gpu: GpuContext,
    layouts: SharedLayouts,
    shadow_pass: ShadowPass,
    surface: SurfacePass,
    scatter: ScatterPass,
    raymarch: RaymarchPass,
    downsample: DepthDownsamplePass,
    upsample: UpsamplePass,
    refine_mask: RefineMaskPass,
    bloom: BloomPass,
    tonemap: TonemapPass,
    frame: FrameBinding,
    scene: Option<GpuScene>,
    sized: Option<SizedTargets>,
    timer: Option<PassTimer>,
    frame_index: u32,
    last_exposure: f32,
    /// Where the last frame left I_s when it was drawn at a reduced resolution and upsampled inline by the tone
    /// mapping (so that only the reduced targets hold it, but for the pixels refined into the surfaces).
    last_inline_upsample: Option<InlineUpsample>,
    hdr: wgpu::TextureFormat,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("gpu", &self.gpu).finish_non_exhaustive()
    }
}

fn mesh_vertices(mesh: &shafts_scene::gltf::Mesh) -> Vec<MeshVertex> {
    (0..mesh.positions.len())
        .map(|i| MeshVertex {
            position: mesh.positions[i].to_array(),
            normal: mesh.normals.get(i).copied().unwrap_or(Vec3::Y).to_array(),
            uv: mesh.tex_coords.get(i).copied().unwrap_or_default().to_array(),
        })
        .collect()
}

fn geometry_key(scene: &LoadedScene) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    scene.meshes.len().hash(&mut h);
    for mesh in &scene.meshes {
        (mesh.positions.len(), mesh.indices.len(), mesh.material).hash(&mut h);
        for p in mesh.positions.iter().step_by(97) {
            p.to_array().map(f32::to_bits).hash(&mut h);
        }
    }
    for instance in &scene.instances {
        instance.mesh.hash(&mut h);
        instance.world_from_local.to_cols_array().map(f32::to_bits).hash(&mut h);
    }
    for material in &scene.materials {
        material.base_color_factor.to_array().map(f32::to_bits).hash(&mut h);
        material.base_color_texture.hash(&mut h);
        [material.metallic, material.roughness].map(f32::to_bits).hash(&mut h);
        material.emissive_factor.to_array().map(f32::to_bits).hash(&mut h);
        material.emissive_texture.hash(&mut h);
    }
    scene.textures.len().hash(&mut h);
    h.finish()
}

impl Renderer {
    /// A renderer on `gpu` whose display image has `display_format` (an sRGB format for files; the editor's
    /// choice for its viewport).
    pub fn new(gpu: GpuContext, display_format: wgpu::TextureFormat) -> Self {
        let hdr = hdr_format(&gpu.device);
        Self::with_hdr_format(gpu, display_format, hdr)
    }

    /// A renderer whose HDR targets have `hdr` format: `Rgba32Float` (the default where the device can blend it)
    /// sums planes exactly enough to compare with CPU sums; `Rgba16Float` blends faster (about 20% less time for
    /// the scattering pass on lavapipe) at about 1e-3 relative precision per plane.
    pub fn with_hdr_format(gpu: GpuContext, display_format: wgpu::TextureFormat, hdr: wgpu::TextureFormat) -> Self {
        let device = &gpu.device;
        let layouts = SharedLayouts::new(device);
        let shadow_pass = ShadowPass::new(device);
        let surface = SurfacePass::new(device, &gpu.queue, &layouts, &shadow_pass, hdr);
        let scatter = ScatterPass::new(device, &layouts, &shadow_pass, hdr);
        let raymarch = RaymarchPass::new(device, &layouts, &shadow_pass, hdr);
        let downsample = DepthDownsamplePass::new(device, &layouts);
        let upsample = UpsamplePass::new(device, &layouts, hdr);
        let refine_mask = RefineMaskPass::new(device, &layouts, &upsample);
        let bloom = BloomPass::new(device);
        let tonemap = TonemapPass::new(device, &gpu.queue, display_format);
        let frame = FrameBinding::new(device, &layouts);
        let timer = PassTimer::new(device, &gpu.queue, 16);
        Self {
            gpu,
            layouts,
            shadow_pass,
            surface,
            scatter,
            raymarch,
            downsample,
            upsample,
            refine_mask,
            bloom,
            tonemap,
            frame,
            scene: None,
            sized: None,
            timer,
            frame_index: 0,
            last_exposure: 1.0,
            last_inline_upsample: None,
            hdr,
        }
    }

    /// The device and queue it renders with.
    pub fn gpu(&self) -> &GpuContext {
        &self.gpu
    }

    /// Uploads `scene`. Meshes and textures are uploaded again only when the geometry changed, so calling this on
    /// every edit of lights or medium is cheap.
    pub fn set_scene(&mut self, scene: &LoadedScene) -> Result<(), RenderError> {
        let key = geometry_key(scene);
        let keep_geometry = self.scene.as_ref().is_some_and(|s| s.geometry_key == key);
        // With the geometry kept, a light whose map is unchanged keeps its map texture and its shadow map, which
        // `render` draws again when the light or its casters moved: dragging a light re-uploads nothing. New
        // geometry takes new lights too, as a shadow map knows its casters by index and transform alone.
        let (meshes, instances, casters, old_lights) = match self.scene.take() {
            Some(old) if keep_geometry => (old.meshes, old.instances, old.casters, old.lights),
            _ => {
                let (meshes, instances, casters) = self.upload_geometry(scene)?;
                (meshes, instances, casters, Vec::new())
            }
        };
        let resolution = scene.render.shadow_map_resolution;
        let mut old_lights: Vec<Option<GpuLight>> = old_lights.into_iter().map(Some).collect();
        let lights = (scene.lights.iter().enumerate())
            .map(|(i, loaded)| match old_lights.get_mut(i).and_then(Option::take) {
                // A new map, or a light that becomes or stops being a spot (whose binding has room for its
                // falloff's table), needs a new binding.
                Some(old)
                    if old.loaded.map == loaded.map
                        && old.loaded.light.as_spot().is_some() == loaded.light.as_spot().is_some() =>
                {
                    Ok(old.updated(loaded))
                }
                _ => self.upload_light(loaded, resolution),
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.scene = Some(GpuScene {
            meshes,
            instances,
            casters,
            lights,
            medium: scene.medium,
            phase: scene.phase,
            geometry_key: key,
        });
        Ok(())
    }

    #[allow(clippy::type_complexity)]
    fn upload_geometry(
        &self,
        scene: &LoadedScene,
    ) -> Result<(Vec<GpuMesh>, SurfaceInstances, Vec<(usize, Mat4)>), RenderError> {
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        self.gpu
            .capture("uploading the scene's geometry", || {
                let meshes: Vec<GpuMesh> = scene
                    .meshes
                    .iter()
                    .map(|m| GpuMesh::new(device, queue, &m.name, &mesh_vertices(m), &m.indices))
                    .collect();
                let textures: Vec<SurfaceTexture> = scene
                    .textures
                    .iter()
                    .map(|t| SurfaceTexture { width: t.width, height: t.height, rgba8_srgb: t.rgba8.clone() })
                    .collect();
                let mut descs = Vec::new();
                let mut casters = Vec::new();
                for instance in &scene.instances {
                    let Some(mesh) = scene.meshes.get(instance.mesh) else {
                        continue;
                    };
                    let material = mesh.material.and_then(|m| scene.materials.get(m));
                    descs.push(InstanceDesc {
                        mesh: instance.mesh,
                        transform: instance.world_from_local,
                        material: material.map_or_else(SurfaceMaterial::default, shafts_scene::gltf::Material::surface),
                        texture: material.and_then(|m| m.base_color_texture),
                        emissive_texture: material.and_then(|m| m.emissive_texture),
                    });
                    casters.push((instance.mesh, instance.world_from_local));
                }
                let instances = self.surface.create_instances(device, queue, &descs, &textures);
                (meshes, instances, casters)
            })
            .map_err(RenderError::from)
    }

    fn upload_light(&self, loaded: &LoadedLight, resolution: u32) -> Result<GpuLight, RenderError> {
        let device = &self.gpu.device;
        let light = folded_light(loaded);
        let map = loaded.map.clone().filter(|m| !m.is_constant());
        self.gpu
            .capture("uploading a light", || {
                let binding =
                    LightBinding::new(device, &self.gpu.queue, &self.layouts, map.as_ref(), light.as_spot().is_some());
                let shadow = self.shadow_pass.create_map(
                    device,
                    &self.gpu.queue,
                    &light,
                    ShadowSettings { resolution, ..ShadowSettings::default() },
                );
                GpuLight {
                    loaded: loaded.clone(),
                    light,
                    map,
                    binding,
                    shadow,
                    planes: PlaneBuffers::default(),
                    mesh: shafts_planes::PlaneMesh::default(),
                    march_table: None,
                    table_in_binding: TableSource::None,
                    stage: None,
                    occlusion: None,
                }
            })
            .map_err(RenderError::from)
    }

    fn ensure_size(&mut self, width: u32, height: u32, separate_scatter: bool, divisor: u32, refine: bool) {
        let refine = refine && divisor > 1;
        if self.sized.as_ref().is_some_and(|s| {
            s.targets.width == width
                && s.targets.height == height
                && s.targets.scatter.is_some() == separate_scatter
                && s.reduced.as_ref().map_or(1, |r| r.targets.divisor) == divisor
                && s.reduced.as_ref().is_some_and(|r| r.targets.refine_mask.is_some()) == refine
        }) {
            return;
        }
        // Free the old targets before allocating the new ones.
        self.sized = None;
        let device = &self.gpu.device;
        let targets = FrameTargets::new(device, width, height, self.hdr, separate_scatter);
        let bloom = self.bloom.create_chain(device, &self.gpu.queue, &targets);
        let depth = self.layouts.scene_depth_bind_group(device, &targets.depth.view);
        let reduced = (divisor > 1).then(|| {
            let reduced = ReducedTargets::new(device, width, height, divisor, self.hdr, refine);
            ReducedScatter {
                downsample: self.downsample.bind_group(device, &targets),
                upsample: self.upsample.bind_group(device, &targets, &reduced),
                depth: self.layouts.scene_depth_bind_group(device, &reduced.depth.view),
                targets: reduced,
            }
        });
        let tonemap = self.tonemap.bind_group(device, &targets, &bloom, reduced.as_ref().map(|r| &r.targets));
        self.sized = Some(SizedTargets { targets, bloom, tonemap, depth, reduced });
    }

    /// Renders a frame of `width`×`height` pixels seen by `camera` into the renderer's targets.
    pub fn render(
        &mut self,
        camera: &Camera,
        width: u32,
        height: u32,
        options: &FrameOptions,
    ) -> Result<FrameReport, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::EmptyImage { width, height });
        }
        let start = Instant::now();
        self.gpu.check_texture_size(width, height)?;
        camera.validate().map_err(shafts_planes::PlanesError::from)?;
        if self.scene.is_none() {
            return Err(RenderError::NoScene);
        }
        let gpu = self.gpu.clone();
        let result = gpu.capture("rendering a frame", || self.render_inner(camera, width, height, options, start));
        result?
    }

    fn render_inner(
        &mut self,
        camera: &Camera,
        width: u32,
        height: u32,
        options: &FrameOptions,
        start: Instant,
    ) -> Result<FrameReport, RenderError> {
        // A reduced resolution only where it saves pixels: an image at most the divisor wide or high stays full.
        let divisor = options.scatter_resolution.divisor();
        let divisor = if width.min(height) > divisor { divisor } else { 1 };
        // At a reduced resolution the tone mapping upsamples I_s inline, unless it is kept apart or bloom, which
        // reads the HDR targets, needs it at full resolution.
        let keep_apart = options.separate_scatter || (divisor > 1 && options.bloom > 0.0);
        self.ensure_size(width, height, keep_apart, divisor, options.refine_edges);
        let device = self.gpu.device.clone();
        let queue = self.gpu.queue.clone();
        let Some(scene) = self.scene.as_mut() else {
            return Err(RenderError::NoScene);
        };
        let Some(sized) = self.sized.as_ref() else {
            return Err(RenderError::NothingRendered);
        };
        let mut report = FrameReport::default();
        let stats = &mut report.stats;
        stats.lights = scene.lights.len() as u32;

        let frame_camera = FrameCamera::from(camera);
        let params = FrameParams {
            medium: scene.medium,
            phase: scene.phase,
            exposure: options.exposure,
            march_jitter: options.raymarch_jitter,
            frame_index: self.frame_index,
            scatter_divisor: divisor,
        };
        self.frame_index = self.frame_index.wrapping_add(1);
        self.last_exposure = options.exposure;
        self.frame.write(&queue, &FrameUniform::new(&frame_camera, &params, width, height));

        // Shadow maps.
        let casters: Vec<ShadowCaster<'_>> = scene
            .casters
            .iter()
            .enumerate()
            .filter_map(|(i, (mesh, transform))| {
                scene.meshes.get(*mesh).map(|m| ShadowCaster { mesh: m, transform: *transform, id: i as u64 })
            })
            .collect();
        let shadow_settings = ShadowSettings { resolution: options.shadow_resolution, pcf_radius: options.pcf_radius };
        let focus = if scene.lights.iter().any(|l| l.light.is_directional()) {
            let bounds: Vec<CasterBounds> = casters.iter().map(CasterBounds::of).collect();
            directional_focus(&scene.medium, &bounds, camera.view_projection())
        } else {
            Vec::new()
        };
        let mut plans = Vec::with_capacity(scene.lights.len());
        for light in &mut scene.lights {
            if !light.shadow.fits(&light.light, shadow_settings) {
                light.shadow = self.shadow_pass.create_map(&device, &queue, &light.light, shadow_settings);
            }
            let plan = self.shadow_pass.prepare(&device, &queue, &mut light.shadow, &light.light, &casters, &focus);
            stats.shadow_maps_rendered += u32::from(plan.render);
            stats.shadow_maps_reused += u32::from(plan.reused);
            stats.shadow_maps_skipped += u32::from(plan.no_casters);
            stats.shadow_draws += plan.draws;
            plans.push(plan);
        }

        // Draw the shadow maps first, in their own submission: a spot map that changed is read back once to find
        // how far its cone reaches before the casters block it, which bounds that light's planes.
        let measure = options.measure && self.timer.is_some();
        if let Some(timer) = self.timer.as_mut() {
            timer.begin_frame();
        }
        let mut timer = if measure { self.timer.as_mut() } else { None };
        if plans.iter().any(|p| p.render) {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("shadows") });
            for (light, plan) in scene.lights.iter().zip(&plans) {
                let ts = if plan.render { timer.as_mut().and_then(|t| t.pass("shadow")) } else { None };
                self.shadow_pass.record(&mut encoder, &light.shadow, &casters, plan, ts);
            }
            queue.submit([encoder.finish()]);
        }
        for (light, plan) in scene.lights.iter_mut().zip(&plans) {
            if plan.no_casters {
                light.occlusion = None;
            } else if plan.render {
                light.occlusion = shafts_shadow::occlusion_radius(&device, &queue, &light.shadow, &light.light)?;
            }
        }

        // Per-light scattering set-up: planes, bounds, skips.
        let scatters = scene.medium.scatters();
        let mut active = vec![false; scene.lights.len()];
        let mut marched = vec![false; scene.lights.len()];
        let generation_start = Instant::now();
        for (i, light) in scene.lights.iter_mut().enumerate() {
            let lit =
                LitMedium { light: &light.light, map: light.map.as_ref(), medium: scene.medium, phase: scene.phase };
            let quality = options.light_quality(i);
            let plane_settings = options.plane_settings_for(&quality);
            // Medium beyond the casters' farthest depth is in shadow, when shadows apply to the medium.
            let occlusion = light.occlusion.filter(|_| light.loaded.casts_volumetric_shadows);
            let light_settings = shafts_planes::PlaneSettings { occlusion_radius: occlusion, ..plane_settings };
            let bound = shafts_planes::influence_radius(&lit, plane_settings.intensity_cutoff)
                .min(occlusion.map_or(f64::INFINITY, f64::from));
            let mut light_params = LightParams {
                volumetric_multiplier: light.loaded.volumetric_multiplier,
                volumetric_shadows: light.loaded.casts_volumetric_shadows,
                bound: if bound.is_finite() { bound as f32 } else { 0.0 },
                min_ray_distance: plane_settings.slab.min_ray_distance,
                raymarch_steps: quality.raymarch_steps,
                edge_piece_texels: light
                    .map
                    .as_ref()
                    .map_or(shafts_planes::eval::EDGE_PIECE_TEXELS, shafts_planes::eval::edge_piece_texels),
                held_by_only_fog_volume: light
                    .light
                    .position()
                    .is_some_and(|p| scene.medium.volumes.only_one_holds(p.as_dvec3())),
                ..LightParams::default()
            };
            stats.map_fetches += u32::from(light.binding.has_map());
            let emits = light.light.emission().max_element() > 0.0 && light.loaded.volumetric_multiplier > 0.0;
            if !scatters || !emits {
                light.binding.write(&queue, &light.light, &light_params);
                stats.scatter_skipped += 1;
                continue;
            }
            match quality.method {
                Method::Planes | Method::PlanesFragment => {
                    light.mesh.regenerate(camera, &lit, &light_settings)?;
                    let mesh = &light.mesh;
                    let s = mesh.stats();
                    stats.planes_drawn += s.planes;
                    stats.planes_skipped += s.planes_skipped;
                    stats.quads_drawn += s.quads;
                    stats.quads_culled += s.quads_culled;
                    stats.plane_vertices += s.vertices;
                    light.planes.upload(&device, &queue, mesh);
                    // The table is on the GPU already when the mesh kept it and the binding holds it.
                    let source = if mesh.epipolar().is_some() { TableSource::Planes } else { TableSource::None };
                    if mesh.epipolar_rebuilt() || light.table_in_binding != source {
                        light.binding.write_epipolar(&queue, mesh.epipolar());
                        light.table_in_binding = source;
                    }
                    light.stage = mesh.fragment_stage();
                    if let Some(stage) = light.stage {
                        light_params.min_ray_distance = stage.min_ray_distance;
                        light_params.stretch_piece_angle = stage.piece_angle;
                    }
                    active[i] = !mesh.is_empty() && light.stage.is_some();
                }
                Method::Raymarch => {
                    marched[i] = true;
                    active[i] = light_in_view(&light.light, bound, camera);
                    // A spot's map is taken over each step from its epipolar table while the steps are coarser than
                    // the map (fewer than its larger side: finer steps resolve it, and the table's own error, about
                    // 0.3% on figure6c, would be the floor), unless they are jittered: a jittered step samples the
                    // density at a random point of its stretch, and the map there.
                    let map = (light.map.as_ref()).filter(|m| {
                        matches!(light.light, Light::Spot(_))
                            && !options.raymarch_jitter
                            && auto::marches_over_table(Some(m), quality.raymarch_steps)
                    });
                    let kept = match (map, light.march_table.as_ref()) {
                        (Some(map), Some(table)) => table.is_for(&light.light, map, camera.position),
                        (None, None) => true,
                        _ => false,
                    };
                    if !kept {
                        light.march_table =
                            map.and_then(|m| shafts_model::EpipolarTable::new(&light.light, m, camera.position));
                    }
                    let source = if light.march_table.is_some() { TableSource::March } else { TableSource::None };
                    if !kept || light.table_in_binding != source {
                        light.binding.write_epipolar(&queue, light.march_table.as_ref());
                        light.table_in_binding = source;
                    }
                }
            }
            light.binding.write(&queue, &light.light, &light_params);
            if !active[i] {
                stats.scatter_skipped += 1;
            }
        }
        report.plane_generation_ms = generation_start.elapsed().as_secs_f64() * 1e3;

        // Record.
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let lights_and_shadows: Vec<(&LightBinding, &ShadowMap)> =
            scene.lights.iter().map(|l| (&l.binding, &l.shadow)).collect();
        stats.surface_draws = self.surface.record(
            &mut encoder,
            &sized.targets,
            &self.frame,
            &lights_and_shadows,
            &scene.meshes,
            &scene.instances,
            timer.as_mut().and_then(|t| t.pass("surface")),
        );
        let any_active = active.iter().any(|a| *a);
        stats.scatter_pass_skipped = !any_active;
        // At a reduced resolution: the scene depth reduced first, the in-scattering of the lights drawn at that
        // resolution into the reduced target, then upsampled onto the full-resolution one (here, when I_s is kept
        // apart; else inline by the tone mapping); the lights drawn at full resolution add to the full-resolution
        // target. Without anything to draw, the full-resolution target is only cleared (when it is separate).
        let scene_lights: Vec<&Light> = scene.lights.iter().map(|l| &l.light).collect();
        let at_full = match sized.reduced {
            None => vec![true; scene_lights.len()],
            Some(_) => options.lights_at_full_resolution(&scene_lights, camera, [width, height]),
        };
        let reduced = sized.reduced.as_ref().filter(|_| active.iter().zip(&at_full).any(|(a, f)| *a && !*f));
        if let Some(r) = reduced {
            let ts = timer.as_mut().and_then(|t| t.pass("downsample"));
            self.downsample.record(&mut encoder, &r.targets, &self.frame, &r.downsample, ts);
        }
        // Each resolution's planes, then its ray-marched lights, each pass adding into the same target (only the
        // first clears it).
        let (lights, active, at_full, marched) = (&scene.lights, &active, &at_full, &marched);
        let group = |full: bool| {
            let chosen = || lights.iter().enumerate().filter(move |(i, _)| active[*i] && at_full[*i] == full);
            let draws: Vec<PlaneDraw<'_>> = chosen()
                .filter(|(i, _)| !marched[*i])
                .filter_map(|(_, l)| {
                    l.stage.map(|stage| PlaneDraw { light: &l.binding, shadow: &l.shadow, planes: &l.planes, stage })
                })
                .collect();
            let marches: Vec<(&LightBinding, &ShadowMap)> =
                chosen().filter(|(i, _)| marched[*i]).map(|(_, l)| (&l.binding, &l.shadow)).collect();
            (draws, marches)
        };
        let record_group = |encoder: &mut wgpu::CommandEncoder,
                            mut output: ScatterOutput<'_>,
                            depth: &wgpu::BindGroup,
                            (draws, marches): (Vec<PlaneDraw<'_>>, Vec<(&LightBinding, &ShadowMap)>),
                            timer: &mut Option<&mut PassTimer>| {
            let mut draws_recorded = 0;
            if !draws.is_empty() || (marches.is_empty() && output.clear) {
                let ts = if any_active { timer.as_mut().and_then(|t| t.pass("scatter")) } else { None };
                draws_recorded += self.scatter.record(encoder, output, depth, &self.frame, &draws, ts);
                output.clear = false;
            }
            if !marches.is_empty() {
                let ts = timer.as_mut().and_then(|t| t.pass("scatter"));
                draws_recorded += self.raymarch.record(encoder, output, depth, None, &self.frame, &marches, ts);
            }
            draws_recorded
        };
        // Refinement marches the reduced lights again at full resolution where the upsample is unsure, which the
        // upsample (here or in the tone mapping) then leaves out: only where the ray march draws them all.
        let reduced_lights = group(false);
        let refine = reduced
            .and_then(|r| r.targets.refine_mask.as_ref())
            .filter(|_| options.refine_edges && reduced_lights.0.is_empty());
        let refined_marches = if refine.is_some() { reduced_lights.1.clone() } else { Vec::new() };
        let full_output = sized.targets.scatter_output(reduced.is_none());
        if let Some(r) = reduced {
            stats.scatter_draws +=
                record_group(&mut encoder, r.targets.scatter_output(), &r.depth, reduced_lights, &mut timer);
            if let Some(mask) = refine {
                let ts = timer.as_mut().and_then(|t| t.pass("refine mask"));
                self.refine_mask.record(&mut encoder, &mask.view, &self.frame, &r.upsample, ts);
            }
            if sized.targets.scatter.is_some() {
                let ts = timer.as_mut().and_then(|t| t.pass("upsample"));
                let output = sized.targets.scatter_output(true);
                self.upsample.record(&mut encoder, output, &self.frame, &r.upsample, refine.is_some(), ts);
            }
            if let Some(mask) = refine {
                let ts = timer.as_mut().and_then(|t| t.pass("refine"));
                stats.scatter_draws += self.raymarch.record(
                    &mut encoder,
                    full_output,
                    &sized.depth,
                    Some(&mask.view),
                    &self.frame,
                    &refined_marches,
                    ts,
                );
            }
        }
        let full_lights = group(true);
        if reduced.is_none() || !full_lights.0.is_empty() || !full_lights.1.is_empty() {
            stats.scatter_draws += record_group(&mut encoder, full_output, &sized.depth, full_lights, &mut timer);
        }
        let projection = camera.projection_matrix();
        let depth_from_ndc = [projection.z_axis.z, projection.w_axis.z];
        let scatter_input = match (reduced, sized.targets.scatter.is_some()) {
            (Some(_), true) => ScatterInput::Separate,
            (Some(_), false) => ScatterInput::Reduced { depth_from_ndc, far: camera.far, refined: refine.is_some() },
            (None, true) => ScatterInput::Separate,
            (None, false) => ScatterInput::AddedToSurfaces,
        };
        self.last_inline_upsample = match scatter_input {
            ScatterInput::Reduced { depth_from_ndc, far, refined } => {
                Some(InlineUpsample { depth_from_ndc, far, refined })
            }
            _ => None,
        };
        let bloom_levels = sized.bloom.levels();
        if options.bloom > 0.0 {
            self.bloom.record(&mut encoder, &sized.bloom);
        }
        let tone = ToneSettings { bloom: options.bloom, filmic: true };
        self.tonemap.prepare(&queue, &tone, bloom_levels, scatter_input);
        self.tonemap.record(
            &mut encoder,
            &sized.tonemap,
            &sized.targets.display.view,
            &tone,
            scatter_input,
            timer.as_mut().and_then(|t| t.pass("tonemap")),
        );
        if let Some(t) = timer.as_ref() {
            t.resolve(&mut encoder);
        }
        queue.submit([encoder.finish()]);
        if measure {
            if let Some(t) = self.timer.as_ref() {
                report.passes = t.read(&device);
            }
        } else if options.measure {
            // No timestamps: wait for the GPU so that the wall time covers the frame.
            let _ = device.poll(wgpu::PollType::wait_indefinitely());
        }
        report.cpu_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(report)
    }

    fn targets(&self) -> Result<&FrameTargets, RenderError> {
        self.sized.as_ref().map(|s| &s.targets).ok_or(RenderError::NothingRendered)
    }

    /// The tone-mapped display texture of the last frame (for registering with egui).
    pub fn display_texture(&self) -> Option<&wgpu::Texture> {
        self.sized.as_ref().map(|s| &s.targets.display.texture)
    }

    /// The last frame's display image, RGBA8 as the display format stores it, row by row from the top.
    pub fn read_display(&self) -> Result<Vec<[u8; 4]>, RenderError> {
        let t = self.targets()?;
        Ok(shafts_gpu::read_rgba8(&self.gpu.device, &self.gpu.queue, &t.display.texture)?)
    }

    /// The last frame's in-scattered radiance I_s, linear and scene-referred (before exposure), RGBA f32. Needs a
    /// frame rendered with [`FrameOptions::separate_scatter`] ([`RenderError::ScatterNotKept`] otherwise).
    pub fn read_scatter(&self) -> Result<Vec<[f32; 4]>, RenderError> {
        let t = self.targets()?;
        let scatter = t.scatter.as_ref().ok_or(RenderError::ScatterNotKept)?;
        let e = self.last_exposure;
        let pixels = shafts_gpu::read_rgba32f_or_16f(&self.gpu.device, &self.gpu.queue, &scatter.texture)?;
        Ok(pixels.into_iter().map(|p| [p[0] / e, p[1] / e, p[2] / e, 1.0]).collect())
    }

    /// The last frame's linear, scene-referred radiance I_c = I_o β(T) + I_s (before exposure and tone mapping).
    pub fn read_linear(&self) -> Result<Vec<[f32; 4]>, RenderError> {
        let t = self.targets()?;
        let e = self.last_exposure;
        let mut pixels = shafts_gpu::read_rgba32f_or_16f(&self.gpu.device, &self.gpu.queue, &t.surface.texture)?;
        if let Some(scatter) = &t.scatter {
            let scatter = shafts_gpu::read_rgba32f_or_16f(&self.gpu.device, &self.gpu.queue, &scatter.texture)?;
            for (a, b) in pixels.iter_mut().zip(&scatter) {
                for c in 0..3 {
                    a[c] += b[c];
                }
            }
        }
        // I_s drawn at a reduced resolution and upsampled only inside the tone mapping: upsample it here by the
        // pass's CPU twin, which matches it exactly (crates/render/tests/reduced.rs).
        if let (Some(inline), Some(reduced)) = (self.last_inline_upsample, self.read_reduced()?) {
            let depth = self.read_depth()?;
            let image = shafts_composite::upsample::ReducedImage {
                width: reduced.width,
                height: reduced.height,
                color: &reduced.exposed,
                depth: &reduced.depth,
            };
            let (width, height) = (t.width, t.height);
            for (i, p) in pixels.iter_mut().enumerate() {
                let (x, y) = (i as u32 % width, i as u32 / width);
                // A refined pixel's I_s is in the surfaces already.
                if inline.refined && shafts_composite::refine::needs_refinement(&image, [width, height], x, y) {
                    continue;
                }
                let s = shafts_composite::upsample::upsample_pixel(
                    &image,
                    [width, height],
                    x,
                    y,
                    depth[i],
                    inline.depth_from_ndc,
                    inline.far,
                );
                for c in 0..3 {
                    p[c] += s[c];
                }
            }
        }
        Ok(pixels.into_iter().map(|p| [p[0] / e, p[1] / e, p[2] / e, 1.0]).collect())
    }

    /// The last frame's scene depth (WebGPU depth-buffer values, 1 where nothing was drawn), row by row.
    pub fn read_depth(&self) -> Result<Vec<f32>, RenderError> {
        let t = self.targets()?;
        Ok(shafts_gpu::read_depth32(&self.gpu.device, &self.gpu.queue, &t.depth.texture)?)
    }

    /// The reduced-resolution targets of the last frame, when its targets have them (the in-scattering drawn at a
    /// reduced resolution, [`FrameOptions::scatter_resolution`]): the exposed in-scattering and the reduced
    /// depth, before the upsample. For checking the upsample against its CPU twin.
    pub fn read_reduced(&self) -> Result<Option<ReducedImage>, RenderError> {
        let Some(reduced) = self.sized.as_ref().and_then(|s| s.reduced.as_ref()) else {
            return Ok(None);
        };
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let (color, depth) = (&reduced.targets.color.texture, &reduced.targets.depth.texture);
        Ok(Some(ReducedImage {
            width: color.width(),
            height: color.height(),
            exposed: shafts_gpu::read_rgba32f_or_16f(device, queue, color)?
                .into_iter()
                .map(|[r, g, b, _]| [r, g, b])
                .collect(),
            depth: shafts_gpu::read_depth32(device, queue, depth)?,
        }))
    }

    /// GPU memory held by the renderer's own resources (targets, shadow maps, maps, plane buffers), bytes; the
    /// scene's meshes and textures are not counted.
    pub fn memory_bytes(&self) -> u64 {
        let sized = self.sized.as_ref().map_or(0, |s| {
            s.targets.memory_bytes()
                + s.bloom.memory_bytes()
                + s.reduced.as_ref().map_or(0, |r| r.targets.memory_bytes())
        });
        let lights = self.scene.as_ref().map_or(0, |s| {
            s.lights.iter().map(|l| l.shadow.memory_bytes() + l.binding.memory_bytes() + l.planes.memory_bytes()).sum()
        });
        sized + lights
    }
}

/// How far outside the image, in texels of the reduced target, a light's projection may lie and still count as in
/// view for [`light_peak_in_image`]: the image's nearest pixels are then within that many texels of the 1 / distance
/// peak, where the upsample's error is large.
pub const IN_VIEW_MARGIN_TEXELS: f32 = 8.0;

/// [`IN_VIEW_MARGIN_TEXELS`] in a frame that refines its edges ([`FrameOptions::refine_edges`]): beside a peak
/// outside the image the four reduced texels around a pixel spread by more than the refinement's 1/32 wherever
/// the upsample would blur it, and those pixels are marched again at full resolution. A peak inside the image
/// is another matter: the reduced texels may straddle it, a spot's cone narrower than a texel next to its apex.
pub const REFINED_IN_VIEW_MARGIN_TEXELS: f32 = 2.0;

/// Whether a spot or point light's I_s peak reaches into the `width`×`height` image of `camera` rendered at
/// 1/`divisor` of its size: the light is in front of the camera and projects into the image or less than
/// [`IN_VIEW_MARGIN_TEXELS`] reduced texels outside it ([`REFINED_IN_VIEW_MARGIN_TEXELS`] when the frame
/// `refines` its edges). I_s grows like 1 / distance towards the light's projection, which an upsample from a
/// reduced resolution blurs ([`FrameOptions::lights_in_view_at_full`]).
pub fn light_peak_in_image(
    light: &Light,
    camera: &Camera,
    [width, height]: [u32; 2],
    divisor: u32,
    refines: bool,
) -> bool {
    let Some(position) = light.position() else {
        return false;
    };
    let clip = camera.view_projection() * position.extend(1.0);
    let margin_texels = if refines { REFINED_IN_VIEW_MARGIN_TEXELS } else { IN_VIEW_MARGIN_TEXELS };
    let texels = margin_texels * divisor as f32;
    let margin = [2.0 * texels / width.max(1) as f32, 2.0 * texels / height.max(1) as f32];
    clip.z >= 0.0
        && clip.w > 0.0
        && clip.x.abs() <= clip.w * (1.0 + margin[0])
        && clip.y.abs() <= clip.w * (1.0 + margin[1])
}

/// Whether any of `light`'s volume (its cone, bounded at `bound`) can be in `camera`'s view: a conservative test
/// of the bounding sphere (or, unbounded, of the cone's axis) against the frustum planes.
fn light_in_view(light: &Light, bound: f64, camera: &Camera) -> bool {
    let view_proj = camera.view_projection();
    let m = view_proj.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2];
    let Some(center) = light.position().filter(|_| bound.is_finite()) else {
        return true;
    };
    let radius = bound as f32;
    planes.iter().all(|p| {
        let n = p.truncate();
        let len = n.length();
        len == 0.0 || (n.dot(center) + p.w) / len >= -radius
    })
}

/// Where a directional light's shadow map is read this frame: the view frustum clipped to each fog volume (the
/// in-scattering) and to the receivers' bounds (the surfaces). Empty, for no narrowing, when the medium fills space.
pub(crate) fn directional_focus(medium: &Medium, casters: &[CasterBounds], view_proj: Mat4) -> Vec<Vec3> {
    let volumes = medium.volumes.as_slice();
    if volumes.is_empty() {
        return Vec::new();
    }
    let mut focus = Vec::new();
    for v in volumes.iter().filter(|v| v.density > 0.0) {
        let bounds = OrientedBox { center: v.center, orientation: v.orientation, half_extents: v.half_extents };
        focus.extend(frustum_box_intersection(view_proj, &bounds));
    }
    let (mut lo, mut hi) = (Vec3::MAX, Vec3::MIN);
    for corner in casters.iter().flat_map(|c| c.corners) {
        lo = lo.min(corner);
        hi = hi.max(corner);
    }
    if lo.cmple(hi).all() {
        focus.extend(frustum_box_intersection(view_proj, &OrientedBox::from_min_max(lo, hi)));
    }
    focus
}
