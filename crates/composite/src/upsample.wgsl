// In-scattering rendered at a reduced resolution (the same view, fewer texels), brought back to full resolution by nearest-depth
// upsampling (shafts_composite::upsample::upsample_pixel in Rust): bilinear between the four nearest reduced
// texels where their depths all agree with the pixel's to within DEPTH_TOLERANCE (relative, in view depth);
// otherwise, at a silhouette, the texels of the 3×3 around the pixel whose depths agree, and with none, the one
// whose depth is nearest, so that a shaft does not bleed across a silhouette. Added onto the full-resolution
// scatter target.

@group(3) @binding(0) var full_depth: texture_depth_2d;
@group(3) @binding(1) var reduced_depth: texture_depth_2d;
@group(3) @binding(2) var reduced_color: texture_2d<f32>;

const DEPTH_TOLERANCE: f32 = 0.1;

fn reduced_gap(tap: vec2<i32>, z: f32) -> f32 {
    return abs(view_depth(textureLoad(reduced_depth, tap, 0)) - z);
}

@fragment
fn fs_upsample(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    let size = vec2<i32>(textureDimensions(reduced_color));
    let scale = vec2<f32>(size) / vec2<f32>(textureDimensions(full_depth));
    let q = (vec2<f32>(pixel) + 0.5) * scale - 0.5;
    let q0 = floor(q);
    let f = q - q0;
    let base = vec2<i32>(q0);
    let z = view_depth(textureLoad(full_depth, pixel, 0));
    let tolerance = DEPTH_TOLERANCE * z;
    let weights = array<f32, 4>((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y), (1.0 - f.x) * f.y, f.x * f.y);
    var sum = vec3<f32>(0.0);
    var agree = true;
    for (var k = 0; k < 4; k++) {
        let tap = clamp(base + vec2<i32>(k & 1, k >> 1u), vec2<i32>(0), size - 1);
        sum += weights[k] * textureLoad(reduced_color, tap, 0).rgb;
        agree = agree && reduced_gap(tap, z) <= tolerance;
    }
    if agree {
        return vec4<f32>(sum, 1.0);
    }
    // A silhouette: the 3×3 texels around the one under the pixel, those whose depth agrees with the pixel's
    // weighted by a tent about q; with none agreeing, the one whose depth is nearest.
    let centre = clamp(vec2<i32>(floor(q + 0.5)), vec2<i32>(0), size - 1);
    var matched = vec3<f32>(0.0);
    var matched_weight = 0.0;
    var nearest = vec3<f32>(0.0);
    var nearest_gap = 3.4e38;
    for (var k = 0; k < 9; k++) {
        let tap = clamp(centre + vec2<i32>(k % 3 - 1, k / 3 - 1), vec2<i32>(0), size - 1);
        let c = textureLoad(reduced_color, tap, 0).rgb;
        let gap = reduced_gap(tap, z);
        let d = abs(vec2<f32>(tap) - q);
        let w = max(1.5 - d.x, 0.0) * max(1.5 - d.y, 0.0);
        if gap <= tolerance && w > 0.0 {
            matched += w * c;
            matched_weight += w;
        }
        if gap < nearest_gap {
            nearest_gap = gap;
            nearest = c;
        }
    }
    if matched_weight > 0.0 {
        return vec4<f32>(matched / matched_weight, 1.0);
    }
    return vec4<f32>(nearest, 1.0);
}
