// Output: surfaces + in-scattering (already exposed; upsampled here when it was drawn at a reduced resolution and
// not kept apart), optional bloom, ACES filmic tone curve (Narkowicz's fit),
// and sRGB encoding when the target format does not do it.

struct TonemapParams {
    // x: bloom strength; y: 1 / bloom levels; z: unused; w: 1 for no tone curve.
    settings: vec4<f32>,
    // xyz: nearest_depth_upsample's depth_params (the projection's P[2][2] and P[3][2], the far plane).
    depth: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: TonemapParams;
@group(0) @binding(1) var surface_color: texture_2d<f32>;
@group(0) @binding(2) var scatter_color: texture_2d<f32>;
@group(0) @binding(3) var bloom_color: texture_2d<f32>;
@group(0) @binding(4) var edge_sampler: sampler;
@group(0) @binding(5) var full_depth: texture_depth_2d;
@group(0) @binding(6) var reduced_depth: texture_depth_2d;
@group(0) @binding(7) var reduced_color: texture_2d<f32>;
// The refinement mask (refine.wgsl): 0 where a pixel was drawn again at full resolution.
@group(0) @binding(8) var refine_mask: texture_depth_2d;

// The variants (tonemap::variant). Where I_s is: added to the surfaces by the scattering passes (none of the
// first three); kept apart in its own target; at a reduced resolution, upsampled here (nearest_depth.wgsl); and
// so with the pixels whose upsample is unsure left out, as they were drawn again at full resolution into the
// surfaces (upsample_needs_refinement, read from the refinement mask). Then bloom mixed in, and sRGB encoded here
// for a target format that does not encode it. A variant does not carry the code of the others (it slows
// llvmpipe's shader even where a branch is not taken).
override SEPARATE_SCATTER: bool = false;
override INLINE_UPSAMPLE: bool = false;
override REFINED_UPSAMPLE: bool = false;
override BLOOM: bool = false;
override ENCODE_SRGB: bool = false;

fn aces(x: vec3<f32>) -> vec3<f32> {
    let a = 2.51;
    let b = 0.03;
    let c = 2.43;
    let d = 0.59;
    let e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_tonemap(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    var hdr = textureLoad(surface_color, pixel, 0).rgb;
    if SEPARATE_SCATTER {
        hdr += textureLoad(scatter_color, pixel, 0).rgb;
    } else if INLINE_UPSAMPLE {
        let refined = REFINED_UPSAMPLE && textureLoad(refine_mask, pixel, 0) == 0.0;
        if !refined {
            hdr += nearest_depth_upsample(pixel, full_depth, reduced_depth, reduced_color, edge_sampler, params.depth.xyz);
        }
    }
    if BLOOM {
        let bloom = textureSampleLevel(bloom_color, edge_sampler, in.uv, 0.0).rgb * params.settings.y;
        hdr = mix(hdr, bloom, params.settings.x);
    }
    var mapped = aces(max(hdr, vec3<f32>(0.0)));
    if params.settings.w != 0.0 {
        mapped = clamp(hdr, vec3<f32>(0.0), vec3<f32>(1.0));
    }
    if ENCODE_SRGB {
        mapped = srgb_encode(mapped);
    }
    return vec4<f32>(mapped, 1.0);
}
