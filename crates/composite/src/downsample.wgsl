// The scene depth at a reduced resolution, for in-scattering rendered at 1/divisor of the image's size: each
// texel takes the nearest (smallest) or, in a checkerboard, the farthest depth of the full-resolution pixels in
// its footprint (shafts_composite::downsample::footprint_depth in Rust), so that any 2×2 texels hold both sides of
// a silhouette for the nearest-depth upsample. Written as the reduced depth attachment.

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
    let farthest = ((texel.x + texel.y) & 1) != 0;
    var nearest = 1.0;
    var far = 0.0;
    for (var y = lo.y; y < hi.y; y++) {
        for (var x = lo.x; x < hi.x; x++) {
            let d = textureLoad(full_depth, vec2<i32>(x, y), 0);
            nearest = min(nearest, d);
            far = max(far, d);
        }
    }
    return select(nearest, far, farthest);
}
