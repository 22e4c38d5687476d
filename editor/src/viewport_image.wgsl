// The viewport's image (viewport_image.rs): the renderer's display texture drawn opaque over the viewport that
// egui sets for the paint callback, by the full-screen triangle of fullscreen.wgsl (uv from 0 to 1, v downwards).

@group(0) @binding(0) var image: texture_2d<f32>;
@group(0) @binding(1) var image_sampler: sampler;

@fragment
fn fs_image(in: FullscreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSampleLevel(image, image_sampler, in.uv, 0.0).rgb, 1.0);
}
