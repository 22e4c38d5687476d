#![doc = include_str!("../README.md")]
//!
//! # What it computes
//!
//! For each pixel, one view ray through the pixel's centre (as the rasteriser samples it) is cast against the
//! scene's triangles through a BVH ([`obvhs`]'s compressed wide BVH, with the triangle tests redone in f64).
//!
//! - **T**, the upper limit of I_s, is the distance to the first surface hit between the near and far planes, or
//!   the far plane's distance along the ray when nothing is hit — exactly where the renderer's depth buffer ends
//!   the planes and the ray march.
//! - **I_s** is [`shafts_model::reference::in_scattering`] per light over [0, T] (from the camera, not from the
//!   near plane), times the light's volumetric multiplier. Visibility H is exact: a shadow ray from the point to the
//!   light against every triangle ([`ShadowRays`]); the integrator finds shadow edges by sampling H at
//!   [`ReferenceOptions::visibility_samples`] points per ray and bisecting each change to machine precision.
//!   Lights that do not cast volumetric shadows use H = 1, as the renderer does.
//! - **I_o β(T)**, the surface term, shades the hit as the renderer's `surface.wgsl` does, with
//!   [`shafts_model::surface`]: glTF's metallic-roughness BRDF with the interpolated vertex normal (flipped on back
//!   faces), base colour = factor × the base-colour texture (sRGB-decoded, bilinear, repeating, as the GPU's sampler
//!   does), and per light f_r cos θ_i · I(θ,Φ) · H · w(r) · e^{−σr} / max(r² + ε², 10⁻¹²); plus, once, the
//!   ambient fraction [`shafts_model::surface::AMBIENT`] of the base colour and the emission (factor × emissive
//!   texture); all times β(T) = e^{−σT}. H is an exact shadow ray here, where the
//!   renderer uses a shadow map with PCF, so shadow edges differ by the shadow map's resolution and filter.
//!
//! What the reference leaves out: anti-aliasing (one sample per pixel, at its centre, like the renderer), bloom,
//! exposure and tone mapping (it is scene-referred, like the renderer's linear read-back). A ray that
//! passes within 10⁻¹² m of an ideal point light has infinite I_s; such pixels are stored as +∞ and counted in
//! [`ReferenceStats::through_light`].

mod texture;
mod tracer;

pub use tracer::{DIRECTIONAL_SHADOW_RAY, Hit, SceneTracer, ShadowRays};

use glam::{DVec2, DVec3, UVec2};
use rayon::prelude::*;
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering};
use shafts_model::{Camera, ModelError, Ray, Unoccluded};
use shafts_scene::LoadedScene;
use std::time::Instant;

/// Errors of the reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// The integrator of `shafts-model` failed.
    #[error("the reference integrator failed: {0}")]
    Integrator(#[source] ModelError),
}

/// The smallest r² + ε² the surface term divides by, m², as `MIN_DISTANCE_SQUARED` in `model.wgsl`.
const MIN_DISTANCE_SQUARED: f64 = 1e-12;

/// Tolerances of the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceOptions {
    /// Relative tolerance of the quadrature, per pixel, light and channel. Default 1e-5.
    pub rel_tol: f64,
    /// Points per view ray at which visibility is sampled to find shadow edges. Default 128.
    pub visibility_samples: usize,
    /// The most integrand evaluations per pixel, light and channel. Default 20 000.
    pub max_evals: usize,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self { rel_tol: 1e-5, visibility_samples: 128, max_evals: 20_000 }
    }
}

impl ReferenceOptions {
    fn settings(&self) -> ReferenceSettings {
        ReferenceSettings {
            rel_tol: self.rel_tol,
            max_evals: self.max_evals,
            visibility_samples: self.visibility_samples,
            ..ReferenceSettings::default()
        }
    }
}

/// The reference's value at one pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelSample {
    /// I_s, summed over the lights, per linear-RGB channel.
    pub scatter: DVec3,
    /// I_o β(T), the lit surface attenuated on its way to the camera; 0 where nothing is hit.
    pub surface: DVec3,
    /// T, the upper limit of I_s.
    pub length: f64,
    /// Whether the ray hit a surface before the far plane.
    pub hit: bool,
    /// Whether every light's quadrature met its tolerance.
    pub converged: bool,
    /// Whether the ray passes through an ideal point light (I_s infinite).
    pub through_light: bool,
    /// Integrand evaluations, all lights and channels.
    pub evaluations: usize,
}

/// Counts over a reference image.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ReferenceStats {
    /// Triangles in the BVH.
    pub triangles: usize,
    /// Pixels whose ray hit a surface.
    pub hits: usize,
    /// Pixels where some light's quadrature did not meet the tolerance.
    pub not_converged: usize,
    /// Pixels whose ray passes through an ideal point light.
    pub through_light: usize,
    /// Integrand evaluations over the image.
    pub evaluations: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// A reference image: I_s and the surface term per pixel, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// I_s per pixel.
    pub scatter: Vec<DVec3>,
    /// I_o β(T) per pixel.
    pub surface: Vec<DVec3>,
    /// What it took.
    pub stats: ReferenceStats,
}

impl ReferenceImage {
    /// I_s as f32 RGB.
    pub fn scatter_f32(&self) -> Vec<[f32; 3]> {
        self.scatter.iter().map(|c| c.as_vec3().to_array()).collect()
    }

    /// The full linear radiance I_c = I_o β(T) + I_s, as f64.
    pub fn linear(&self) -> Vec<DVec3> {
        self.surface.iter().zip(&self.scatter).map(|(a, b)| *a + *b).collect()
    }

    /// [`ReferenceImage::linear`] as f32 RGB.
    pub fn linear_f32(&self) -> Vec<[f32; 3]> {
        self.linear().iter().map(|c| c.as_vec3().to_array()).collect()
    }
}

/// Computes the reference for a scene: see the module docs for what it includes.
pub struct Reference<'a> {
    scene: &'a LoadedScene,
    tracer: SceneTracer,
    settings: ReferenceSettings,
    options: ReferenceOptions,
}

impl std::fmt::Debug for Reference<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Reference").field("tracer", &self.tracer).field("options", &self.options).finish()
    }
}

impl<'a> Reference<'a> {
    /// Prepares the reference of `scene` (builds its BVH).
    pub fn new(scene: &'a LoadedScene, options: ReferenceOptions) -> Self {
        Self { scene, tracer: SceneTracer::new(scene), settings: options.settings(), options }
    }

    /// The scene's triangles.
    pub fn tracer(&self) -> &SceneTracer {
        &self.tracer
    }

    /// The unit view ray through NDC point `ndc` ([`Camera::pixel_ndc_f64`] gives a pixel's), and the distances
    /// along it of the near and far planes.
    pub fn view_ray(camera: &Camera, ndc: DVec2) -> (DVec3, DVec3, f64, f64) {
        let d = camera.ndc_direction_f64(ndc);
        let scale = d.length();
        (camera.position.as_dvec3(), d / scale, f64::from(camera.near) * scale, f64::from(camera.far) * scale)
    }

    /// The reference along the view ray through NDC point `ndc`.
    ///
    /// # Errors
    ///
    /// [`ReferenceError::Integrator`] on a quadrature failure (not a ray through an ideal point light, which is
    /// flagged in the sample).
    pub fn pixel(&self, camera: &Camera, ndc: DVec2) -> Result<PixelSample, ReferenceError> {
        let (origin, dir, near, far) = Self::view_ray(camera, ndc);
        let hit = self.tracer.closest_hit(origin, dir, near, far);
        let length = hit.map_or(far, |h| h.t);
        let ray = Ray { origin, direction: dir, length };
        let mut sample = PixelSample {
            scatter: DVec3::ZERO,
            surface: DVec3::ZERO,
            length,
            hit: hit.is_some(),
            converged: true,
            through_light: false,
            evaluations: 0,
        };
        for light in &self.scene.lights {
            let lit = LitMedium {
                light: &light.light,
                map: light.map.as_ref(),
                medium: self.scene.medium,
                phase: self.scene.phase,
            };
            let estimate = if light.casts_volumetric_shadows {
                let visibility = ShadowRays { tracer: &self.tracer, light: &light.light };
                in_scattering(&ray, &lit, &visibility, &self.settings)
            } else {
                in_scattering(&ray, &lit, &Unoccluded, &self.settings)
            };
            match estimate {
                Ok(e) => {
                    sample.scatter += e.value * f64::from(light.volumetric_multiplier);
                    sample.converged &= e.converged;
                    sample.evaluations += e.evaluations;
                }
                Err(ModelError::RayThroughLight { .. }) if light.volumetric_multiplier > 0.0 => {
                    sample.through_light = true;
                    sample.scatter = DVec3::INFINITY;
                }
                Err(ModelError::RayThroughLight { .. }) => {}
                Err(e) => return Err(ReferenceError::Integrator(e)),
            }
        }
        if let Some(hit) = hit {
            sample.surface = self.shade(&hit, origin, dir);
        }
        Ok(sample)
    }

    /// I_o β(T) at a hit, as `surface.wgsl` computes it.
    fn shade(&self, hit: &Hit, origin: DVec3, dir: DVec3) -> DVec3 {
        let tri = &self.tracer.triangles[hit.triangle];
        let (u, v) = (hit.u, hit.v);
        let w = 1.0 - u - v;
        let point = origin + dir * hit.t;
        let mut normal = (tri.n[0] * w + tri.n[1] * u + tri.n[2] * v).normalize_or_zero();
        // Front faces wind counter-clockwise towards the viewer (wgpu's default); the shader flips back faces.
        let geometric = (tri.p[1] - tri.p[0]).cross(tri.p[2] - tri.p[0]);
        if geometric.dot(-dir) <= 0.0 {
            normal = -normal;
        }
        let material = tri.material.and_then(|m| self.tracer.materials.get(m));
        let surface = material.map_or_else(shafts_model::SurfaceMaterial::default, |m| m.surface);
        let uv = tri.uv[0] * w + tri.uv[1] * u + tri.uv[2] * v;
        let texture = |t: Option<usize>| t.and_then(|t| self.tracer.textures.get(t)).map(|t| t.sample(uv));
        let mut albedo = DVec3::from(surface.base_color.map(f64::from));
        if let Some(texel) = texture(material.and_then(|m| m.texture)) {
            albedo *= texel;
        }
        let mut emission = DVec3::from(surface.emissive.map(f64::from));
        if let Some(texel) = texture(material.and_then(|m| m.emissive_texture)) {
            emission *= texel;
        }
        let to_viewer = -dir;
        let medium = &self.scene.medium;
        let mut radiance = DVec3::ZERO;
        for (i, light) in self.scene.lights.iter().enumerate() {
            if i == 0 {
                radiance += albedo * f64::from(shafts_model::surface::AMBIENT) + emission;
            }
            let rays = ShadowRays { tracer: &self.tracer, light: &light.light };
            let (l, irradiance) = match light.light.position() {
                Some(position) => {
                    let position = position.as_dvec3();
                    let to_light = position - point;
                    let r2 = to_light.length_squared();
                    let r = r2.sqrt();
                    let radius = f64::from(light.light.radius());
                    let transmittance = medium.transmittance_between(position, point);
                    let irradiance = light.light.intensity_towards_f64(-to_light / r.max(1e-20), light.map.as_ref())
                        * light.light.range_window(r)
                        * transmittance
                        / (r2 + radius * radius).max(MIN_DISTANCE_SQUARED);
                    (to_light / r.max(1e-20), irradiance)
                }
                None => {
                    let travel = light.light.axis().as_dvec3();
                    (-travel, light.light.emission().as_dvec3() * medium.transmittance_from_infinity(point, travel))
                }
            };
            if normal.dot(l) > 0.0 && rays.sees_light(point, Some(hit.triangle)) {
                let (metallic, roughness) = (f64::from(surface.metallic), f64::from(surface.roughness));
                let reflectance = shafts_model::surface::reflectance(
                    albedo.to_array(),
                    metallic,
                    roughness,
                    normal.to_array(),
                    l.to_array(),
                    to_viewer.to_array(),
                );
                radiance += DVec3::from(reflectance) * irradiance;
            }
        }
        radiance * medium.transmittance_between(origin, point)
    }

    /// Silhouette pixels: those whose view ray's first surface changes (a hit becomes a miss, or the distance
    /// jumps by more than 2%) when the ray moves by `offset` pixels left, right, up or down. There a
    /// rasteriser's sub-pixel precision (Vulkan guarantees 1/16 of a pixel) decides what the pixel shows, so a GPU
    /// image may differ from the reference by a whole surface without either being wrong.
    pub fn silhouettes(&self, camera: &Camera, width: u32, height: u32, offset: f64) -> Vec<bool> {
        let size = UVec2::new(width, height);
        let first = |x: f64, y: f64| {
            let ndc = Camera::pixel_ndc_f64(DVec2::new(x, y), size);
            let (origin, dir, near, far) = Self::view_ray(camera, ndc);
            self.tracer.closest_hit(origin, dir, near, far).map(|hit| hit.t)
        };
        (0..height)
            .into_par_iter()
            .flat_map_iter(|j| {
                (0..width).map(move |i| {
                    let (x, y) = (f64::from(i), f64::from(j));
                    let centre = first(x, y);
                    [(offset, 0.0), (-offset, 0.0), (0.0, offset), (0.0, -offset)].iter().any(|(dx, dy)| {
                        match (centre, first(x + dx, y + dy)) {
                            (Some(a), Some(b)) => (a - b).abs() > 0.02 * a.max(b),
                            (None, None) => false,
                            _ => true,
                        }
                    })
                })
            })
            .collect()
    }

    /// The reference image seen by `camera`, `width`×`height` pixels, rows in parallel.
    ///
    /// # Errors
    ///
    /// [`ReferenceError::Integrator`] on a quadrature failure at some pixel.
    pub fn render(&self, camera: &Camera, width: u32, height: u32) -> Result<ReferenceImage, ReferenceError> {
        self.render_with_progress(camera, width, height, &|| {})
    }

    /// [`Reference::render`], calling `row_done` (from any thread) as each row is finished.
    ///
    /// # Errors
    ///
    /// [`ReferenceError::Integrator`] on a quadrature failure at some pixel.
    pub fn render_with_progress(
        &self,
        camera: &Camera,
        width: u32,
        height: u32,
        row_done: &(dyn Fn() + Sync),
    ) -> Result<ReferenceImage, ReferenceError> {
        let start = Instant::now();
        let size = UVec2::new(width, height);
        let rows: Vec<Vec<PixelSample>> = (0..height)
            .into_par_iter()
            .map(|j| {
                let row = (0..width)
                    .map(|i| self.pixel(camera, Camera::pixel_ndc_f64(DVec2::new(f64::from(i), f64::from(j)), size)))
                    .collect::<Result<Vec<_>, _>>();
                row_done();
                row
            })
            .collect::<Result<_, _>>()?;
        let mut stats = ReferenceStats { triangles: self.tracer.triangle_count(), ..ReferenceStats::default() };
        let mut scatter = Vec::with_capacity((width * height) as usize);
        let mut surface = Vec::with_capacity(scatter.capacity());
        for s in rows.iter().flatten() {
            stats.hits += usize::from(s.hit);
            stats.not_converged += usize::from(!s.converged);
            stats.through_light += usize::from(s.through_light);
            stats.evaluations += s.evaluations;
            scatter.push(s.scatter);
            surface.push(s.surface);
        }
        stats.seconds = start.elapsed().as_secs_f64();
        Ok(ReferenceImage { width, height, scatter, surface, stats })
    }
}
