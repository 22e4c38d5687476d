//! Unit tests of generation, culling and the evaluator against the `shafts_model` reference.

mod accuracy;
mod culling;
mod geometry;
mod robustness;

use crate::{Camera, PlaneSettings};
use glam::{DVec3, Vec2, Vec3};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering};
use shafts_model::{Light, Medium, Phase, PointLight, Ray, SpotLight, Visibility};

/// The notes' benchmark scene: the camera at (0, 1.5, 6) looking at (0, 1.2, 0), a 30° spot 5 m up shining down.
pub(crate) fn bench_camera() -> Camera {
    Camera::looking_at(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y)
}

pub(crate) fn bench_spot(range: Option<f32>) -> Light {
    let mut spot = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians());
    spot.range = range;
    Light::Spot(spot)
}

pub(crate) fn lit(light: &Light, sigma: f32, phase: Phase) -> LitMedium<'_> {
    LitMedium { light, map: None, medium: Medium::uniform(sigma), phase }
}

/// [`lit`] with the medium in a fog volume 100 m across round the origin: the same medium wherever the tests look,
/// but bounded, so that a spot without a map keeps the cone-edge integration instead of its falloff's table.
pub(crate) fn lit_in_volume(light: &Light, sigma: f32, phase: Phase) -> LitMedium<'_> {
    let volume = shafts_model::FogVolume::from_corners(Vec3::splat(-50.0), Vec3::splat(50.0));
    let volumes = shafts_model::FogVolumes::new(&[volume]).expect("a valid fog volume");
    LitMedium { light, map: None, medium: Medium { volumes, ..Medium::uniform(sigma) }, phase }
}

pub(crate) fn point_light(position: Vec3) -> Light {
    Light::Point(PointLight { position, ..PointLight::default() })
}

/// The reference for the pixel at `ndc`: the in-scattering between view depths `z0` and `z1` along its ray.
pub(crate) fn reference(
    camera: &Camera,
    lit: &LitMedium<'_>,
    ndc: Vec2,
    (z0, z1): (f64, f64),
    visibility: &dyn Visibility,
) -> DVec3 {
    let dir = camera.ndc_direction_f64(ndc.as_dvec2());
    let stretch = dir.length();
    let d = dir / stretch;
    let (t0, t1) = (z0 * stretch, z1 * stretch);
    let ray = Ray { origin: camera.position.as_dvec3() + d * t0, direction: d, length: t1 - t0 };
    let settings = ReferenceSettings { rel_tol: 1e-8, max_evals: 100_000, ..ReferenceSettings::default() };
    let e = in_scattering(&ray, lit, visibility, &settings).expect("reference");
    e.value * (-f64::from(lit.medium.extinction) * t0).exp()
}

/// Settings with the given counts, everything else default.
pub(crate) fn settings(planes: u32, grid: u32) -> PlaneSettings {
    PlaneSettings { spacing: crate::Spacing::Uniform { count: planes }, grid: [grid, grid], ..PlaneSettings::default() }
}
