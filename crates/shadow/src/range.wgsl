// The occluders' depth range pyramid of a one-layer shadow map: texel (x, y) of level k holds the least and the
// greatest stored depth of the map's 4·2^k × 4·2^k block at (x, y) (the last texel of a row or column takes what is
// left). Level 0 is built from the map (4×4 texels per texel), each further level from the one before (2×2). Its
// dilated copy holds, per texel, the range of the pyramid's 2×2 texels from (x, y) on (clamped to the level), so that
// one lookup covers a stretch whose footprint spans two texels per side; a ray march asks that copy whether H can
// change along a stretch (visibility.wgsl, shadow_segment_may_change). The CPU twins are
// shafts_shadow::range::depth_range_pyramid and shafts_shadow::range::dilated.

@group(0) @binding(0) var depth_map: texture_depth_2d_array;
@group(0) @binding(1) var previous: texture_2d<f32>;
@group(0) @binding(2) var level_out: texture_storage_2d<rg32float, write>;

@compute @workgroup_size(8, 8)
fn from_depth(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(level_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let map_size = textureDimensions(depth_map);
    var lo = 1.0;
    var hi = 0.0;
    for (var dy = 0u; dy < 4u; dy++) {
        for (var dx = 0u; dx < 4u; dx++) {
            let p = min(id.xy * 4u + vec2<u32>(dx, dy), map_size - vec2<u32>(1u));
            let d = textureLoad(depth_map, p, 0, 0);
            lo = min(lo, d);
            hi = max(hi, d);
        }
    }
    textureStore(level_out, id.xy, vec4<f32>(lo, hi, 0.0, 0.0));
}

@compute @workgroup_size(8, 8)
fn from_level(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(level_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    // Texels 2x and 2x + 1 below; the last texel of a level also takes the odd one left over below it.
    let below = textureDimensions(previous);
    let first = id.xy * 2u;
    let last = select(min(first + vec2<u32>(1u), below - vec2<u32>(1u)), below - vec2<u32>(1u), id.xy == size - vec2<u32>(1u));
    var lo = 1.0;
    var hi = 0.0;
    for (var y = first.y; y <= last.y; y++) {
        for (var x = first.x; x <= last.x; x++) {
            let r = textureLoad(previous, vec2<u32>(x, y), 0).xy;
            lo = min(lo, r.x);
            hi = max(hi, r.y);
        }
    }
    textureStore(level_out, id.xy, vec4<f32>(lo, hi, 0.0, 0.0));
}

// The dilated copy of a level of the pyramid (`previous`, the same size as `level_out`): each texel the range of
// the 2×2 texels from it on, clamped to the level.
@compute @workgroup_size(8, 8)
fn dilate(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(level_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let last = min(id.xy + vec2<u32>(1u), size - vec2<u32>(1u));
    var lo = 1.0;
    var hi = 0.0;
    for (var y = id.y; y <= last.y; y++) {
        for (var x = id.x; x <= last.x; x++) {
            let r = textureLoad(previous, vec2<u32>(x, y), 0).xy;
            lo = min(lo, r.x);
            hi = max(hi, r.y);
        }
    }
    textureStore(level_out, id.xy, vec4<f32>(lo, hi, 0.0, 0.0));
}
