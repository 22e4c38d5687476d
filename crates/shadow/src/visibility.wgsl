// Visibility H from a shadow map, for any pass that includes this file. It expects its bindings in group 2.
//
// A spot light's map has one layer, a point light's six (cube faces +X, −X, +Y, −Y, +Z, −Z). Points outside a
// map's frustum, or with no map at all (nothing in the light's volume casts a shadow), are lit.

struct ShadowData {
    view_proj: array<mat4x4<f32>, 6>,
    // xyz: light position; w: 0 no map, 1 one layer (spot: perspective; directional: orthographic), 2 point (six
    // layers).
    light: vec4<f32>,
    // x: 1 / resolution; y: PCF radius in texels (0 = one hardware-filtered tap); z, w: the light's depth range
    // near and far (a directional light: z its map's width in metres).
    params: vec4<f32>,
}

@group(2) @binding(0) var<uniform> shadow: ShadowData;
@group(2) @binding(1) var shadow_map: texture_depth_2d_array;
@group(2) @binding(2) var shadow_sampler: sampler_comparison;
// A one-layer map's occluder depth range per block of texels, level k: 4·2^k texels per side, dilated to the 2×2
// blocks from each on (range.wgsl).
@group(2) @binding(3) var shadow_range: texture_2d<f32>;

fn shadow_cube_face(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        return select(1u, 0u, d.x > 0.0);
    }
    if a.y >= a.z {
        return select(3u, 2u, d.y > 0.0);
    }
    return select(5u, 4u, d.z > 0.0);
}

// Whether the pipeline knows that the map has one layer (a spot's or a directional light's); otherwise the layer
// is read from `shadow.light.w`, and a point's layer indexes the six view-projections per invocation, which
// lavapipe does by gathering all sixteen entries of one (still fewer instructions than transforming by all six).
override SHADOW_ONE_LAYER: bool = false;
// The surfaces' PCF radius where a pipeline knows it (shafts_shadow::ShadowSettings::pcf_radius), so that the
// filter's loops unroll (on lavapipe a loop costs more than its few taps); −1, the default, reads it from
// `shadow.params.y`.
override PCF_RADIUS: i32 = -1;

// Where `world` falls in the map: uv in xy, reference depth in z, layer in w; w < 0 when outside (lit).
fn shadow_lookup(world: vec3<f32>) -> vec4<f32> {
    let p = vec4<f32>(world, 1.0);
    if SHADOW_ONE_LAYER {
        return shadow_lookup_clip(shadow.view_proj[0] * p, 0u);
    }
    var layer = 0u;
    if shadow.light.w == 2.0 {
        layer = shadow_cube_face(world - shadow.light.xyz);
    }
    return shadow_lookup_clip(shadow.view_proj[layer] * p, layer);
}

// shadow_lookup from the point's clip coordinates in `layer`'s map. Clip coordinates are affine along a ray, so a
// march along one can step them instead of transforming every point.
fn shadow_lookup_clip(clip: vec4<f32>, layer: u32) -> vec4<f32> {
    if clip.w <= 0.0 {
        return vec4<f32>(0.0, 0.0, 0.0, -1.0);
    }
    let ndc = clip.xyz / clip.w;
    let uv = vec2<f32>(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || ndc.z < 0.0 {
        return vec4<f32>(0.0, 0.0, 0.0, -1.0);
    }
    // Beyond the far plane a point is behind every caster in its direction: compare just inside it.
    return vec4<f32>(uv, min(ndc.z, 0.999999), f32(layer));
}

// A ray's clip coordinates in each of a point light's six maps, of its origin and of its direction, so that a
// march along it steps them as a spot's one map is stepped (shadow_lookup_clip). Its faces are picked by
// selection: on lavapipe an index that differs between invocations, into an array or into the six
// view-projections, costs a gather.
struct ShadowCubeRay {
    origin0: vec4<f32>, origin1: vec4<f32>, origin2: vec4<f32>,
    origin3: vec4<f32>, origin4: vec4<f32>, origin5: vec4<f32>,
    step0: vec4<f32>, step1: vec4<f32>, step2: vec4<f32>,
    step3: vec4<f32>, step4: vec4<f32>, step5: vec4<f32>,
}

fn shadow_cube_ray(origin: vec3<f32>, dir: vec3<f32>) -> ShadowCubeRay {
    let p = vec4<f32>(origin, 1.0);
    let d = vec4<f32>(dir, 0.0);
    let m = shadow.view_proj;
    return ShadowCubeRay(m[0] * p, m[1] * p, m[2] * p, m[3] * p, m[4] * p, m[5] * p,
        m[0] * d, m[1] * d, m[2] * d, m[3] * d, m[4] * d, m[5] * d);
}

// shadow_lookup of the ray's point at parameter t, whose offset from the light is `from_light`.
fn shadow_cube_ray_lookup(ray: ShadowCubeRay, from_light: vec3<f32>, t: f32) -> vec4<f32> {
    let face = shadow_cube_face(from_light);
    let origin = select(select(select(select(select(ray.origin5, ray.origin4, face == 4u), ray.origin3, face == 3u),
        ray.origin2, face == 2u), ray.origin1, face == 1u), ray.origin0, face == 0u);
    let step = select(select(select(select(select(ray.step5, ray.step4, face == 4u), ray.step3, face == 3u),
        ray.step2, face == 2u), ray.step1, face == 1u), ray.step0, face == 0u);
    return shadow_lookup_clip(origin + t * step, face);
}

// One hardware-filtered comparison (2×2 bilinear PCF): what the volume passes use, since the many planes or
// steps along a ray already average the shadow edge.
fn shadow_visibility_tap(world: vec3<f32>) -> f32 {
    if shadow.light.w == 0.0 {
        return 1.0;
    }
    let at = shadow_lookup(world);
    if at.w < 0.0 {
        return 1.0;
    }
    return textureSampleCompareLevel(shadow_map, shadow_sampler, at.xy, u32(at.w), at.z);
}

// shadow_visibility_tap for a spot light's single map, from the point's clip coordinates in it.
fn shadow_visibility_tap_clip(clip: vec4<f32>) -> f32 {
    return shadow_tap_at(shadow_lookup_clip(clip, 0u));
}

// The tap from a lookup already made (shadow_lookup or shadow_lookup_clip), in the lookup's layer.
fn shadow_tap_at(at: vec4<f32>) -> f32 {
    if at.w < 0.0 {
        return 1.0;
    }
    return textureSampleCompareLevel(shadow_map, shadow_sampler, at.xy, u32(at.w), at.z);
}

// The mean of (2r + 1)² filtered comparisons a texel apart around the point, r = params.y: what surfaces use
// (shafts_shadow::lookup::pcf_visibility in Rust). Along each axis those taps weigh the 2r + 2 texels from
// i − r to i + r + 1 by 1 − f, 1, …, 1, f (i + f the point's texel coordinate), so r + 1 filtered taps a side
// take the same sum: one on the first two texels (weights 1 − f and 1), one on each later pair (1 and 1), the
// last on the final two (1 and f), each placed between its texels in the ratio of their weights.
fn shadow_visibility(world: vec3<f32>) -> f32 {
    if shadow.light.w == 0.0 {
        return 1.0;
    }
    let at = shadow_lookup(world);
    if at.w < 0.0 {
        return 1.0;
    }
    let layer = u32(at.w);
    let depth = at.z;
    var radius = PCF_RADIUS;
    if PCF_RADIUS < 0 {
        radius = max(i32(shadow.params.y), 0);
    }
    let texel = at.xy / shadow.params.x - 0.5;
    let first = floor(texel);
    let f = texel - first;
    // Per axis: the first tap's texel position past texel (first − r) and its weight, and the last's past texel
    // (first + r). With r = 0 the one tap is both, at f with weight 1.
    let lead = select(1.0 / (2.0 - f), f, radius == 0);
    let lead_weight = select(2.0 - f, vec2<f32>(1.0), radius == 0);
    let tail = f / (1.0 + f);
    let tail_weight = 1.0 + f;
    var lit = 0.0;
    for (var y = 0; y <= radius; y++) {
        for (var x = 0; x <= radius; x++) {
            let k = vec2<i32>(x, y);
            let is_first = k == vec2<i32>(0);
            let is_last = k == vec2<i32>(radius) & !is_first;
            let inside = select(vec2<f32>(0.5), lead, is_first);
            let position = first - f32(radius) + 2.0 * vec2<f32>(k) + select(inside, tail, is_last);
            let weight = select(select(vec2<f32>(2.0), lead_weight, is_first), tail_weight, is_last);
            let uv = (position + 0.5) * shadow.params.x;
            lit += weight.x * weight.y * textureSampleCompareLevel(shadow_map, shadow_sampler, uv, layer, depth);
        }
    }
    let taps = f32(2 * radius + 1);
    return lit / (taps * taps);
}

// Whether H can change anywhere on the straight stretch between two points of a one-layer map, given by their
// clip coordinates: whether the occluder depths over the stretch's footprint (at the pyramid's level where it
// spans at most two texels per side, widened by a map texel for the filtered taps) straddle the stretch's own.
// False for a point light's map, or no map; true where either end is outside the map. Its CPU twin is
// shafts_shadow::range::segment_may_change.
fn shadow_segment_may_change(a: vec4<f32>, b: vec4<f32>) -> bool {
    return shadow_lookups_may_change(shadow_lookup_clip(a, 0u), shadow_lookup_clip(b, 0u));
}

// shadow_segment_may_change from the two ends' lookups (shadow_lookup_clip), which a march has made for its taps.
fn shadow_lookups_may_change(la: vec4<f32>, lb: vec4<f32>) -> bool {
    let texels = 1.0 / shadow.params.x;
    let extent = (max(la.xy, lb.xy) * texels + vec2<f32>(1.0)) - (min(la.xy, lb.xy) * texels - vec2<f32>(1.0));
    return shadow_lookups_may_change_at(la, lb, shadow_range_level(max(extent.x, extent.y)));
}

// shadow_lookups_may_change at a level of the depth range pyramid chosen beforehand (shadow_range_level), one at
// least as coarse as the stretch's own: a march whose stretches all span about as many texels picks it once.
fn shadow_lookups_may_change_at(la: vec4<f32>, lb: vec4<f32>, at: ShadowRangeLevel) -> bool {
    if shadow.light.w != 1.0 {
        return false;
    }
    if la.w < 0.0 || lb.w < 0.0 {
        return true;
    }
    let range = shadow_range_over(la.xy, lb.xy, at);
    return !(range.x > max(la.z, lb.z) || range.y < min(la.z, lb.z));
}

// A level of the depth range pyramid, its blocks' size (as its inverse, in map texels) and its last texel.
struct ShadowRangeLevel {
    level: i32,
    inverse_block: f32,
    last: vec2<i32>,
}

// The level at which a footprint `extent` map texels wide (the stretch's, widened by a texel each way for the
// filtered taps) spans at most two blocks per side.
fn shadow_range_level(extent: f32) -> ShadowRangeLevel {
    let levels = textureNumLevels(shadow_range);
    let level = u32(clamp(ceil(log2(max(extent / 4.0, 1.0))), 0.0, f32(levels - 1u)));
    // From level 0's size: a size query with a level that differs across invocations is not reliable on every
    // driver (lavapipe answers one invocation's).
    let size = max(vec2<i32>(textureDimensions(shadow_range) >> vec2<u32>(level)), vec2<i32>(1));
    return ShadowRangeLevel(i32(level), 0.25 * exp2(-f32(level)), size - vec2<i32>(1));
}

// The least and greatest occluder depth over the footprint of the stretch between map coordinates a and b, at a
// level where that spans at most two blocks per side: the dilated texel of its first block covers them.
fn shadow_range_over(a: vec2<f32>, b: vec2<f32>, at: ShadowRangeLevel) -> vec2<f32> {
    let lo = min(a, b) * (1.0 / shadow.params.x) - vec2<f32>(1.0);
    let first = clamp(vec2<i32>(floor(lo * at.inverse_block)), vec2<i32>(0), at.last);
    return textureLoad(shadow_range, first, at.level).xy;
}
