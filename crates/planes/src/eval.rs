//! The CPU evaluator: the planes summed for one pixel exactly as the GPU pass rasterises and blends them.
//!
//! # What the GPU does, and what this reproduces
//!
//! Per vertex (in the buffers, computed by [`crate::generate`]): `position`, `weight`, `slab`, `plane`
//! ([`crate::PlaneVertex`]).
//!
//! Per fragment, for each plane whose triangle covers the pixel centre and passes the depth test:
//!
//! 1. The rasteriser interpolates `position` and `weight` barycentrically over the triangle (the quad's two
//!    triangles split along v₀₀–v₁₁, see [`PlaneMesh`]); `slab` and `plane` are flat. Because every plane is
//!    parallel to the image plane, perspective-correct and screen-linear interpolation agree.
//! 2. `towards = normalize(position − light.position)` (the light's axis when they coincide), and
//!    I(θ,Φ) = [`Light::intensity_towards`]`(towards, map)`: emission × cone falloff × illumination map, all per
//!    fragment, so cone edges and map detail stay sharp within a quad.
//! 3. H = visibility of `position` from the light (shadow map), 0 or 1 here.
//! 4. ξ = the interpolated `weight` in [`WeightMode::Point`] and [`WeightMode::Slab`], times the fragment's own
//!    [`geometry_factor`] when the mesh was made with
//!    [`inverse_square_per_fragment`](crate::PlaneSettings::inverse_square_per_fragment); in
//!    [`WeightMode::Fragment`], ξ = [`shafts_model::sample_weight`]`(camera, position, light, medium, phase, Δt)` with
//!    Δt = (slab.y − slab.x)·t/z, t = |position − camera| and z = (position − camera)·forward.
//! 5. The fragment adds I·H·ξ (per channel) to the colour target. The planes are drawn nearest first, in index
//!    order; the evaluator sums in the same order, in f32.
//!
//! A plane passes the depth test where its view depth is less than the surface's (`CompareFunction::Less`).
//!
//! [`Light::intensity_towards`]: shafts_model::Light::intensity_towards

use crate::{Camera, PlaneMesh, WeightMode};
use glam::{Vec2, Vec3};
use shafts_model::reference::LitMedium;
use shafts_model::terms::MIN_DISTANCE_SQUARED;
use shafts_model::{Light, Phase, Visibility, sample_weight};

/// The interpolated attributes of one fragment of one plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    /// World-space position, metres: the pixel's view ray meets the plane here.
    pub position: Vec3,
    /// The interpolated vertex weight.
    pub weight: f32,
    /// The plane's slab, view depths [z⁻, z⁺].
    pub slab: [f32; 2],
    /// The plane's index.
    pub plane: u32,
}

/// What the fragment shader needs to know about how a mesh stored its weights, besides the light, medium and
/// phase: [`PlaneMesh::fragment_stage`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FragmentStage {
    /// The weight mode.
    pub weights: WeightMode,
    /// Whether the vertices carry their weight divided by the [`geometry_factor`], which the fragment restores
    /// ([`PlaneSettings::inverse_square_per_fragment`](crate::PlaneSettings::inverse_square_per_fragment)).
    pub inverse_square_per_fragment: bool,
    /// [`SlabSettings::min_ray_distance`](crate::SlabSettings::min_ray_distance), for the slab geometry factor.
    pub min_ray_distance: f32,
    /// The phase function the slab geometry factor integrates as well, in closed form: the medium's, for slab
    /// weights restored per fragment with a Nishita or isotropic phase; `None` otherwise (Henyey–Greenstein has
    /// no closed form, and its lobe stays in the interpolated part of the weight).
    pub phase: Option<Phase>,
}

/// The inverse-square geometry of a fragment's stretch of view ray, G, in f32 as a shader computes it. With
/// v = position − camera, t = |v|, z = v·forward, d = v/t, and Δz = slab.y − slab.x:
///
/// - [`WeightMode::Point`]: G = Δt / max(r² + ε², 10⁻¹²), Δt = Δz·t/z, r = |position − light|: the 1/r² and
///   the slab length of eq. (7).
/// - [`WeightMode::Slab`]: G = ∫ F(α) dt / ((t − b)² + h'²) over the fragment's ray through the slab,
///   [t₀, t₁] = slab·t/z, with b = d·(light − camera), h = |(light − camera) × d|,
///   h' = max(√(h² + ε²), min_ray_distance) and F the [`FragmentStage::phase`] (1 without one). In the angular
///   variable ξ = π/4 + ½ atan((t − b)/h'), where α = 2ξ, this is (2/h') ∫ F(2ξ) dξ over
///   [ξ₀, ξ₀ + Δξ], 2Δξ = atan2(u₁ − u₀, 1 + u₀u₁), uᵢ = (tᵢ − b)/h': 2Δξ/h' without a phase, the closed form
///   of `shafts_model::phase::angular_integral` for Δξ ≥ 0.05, and 3-point Gauss–Legendre below, where the
///   closed form's difference of antiderivatives would cancel in f32. The phase angle turns by half a turn along
///   a ray that passes the light; integrating it here, per fragment, leaves only the attenuation to be
///   interpolated.
/// - [`WeightMode::Fragment`], or a fragment not in front of the camera: 1 and 0 respectively.
///
/// ε is the light's radius. G is the factor of the weight that varies fastest near the light; dividing it out
/// of the vertex weights and multiplying it back per fragment leaves only the slowly varying phase and
/// attenuation to Gouraud interpolation.
pub fn geometry_factor(camera: &Camera, light: &Light, stage: &FragmentStage, position: Vec3, slab: [f32; 2]) -> f32 {
    let v = position - camera.position;
    let (t, z) = (v.length(), v.dot(camera.forward()));
    if !(z > 0.0) {
        return 0.0;
    }
    let stretch = t / z;
    let eps2 = light.radius() * light.radius();
    match stage.weights {
        WeightMode::Point => {
            let r2 = (position - light.position()).length_squared();
            (slab[1] - slab[0]) * stretch / (r2 + eps2).max(MIN_DISTANCE_SQUARED)
        }
        WeightMode::Slab => {
            let d = v / t;
            let w = light.position() - camera.position;
            let b = d.dot(w);
            let h2 = w.cross(d).length_squared();
            let hp = (h2 + eps2).sqrt().max(stage.min_ray_distance);
            let (u0, u1) = ((slab[0] * stretch - b) / hp, (slab[1] * stretch - b) / hp);
            let width = (u1 - u0).atan2(1.0 + u0 * u1);
            match stage.phase {
                None => width / hp,
                Some(phase) => {
                    let xi0 = std::f32::consts::FRAC_PI_4 + 0.5 * u0.atan();
                    2.0 * slab_phase_integral(&phase, xi0, 0.5 * width) / hp
                }
            }
        }
        WeightMode::Fragment => 1.0,
    }
}

/// Below this width in ξ, [`slab_phase_integral`] uses Gauss–Legendre instead of the closed form.
const PHASE_CLOSED_FORM_WIDTH: f32 = 0.05;

/// ∫ F(2ξ) dξ over [ξ₀, ξ₀ + Δξ] in f32, as `scatter.wgsl` computes it: the closed form for Δξ ≥ 0.05, 3-point
/// Gauss–Legendre below (error below 10⁻⁸ relative for Nishita's lobe there). Henyey–Greenstein gives Δξ.
fn slab_phase_integral(phase: &Phase, xi0: f32, width: f32) -> f32 {
    match *phase {
        Phase::Nishita { k } => {
            if width >= PHASE_CLOSED_FORM_WIDTH {
                k * (width + 9.0 * (cos16_antiderivative(xi0 + width) - cos16_antiderivative(xi0)))
            } else {
                const NODES: [f32; 3] = [-0.774_596_7, 0.0, 0.774_596_7];
                const WEIGHTS: [f32; 3] = [0.555_555_6, 0.888_888_9, 0.555_555_6];
                let (mid, half) = (xi0 + 0.5 * width, 0.5 * width);
                let sum: f32 =
                    NODES.iter().zip(WEIGHTS).map(|(x, w)| w * (1.0 + 9.0 * (mid + half * x).cos().powi(16))).sum();
                k * half * sum
            }
        }
        Phase::Isotropic => width / (4.0 * std::f32::consts::PI),
        Phase::HenyeyGreenstein { .. } => width,
    }
}

/// ∫₀^ξ cos¹⁶ in f32 by the reduction formula I_n = cⁿ⁻¹s/n + (n − 1)/n I_{n−2}.
fn cos16_antiderivative(xi: f32) -> f32 {
    let (s, c) = xi.sin_cos();
    let mut integral = xi;
    let mut c_pow = c;
    let mut n = 2.0f32;
    while n <= 16.0 {
        integral = c_pow * s / n + (n - 1.0) / n * integral;
        c_pow *= c * c;
        n += 2.0;
    }
    integral
}

/// The fragment shader's output for `fragment`, without visibility: I(θ,Φ)·ξ per channel (steps 2 and 4 of the
/// [module docs](self)). This is the function a WGSL port must match.
pub fn shade_fragment(lit: &LitMedium<'_>, camera: &Camera, stage: &FragmentStage, fragment: &Fragment) -> Vec3 {
    let light = lit.light;
    let to_point = fragment.position - light.position();
    let r = to_point.length();
    let towards = if r > 0.0 { to_point / r } else { light.orientation() * Vec3::NEG_Z };
    let intensity = light.intensity_towards(towards, lit.map);
    let xi = match stage.weights {
        WeightMode::Point | WeightMode::Slab if stage.inverse_square_per_fragment => {
            fragment.weight * geometry_factor(camera, light, stage, fragment.position, fragment.slab)
        }
        WeightMode::Point | WeightMode::Slab => fragment.weight,
        WeightMode::Fragment => {
            let v = fragment.position - camera.position;
            let (t, z) = (v.length(), v.dot(camera.forward()));
            if z > 0.0 {
                let dt = (fragment.slab[1] - fragment.slab[0]) * t / z;
                sample_weight(camera.position, fragment.position, light, &lit.medium, &lit.phase, dt)
            } else {
                0.0
            }
        }
    };
    intensity * xi
}

impl PlaneMesh {
    /// The fragment plane `plane` produces at NDC point `ndc`, or `None` where it has no quad (outside the
    /// viewport, or culled).
    ///
    /// The cell is found on the grid lines (a point on a line belongs to the cell above or to the right; the
    /// interpolation is continuous, so either gives the same value), the triangle by the documented split, and the
    /// attributes are interpolated from the vertices the index buffer names.
    pub fn fragment(&self, plane: usize, ndc: Vec2) -> Option<Fragment> {
        let info = self.planes().get(plane)?;
        let (xs, ys) = self.grid_lines();
        let (nx, ny) = (xs.len() - 1, ys.len() - 1);
        if !(ndc.x >= xs[0] && ndc.x <= xs[nx] && ndc.y >= ys[0] && ndc.y <= ys[ny]) {
            return None;
        }
        let i = xs[1..nx].partition_point(|&l| l <= ndc.x);
        let j = ys[1..ny].partition_point(|&l| l <= ndc.y);
        let row = self.rows(info)[j];
        if !(row.start as usize <= i && i < row.end as usize) {
            return None;
        }
        let quad = (row.first_quad as usize + (i - row.start as usize)) * 6;
        let idx = &self.indices()[quad..quad + 6];
        // [v00, v10, v11, v00, v11, v01]
        let (v00, v10, v11, v01) = (idx[0], idx[1], idx[2], idx[5]);
        let u = (ndc.x - xs[i]) / (xs[i + 1] - xs[i]);
        let v = (ndc.y - ys[j]) / (ys[j + 1] - ys[j]);
        let (corners, bary) =
            if u >= v { ([v00, v10, v11], [1.0 - u, u - v, v]) } else { ([v00, v11, v01], [1.0 - v, u, v - u]) };
        let vertices = self.vertices();
        let [a, b, c] = corners.map(|k| &vertices[k as usize]);
        let position =
            bary[0] * Vec3::from(a.position) + bary[1] * Vec3::from(b.position) + bary[2] * Vec3::from(c.position);
        let weight = bary[0] * a.weight + bary[1] * b.weight + bary[2] * c.weight;
        Some(Fragment { position, weight, slab: a.slab, plane: a.plane })
    }

    /// In-scattered radiance at NDC point `ndc` (per channel, in the light's intensity unit per m²): the sum over
    /// the planes, nearest first, of I(θ,Φ)·H·ξ at each plane's fragment, for planes in front of
    /// `surface_depth` (a view depth; `f32::INFINITY` for none) and with H from `visibility`.
    ///
    /// `lit` must be the light, map, medium and phase the mesh was generated for. An empty mesh gives zero.
    pub fn radiance<V: Visibility + ?Sized>(
        &self,
        lit: &LitMedium<'_>,
        ndc: Vec2,
        surface_depth: f32,
        visibility: &V,
    ) -> Vec3 {
        let (Some(camera), Some(stage)) = (self.camera(), self.fragment_stage()) else {
            return Vec3::ZERO;
        };
        let mut sum = Vec3::ZERO;
        for (k, info) in self.planes().iter().enumerate() {
            if !(info.depth < surface_depth) {
                continue;
            }
            let Some(fragment) = self.fragment(k, ndc) else {
                continue;
            };
            if !visibility.is_lit(fragment.position.as_dvec3()) {
                continue;
            }
            sum += shade_fragment(lit, camera, &stage, &fragment);
        }
        sum
    }

    /// [`PlaneMesh::radiance`] with no surface and no shadows.
    pub fn radiance_unshadowed(&self, lit: &LitMedium<'_>, ndc: Vec2) -> Vec3 {
        self.radiance(lit, ndc, f32::INFINITY, &shafts_model::Unoccluded)
    }
}
