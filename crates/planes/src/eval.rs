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
//!    With slab weights restored per fragment under a spot light, a fragment whose stretch of ray through its
//!    slab is not wholly inside the inner cone integrates I·ξ over the part of it inside the outer cone instead,
//!    with H at that part's midpoint ([`fragment_sample`]).
//! 3. H = visibility of that point from the light (shadow map), 0 or 1 here.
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
use shafts_model::epipolar::LUMINANCE;
use shafts_model::reference::LitMedium;
use shafts_model::terms::MIN_DISTANCE_SQUARED;
use shafts_model::{EpipolarTable, FogVolumes, IlluminationMap, Light, Phase, Unoccluded, Visibility, sample_weight};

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
    /// The view depth of the scene's surface at the fragment's pixel, metres; infinite where there is none. The
    /// depth test drops a fragment behind it; a fragment that clips its stretch
    /// ([`PlaneMesh::clips_to_surface`]) ends its stretch there.
    pub scene_depth: f32,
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
    /// The phase function the slab geometry factor integrates as well: the medium's, for slab weights restored per
    /// fragment (Nishita and isotropic in closed form, Henyey–Greenstein by Gauss–Legendre on pieces); `None`
    /// otherwise.
    pub phase: Option<Phase>,
    /// The medium's fog volumes: with any, G counts only the parts of a fragment's stretch inside them, times their
    /// density ([`geometry_factor`]).
    pub volumes: FogVolumes,
    /// Whether the light is directional (no 1/r²).
    pub directional: bool,
    /// The widest piece, in the angle seen from the light, of [`table_stretch_intensity`]:
    /// [`PlaneSettings::piece_angle`](crate::PlaneSettings::piece_angle), or [`stretch_piece_angle`] of the
    /// mesh's plane count.
    pub piece_angle: f32,
}

impl FragmentStage {
    /// Whether the fragments need the fog-volume and directional-light terms: the GPU pass compiles them only
    /// then.
    pub fn needs_volumes(&self) -> bool {
        self.directional || self.volumes.is_bounded()
    }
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
///
/// A directional light has no 1/r²: G = Δt for point weights and F(α)·(t₁ − t₀) for slab weights (α is the same
/// along the ray). In a medium bounded by fog volumes ([`FragmentStage::volumes`]) the slab G is Σᵢ dᵢ G(stretch ∩
/// boxᵢ), so a box's face stays sharp inside a quad ([`fog_slab_geometry`]).
pub fn geometry_factor(camera: &Camera, light: &Light, stage: &FragmentStage, position: Vec3, slab: [f32; 2]) -> f32 {
    let v = position - camera.position;
    let (t, z) = (v.length(), v.dot(camera.forward()));
    if !(z > 0.0) {
        return 0.0;
    }
    let stretch = t / z;
    let eps2 = light.radius() * light.radius();
    match stage.weights {
        WeightMode::Point if light.is_directional() => (slab[1] - slab[0]) * stretch,
        WeightMode::Point => {
            let r2 = (position - crate::apex(light)).length_squared();
            (slab[1] - slab[0]) * stretch / (r2 + eps2).max(MIN_DISTANCE_SQUARED)
        }
        WeightMode::Slab => fog_slab_geometry(camera, light, stage, v / t, [slab[0] * stretch, slab[1] * stretch]),
        WeightMode::Fragment => 1.0,
    }
}

/// The slab G of [`geometry_factor`] for the stretch `[t0, t1]` of the view ray along the unit `d`, clipped to the
/// fog volumes when the medium has any (each part times its volume's density), for any light. `scatter.wgsl`'s
/// `fog_slab_geometry` is the GPU twin.
pub fn fog_slab_geometry(camera: &Camera, light: &Light, stage: &FragmentStage, d: Vec3, [t0, t1]: [f32; 2]) -> f32 {
    let base = |a: f32, b: f32| -> f32 {
        if light.is_directional() {
            let f = stage.phase.map_or(1.0, |phase| phase.eval(light.axis().dot(-d)));
            f * (b - a)
        } else {
            slab_geometry(camera, light, stage, d, [a, b])
        }
    };
    if !stage.volumes.is_bounded() {
        return base(t0, t1);
    }
    let origin = camera.position.as_dvec3();
    let mut sum = 0.0;
    for volume in stage.volumes.as_slice() {
        if let Some([a, b]) = volume.line_interval(origin, d.as_dvec3()) {
            let (a, b) = ((a as f32).max(t0), (b as f32).min(t1));
            if b > a {
                sum += volume.density * base(a, b);
            }
        }
    }
    sum
}

/// G of slab weights for the stretch `[t0, t1]` of the view ray with unit direction `d` ([`geometry_factor`]).
fn slab_geometry(camera: &Camera, light: &Light, stage: &FragmentStage, d: Vec3, [t0, t1]: [f32; 2]) -> f32 {
    let (b, hp) = ray_light_geometry(camera, light, stage, d);
    let (u0, u1) = ((t0 - b) / hp, (t1 - b) / hp);
    let width = (u1 - u0).atan2(1.0 + u0 * u1);
    match stage.phase {
        None => width / hp,
        Some(phase) => {
            let xi0 = std::f32::consts::FRAC_PI_4 + 0.5 * u0.atan();
            let h = (crate::apex(light) - camera.position).cross(d).length();
            2.0 * slab_phase_integral(&phase, xi0, 0.5 * width, (h / hp).min(1.0)) / hp
        }
    }
}

/// Below this width in ξ, [`slab_phase_integral`] uses Gauss–Legendre instead of the closed form.
const PHASE_CLOSED_FORM_WIDTH: f32 = 0.05;

/// The widest piece in ξ of the Henyey–Greenstein rule in [`slab_phase_integral`] (α = 2ξ, so 0.16 rad in α):
/// 2-point Gauss–Legendre per piece follows the forward lobe, whose width in α is about 1 − g.
const HG_PIECE_WIDTH: f32 = 0.08;

/// The most pieces of the Henyey–Greenstein rule: a slab through the light spans at most π/2 in ξ.
const HG_MAX_PIECES: u32 = 20;

/// ∫ F(α(ξ)) dξ over [ξ₀, ξ₀ + Δξ] in f32, as `scatter.wgsl` computes it, where the view ray passes the light at
/// h = `ratio` · h' (h' = √(h² + ε²) of the regularised light). Nishita's: F(2ξ) (α = 2ξ exactly for ε = 0), in
/// closed form for Δξ ≥ 0.05, 3-point Gauss–Legendre below (error below 10⁻⁸ relative for its lobe there).
/// Henyey–Greenstein has no elementary antiderivative in ξ: 2-point Gauss–Legendre on ⌈Δξ / 0.08⌉ equal pieces (at
/// most 20), at the true angle: with a = 2ξ − π/2, cos α = −sin a / √(sin² a + ratio² cos² a), which its strong
/// forward lobe needs on a ray that passes within the light's radius.
fn slab_phase_integral(phase: &Phase, xi0: f32, width: f32, ratio: f32) -> f32 {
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
        Phase::HenyeyGreenstein { g } => {
            let pieces = ((width / HG_PIECE_WIDTH).ceil() as u32).clamp(1, HG_MAX_PIECES);
            let h = width / pieces as f32;
            let mut sum = 0.0f32;
            for i in 0..pieces {
                let mid = xi0 + (i as f32 + 0.5) * h;
                for x in [-0.577_350_3f32, 0.577_350_3] {
                    let (sin_a, cos_a) = (2.0 * (mid + 0.5 * h * x) - std::f32::consts::FRAC_PI_2).sin_cos();
                    let norm = (sin_a * sin_a + ratio * ratio * cos_a * cos_a).sqrt().max(1e-30);
                    sum += henyey_greenstein(g, -sin_a / norm);
                }
            }
            0.5 * h * sum
        }
    }
}

/// Henyey–Greenstein's F(α) from cos α in f32, as `model.wgsl`'s `phase` computes it.
fn henyey_greenstein(g: f32, cos_alpha: f32) -> f32 {
    let g2 = g * g;
    let denom = (1.0 + g2 - 2.0 * g * cos_alpha.clamp(-1.0, 1.0)).max(f32::EPSILON);
    (1.0 - g2) / (4.0 * std::f32::consts::PI * denom * denom.sqrt())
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

/// The part of `[t0, t1]` of the ray `origin + t·dir` (`dir` a unit vector) inside a spot light's cone, as
/// `clip_to_cone` in `shafts-composite`'s `model.wgsl` computes it in f32, each end moved out by `pad` × its
/// length; `None` where the ray misses the cone in that stretch, and `[t0, t1]` for a point light.
///
/// The double cone's quadratic (d·a)² − cos²c |d|² = 0 is written sin²c |d|² − |d × a|² = 0, which keeps f32
/// precision for narrow cones (1 − cos²c cancels below a degree), and of its roots only the stretches whose
/// midpoint is inside the forward cone count (the cone is convex, so they form one interval).
pub fn clip_to_cone(light: &Light, origin: Vec3, dir: Vec3, t0: f32, t1: f32, pad: f32) -> Option<[f32; 2]> {
    if !(t1 > t0) {
        return None;
    }
    let Light::Spot(spot) = light else {
        return Some([t0, t1]);
    };
    clip_to_spot_cone(light, spot.outer_angle, origin, dir, t0, t1, pad)
}

/// [`clip_to_cone`] for the cone of half-angle `angle` about `light`'s axis (`t0 < t1`).
fn clip_to_spot_cone(
    light: &Light,
    angle: f32,
    origin: Vec3,
    dir: Vec3,
    t0: f32,
    t1: f32,
    pad: f32,
) -> Option<[f32; 2]> {
    let (axis, sin2) = axis_and_sin2(light, angle);
    let inside = |p: Vec3| in_cone(crate::apex(light), axis, sin2, p);
    // Both ends inside: so is the whole stretch (the forward cone is convex).
    if inside(origin + dir * t0) && inside(origin + dir * t1) {
        return Some([t0, t1]);
    }
    let w = origin - crate::apex(light);
    let (wx, dx) = (w.cross(axis), dir.cross(axis));
    let a = sin2 * dir.length_squared() - dx.length_squared();
    let b = 2.0 * (sin2 * w.dot(dir) - wx.dot(dx));
    let c = sin2 * w.length_squared() - wx.length_squared();
    // The roots, clamped to [t0, t1], split it into three stretches (some empty) that are each wholly in or out.
    let (mut p1, mut p2) = (t1, t1);
    let disc = b * b - 4.0 * a * c;
    if a.abs() > 1e-12 && disc >= 0.0 {
        let q = -0.5 * (b + if b >= 0.0 { 1.0 } else { -1.0 } * disc.sqrt());
        let r0 = q / a;
        let r1 = if q != 0.0 { c / q } else { r0 };
        p1 = r0.min(r1).clamp(t0, t1);
        p2 = r0.max(r1).clamp(t0, t1);
    } else if a.abs() <= 1e-12 && b != 0.0 {
        p1 = (-c / b).clamp(t0, t1);
        p2 = p1;
    }
    let (mut start, mut end) = (t1, t0);
    let lit_stretch = |lo: f32, hi: f32| hi > lo && inside(origin + dir * (0.5 * (lo + hi)));
    if lit_stretch(t0, p1) {
        (start, end) = (t0, p1);
    }
    if lit_stretch(p1, p2) {
        (start, end) = (start.min(p1), p2);
    }
    if lit_stretch(p2, t1) {
        (start, end) = (start.min(p2), t1);
    }
    let margin = pad * (end - start);
    let (start, end) = (t0.max(start - margin), t1.min(end + margin));
    (end > start).then_some([start, end])
}

/// What a fragment multiplies its interpolated weight by: [`fragment_sample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FragmentSample {
    /// Where H (the shadow map) is looked up.
    pub point: Vec3,
    /// The geometry factor restored per fragment (1 when the weights are used as they are).
    pub geometry: f32,
    /// I(θ,Φ) per channel, candela, at the plane's point; or, with `replaces_weight`, the whole of ∫ I ξ dt
    /// over the fragment's stretch of ray.
    pub intensity: Vec3,
    /// Whether `intensity` is the whole integral, the interpolated vertex weight unused.
    pub replaces_weight: bool,
    /// Whether `intensity` already holds H, taken along the stretch, so that none is taken at `point`.
    pub visibility_included: bool,
}

/// Where and how a fragment samples I(θ,Φ) and H, and the geometry factor it restores. In general: I and H at
/// the plane's point, and [`geometry_factor`]. With slab weights restored per fragment
/// ([`FragmentStage::inverse_square_per_fragment`]) under a spot light, a fragment whose stretch of ray through
/// its slab is not wholly inside the inner cone (where the falloff is flat) clips that stretch to the outer cone
/// ([`clip_to_cone`]) and integrates I·ξ
/// over the part inside, in place of its interpolated weight: 2-point Gauss–Legendre in the angle seen from the
/// light (where the 1/r² peak is flat), on either side of the inner cone's crossings (where the falloff has
/// kinks), on equal sub-pieces of at most 0.16 rad (so that a forward phase lobe is followed where the stretch
/// passes the light), with H at the part's midpoint. The cone's edge, which point sampling in depth would put at the nearest
/// plane, stays where it is along each ray; near the apex, where a ray can cross the whole beam between two
/// planes, this is what keeps the light.
///
/// With the spot's `epipolar` table (the mesh's [`PlaneMesh::epipolar`], of its map or of its falloff alone) under
/// slab weights, every fragment instead integrates I·ξ·H over its whole stretch by [`table_stretch_intensity`], H
/// from `visibility` along it, in place of its interpolated weight: the table's integrals are exact across the
/// cone's edge and its falloff, so no fragment needs the cone-edge integration.
pub fn fragment_sample<V: Visibility + ?Sized>(
    lit: &LitMedium<'_>,
    camera: &Camera,
    stage: &FragmentStage,
    epipolar: Option<&EpipolarTable>,
    visibility: &V,
    fragment: &Fragment,
) -> FragmentSample {
    let light = lit.light;
    let position = fragment.position;
    if !stage.inverse_square_per_fragment {
        return FragmentSample {
            point: position,
            geometry: 1.0,
            intensity: intensity_at(lit, position),
            replaces_weight: false,
            visibility_included: false,
        };
    }
    // With the inverse square restored per fragment the slab's stretch of ray is known, and a map is looked up
    // prefiltered over it ([`stretch_intensity`]).
    let at_plane = |geometry: f32| FragmentSample {
        point: position,
        geometry,
        intensity: stretch_intensity(lit, camera, stage, epipolar, position, fragment.slab),
        replaces_weight: false,
        visibility_included: false,
    };
    let (Light::Spot(spot), WeightMode::Slab) = (light, stage.weights) else {
        return at_plane(geometry_factor(camera, light, stage, position, fragment.slab));
    };
    let v = position - camera.position;
    let (t, z) = (v.length(), v.dot(camera.forward()));
    if !(z > 0.0) {
        return at_plane(0.0);
    }
    let stretch = t / z;
    let d = v / t;
    let (t0, t1) = (fragment.slab[0] * stretch, fragment.slab[1] * stretch);
    let origin = camera.position;
    if let Some(table) = epipolar {
        // Up to the scene's surface: the plane is at the slab's near end.
        let Some(clipped) = clip_to_cone(light, origin, d, t0, t1.min(fragment.scene_depth * stretch), 0.0) else {
            return FragmentSample {
                point: position,
                geometry: 0.0,
                intensity: Vec3::ZERO,
                replaces_weight: false,
                visibility_included: true,
            };
        };
        let intensity =
            table_stretch_intensity(lit, camera, stage, table, Some(visibility), false, d, [t0, t1], clipped);
        return FragmentSample {
            point: origin + d * (0.5 * (clipped[0] + clipped[1])),
            geometry: 1.0,
            intensity,
            replaces_weight: true,
            visibility_included: true,
        };
    }
    // Wholly inside the inner cone, where I(θ,Φ) has no falloff: the plane's point stands for the stretch.
    let (axis, inner_sin2) = axis_and_sin2(light, spot.inner_angle);
    let in_inner = |p: Vec3| in_cone(crate::apex(light), axis, inner_sin2, p);
    if spot.inner_angle > 0.0 && in_inner(origin + d * t0) && in_inner(origin + d * t1) {
        return at_plane(fog_slab_geometry(camera, light, stage, d, [t0, t1]));
    }
    let Some([c0, c1]) = clip_to_cone(light, origin, d, t0, t1, 0.0) else {
        return FragmentSample {
            point: position,
            geometry: 0.0,
            intensity: Vec3::ZERO,
            replaces_weight: true,
            visibility_included: false,
        };
    };
    let (b, hp) = ray_light_geometry(camera, light, stage, d);
    // The falloff between the inner and outer cones has kinks at both: integrate on either side of each.
    let cuts = match clip_to_spot_cone(light, spot.inner_angle, origin, d, c0, c1, 0.0) {
        Some([i0, i1]) if spot.inner_angle > 0.0 => [c0, i0, i1, c1],
        _ => [c0, c1, c1, c1],
    };
    let mut sum = Vec3::ZERO;
    for piece in cuts.windows(2) {
        let (lo, hi) = (piece[0], piece[1]);
        if !(hi > lo) {
            continue;
        }
        let (a0, a1) = (((lo - b) / hp).atan(), ((hi - b) / hp).atan());
        // Equal sub-pieces of at most EDGE_PIECE_ANGLE: a stretch that passes the light turns the phase function's
        // angle through up to π, more than two nodes can follow under a forward lobe.
        // With a map, also at most `edge_piece_texels` of it a sub-piece.
        let span = lit.map.map_or((a1 - a0) / EDGE_PIECE_ANGLE, |map| {
            ((a1 - a0) / EDGE_PIECE_ANGLE)
                .max(footprint_texels(light, map, origin + d * lo, origin + d * hi) / edge_piece_texels(map))
        });
        let pieces = span.ceil().clamp(1.0, EDGE_MAX_PIECES);
        let half = 0.5 * (a1 - a0) / pieces;
        let mut k = 0.0f32;
        while k < pieces {
            let mid = a0 + (2.0 * k + 1.0) * half;
            let tans = GAUSS_LEGENDRE_2.map(|(x, _)| (mid + half * x).tan());
            let nodes = tans.map(|tan_a| origin + d * (b + hp * tan_a));
            // A map is looked up at the level whose texels match the nodes' spacing.
            let lod = lit.map.map_or(0.0, |map| footprint_texels(light, map, nodes[0], nodes[1]).max(1.0).log2());
            for ((tan_a, p), (_, w)) in tans.into_iter().zip(nodes).zip(GAUSS_LEGENDRE_2) {
                // dt = h' sec²a da.
                let dt = half * w * hp * (1.0 + tan_a * tan_a);
                sum += intensity_at_lod(lit, p, lod) * sample_weight(origin, p, light, &lit.medium, &lit.phase, dt);
            }
            k += 1.0;
        }
    }
    FragmentSample {
        point: origin + d * (0.5 * (c0 + c1)),
        geometry: 1.0,
        intensity: sum,
        replaces_weight: true,
        visibility_included: false,
    }
}

/// The widest sub-piece, in the angle seen from the light, of the cone-edge integration in [`fragment_sample`].
const EDGE_PIECE_ANGLE: f32 = 0.16;

/// The map coordinates of the world point `p` as `light` sees it; the map's centre where it has none (behind a
/// spot), which no caller reaches: they look up points inside the cone.
fn map_uv_at(light: &Light, p: Vec3) -> Vec2 {
    light.map_uv(light.orientation().inverse() * (p - crate::apex(light))).unwrap_or(Vec2::splat(0.5))
}

/// The widest piece, in the angle seen from the light, of [`table_stretch_intensity`] for a mesh of `planes`
/// planes where [`PlaneSettings::piece_angle`](crate::PlaneSettings::piece_angle) does not set it: 0.32 rad / n,
/// within [0.04, 0.16] rad, so that more planes also follow H more finely (a view ray through a beam turns by
/// about a radian seen from the light: one plane cuts it in about 7 pieces, eight planes and more in about 25).
pub fn stretch_piece_angle(planes: u32) -> f32 {
    (0.32 / planes.max(1) as f32).clamp(0.04, 0.16)
}

/// The most such pieces along one stretch (a stretch spans less than π).
pub const STRETCH_MAX_PIECES: f32 = 64.0;

/// Under a spot light with its `table`, over the stretch [t0, t1] of the view ray from the camera in the unit
/// direction `d` whose part inside the outer cone is `clipped`: ∫ I ξ H dt over the stretch, with H from
/// `visibility` (1 without), or with `mean` the ξ-weighted mean of I, ∫ I ξ dt / ∫ ξ dt.
///
/// The part inside the cone (for the mean, the whole stretch) is cut into K = min(⌈(a₁ − a₀) /
/// [`FragmentStage::piece_angle`]⌉, [`STRETCH_MAX_PIECES`]) equal pieces in the angle a seen from the light
/// (t = b + h′ tan a). Over each piece's part inside the cone, [a_k, a_k+1], the integral of I is exact from the
/// table, whatever the map's detail: ΔT along the one line of the table that the whole view ray maps onto
/// ([`EpipolarTable::line`]). Its light lies at the centroid ĉ_k = ΔM / ΔT_lum of the table's moment, and w H
/// (w = ξ's density in a, [`sample_weight`] × dt/da) is taken there:
///
///   ∫ I ξ H dt ≈ Σ_k (w H)(c_k) |ΔT_k| (a_k+1 − a_k) / |â_k+1 − â_k|,
///   c_k = a_k + (ĉ_k − â_k) / (â_k+1 − â_k) (a_k+1 − a_k),
///
/// â the table's angle along the line ([`EpipolarTable::angle_on`]): the true angle atan((t − b) / h) from its
/// value at the cone's first crossing, where a is the angle for the regularised h′ ≥ h. ΔT is over â, and
/// Δa / Δâ (1 but within a few ε of the light) makes it per unit of a.
/// This is exact for w H linear over a piece whatever the map; where the map is uniform it is the midpoint rule.
/// The mean divides by the midpoint rule on w over the whole stretch, which the sum is where the map is uniform.
/// `scatter.wgsl`'s `table_stretch_intensity` is the GPU twin.
#[allow(clippy::too_many_arguments)]
pub fn table_stretch_intensity<V: Visibility + ?Sized>(
    lit: &LitMedium<'_>,
    camera: &Camera,
    stage: &FragmentStage,
    table: &EpipolarTable,
    visibility: Option<&V>,
    mean: bool,
    d: Vec3,
    [t0, t1]: [f32; 2],
    [c0, c1]: [f32; 2],
) -> Vec3 {
    let light = lit.light;
    let origin = camera.position;
    let Some(line) = table.line(map_uv_at(light, origin + d * (0.5 * (c0 + c1)))) else {
        return Vec3::ZERO;
    };
    let (b, hp) = ray_light_geometry(camera, light, stage, d);
    let at = |tan_a: f32| origin + d * (b + hp * tan_a);
    // The true angle seen from the light, â = atan((t − b) / h), which the table is integrated in; a is it for
    // the regularised h′ ≥ h.
    let h = (crate::apex(light) - origin).cross(d).length();
    let true_angle = |tan_a: f32| (hp * tan_a).atan2(h);
    let (tan0, tan1) = ((t0 - b) / hp, (t1 - b) / hp);
    let (a0, a1) = (tan0.atan(), tan1.atan());
    // The cone's crossings, where the pieces' parts inside it end (tan is increasing), and the table's angle
    // there.
    let (tan_lo, tan_hi) = ((c0 - b) / hp, (c1 - b) / hp);
    let (a_lo, a_hi) = (tan_lo.atan(), tan_hi.atan());
    let true_lo = true_angle(tan_lo);
    let angle_lo = table.angle_on(&line, map_uv_at(light, at(tan_lo)));
    let turn = if table.angle_on(&line, map_uv_at(light, at(tan_hi))) >= angle_lo { 1.0 } else { -1.0 };
    // The pieces span the part inside the cone, or for the mean the whole stretch, whose ξ it weighs by.
    let ((s0, s1), (tan_s0, tan_s1)) = if mean { ((a0, a1), (tan0, tan1)) } else { ((a_lo, a_hi), (tan_lo, tan_hi)) };
    let pieces = ((s1 - s0) / stage.piece_angle).ceil().clamp(1.0, STRETCH_MAX_PIECES);
    let width = (s1 - s0) / pieces;
    let density =
        |tan_a: f32| sample_weight(origin, at(tan_a), light, &lit.medium, &lit.phase, hp * (1.0 + tan_a * tan_a));
    // The pieces' ends by rotating (cos a, sin a) by the pieces' width, and each centroid by rotating its
    // piece's start by a small angle ([`small_angle_cos_sin`]), as the shader does: no tan per piece.
    let unit = |tan_a: f32| Vec2::new(1.0, tan_a) / (1.0 + tan_a * tan_a).sqrt();
    let step = Vec2::new(width.cos(), width.sin());
    let mut end_cs = unit(tan_s0);
    // At the end of piece k (its start for k = 0): T and M, â, a and (cos a, sin a) of its part inside the cone;
    // and (cos a, sin a) of the end itself.
    let mut end = |k: f32| {
        let (a, tan_a) = if k == 0.0 {
            (s0, tan_s0)
        } else if k == pieces {
            (s1, tan_s1)
        } else {
            (s0 + k * width, end_cs.y / end_cs.x)
        };
        let cs = end_cs;
        end_cs = Vec2::new(end_cs.x * step.x - end_cs.y * step.y, end_cs.y * step.x + end_cs.x * step.y);
        let (a_in, tan_in) = (a.clamp(a_lo, a_hi), tan_a.clamp(tan_lo, tan_hi));
        let cumulative = table.cumulative_on(&line, map_uv_at(light, at(tan_in)));
        let angle = angle_lo + turn * (true_angle(tan_in) - true_lo);
        (cumulative, angle, a_in, unit(tan_in), cs)
    };
    let half = small_angle_cos_sin(0.5 * width);
    let mut previous = end(0.0);
    let (mut sum, mut weights) = (Vec3::ZERO, 0.0f32);
    let mut k = 1.0f32;
    while k <= pieces {
        let next = end(k);
        let delta = next.0 - previous.0;
        let (luminance, span) = (delta.truncate().dot(LUMINANCE), next.1 - previous.1);
        let phi = if luminance.abs() > 1e-20 && span.abs() > 1e-12 {
            ((delta.w / luminance - previous.1) / span).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let (cs, start) = (small_angle_cos_sin(phi * (next.2 - previous.2)), previous.3);
        let tan_c = ((start.y * cs.x + start.x * cs.y) / (start.x * cs.x - start.y * cs.y)).clamp(tan_lo, tan_hi);
        // ΔT is over â: per unit of a, times Δa / Δâ (1 but within about ε of the light).
        let stretch = if span.abs() > 1e-12 { (next.2 - previous.2) / span.abs() } else { 1.0 };
        let mut lit_w = density(tan_c) * stretch;
        if let Some(v) = visibility
            && !v.is_lit(at(tan_c).as_dvec3())
        {
            lit_w = 0.0;
        }
        sum += lit_w * delta.truncate().abs();
        if mean {
            let start = previous.4;
            let tan_mid = (start.y * half.x + start.x * half.y) / (start.x * half.x - start.y * half.y);
            weights += density(tan_mid) * width;
        }
        previous = next;
        k += 1.0;
    }
    if mean {
        return if weights > 0.0 { light.emission() * sum / weights } else { Vec3::ZERO };
    }
    light.emission() * sum
}

/// (cos x, sin x) by their Taylor series to x⁶ and x⁷: within 3e-6 for |x| ≤ 0.5, and 1e-8 at the widest piece
/// of [`stretch_piece_angle`], 0.16 rad. `scatter.wgsl`'s `small_angle_cos_sin` is the GPU twin.
pub fn small_angle_cos_sin(x: f32) -> Vec2 {
    let x2 = x * x;
    Vec2::new(
        1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 - x2 / 720.0)),
        x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 - x2 / 5040.0))),
    )
}

/// The most texels of a map one sub-piece of the cone-edge integration spans, where the map has detail at the
/// texel scale.
pub const EDGE_PIECE_TEXELS: f32 = 2.0;

/// The most texels of `map` one sub-piece of the cone-edge integration spans: [`EDGE_PIECE_TEXELS`] times the
/// scale the map is smooth over ([`IlluminationMap::smooth_scale`]), so that smooth maps cost fewer pieces. The
/// renderer hands the same value to `scatter.wgsl`.
pub fn edge_piece_texels(map: &IlluminationMap) -> f32 {
    EDGE_PIECE_TEXELS * map.smooth_scale() as f32
}

/// The most sub-pieces of one piece of the cone-edge integration (a stretch spans less than π).
const EDGE_MAX_PIECES: f32 = 64.0;

/// 2-point Gauss–Legendre nodes and weights on [−1, 1].
const GAUSS_LEGENDRE_2: [(f32, f32); 2] = [(-0.577_350_3, 1.0), (0.577_350_3, 1.0)];

/// The most map lookups [`stretch_intensity`] takes along one stretch.
pub const STRETCH_MAX_TAPS: f32 = 64.0;

/// I(θ,Φ) for a fragment at `position` standing for the stretch of its view ray through `slab` (view depths):
/// without a map, or where the stretch spans at most one texel of it, I towards `position`; otherwise the mean
/// of I over the stretch, prefiltered so that a map finer than the planes' spacing does not alias between them.
///
/// The stretch's ends project to map coordinates uv₀ and uv₁, L = |uv₁ − uv₀| texels apart (across the seam of
/// a latitude–longitude map the short way). K = min(⌈L⌉, [`STRETCH_MAX_TAPS`]) lookups at angles from the light
/// evenly spaced over the stretch (so that each stands for an equal share of ∫ dt / r², the slab weight's
/// dominant factor), each trilinear at lod = log₂(L / K) in the map's pyramid
/// ([`shafts_model::IlluminationMap::sample_lod`]), so that together they cover the stretch's footprint. The
/// falloff is taken at each lookup.
///
/// Under a spot light with its `epipolar` table, the mean is [`table_stretch_intensity`]'s, H left to the plane's
/// point. `scatter.wgsl`'s `stretch_intensity` is the GPU twin.
pub fn stretch_intensity(
    lit: &LitMedium<'_>,
    camera: &Camera,
    stage: &FragmentStage,
    epipolar: Option<&EpipolarTable>,
    position: Vec3,
    slab: [f32; 2],
) -> Vec3 {
    let light = lit.light;
    let Some(map) = lit.map else {
        return intensity_at(lit, position);
    };
    let v = position - camera.position;
    let (t, z) = (v.length(), v.dot(camera.forward()));
    if !(z > 0.0 && t > 0.0) {
        return intensity_at(lit, position);
    }
    let d = v / t;
    let (t0, t1) = (slab[0] * t / z, slab[1] * t / z);
    let origin = camera.position;
    if let Some(table) = epipolar {
        let Some(clipped) = clip_to_cone(light, origin, d, t0, t1, 0.0) else {
            return Vec3::ZERO;
        };
        return table_stretch_intensity(lit, camera, stage, table, None::<&Unoccluded>, true, d, [t0, t1], clipped);
    }
    let to_local = light.orientation().inverse();
    let texels = footprint_texels(light, map, origin + d * t0, origin + d * t1);
    if !(texels > 1.0) {
        return intensity_at(lit, position);
    }
    let (b, hp) = ray_light_geometry(camera, light, stage, d);
    let (a0, a1) = (((t0 - b) / hp).atan(), ((t1 - b) / hp).atan());
    let taps = texels.ceil().min(STRETCH_MAX_TAPS);
    let lod = (texels / taps).log2().max(0.0);
    let (mut sum, mut weights) = (Vec3::ZERO, 0.0f32);
    let mut k = 0.0f32;
    while k < taps {
        let a = a0 + (k + 0.5) * (a1 - a0) / taps;
        let local = to_local * (origin + d * (b + hp * a.tan()) - crate::apex(light));
        let factor = light.angular_factor(local);
        // Weighted by the phase at the lookup's scattering angle, cos α = −sin a.
        let w = lit.phase.eval(-a.sin());
        weights += w;
        if let (true, Some(uv)) = (factor > 0.0, light.map_uv(local)) {
            sum += (w * factor) * map.sample_lod(uv, lod);
        }
        k += 1.0;
    }
    if !(weights > 0.0) {
        return intensity_at(lit, position);
    }
    light.emission() * sum / weights
}

/// How many texels of `map` (level 0) lie between the map coordinates of the world points `a` and `b` as `light`
/// sees them (across the seam of a latitude–longitude map the short way); 0 where either is off the map.
pub fn footprint_texels(light: &Light, map: &IlluminationMap, a: Vec3, b: Vec3) -> f32 {
    let to_local = light.orientation().inverse();
    let uv_at = |p: Vec3| light.map_uv(to_local * (p - crate::apex(light)));
    let (Some(uv0), Some(uv1)) = (uv_at(a), uv_at(b)) else {
        return 0.0;
    };
    let mut du = uv1 - uv0;
    if matches!(light, Light::Point(_)) {
        du.x -= du.x.round();
    }
    (du * Vec2::new(map.width() as f32, map.height() as f32)).length()
}

/// I(θ,Φ) towards `p`, a map looked up at `lod` of its pyramid (the light's axis at the light itself).
fn intensity_at_lod(lit: &LitMedium<'_>, p: Vec3, lod: f32) -> Vec3 {
    let light = lit.light;
    let to_point = p - crate::apex(light);
    let r = to_point.length();
    let towards = if r > 0.0 { to_point / r } else { light.orientation() * Vec3::NEG_Z };
    light.intensity_towards_lod(towards, lit.map, lod)
}

/// I(θ,Φ) towards `p` (the light's axis at the light itself, and for a directional light).
fn intensity_at(lit: &LitMedium<'_>, p: Vec3) -> Vec3 {
    let light = lit.light;
    if light.is_directional() {
        return light.intensity_towards(light.axis(), lit.map);
    }
    let to_point = p - crate::apex(light);
    let r = to_point.length();
    let towards = if r > 0.0 { to_point / r } else { light.orientation() * Vec3::NEG_Z };
    light.intensity_towards(towards, lit.map)
}

/// b and h' of the view ray with unit direction `d` ([`geometry_factor`]).
fn ray_light_geometry(camera: &Camera, light: &Light, stage: &FragmentStage, d: Vec3) -> (f32, f32) {
    let eps2 = light.radius() * light.radius();
    let w = crate::apex(light) - camera.position;
    let hp = (w.cross(d).length_squared() + eps2).sqrt().max(stage.min_ray_distance);
    (d.dot(w), hp)
}

/// Whether `p` is inside the forward cone with apex `apex`, unit `axis` and sin² of its half-angle `sin2`, in the
/// cross-product form `in_forward_cone` of `model.wgsl` uses: |v × axis|² ≤ sin² |v|² with v·axis > 0.
fn in_cone(apex: Vec3, axis: Vec3, sin2: f32, p: Vec3) -> bool {
    let v = p - apex;
    v.dot(axis) > 0.0 && v.cross(axis).length_squared() <= sin2 * v.length_squared()
}

/// The light's axis and sin² of the half-angle `angle`, from 1 − cos as the light's uniform block stores it.
fn axis_and_sin2(light: &Light, angle: f32) -> (Vec3, f32) {
    let one_minus_cos = 2.0 * (0.5 * angle).sin().powi(2);
    (light.orientation() * Vec3::NEG_Z, one_minus_cos * (2.0 - one_minus_cos))
}

/// The fragment shader's output for `fragment`: I(θ,Φ)·ξ·H per channel (steps 2 and 4 of the
/// [module docs](self)), I(θ,Φ) taken as [`fragment_sample`] says, and H from `visibility` at its point unless it is
/// already included. This is the function a WGSL port must match.
pub fn shade_fragment<V: Visibility + ?Sized>(
    lit: &LitMedium<'_>,
    camera: &Camera,
    stage: &FragmentStage,
    epipolar: Option<&EpipolarTable>,
    visibility: &V,
    fragment: &Fragment,
) -> Vec3 {
    let light = lit.light;
    let sample = fragment_sample(lit, camera, stage, epipolar, visibility, fragment);
    if !sample.visibility_included && !visibility.is_lit(sample.point.as_dvec3()) {
        return Vec3::ZERO;
    }
    let intensity = sample.intensity;
    let xi = match stage.weights {
        _ if sample.replaces_weight => 1.0,
        WeightMode::Point | WeightMode::Slab if stage.inverse_square_per_fragment => fragment.weight * sample.geometry,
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
        Some(Fragment { position, weight, slab: a.slab, plane: a.plane, scene_depth: f32::INFINITY })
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
            let fragment = Fragment { scene_depth: surface_depth, ..fragment };
            sum += shade_fragment(lit, camera, &stage, self.epipolar(), visibility, &fragment);
        }
        sum
    }

    /// [`PlaneMesh::radiance`] with no surface and no shadows.
    pub fn radiance_unshadowed(&self, lit: &LitMedium<'_>, ndc: Vec2) -> Vec3 {
        self.radiance(lit, ndc, f32::INFINITY, &shafts_model::Unoccluded)
    }
}
