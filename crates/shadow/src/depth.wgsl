// The shadow map pass: casters' depth from the light, one face (layer) at a time.

struct Face {
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> face: Face;
@group(0) @binding(1) var<storage, read> models: array<mat4x4<f32>>;

@vertex
fn vs_main(@location(0) position: vec3<f32>, @builtin(instance_index) instance: u32) -> @builtin(position) vec4<f32> {
    return face.view_proj * models[instance] * vec4<f32>(position, 1.0);
}
