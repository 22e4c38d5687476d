// The viewport's image (viewport_image.rs): the renderer's display texture drawn opaque over the viewport that
// egui sets for the paint callback. One triangle covers it; uv runs from 0 to 1 across it, v downwards.

@group(0) @binding(0) var image: texture_2d<f32>;
@group(0) @binding(1) var image_sampler: sampler;

struct ImageOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_image(@builtin(vertex_index) index: u32) -> ImageOut {
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return ImageOut(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0), uv);
}

@fragment
fn fs_image(in: ImageOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSampleLevel(image, image_sampler, in.uv, 0.0).rgb, 1.0);
}
