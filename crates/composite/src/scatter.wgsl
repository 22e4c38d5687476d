// The paper's method: sampling planes parallel to the image plane, drawn nearest first with additive blending and
// depth-tested against the scene. Per fragment: I(θ,Φ) (projective map × cone falloff × emission) × H (shadow
// map) × ξ, where ξ is the Gouraud-interpolated vertex weight or, in the fragment-weight variant, eq. (7)
// evaluated here (the paper's "programmable shaders" future work). This is shafts_planes::shade_fragment.

override FRAGMENT_WEIGHTS: bool = false;
// How the vertex weights were stored (shafts_planes::FragmentStage): 0 as is; 1 (point) or 2 (slab) divided by
// the geometry factor G, which each fragment restores (shafts_planes::geometry_factor).
override GEOMETRY: u32 = 0u;
// Whether slab fragments under a spot may need the cone-edge integration. The quads inside the inner cone
// (shafts_planes::PlaneMesh::cone_split) are drawn without it: their fragments all take the plain path.
override CONE_EDGES: bool = true;

// The scene depth at the target's resolution, to which fragments under a spot map's epipolar table clip their
// stretch. It is also the pass's depth attachment, read-only.
@group(3) @binding(0) var scene_depth: texture_depth_2d;


struct PlaneIn {
    @location(0) position: vec3<f32>,
    @location(1) weight: f32,
    @location(2) slab: vec2<f32>,
    @location(3) plane: u32,
}

struct PlaneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) weight: f32,
    @location(2) @interpolate(flat) slab: vec2<f32>,
}

// What a fragment multiplies its interpolated weight by (shafts_planes::fragment_sample): G for its stretch of
// view ray, the 1/r² and slab length that vary fastest near the light (and for slab weights the phase too; the slab form's min ray distance is in light_min_ray_distance()), and I(θ,Φ). Slab
// weights under a spot whose stretch is not wholly inside the inner cone clip it to the outer cone and integrate
// I·ξ over the part inside, in place of the interpolated weight: 2-point Gauss–Legendre in the angle seen from
// the light on sub-pieces of at most 0.16 rad, on either side of the inner cone's crossings, H at the part's
// midpoint. The cone's edge stays where
// it is along each ray, and a ray crossing the beam near its apex between two planes keeps its light. Under a spot
// epipolar table (of its map, or of its falloff) every slab fragment takes table_stretch_intensity instead, H
// included.
struct FragmentSample {
    point: vec3<f32>,
    g: f32,
    intensity: vec3<f32>,
    // Whether `intensity` is already the whole of I·ξ over the stretch, the interpolated weight unused.
    replaces_weight: bool,
}

fn fragment_sample(world: vec3<f32>, slab: vec2<f32>, pixel: vec2<f32>) -> FragmentSample {
    var out = FragmentSample(world, 0.0, vec3<f32>(0.0), false);
    let v = world - frame.camera.xyz;
    let t = length(v);
    let z = dot(v, frame.forward.xyz);
    if !(z > 0.0) {
        return out;
    }
    let stretch = t / z;
    let d = v / t;
    let origin = frame.camera.xyz;
    let t0 = slab.x * stretch;
    let t1 = slab.y * stretch;
    if GEOMETRY == 1u {
        let to_light = world - light.position.xyz;
        out.g = (slab.y - slab.x) * stretch;
        if !(GENERIC_LIGHT && light_is_directional()) {
            out.g /= max(dot(to_light, to_light) + light_radius_squared(), MIN_DISTANCE_SQUARED);
        }
        out.intensity = stretch_intensity(world, d, t0, t1);
        return out;
    }
    // A spot's epipolar table (of its map, or of its falloff alone): its integrals are exact across the cone's
    // edge and its falloff, so every fragment integrates I·ξ·H over its stretch, H along it, up to the scene's
    // surface (its plane is at the slab's near end, so that the depth test keeps every slab that starts in front
    // of it).
    if EPIPOLAR_MAP {
        let depth = textureLoad(scene_depth, vec2<i32>(pixel), 0);
        let t_scene = linear_view_depth(depth, vec3<f32>(frame.depth_from_ndc.xy, frame.viewport.w)) * stretch;
        let clipped = clip_to_cone(origin, d, t0, min(t1, t_scene), 0.0);
        if !(clipped.y > clipped.x) {
            return out;
        }
        out.point = origin + d * (0.5 * (clipped.x + clipped.y));
        out.g = 1.0;
        out.intensity = table_stretch_intensity(origin, d, t0, t1, clipped, true, false);
        out.replaces_weight = true;
        return out;
    }
    // Wholly inside the inner cone, where I(θ,Φ) has no falloff, the plane's point stands for the stretch.
    if !CONE_EDGES {
        out.g = fog_slab_geometry(d, t0, t1);
        out.intensity = stretch_intensity(world, d, t0, t1);
        return out;
    }
    let one_minus_cos = light_one_minus_cos_inner();
    let sin2 = one_minus_cos * (2.0 - one_minus_cos);
    let axis = -light.to_local_z.xyz;
    let in_inner = one_minus_cos > 0.0 && in_forward_cone(origin + d * t0, axis, sin2)
        && in_forward_cone(origin + d * t1, axis, sin2);
    if !light_has_cone() || in_inner {
        out.g = fog_slab_geometry(d, t0, t1);
        out.intensity = stretch_intensity(world, d, t0, t1);
        return out;
    }
    let clipped = clip_to_cone(origin, d, t0, t1, 0.0);
    if !(clipped.y > clipped.x) {
        return out;
    }
    let g = ray_light_geometry(d);
    // The falloff between the inner and outer cones has kinks at both: integrate on either side of each.
    var cuts = vec4<f32>(clipped.x, clipped.y, clipped.y, clipped.y);
    let inner = clip_to_cone_of(light_one_minus_cos_inner(), origin, d, clipped.x, clipped.y, 0.0);
    if inner.y > inner.x {
        cuts = vec4<f32>(clipped.x, inner.x, inner.y, clipped.y);
    }
    var sum = vec3<f32>(0.0);
    for (var piece = 0; piece < 3; piece++) {
        let lo = cuts[piece];
        let hi = cuts[piece + 1];
        if !(hi > lo) {
            continue;
        }
        let a0 = atan((lo - g.x) / g.y);
        let a1 = atan((hi - g.x) / g.y);
        // Equal sub-pieces of at most 0.16 rad: a stretch that passes the light turns the phase function's angle
        // through up to π, more than two nodes can follow under a forward lobe.
        // With a map, also at most light_edge_piece_texels() of it a sub-piece.
        var span = (a1 - a0) / 0.16;
        if USE_MAP {
            span = max(span, footprint_texels(origin + d * lo, origin + d * hi) / light_edge_piece_texels());
        }
        let pieces = clamp(ceil(span), 1.0, 64.0);
        let half = 0.5 * (a1 - a0) / pieces;
        for (var k = 0.0; k < pieces; k += 1.0) {
            let mid = a0 + (2.0 * k + 1.0) * half;
            let tans = vec2<f32>(tan(mid - 0.5773503 * half), tan(mid + 0.5773503 * half));
            let nodes = array<vec3<f32>, 2>(origin + d * (g.x + g.y * tans.x), origin + d * (g.x + g.y * tans.y));
            // A map is looked up at the level whose texels match the nodes' spacing.
            var lod = 0.0;
            if USE_MAP {
                lod = log2(max(footprint_texels(nodes[0], nodes[1]), 1.0));
            }
            for (var i = 0; i < 2; i++) {
                let tan_a = tans[i];
                let p = nodes[i];
                // dt = h' sec²a da.
                let dt = half * g.y * (1.0 + tan_a * tan_a);
                sum += intensity_at_lod(p, lod) * (sample_weight_density(p) * dt);
            }
        }
    }
    out.point = origin + d * (0.5 * (clipped.x + clipped.y));
    out.g = 1.0;
    out.intensity = sum;
    out.replaces_weight = true;
    return out;
}

// The most pieces of table_stretch_intensity (shafts_planes::eval); the widest is light_stretch_piece_angle().
const STRETCH_MAX_PIECES: f32 = 64.0;

// I(θ,Φ) for the fragment at `world` standing for the stretch [t0, t1] of its view ray (unit direction d): the
// map prefiltered over the stretch when it spans more than a texel, I towards `world` otherwise
// (shafts_planes::eval::stretch_intensity): up to STRETCH_MAX_TAPS trilinear lookups at angles from the light
// evenly spaced over the stretch, at the level whose texels match their spacing.
const STRETCH_MAX_TAPS: f32 = 64.0;

fn stretch_intensity(world: vec3<f32>, d: vec3<f32>, t0: f32, t1: f32) -> vec3<f32> {
    if !USE_MAP {
        return intensity_towards(direction_from_light(world));
    }
    let origin = frame.camera.xyz;
    if EPIPOLAR_MAP {
        let clipped = clip_to_cone(origin, d, t0, t1, 0.0);
        if !(clipped.y > clipped.x) {
            return vec3<f32>(0.0);
        }
        return table_stretch_intensity(origin, d, t0, t1, clipped, false, true);
    }
    let texels = footprint_texels(origin + d * t0, origin + d * t1);
    if !(texels > 1.0) {
        return intensity_towards(direction_from_light(world));
    }
    let g = ray_light_geometry(d);
    let a0 = atan((t0 - g.x) / g.y);
    let a1 = atan((t1 - g.x) / g.y);
    let taps = min(ceil(texels), STRETCH_MAX_TAPS);
    let lod = max(log2(texels / taps), 0.0);
    var sum = vec3<f32>(0.0);
    var weights = 0.0;
    for (var k = 0.0; k < taps; k += 1.0) {
        let a = a0 + (k + 0.5) * (a1 - a0) / taps;
        let local = to_light_local(origin + d * (g.x + g.y * tan(a)) - light.position.xyz);
        let factor = angular_factor(local);
        let uv = map_uv(local);
        // Weighted by the phase at the lookup's scattering angle, cos α = −sin a.
        let w = phase(-sin(a));
        weights += w;
        if factor > 0.0 && uv.z != 0.0 {
            sum += (w * factor) * sample_map_lod(uv.xy, lod);
        }
    }
    if !(weights > 0.0) {
        return intensity_towards(direction_from_light(world));
    }
    return light.emission.rgb * sum / weights;
}

// Under a spot with its epipolar table, over the stretch [t0, t1] of the view ray origin + t d (unit d) whose part
// inside the outer cone is `clipped` (shafts_planes::eval::table_stretch_intensity): with `mean` false, ∫ I ξ H dt
// over it, H taken where `shadows`; with `mean`, the ξ-weighted mean of I, H left out. Pieces of at most
// light_stretch_piece_angle() in the angle a from the light over the part inside the cone (for the mean, the whole
// stretch): on each, the exact integral of I from the table, times ξ's density in a (times H) at the centroid of
// its light, ΔM / ΔT_lum.
const LUMINANCE: vec3<f32> = vec3<f32>(0.2126, 0.7152, 0.0722);

fn table_stretch_intensity(origin: vec3<f32>, d: vec3<f32>, t0: f32, t1: f32, clipped: vec2<f32>,
                           shadows: bool, mean: bool) -> vec3<f32> {
    let line = epipolar_line(map_uv_at(origin + d * (0.5 * (clipped.x + clipped.y))));
    if !line.valid {
        return vec3<f32>(0.0);
    }
    let g = ray_light_geometry(d);
    let tan0 = (t0 - g.x) / g.y;
    let tan1 = (t1 - g.x) / g.y;
    let a0 = atan(tan0);
    let a1 = atan(tan1);
    // The cone's crossings, where the pieces' parts inside it end (tan is increasing), and the table's angle
    // there.
    let tan_lo = (clipped.x - g.x) / g.y;
    let tan_hi = (clipped.y - g.x) / g.y;
    let a_lo = atan(tan_lo);
    let a_hi = atan(tan_hi);
    // The true angle seen from the light, â = atan((t − b) / h), which the table is integrated in; a is it for
    // the regularised h′ ≥ h.
    let across = cross(light.position.xyz - origin, d);
    let h = length(across);
    let true_lo = atan2(g.y * tan_lo, h);
    let angle_lo = epipolar_angle(line, map_uv_at(origin + d * (g.x + g.y * tan_lo)));
    var turn = -1.0;
    if epipolar_angle(line, map_uv_at(origin + d * (g.x + g.y * tan_hi))) >= angle_lo {
        turn = 1.0;
    }
    // The pieces span the part inside the cone, or for the mean the whole stretch, whose ξ it weighs by.
    var span = vec2<f32>(a_lo, a_hi);
    var span_tan = vec2<f32>(tan_lo, tan_hi);
    if mean {
        span = vec2<f32>(a0, a1);
        span_tan = vec2<f32>(tan0, tan1);
    }
    let pieces = clamp(ceil((span.y - span.x) / light_stretch_piece_angle()), 1.0, STRETCH_MAX_PIECES);
    let width = (span.y - span.x) / pieces;
    // Along the ray, the light's frame is affine in t, and so is everything ξ's density needs (the ray march's
    // set-up): r² = (t − b)² + h², cos α = −(t − b) / r.
    let local_origin = to_light_local(origin - light.position.xyz);
    let local_step = to_light_local(d);
    let ray = RayWeight(g.x, dot(across, across));
    // H by the spot's one map, from clip coordinates stepped along the ray.
    let with_shadows = shadows && light_casts_volumetric_shadows() && shadow.light.w != 0.0;
    let clip_origin = shadow.view_proj[0] * vec4<f32>(origin, 1.0);
    let clip_step = shadow.view_proj[0] * vec4<f32>(d, 0.0);
    // The pieces' ends by rotating (cos a, sin a) by the pieces' width, and each centroid by rotating its piece's
    // start by a small angle (small_angle_cos_sin): on lavapipe a tan costs more than a table lookup. The first
    // piece's start is looked up before the loop, whose every pass then makes a piece (lavapipe runs an `if` body
    // on every pass, taken or not).
    let step = vec2<f32>(cos(width), sin(width));
    let half = small_angle_cos_sin(0.5 * width);
    var previous_end_cs = vec2<f32>(1.0, span_tan.x) * inverseSqrt(1.0 + span_tan.x * span_tan.x);
    var end_cs = vec2<f32>(previous_end_cs.x * step.x - previous_end_cs.y * step.y,
                           previous_end_cs.y * step.x + previous_end_cs.x * step.y);
    var previous_in = clamp(span.x, a_lo, a_hi);
    let start_tan_in = clamp(span_tan.x, tan_lo, tan_hi);
    var previous_cs = vec2<f32>(1.0, start_tan_in) * inverseSqrt(1.0 + start_tan_in * start_tan_in);
    var previous = epipolar_cumulative_on(line, spot_map_uv(local_origin + (g.x + g.y * start_tan_in) * local_step));
    var previous_angle = angle_lo + turn * (atan2(g.y * start_tan_in, h) - true_lo);
    var sum = vec3<f32>(0.0);
    var weights = 0.0;
    for (var k = 1.0; k <= pieces; k += 1.0) {
        // The end of piece k and of its part inside the cone: T and M, â and a.
        var a = span.x + k * width;
        var tan_a = end_cs.y / end_cs.x;
        if k == pieces {
            a = span.y;
            tan_a = span_tan.y;
        }
        let this_end_cs = end_cs;
        end_cs = vec2<f32>(end_cs.x * step.x - end_cs.y * step.y, end_cs.y * step.x + end_cs.x * step.y);
        let a_in = clamp(a, a_lo, a_hi);
        let tan_in = clamp(tan_a, tan_lo, tan_hi);
        let in_cs = vec2<f32>(1.0, tan_in) * inverseSqrt(1.0 + tan_in * tan_in);
        let next = epipolar_cumulative_on(line, spot_map_uv(local_origin + (g.x + g.y * tan_in) * local_step));
        let angle = angle_lo + turn * (atan2(g.y * tan_in, h) - true_lo);
        // The piece's light at its centroid ΔM / ΔT_lum, where w H is taken (ξ's density in a:
        // dt/da = h' sec² a).
        let delta = next - previous;
        let luminance = dot(delta.xyz, LUMINANCE);
        let span_angle = angle - previous_angle;
        var phi = 0.5;
        if abs(luminance) > 1e-20 && abs(span_angle) > 1e-12 {
            phi = clamp((delta.w / luminance - previous_angle) / span_angle, 0.0, 1.0);
        }
        let cs = small_angle_cos_sin(phi * (a_in - previous_in));
        let c = previous_cs.x * cs.x - previous_cs.y * cs.y;
        let tan_c = clamp((previous_cs.y * cs.x + previous_cs.x * cs.y) / c, tan_lo, tan_hi);
        let t = g.x + g.y * tan_c;
        // ΔT is over â: per unit of a, times Δa / Δâ (1 but within about ε of the light).
        var stretch = 1.0;
        if abs(span_angle) > 1e-12 {
            stretch = (a_in - previous_in) / abs(span_angle);
        }
        var lit_w = ray_weight_density(ray, origin, d, t) * (g.y * (1.0 + tan_c * tan_c)) * stretch;
        if with_shadows {
            lit_w *= shadow_visibility_tap_clip(clip_origin + t * clip_step);
        }
        sum += lit_w * abs(delta.xyz);
        if mean {
            // The midpoint rule on w, which the sum is where the map is uniform.
            let p = previous_end_cs;
            let tan_mid = (p.y * half.x + p.x * half.y) / (p.x * half.x - p.y * half.y);
            let t_mid = g.x + g.y * tan_mid;
            weights += ray_weight_density(ray, origin, d, t_mid) * (g.y * (1.0 + tan_mid * tan_mid)) * width;
        }
        previous = next;
        previous_angle = angle;
        previous_in = a_in;
        previous_cs = in_cs;
        previous_end_cs = this_end_cs;
    }
    if mean {
        if !(weights > 0.0) {
            return vec3<f32>(0.0);
        }
        sum /= weights;
    }
    return light.emission.rgb * sum;
}

// (cos x, sin x) by their Taylor series to x⁶ and x⁷: within 3e-6 for |x| ≤ 0.5, 1e-8 at the widest piece's
// 0.16 rad (shafts_planes::eval::stretch_piece_angle).
fn small_angle_cos_sin(x: f32) -> vec2<f32> {
    let x2 = x * x;
    return vec2<f32>(
        1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 - x2 / 720.0)),
        x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 - x2 / 5040.0))),
    );
}

// A view ray as ξ's density along it needs it: b, where it passes the light, and h², its squared distance there.
struct RayWeight {
    b: f32,
    h2: f32,
}

// sample_weight_density at origin + t d (unit d) on `ray`: the same terms from t alone where the medium fills space.
fn ray_weight_density(ray: RayWeight, origin: vec3<f32>, d: vec3<f32>, t: f32) -> f32 {
    if GENERIC_LIGHT && fog_is_bounded() {
        return sample_weight_density(origin + d * t);
    }
    let along = t - ray.b;
    let r2 = along * along + ray.h2;
    let r = sqrt(r2);
    var cos_alpha = 1.0;
    if r > 0.0 && t > 0.0 {
        cos_alpha = -along / r;
    }
    return frame.medium.y * phase(cos_alpha) * exp(-frame.medium.x * (t + r)) * range_window(r)
        / max(r2 + light_radius_squared(), MIN_DISTANCE_SQUARED);
}

// I(θ,Φ) towards p, a map looked up at `lod` of its pyramid.
fn intensity_at_lod(p: vec3<f32>, lod: f32) -> vec3<f32> {
    return intensity_towards_local_lod(to_light_local(p - light.position.xyz), lod);
}

// b and h' of the view ray with unit direction d.
fn ray_light_geometry(d: vec3<f32>) -> vec2<f32> {
    let w = light.position.xyz - frame.camera.xyz;
    let c = cross(w, d);
    return vec2<f32>(dot(d, w), max(sqrt(dot(c, c) + light_radius_squared()), light_min_ray_distance()));
}

// G of slab weights over [t0, t1] for any light: F(α)·(t1 − t0) for a directional light, slab_geometry otherwise.
fn slab_geometry_of_light(d: vec3<f32>, t0: f32, t1: f32) -> f32 {
    if GENERIC_LIGHT && light_is_directional() {
        return phase(dot(light_axis(), -d)) * (t1 - t0);
    }
    return slab_geometry(d, t0, t1);
}

// G of slab weights over [t0, t1], clipped to the fog volumes (each part times its density) when there are any
// (shafts_planes::eval::fog_slab_geometry).
fn fog_slab_geometry(d: vec3<f32>, t0: f32, t1: f32) -> f32 {
    if !(GENERIC_LIGHT && fog_is_bounded()) {
        return slab_geometry_of_light(d, t0, t1);
    }
    var sum = 0.0;
    for (var i = 0u; i < fog_volume_count(); i++) {
        let s = fog_interval(i, frame.camera.xyz, d);
        let a = max(s.x, t0);
        let b = min(s.y, t1);
        if b > a {
            sum += frame.volumes[i].center.w * slab_geometry_of_light(d, a, b);
        }
    }
    return sum;
}

// G of slab weights over [t0, t1] along the view ray with unit direction d.
fn slab_geometry(d: vec3<f32>, t0: f32, t1: f32) -> f32 {
    let g = ray_light_geometry(d);
    let b = g.x;
    let hp = g.y;
    let u0 = (t0 - b) / hp;
    let u1 = (t1 - b) / hp;
    let width = atan2(u1 - u0, 1.0 + u0 * u1);
    let kind = frame.medium.z;
    let xi0 = 0.7853982 + 0.5 * atan(u0);
    let across = cross(light.position.xyz - frame.camera.xyz, d);
    let ratio = min(sqrt(dot(across, across)) / hp, 1.0);
    return 2.0 * slab_phase_integral(kind, frame.medium.w, xi0, 0.5 * width, ratio) / hp;
}

// ∫₀^ξ cos¹⁶ by the reduction formula I_n = cⁿ⁻¹s/n + (n − 1)/n I_{n−2}.
fn cos16_antiderivative(xi: f32) -> f32 {
    let s = sin(xi);
    let c = cos(xi);
    var integral = xi;
    var c_pow = c;
    for (var n = 2.0; n <= 16.0; n += 2.0) {
        integral = c_pow * s / n + (n - 1.0) / n * integral;
        c_pow *= c * c;
    }
    return integral;
}

// ∫ F(α(ξ)) dξ over [ξ0, ξ0 + width] for a view ray passing the light at h = ratio · h'
// (shafts_planes::eval::slab_phase_integral): Nishita's F(2ξ) in closed form from a width of 0.05, 3-point
// Gauss–Legendre below; Henyey–Greenstein by 2-point Gauss–Legendre on ⌈width / 0.08⌉ equal pieces (at most 20)
// at the true angle, cos α = −sin a / √(sin² a + ratio² cos² a) with a = 2ξ − π/2.
fn slab_phase_integral(kind: f32, k: f32, xi0: f32, width: f32, ratio: f32) -> f32 {
    if kind == 1.0 {
        return width / (4.0 * 3.1415927);
    }
    if kind == 2.0 {
        let pieces = clamp(ceil(width / 0.08), 1.0, 20.0);
        let h = width / pieces;
        var sum = 0.0;
        for (var i = 0.0; i < pieces; i += 1.0) {
            let mid = xi0 + (i + 0.5) * h;
            sum += hg_at(mid - 0.2886751 * h, ratio) + hg_at(mid + 0.2886751 * h, ratio);
        }
        return 0.5 * h * sum;
    }
    if width >= 0.05 {
        return k * (width + 9.0 * (cos16_antiderivative(xi0 + width) - cos16_antiderivative(xi0)));
    }
    let mid = xi0 + 0.5 * width;
    let half = 0.5 * width;
    let lobe = vec3<f32>(
        pow16(cos(mid - 0.7745967 * half)),
        pow16(cos(mid)),
        pow16(cos(mid + 0.7745967 * half)),
    );
    return k * half * dot(vec3<f32>(0.5555556, 0.8888889, 0.5555556), vec3<f32>(1.0) + 9.0 * lobe);
}

// F(α) at angular variable ξ on a ray passing the light at h = ratio · h' (slab_phase_integral).
fn hg_at(xi: f32, ratio: f32) -> f32 {
    let a = 2.0 * xi - 1.5707964;
    let sin_a = sin(a);
    let cos_a = cos(a);
    return phase(-sin_a / max(sqrt(sin_a * sin_a + ratio * ratio * cos_a * cos_a), 1e-30));
}

fn pow16(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    return x8 * x8;
}

@vertex
fn vs_plane(in: PlaneIn) -> PlaneOut {
    var out: PlaneOut;
    out.clip = frame.view_proj * vec4<f32>(in.position, 1.0);
    out.world = in.position;
    out.weight = in.weight;
    out.slab = in.slab;
    return out;
}

@fragment
fn fs_plane(in: PlaneOut) -> @location(0) vec4<f32> {
    var point = in.world;
    var xi = in.weight;
    var intensity: vec3<f32>;
    if !FRAGMENT_WEIGHTS && GEOMETRY != 0u {
        let sample = fragment_sample(in.world, in.slab, in.clip.xy);
        point = sample.point;
        xi = select(xi * sample.g, 1.0, sample.replaces_weight);
        intensity = sample.intensity;
    } else {
        intensity = intensity_towards(direction_from_light(in.world));
    }
    if FRAGMENT_WEIGHTS {
        let v = in.world - frame.camera.xyz;
        let z = dot(v, frame.forward.xyz);
        xi = 0.0;
        if z > 0.0 {
            let dt = (in.slab.y - in.slab.x) * length(v) / z;
            xi = sample_weight_density(in.world) * dt;
        }
    }
    var h = 1.0;
    if light_casts_volumetric_shadows() && !(EPIPOLAR_MAP && GEOMETRY == 2u) {
        h = shadow_visibility_tap(point);
    }
    return vec4<f32>(intensity * (xi * h * light_volumetric_multiplier() * frame_exposure()), 1.0);
}
