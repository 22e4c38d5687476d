//! The ground truth of a whole image, on the CPU in f64: what every error figure of `shafts bench` is measured
//! against.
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
//! exposure and tone mapping (it is scene-referred, like [`shafts_render::Renderer::read_linear`]). A ray that
//! passes within 10⁻¹² m of an ideal point light has infinite I_s; such pixels are stored as +∞ and counted in
//! [`ReferenceStats::through_light`].

use crate::progress::Progress;
use anyhow::{Context, Result};
use glam::{DMat3, DVec2, DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray as BvhRay, RayHit};
use obvhs::triangle::Triangle;
use rayon::prelude::*;
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering};
use shafts_model::{ModelError, Ray, Unoccluded, Visibility};
use shafts_planes::Camera;
use shafts_scene::LoadedScene;
use std::time::Instant;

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
    /// Show a progress bar on stderr (after a second).
    pub progress: bool,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self { rel_tol: 1e-5, visibility_samples: 128, max_evals: 20_000, progress: true }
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

/// A triangle in world space, with what shading needs.
#[derive(Clone, Debug)]
struct TracedTriangle {
    p: [DVec3; 3],
    /// World-space vertex normals (the inverse transpose of the instance's matrix applied), not normalised.
    n: [DVec3; 3],
    uv: [DVec2; 3],
    /// Index into [`SceneTracer::materials`].
    material: Option<usize>,
}

/// A material as the surface pass sees it: the model's material and maybe a base-colour and an emissive texture.
#[derive(Clone, Debug)]
struct TracedMaterial {
    surface: shafts_model::SurfaceMaterial,
    texture: Option<usize>,
    emissive_texture: Option<usize>,
}

/// A base-colour texture decoded to linear f64.
#[derive(Clone, Debug)]
struct LinearTexture {
    width: usize,
    height: usize,
    texels: Vec<DVec3>,
}

impl LinearTexture {
    fn new(texture: &shafts_scene::gltf::Texture) -> Self {
        let decode = |c: u8| shafts_model::display::srgb_decode(f64::from(c) / 255.0);
        let texels = texture
            .rgba8
            .chunks_exact(4)
            .map(|p| DVec3::new(decode(p[0]), decode(p[1]), decode(p[2])))
            .collect::<Vec<_>>();
        let (width, height) = (texture.width.max(1) as usize, texture.height.max(1) as usize);
        let texels = if texels.len() == width * height { texels } else { vec![DVec3::ONE; width * height] };
        Self { width, height, texels }
    }

    /// Bilinear, repeating, texel centres at (i + ½)/size: the GPU's linear sampler on one mip level.
    fn sample(&self, uv: DVec2) -> DVec3 {
        let x = uv.x * self.width as f64 - 0.5;
        let y = uv.y * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |i: f64, j: f64| {
            let i = (i as i64).rem_euclid(self.width as i64) as usize;
            let j = (j as i64).rem_euclid(self.height as i64) as usize;
            self.texels[j * self.width + i]
        };
        let top = texel(x0, y0).lerp(texel(x0 + 1.0, y0), fx);
        let bottom = texel(x0, y0 + 1.0).lerp(texel(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy)
    }
}

/// Where a ray first meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub t: f64,
    /// The triangle's index.
    pub triangle: usize,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f64,
    /// Barycentric weight of its third vertex.
    pub v: f64,
}

/// Every triangle of a scene in world space, in a BVH, for closest-hit and shadow rays in f64.
///
/// The BVH itself is f32 (its boxes only cull); every triangle test is Möller–Trumbore in f64.
pub struct SceneTracer {
    bvh: Option<CwBvh>,
    triangles: Vec<TracedTriangle>,
    materials: Vec<TracedMaterial>,
    textures: Vec<LinearTexture>,
}

impl std::fmt::Debug for SceneTracer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneTracer").field("triangles", &self.triangles.len()).finish_non_exhaustive()
    }
}

/// Ray–triangle intersection in f64 (Möller–Trumbore): (t, u, v) with t in [tmin, tmax].
fn intersect(p: &[DVec3; 3], origin: DVec3, dir: DVec3, tmin: f64, tmax: f64) -> Option<(f64, f64, f64)> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let pv = dir.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = origin - p[0];
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = tv.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= tmin && t <= tmax).then_some((t, u, v))
}

fn bvh_ray(origin: DVec3, dir: DVec3, tmin: f64, tmax: f64) -> BvhRay {
    let max = if tmax.is_finite() { (tmax as f32).next_up() } else { f32::INFINITY };
    BvhRay::new(Vec3A::from(origin.as_vec3()), Vec3A::from(dir.as_vec3()), (tmin as f32).next_down().max(0.0), max)
}

impl SceneTracer {
    /// Collects every instance's triangles in world space and builds the BVH.
    pub fn new(scene: &LoadedScene) -> Self {
        let mut triangles = Vec::new();
        for instance in &scene.instances {
            let Some(mesh) = scene.meshes.get(instance.mesh) else {
                continue;
            };
            let m = instance.world_from_local.as_dmat4();
            let normal_matrix = DMat3::from_mat4(m).inverse().transpose();
            let vertex = |i: u32| {
                let i = i as usize;
                let p = mesh.positions.get(i).map_or(DVec3::ZERO, |p| m.transform_point3(p.as_dvec3()));
                let n = normal_matrix * mesh.normals.get(i).map_or(DVec3::Y, |n| n.as_dvec3());
                let uv = mesh.tex_coords.get(i).map_or(DVec2::ZERO, |t| t.as_dvec2());
                (p, n, uv)
            };
            for tri in mesh.indices.chunks_exact(3) {
                let [a, b, c] = [vertex(tri[0]), vertex(tri[1]), vertex(tri[2])];
                triangles.push(TracedTriangle {
                    p: [a.0, b.0, c.0],
                    n: [a.1, b.1, c.1],
                    uv: [a.2, b.2, c.2],
                    material: mesh.material.filter(|&m| m < scene.materials.len()),
                });
            }
        }
        let materials = scene
            .materials
            .iter()
            .map(|m| TracedMaterial {
                surface: m.surface(),
                texture: m.base_color_texture.filter(|&t| t < scene.textures.len()),
                emissive_texture: m.emissive_texture.filter(|&t| t < scene.textures.len()),
            })
            .collect();
        let textures = scene.textures.iter().map(LinearTexture::new).collect();
        let bvh = (!triangles.is_empty()).then(|| {
            let tris: Vec<Triangle> = triangles
                .iter()
                .map(|t| Triangle {
                    v0: Vec3A::from(t.p[0].as_vec3()),
                    v1: Vec3A::from(t.p[1].as_vec3()),
                    v2: Vec3A::from(t.p[2].as_vec3()),
                })
                .collect();
            build_cwbvh_from_tris(&tris, BvhBuildParams::medium_build(), &mut std::time::Duration::default())
        });
        Self { bvh, triangles, materials, textures }
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The first triangle along the unit ray `origin + t·dir` with t in [tmin, tmax].
    pub fn closest_hit(&self, origin: DVec3, dir: DVec3, tmin: f64, tmax: f64) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let mut best: Option<Hit> = None;
        let mut record = RayHit::none();
        bvh.ray_traverse(bvh_ray(origin, dir, tmin, tmax), &mut record, |_, id| {
            let triangle = bvh.primitive_indices[id] as usize;
            let limit = best.map_or(tmax, |b| b.t);
            match intersect(&self.triangles[triangle].p, origin, dir, tmin, limit) {
                Some((t, u, v)) => {
                    best = Some(Hit { t, triangle, u, v });
                    // Slightly beyond t, so that the f32 traversal never culls a box holding an equally near hit.
                    (t as f32).next_up()
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// Whether any triangle (but `exclude`) blocks the open segment from `from` to `to`, leaving out a relative
    /// 10⁻⁹ at each end so that a point on a surface does not shadow itself.
    pub fn occluded(&self, from: DVec3, to: DVec3, exclude: Option<usize>) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let offset = to - from;
        let distance = offset.length();
        if !distance.is_finite() || distance <= 0.0 {
            return false;
        }
        let dir = offset / distance;
        let eps = 1e-9 * (1.0 + distance + from.abs().max_element());
        let (tmin, tmax) = (eps, distance - eps);
        if tmax <= tmin {
            return false;
        }
        !bvh.ray_traverse_miss(bvh_ray(from, dir, tmin, tmax), |_, id| {
            let triangle = bvh.primitive_indices[id] as usize;
            if Some(triangle) == exclude {
                return f32::INFINITY;
            }
            match intersect(&self.triangles[triangle].p, from, dir, tmin, tmax) {
                Some(_) => 0.0,
                None => f32::INFINITY,
            }
        })
    }
}

/// Exact visibility H of a light: a shadow ray from the point to the light (for a directional light, towards it
/// for [`DIRECTIONAL_SHADOW_RAY`] metres) against every triangle.
#[derive(Clone, Copy, Debug)]
pub struct ShadowRays<'a> {
    /// The scene's triangles.
    pub tracer: &'a SceneTracer,
    /// The light.
    pub light: &'a shafts_model::Light,
}

/// How far a directional light's shadow rays reach, metres: beyond any scene shafts renders.
pub const DIRECTIONAL_SHADOW_RAY: f64 = 1e5;

impl ShadowRays<'_> {
    /// Whether `point` sees the light past every triangle but `exclude`.
    fn sees_light(&self, point: DVec3, exclude: Option<usize>) -> bool {
        let to = match self.light.position() {
            Some(position) => position.as_dvec3(),
            None => point - self.light.axis().as_dvec3() * DIRECTIONAL_SHADOW_RAY,
        };
        !self.tracer.occluded(point, to, exclude)
    }
}

impl Visibility for ShadowRays<'_> {
    fn is_lit(&self, point: DVec3) -> bool {
        self.sees_light(point, None)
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

    /// The unit view ray through NDC point `ndc`, and the distances along it of the near and far planes.
    pub fn view_ray(camera: &Camera, ndc: DVec2) -> (DVec3, DVec3, f64, f64) {
        let d = camera.ndc_direction_f64(ndc);
        let scale = d.length();
        (camera.position.as_dvec3(), d / scale, f64::from(camera.near) * scale, f64::from(camera.far) * scale)
    }

    /// The reference along the view ray through NDC point `ndc`.
    ///
    /// # Errors
    ///
    /// A quadrature failure (not a ray through an ideal point light, which is flagged in the sample).
    pub fn pixel(&self, camera: &Camera, ndc: DVec2) -> Result<PixelSample> {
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
                Err(e) => return Err(e).context("the reference integrator failed"),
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
        let (w, h) = (f64::from(width), f64::from(height));
        let first = |x: f64, y: f64| {
            let ndc = DVec2::new(x / w * 2.0 - 1.0, 1.0 - y / h * 2.0);
            let (origin, dir, near, far) = Self::view_ray(camera, ndc);
            self.tracer.closest_hit(origin, dir, near, far).map(|hit| hit.t)
        };
        (0..height)
            .into_par_iter()
            .flat_map_iter(|j| {
                (0..width).map(move |i| {
                    let (x, y) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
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
    /// A quadrature failure at some pixel.
    pub fn render(&self, camera: &Camera, width: u32, height: u32) -> Result<ReferenceImage> {
        let start = Instant::now();
        let progress = self.options.progress.then(|| Progress::new(u64::from(height), "reference rows"));
        let rows: Vec<Vec<PixelSample>> = (0..height)
            .into_par_iter()
            .map(|j| {
                let row = (0..width)
                    .map(|i| {
                        let ndc = DVec2::new(
                            (f64::from(i) + 0.5) / f64::from(width) * 2.0 - 1.0,
                            1.0 - (f64::from(j) + 0.5) / f64::from(height) * 2.0,
                        );
                        self.pixel(camera, ndc)
                    })
                    .collect::<Result<Vec<_>>>();
                if let Some(p) = &progress {
                    p.inc(1);
                }
                row
            })
            .collect::<Result<_>>()?;
        drop(progress);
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

/// What the `reference` command did.
#[derive(Clone, Debug)]
pub struct ReferenceOutcome {
    /// The image written.
    pub output: std::path::PathBuf,
    /// The image.
    pub image: ReferenceImage,
}

/// `shafts reference`: computes the reference of `args.scene` and writes it (linear EXR, or a PNG through the
/// renderer's exposure and tone curve), I_s alone with `--scatter-only`.
///
/// # Errors
///
/// A scene that does not load, a quadrature failure, or an unwritable output.
pub fn reference(args: &crate::args::ReferenceArgs) -> Result<ReferenceOutcome> {
    crate::images::ImageFormat::of(&args.output)?;
    let scene = crate::scenes::load(&args.scene)?;
    let (width, height) = crate::scenes::image_size(&scene, args.width, args.height);
    let options = ReferenceOptions {
        rel_tol: args.tolerance,
        visibility_samples: args.visibility_samples,
        ..ReferenceOptions::default()
    };
    let reference = Reference::new(&scene, options);
    let camera = shafts_render::camera_for(&scene.camera, width, height);
    let image = reference.render(&camera, width, height)?;
    let pixels = if args.scatter_only { image.scatter_f32() } else { image.linear_f32() };
    let exposure = shafts_render::FrameOptions::from_settings(&scene.render).exposure;
    crate::images::write_linear(&args.output, width, height, &pixels, exposure)?;
    let s = &image.stats;
    println!(
        "wrote {} ({width}×{height}{}) in {:.2} s: {} triangles, {} pixels hit a surface, {} not converged, \
         {} through a point light, {:.0} integrand evaluations per pixel",
        args.output.display(),
        if args.scatter_only { ", I_s only" } else { "" },
        s.seconds,
        s.triangles,
        s.hits,
        s.not_converged,
        s.through_light,
        s.evaluations as f64 / f64::from(width * height).max(1.0)
    );
    Ok(ReferenceOutcome { output: args.output.clone(), image })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [DVec3; 3] {
        [DVec3::new(-1.0, 0.0, -1.0), DVec3::new(1.0, 0.0, -1.0), DVec3::new(0.0, 0.0, 1.0)]
    }

    #[test]
    fn f64_triangle_test_hits_and_misses() {
        let p = tri();
        let (t, u, v) = intersect(&p, DVec3::new(0.0, 2.0, 0.0), DVec3::NEG_Y, 0.0, 10.0).unwrap();
        assert!((t - 2.0).abs() < 1e-15);
        let point = p[0] * (1.0 - u - v) + p[1] * u + p[2] * v;
        assert!((point - DVec3::ZERO).length() < 1e-15);
        assert!(intersect(&p, DVec3::new(3.0, 2.0, 0.0), DVec3::NEG_Y, 0.0, 10.0).is_none());
        assert!(intersect(&p, DVec3::new(0.0, 2.0, 0.0), DVec3::NEG_Y, 0.0, 1.5).is_none());
        assert!(intersect(&p, DVec3::new(0.0, 2.0, 0.0), DVec3::X, 0.0, 10.0).is_none());
    }

    #[test]
    fn textures_filter_bilinearly_and_repeat() {
        let t = LinearTexture { width: 2, height: 1, texels: vec![DVec3::ZERO, DVec3::ONE] };
        assert!((t.sample(DVec2::new(0.25, 0.5)) - DVec3::ZERO).length() < 1e-12);
        assert!((t.sample(DVec2::new(0.75, 0.5)) - DVec3::ONE).length() < 1e-12);
        assert!((t.sample(DVec2::new(0.5, 0.5)) - DVec3::splat(0.5)).length() < 1e-12);
        // u = 0 lies halfway between the last texel (repeated) and the first.
        assert!((t.sample(DVec2::new(0.0, 0.5)) - DVec3::splat(0.5)).length() < 1e-12);
        assert!((t.sample(DVec2::new(1.25, 0.5)) - DVec3::ZERO).length() < 1e-12);
    }
}
