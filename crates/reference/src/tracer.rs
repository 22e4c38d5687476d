//! The scene's triangles in world space, in a BVH, for closest-hit and shadow rays in f64.

use crate::texture::LinearTexture;
use glam::{DMat3, DVec2, DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray as BvhRay, RayHit};
use obvhs::triangle::Triangle;
use shafts_model::Visibility;
use shafts_scene::LoadedScene;

/// A triangle in world space, with what shading needs.
#[derive(Clone, Debug)]
pub(crate) struct TracedTriangle {
    pub(crate) p: [DVec3; 3],
    /// World-space vertex normals (the inverse transpose of the instance's matrix applied), not normalised.
    pub(crate) n: [DVec3; 3],
    pub(crate) uv: [DVec2; 3],
    /// Index into the tracer's materials.
    pub(crate) material: Option<usize>,
}

/// A material as the surface pass sees it: the model's material and maybe a base-colour and an emissive texture.
#[derive(Clone, Debug)]
pub(crate) struct TracedMaterial {
    pub(crate) surface: shafts_model::SurfaceMaterial,
    pub(crate) texture: Option<usize>,
    pub(crate) emissive_texture: Option<usize>,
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
    pub(crate) triangles: Vec<TracedTriangle>,
    pub(crate) materials: Vec<TracedMaterial>,
    pub(crate) textures: Vec<LinearTexture>,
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
    pub(crate) fn sees_light(&self, point: DVec3, exclude: Option<usize>) -> bool {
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
}
