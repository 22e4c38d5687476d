// The scene depth at a reduced resolution, for in-scattering rendered at 1/divisor of the image's size: each
// texel takes the nearest (smallest) depth of the full-resolution pixels in its footprint, so that no reduced ray
// or plane fragment reaches past a surface seen there (shafts_composite::downsample::nearest_footprint_depth in
// Rust). Written as the reduced depth attachment.

@group(3) @binding(0) var full_depth: texture_depth_2d;

// The first full-resolution pixel of reduced texel `texel`'s footprint: the footprint of texel i is
// [footprint_start(i), footprint_start(i + 1)), a partition of the image.
fn footprint_start(texel: vec2<i32>, full: vec2<i32>, reduced: vec2<i32>) -> vec2<i32> {
    return min((texel * full) / reduced, full);
}

@fragment
fn fs_downsample_depth(in: FullscreenOut) -> @builtin(frag_depth) f32 {
    let full = vec2<i32>(textureDimensions(full_depth));
    let divisor = i32(frame.march.w);
    let reduced = (full + divisor - 1) / divisor;
    let texel = vec2<i32>(in.clip.xy);
    let lo = footprint_start(texel, full, reduced);
    let hi = footprint_start(texel + 1, full, reduced);
    var nearest = 1.0;
    for (var y = lo.y; y < hi.y; y++) {
        for (var x = lo.x; x < hi.x; x++) {
            nearest = min(nearest, textureLoad(full_depth, vec2<i32>(x, y), 0));
        }
    }
    return nearest;
}
