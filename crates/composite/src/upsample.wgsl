// The upsample pass: in-scattering drawn at a reduced resolution, brought back to full resolution by nearest-depth
// upsampling (nearest_depth.wgsl) into the cleared full-resolution scatter target. The refining variant leaves
// the pixels whose upsample is unsure (upsample_needs_refinement) at zero, for the ray march to draw them at full
// resolution.

@group(3) @binding(0) var full_depth: texture_depth_2d;
@group(3) @binding(1) var reduced_depth: texture_depth_2d;
@group(3) @binding(2) var reduced_color: texture_2d<f32>;
@group(3) @binding(3) var gather_sampler: sampler;

override REFINE: bool = false;

@fragment
fn fs_upsample(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.clip.xy);
    if REFINE && upsample_needs_refinement(pixel, vec2<i32>(textureDimensions(full_depth)), reduced_color) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let depth_params = vec3<f32>(frame.depth_from_ndc.xy, frame.viewport.w);
    let c = nearest_depth_upsample(pixel, full_depth, reduced_depth, reduced_color, gather_sampler, depth_params);
    return vec4<f32>(c, 1.0);
}
