// Nearest-depth upsampling of in-scattering drawn at a reduced resolution (the same view, fewer texels), as
// functions of the textures they read, for the upsample pass and for the tone-mapping pass that upsamples inline
// (shafts_composite::upsample::upsample_pixel in Rust): the four nearest reduced texels whose view depths agree
// with the pixel's to within NEAREST_DEPTH_TOLERANCE (relative), weighted bilinearly (all four where the surface
// is smooth), and with none agreeing the one whose depth is nearest, so that a shaft does not bleed across a
// silhouette. The reduced depth alternates the nearest and the farthest depth of each texel's footprint in a
// checkerboard (downsample.wgsl), so that at a silhouette the four hold both sides of it.
//
// `depth_params`: x, y the projection's P[2][2] and P[3][2]; z the far plane.

const NEAREST_DEPTH_TOLERANCE: f32 = 0.1;

// View depth of a WebGPU depth-buffer value; the far plane where nothing was drawn
// (shafts_composite::upsample::view_depth).
fn linear_view_depth(depth: f32, depth_params: vec3<f32>) -> f32 {
    let denominator = depth + depth_params.x;
    if depth < 1.0 && denominator < 0.0 {
        return min(depth_params.y / denominator, depth_params.z);
    }
    return depth_params.z;
}

// linear_view_depth of four depth-buffer values at once (view_depth of each, in Rust).
fn linear_view_depths(depth: vec4<f32>, depth_params: vec3<f32>) -> vec4<f32> {
    let denominator = depth + depth_params.x;
    let drawn = depth < vec4<f32>(1.0) & denominator < vec4<f32>(0.0);
    let far = vec4<f32>(depth_params.z);
    return select(far, min(depth_params.y / denominator, far), drawn);
}

// `gather`: a clamp-to-edge sampler. The four reduced texels are gathered (one lookup a channel, where four texel
// loads each cost more on lavapipe); clamped to the edge, they are the texels the Rust twin clamps its taps to.
fn nearest_depth_upsample(
    pixel: vec2<i32>,
    full_depth: texture_depth_2d,
    reduced_depth: texture_depth_2d,
    reduced_color: texture_2d<f32>,
    gather: sampler,
    depth_params: vec3<f32>,
) -> vec3<f32> {
    let size = vec2<f32>(textureDimensions(reduced_color));
    let scale = size / vec2<f32>(textureDimensions(full_depth));
    let q = (vec2<f32>(pixel) + 0.5) * scale - 0.5;
    let q0 = floor(q);
    let f = q - q0;
    let z = linear_view_depth(textureLoad(full_depth, pixel, 0), depth_params);
    let tolerance = NEAREST_DEPTH_TOLERANCE * z;
    let weights = vec4<f32>((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y), (1.0 - f.x) * f.y, f.x * f.y);
    // The texel corner shared by texels q0 and q0 + 1: a gather there returns them as (0, 1), (1, 1), (1, 0),
    // (0, 0); swizzled to k = (k & 1, k >> 1).
    let corner = (q0 + 1.0) / size;
    let gaps = abs(linear_view_depths(textureGather(reduced_depth, gather, corner).wzxy, depth_params) - z);
    let red = textureGather(0, reduced_color, gather, corner).wzxy;
    let green = textureGather(1, reduced_color, gather, corner).wzxy;
    let blue = textureGather(2, reduced_color, gather, corner).wzxy;
    var matched = vec3<f32>(0.0);
    var matched_weight = 0.0;
    var nearest = vec3<f32>(0.0);
    var nearest_gap = 3.4e38;
    for (var k = 0; k < 4; k++) {
        let c = vec3<f32>(red[k], green[k], blue[k]);
        let gap = gaps[k];
        if gap <= tolerance {
            matched += weights[k] * c;
            matched_weight += weights[k];
        }
        if gap < nearest_gap {
            nearest_gap = gap;
            nearest = c;
        }
    }
    if matched_weight > 0.0 {
        return matched / matched_weight;
    }
    return nearest;
}

// Where an upsample is unsure, the in-scattering is marched again at full resolution (refine::needs_refinement in
// Rust): where the largest channels of the four reduced texels around the pixel spread by more than
// REFINE_RELATIVE_SPREAD of the largest and by more than REFINE_ABSOLUTE_SPREAD of exposed radiance, as at a
// shaft's edge or next to a light. The test takes the four texels in integers and compares their values with one
// subtraction and one product, so every pass that asks gets the same answer for the same pixel.
const REFINE_RELATIVE_SPREAD: f32 = 0.03125;
const REFINE_ABSOLUTE_SPREAD: f32 = 0.001953125;

fn upsample_needs_refinement(pixel: vec2<i32>, full_size: vec2<i32>, reduced_color: texture_2d<f32>) -> bool {
    let size = vec2<i32>(textureDimensions(reduced_color));
    // floor((p + ½) · size / full − ½) = floor(((2p + 1) · size − full) / (2 full)).
    let numerator = (2 * pixel + 1) * size - full_size;
    let denominator = 2 * full_size;
    let base = select(numerator / denominator, (numerator - denominator + 1) / denominator, numerator < vec2<i32>(0));
    var high = 0.0;
    var low = 3.4e38;
    for (var k = 0; k < 4; k++) {
        let tap = clamp(base + vec2<i32>(k & 1, k >> 1u), vec2<i32>(0), size - 1);
        let c = textureLoad(reduced_color, tap, 0).rgb;
        let v = max(c.r, max(c.g, c.b));
        high = max(high, v);
        low = min(low, v);
    }
    let spread = high - low;
    return spread > REFINE_RELATIVE_SPREAD * high && spread > REFINE_ABSOLUTE_SPREAD;
}
