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

// Where `world` falls in the map: uv in xy, reference depth in z, layer in w; w < 0 when outside (lit).
fn shadow_lookup(world: vec3<f32>) -> vec4<f32> {
    var layer = 0u;
    if shadow.light.w == 2.0 {
        layer = shadow_cube_face(world - shadow.light.xyz);
    }
    return shadow_lookup_clip(shadow.view_proj[layer] * vec4<f32>(world, 1.0), layer);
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
    let at = shadow_lookup_clip(clip, 0u);
    if at.w < 0.0 {
        return 1.0;
    }
    return textureSampleCompareLevel(shadow_map, shadow_sampler, at.xy, 0u, at.z);
}

// (2r + 1)² filtered comparisons, r = params.y: what surfaces use.
fn shadow_visibility(world: vec3<f32>) -> f32 {
    if shadow.light.w == 0.0 {
        return 1.0;
    }
    let at = shadow_lookup(world);
    if at.w < 0.0 {
        return 1.0;
    }
    let uv = at.xy;
    let layer = u32(at.w);
    let depth = at.z;
    let radius = i32(shadow.params.y);
    if radius <= 0 {
        return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, layer, depth);
    }
    var lit = 0.0;
    var taps = 0.0;
    for (var y = -radius; y <= radius; y++) {
        for (var x = -radius; x <= radius; x++) {
            let offset = vec2<f32>(f32(x), f32(y)) * shadow.params.x;
            lit += textureSampleCompareLevel(shadow_map, shadow_sampler, uv + offset, layer, depth);
            taps += 1.0;
        }
    }
    return lit / taps;
}
