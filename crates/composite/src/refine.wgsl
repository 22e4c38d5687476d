// The refinement mask: depth 0 where the upsample of the reduced in-scattering is unsure
// (upsample_needs_refinement, nearest_depth.wgsl), left at the cleared 1 elsewhere. The ray march of each light
// drawn at the reduced resolution then runs again at full resolution with an Equal test against it, so that
// early depth testing skips the pixels that need nothing, a whole SIMD batch at a time.

// The upsample's bind group (upsample.wgsl), of which the mask reads the full-resolution depth (for its size) and
// the reduced in-scattering.
@group(3) @binding(0) var full_depth: texture_depth_2d;
@group(3) @binding(2) var reduced_color: texture_2d<f32>;

@fragment
fn fs_refine_mask(in: FullscreenOut) {
    if !upsample_needs_refinement(vec2<i32>(in.clip.xy), vec2<i32>(textureDimensions(full_depth)), reduced_color) {
        discard;
    }
}
