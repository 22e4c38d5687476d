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
// Whether the light's map is looked up by its epipolar table (shafts_planes::PlaneMesh::epipolar), which the
// renderer writes for a spot with a map under weights restored per fragment.
override EPIPOLAR_MAP: bool = false;


// T at map point uv, bilinear between the two nearest lines and samples along them; zero at the epipole
// (shafts_model::EpipolarTable::cumulative).
fn epipolar_cumulative(uv: vec2<f32>) -> vec3<f32> {
    let e = light.epipole.xyz;
    let m = clamp(uv, vec2<f32>(0.0), vec2<f32>(1.0));
    var sign = 1.0;
    if e.z < 0.0 {
        sign = -1.0;
    }
    let delta = (m * e.z - e.xy) * sign;
    if !(dot(delta, delta) > 1e-20) {
        return vec3<f32>(0.0);
    }
    // The line m + λ δ through the unit square: where it enters (or the epipole, at λ = −1/|e.z|) and leaves.
    var lo = -1e30;
    var hi = 1e30;
    var exit_face = 0u;
    // Per axis: its faces at 0 and 1 (the perimeter's sides 3 and 1 for u, 0 and 2 for v).
    let faces = array<vec2<u32>, 2>(vec2<u32>(3u, 1u), vec2<u32>(0u, 2u));
    for (var axis = 0; axis < 2; axis++) {
        let p = m[axis];
        let d = delta[axis];
        if d == 0.0 {
            continue;
        }
        let to0 = -p / d;
        let to1 = (1.0 - p) / d;
        var near = to1;
        var far = to0;
        var far_face = faces[axis].x;
        if d > 0.0 {
            near = to0;
            far = to1;
            far_face = faces[axis].y;
        }
        lo = max(lo, near);
        if far < hi {
            hi = far;
            exit_face = far_face;
        }
    }
    var at_epipole = -1e30;
    if e.z != 0.0 {
        at_epipole = -1.0 / abs(e.z);
    }
    let start = min(max(lo, at_epipole), 0.0);
    let leave = max(hi, 0.0);
    let exit = m + delta * leave;
    var perimeter = 4.0 - exit.y;
    if exit_face == 0u {
        perimeter = exit.x;
    } else if exit_face == 1u {
        perimeter = 1.0 + exit.y;
    } else if exit_face == 2u {
        perimeter = 3.0 - exit.x;
    }
    perimeter = clamp(perimeter, 0.0, 4.0);
    let length = leave - start;
    var along = 1.0;
    if length > 0.0 {
        along = clamp(-start / length, 0.0, 1.0);
    }
    let size = vec2<f32>(textureDimensions(epipolar_table));
    let rows = size.y - 2.0;
    let columns = size.x;
    let column = along * (columns - 1.0);
    // Line k is texel row k + 1.
    let row = perimeter / 4.0 * rows - 0.5;
    if FILTERED_MAP {
        let uv_table = vec2<f32>((column + 0.5) / columns, (row + 1.5) / (rows + 2.0));
        return textureSampleLevel(epipolar_table, map_sampler, uv_table, 0.0).rgb;
    }
    let r0 = floor(row);
    let c0 = min(floor(column), columns - 2.0);
    let fr = row - r0;
    let fc = column - c0;
    let i0 = clamp(i32(r0) + 1, 0, i32(rows) + 1);
    let i1 = min(i0 + 1, i32(rows) + 1);
    let c = i32(c0);
    let near = mix(textureLoad(epipolar_table, vec2<i32>(c, i0), 0).rgb,
        textureLoad(epipolar_table, vec2<i32>(c + 1, i0), 0).rgb, fc);
    let far = mix(textureLoad(epipolar_table, vec2<i32>(c, i1), 0).rgb,
        textureLoad(epipolar_table, vec2<i32>(c + 1, i1), 0).rgb, fc);
    return mix(near, far, fr);
}

// The map coordinates of world point p; the map's centre behind a spot, where no caller looks.
fn map_uv_at(p: vec3<f32>) -> vec2<f32> {
    let uv = map_uv(to_light_local(p - light.position.xyz));
    if uv.z == 0.0 {
        return vec2<f32>(0.5);
    }
    return uv.xy;
}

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
// it is along each ray, and a ray crossing the beam near its apex between two planes keeps its light.
struct FragmentSample {
    point: vec3<f32>,
    g: f32,
    intensity: vec3<f32>,
    // Whether `intensity` is already the whole of I·ξ over the stretch, the interpolated weight unused.
    replaces_weight: bool,
}

fn fragment_sample(world: vec3<f32>, slab: vec2<f32>) -> FragmentSample {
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
        if USE_MAP && EPIPOLAR_MAP {
            sum += edge_piece_from_table(origin, d, g, a0, a1);
            continue;
        }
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

// ∫ I ξ dt over the angles [a0, a1] (seen from the light) of the view ray origin + t d, whose b and h' are g, in
// equal pieces of at most 0.16 rad: on each, ξ per unit angle is taken linear through its values at the 2-point
// Gauss–Legendre nodes, and weights the integrals of I from the epipolar table over EPIPOLAR_SUB_PIECES equal
// sub-pieces at their middles (shafts_planes::eval::edge_piece_from_table).
const EPIPOLAR_SUB_PIECES: f32 = 4.0;

fn edge_piece_from_table(origin: vec3<f32>, d: vec3<f32>, g: vec2<f32>, a0: f32, a1: f32) -> vec3<f32> {
    let pieces = clamp(ceil((a1 - a0) / EPIPOLAR_EDGE_PIECE_ANGLE), 1.0, 64.0);
    let half = 0.5 * (a1 - a0) / pieces;
    let sub = 2.0 * half / EPIPOLAR_SUB_PIECES;
    var previous = epipolar_cumulative(map_uv_at(origin + d * (g.x + g.y * tan(a0))));
    var sum = vec3<f32>(0.0);
    for (var k = 0.0; k < pieces; k += 1.0) {
        let mid = a0 + (2.0 * k + 1.0) * half;
        // ξ per unit angle at the nodes: density × dt/da, dt = h' sec²a da.
        var xi = vec2<f32>(0.0);
        for (var i = 0; i < 2; i++) {
            let tan_a = tan(mid + half * select(0.5773503, -0.5773503, i == 0));
            xi[i] = sample_weight_density(origin + d * (g.x + g.y * tan_a)) * (g.y * (1.0 + tan_a * tan_a));
        }
        let mean = 0.5 * (xi.x + xi.y);
        let slope = (xi.y - xi.x) / (1.1547006 * half);
        let start = mid - half;
        for (var j = 0.0; j < EPIPOLAR_SUB_PIECES; j += 1.0) {
            let next = epipolar_cumulative(map_uv_at(origin + d * (g.x + g.y * tan(start + (j + 1.0) * sub))));
            let weight = max(mean + (start + (j + 0.5) * sub - mid) * slope, 0.0);
            sum += weight * abs(next - previous);
            previous = next;
        }
    }
    return light.emission.rgb * sum;
}

// The widest piece, in the angle seen from the light, over which stretch_intensity weights the mean of I from the
// epipolar table by one value of the phase function, and the most pieces (shafts_planes::eval).
const STRETCH_PIECE_ANGLE: f32 = 0.04;
const EPIPOLAR_EDGE_PIECE_ANGLE: f32 = 0.16;
const STRETCH_MAX_PIECES: f32 = 16.0;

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
    let texels = footprint_texels(origin + d * t0, origin + d * t1);
    if !(texels > 1.0) {
        return intensity_towards(direction_from_light(world));
    }
    let g = ray_light_geometry(d);
    let a0 = atan((t0 - g.x) / g.y);
    let a1 = atan((t1 - g.x) / g.y);
    if EPIPOLAR_MAP {
        // Pieces of the stretch in the angle from the light, each I's exact integral over its part inside the
        // outer cone from the table, weighted by the phase at its middle.
        let clipped = clip_to_cone(origin, d, t0, t1, 0.0);
        if !(clipped.y > clipped.x) {
            return vec3<f32>(0.0);
        }
        let lo = atan((clipped.x - g.x) / g.y);
        let hi = atan((clipped.y - g.x) / g.y);
        let pieces = clamp(ceil((a1 - a0) / STRETCH_PIECE_ANGLE), 1.0, STRETCH_MAX_PIECES);
        let width = (a1 - a0) / pieces;
        var previous = epipolar_cumulative(map_uv_at(origin + d * (g.x + g.y * tan(clamp(a0, lo, hi)))));
        var sum = vec3<f32>(0.0);
        var weights = 0.0;
        for (var k = 0.0; k < pieces; k += 1.0) {
            let a = clamp(a0 + (k + 1.0) * width, lo, hi);
            let next = epipolar_cumulative(map_uv_at(origin + d * (g.x + g.y * tan(a))));
            let w = phase(-sin(a0 + (k + 0.5) * width));
            sum += w * abs(next - previous);
            weights += w * width;
            previous = next;
        }
        if !(weights > 0.0) {
            return vec3<f32>(0.0);
        }
        return light.emission.rgb * sum / weights;
    }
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
    for (var i = 0u; i < u32(frame.fog.x); i++) {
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
        let sample = fragment_sample(in.world, in.slab);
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
    if light_casts_volumetric_shadows() {
        h = shadow_visibility_tap(point);
    }
    return vec4<f32>(intensity * (xi * h * light_volumetric_multiplier() * frame_exposure()), 1.0);
}
