//! Shared set-up for the composite tests: a headless device, a camera, and a frame with no meshes.

#![allow(dead_code)]

use glam::{DVec3, Mat4, Vec3};
use shafts_composite::raymarch::RaymarchPass;
use shafts_composite::surface::SurfacePass;
use shafts_composite::targets::{FrameTargets, hdr_format};
use shafts_composite::uniforms::{
    FrameBinding, FrameCamera, FrameParams, FrameUniform, LightBinding, LightParams, SharedLayouts,
};
use shafts_gpu::GpuContext;
use shafts_model::{IlluminationMap, Light};
use shafts_shadow::{ShadowPass, ShadowSettings};

pub fn gpu() -> GpuContext {
    GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

pub fn camera(position: Vec3, target: Vec3, aspect: f32) -> FrameCamera {
    let (near, far) = (0.1, 12.0);
    FrameCamera {
        view: Mat4::look_at_rh(position, target, Vec3::Y),
        projection: Mat4::perspective_rh(50f32.to_radians(), aspect, near, far),
        position,
        near,
        far,
    }
}

/// The world-space view ray through the centre of `pixel`, ending on the far plane (depth 1), in f64.
pub fn pixel_ray(camera: &FrameCamera, x: u32, y: u32, width: u32, height: u32) -> shafts_model::Ray {
    let inv = (camera.projection * camera.view).as_dmat4().inverse();
    let ndc = shafts_model::Camera::pixel_ndc_f64(
        glam::DVec2::new(f64::from(x), f64::from(y)),
        glam::UVec2::new(width, height),
    );
    let far = inv.project_point3(DVec3::new(ndc.x, ndc.y, 1.0));
    shafts_model::Ray::between(camera.position.as_dvec3(), far)
}

/// Ray-marches `light` in an empty scene and returns the scatter target, divided by the exposure; the light is
/// marked as held by the only fog volume where it is, as the renderer marks it.
pub fn raymarch_image(
    gpu: &GpuContext,
    light: &Light,
    map: Option<&IlluminationMap>,
    params: &FrameParams,
    steps: u32,
    camera: &FrameCamera,
    size: (u32, u32),
) -> Vec<[f32; 4]> {
    let held_by_only_fog_volume = light.position().is_some_and(|p| params.medium.volumes.only_one_holds(p.as_dvec3()));
    let light_params = LightParams { raymarch_steps: steps, held_by_only_fog_volume, ..LightParams::default() };
    raymarch_image_with(gpu, light, map, params, &light_params, camera, size)
}

/// [`raymarch_image`] with the light's `light_params` as given.
pub fn raymarch_image_with(
    gpu: &GpuContext,
    light: &Light,
    map: Option<&IlluminationMap>,
    params: &FrameParams,
    light_params: &LightParams,
    camera: &FrameCamera,
    (width, height): (u32, u32),
) -> Vec<[f32; 4]> {
    let device = &gpu.device;
    let layouts = SharedLayouts::new(device);
    let shadow = ShadowPass::new(device);
    let hdr = hdr_format(device);
    let surface = SurfacePass::new(device, &gpu.queue, &layouts, &shadow, hdr);
    let raymarch = RaymarchPass::new(device, &layouts, &shadow, hdr);
    let targets = FrameTargets::new(device, width, height, hdr, true);
    let frame = FrameBinding::new(device, &layouts);
    frame.write(&gpu.queue, &FrameUniform::new(camera, params, width, height));
    let light_binding = LightBinding::new(device, &gpu.queue, &layouts, map, light.as_spot().is_some());
    light_binding.write(&gpu.queue, light, light_params);
    let mut shadow_map = shadow.create_map(device, &gpu.queue, light, ShadowSettings { resolution: 1, pcf_radius: 0 });
    let plan = shadow.prepare(device, &gpu.queue, &mut shadow_map, light, &[], &[]);
    assert!(plan.no_casters);
    let depth = layouts.scene_depth_bind_group(device, &targets.depth.view);
    let mut encoder = device.create_command_encoder(&Default::default());
    let lights = [(&light_binding, &shadow_map)];
    surface.record(&mut encoder, &targets, &frame, &[], &[], &Default::default(), None);
    raymarch.record(&mut encoder, targets.scatter_output(true), &depth, None, &frame, &lights, None);
    gpu.queue.submit([encoder.finish()]);
    let pixels = shafts_gpu::read_rgba32f(device, &gpu.queue, &targets.scatter_target().texture).unwrap();
    pixels.into_iter().map(|p| p.map(|v| v / params.exposure)).collect()
}

/// Relative RMSE of `got` against `want` (channel 0), over pixels where `want` is non-zero.
pub fn relative_rmse(got: &[f64], want: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (g, w) in got.iter().zip(want) {
        num += (g - w).powi(2);
        den += w.powi(2);
    }
    (num / den.max(1e-300)).sqrt()
}

/// Converts a planes camera into the passes' camera.
pub fn frame_camera(camera: &shafts_planes::Camera) -> FrameCamera {
    FrameCamera::from(camera)
}

/// Draws `mesh`'s planes for `light` in an empty scene and returns the scatter target over the exposure.
#[allow(clippy::too_many_arguments)]
pub fn planes_image(
    gpu: &GpuContext,
    light: &Light,
    map: Option<&IlluminationMap>,
    params: &FrameParams,
    camera: &shafts_planes::Camera,
    mesh: &shafts_planes::PlaneMesh,
    width: u32,
    height: u32,
) -> Vec<[f32; 4]> {
    planes_image_with(gpu, &SharedLayouts::new(&gpu.device), light, map, params, camera, mesh, width, height)
}

/// [`planes_image`] with `layouts`, which choose how maps are filtered ([`SharedLayouts::with_map_filtering`]).
#[allow(clippy::too_many_arguments)]
pub fn planes_image_with(
    gpu: &GpuContext,
    layouts: &SharedLayouts,
    light: &Light,
    map: Option<&IlluminationMap>,
    params: &FrameParams,
    camera: &shafts_planes::Camera,
    mesh: &shafts_planes::PlaneMesh,
    width: u32,
    height: u32,
) -> Vec<[f32; 4]> {
    use shafts_composite::scatter::{PlaneBuffers, PlaneDraw, ScatterPass};
    let device = &gpu.device;
    let shadow = ShadowPass::new(device);
    let hdr = hdr_format(device);
    let surface = SurfacePass::new(device, &gpu.queue, layouts, &shadow, hdr);
    let scatter = ScatterPass::new(device, layouts, &shadow, hdr);
    let targets = FrameTargets::new(device, width, height, hdr, true);
    let frame = FrameBinding::new(device, layouts);
    frame.write(&gpu.queue, &FrameUniform::new(&frame_camera(camera), params, width, height));
    let light_binding = LightBinding::new(device, &gpu.queue, layouts, map, light.as_spot().is_some());
    light_binding.write(&gpu.queue, light, &LightParams::default());
    let mut shadow_map = shadow.create_map(device, &gpu.queue, light, ShadowSettings { resolution: 1, pcf_radius: 0 });
    shadow.prepare(device, &gpu.queue, &mut shadow_map, light, &[], &[]);
    let mut buffers = PlaneBuffers::default();
    buffers.upload(device, &gpu.queue, mesh);
    light_binding.write_epipolar(&gpu.queue, mesh.epipolar());
    let stage = mesh.fragment_stage().expect("a generated mesh has a stage");
    light_binding.write(
        &gpu.queue,
        light,
        &LightParams {
            min_ray_distance: stage.min_ray_distance,
            edge_piece_texels: map
                .map_or(shafts_planes::eval::EDGE_PIECE_TEXELS, shafts_planes::eval::edge_piece_texels),
            stretch_piece_angle: stage.piece_angle,
            ..LightParams::default()
        },
    );
    let draws = [PlaneDraw { light: &light_binding, shadow: &shadow_map, planes: &buffers, stage }];
    let mut encoder = device.create_command_encoder(&Default::default());
    surface.record(&mut encoder, &targets, &frame, &[], &[], &Default::default(), None);
    let depth = layouts.scene_depth_bind_group(device, &targets.depth.view);
    scatter.record(&mut encoder, targets.scatter_output(true), &depth, &frame, &draws, None);
    gpu.queue.submit([encoder.finish()]);
    let pixels = shafts_gpu::read_rgba32f(device, &gpu.queue, &targets.scatter_target().texture).unwrap();
    pixels.into_iter().map(|p| p.map(|v| v / params.exposure)).collect()
}
