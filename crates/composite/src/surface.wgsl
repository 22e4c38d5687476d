// The surface pass: the first term of eq. (1), I_o β(T). Each light's pass adds its diffuse light, shadowed and
// masked by its map, attenuated by the medium on the way in (e^{−σr}) and on the way to the camera (β(T)).

struct Instance {
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    // rgb: linear base colour factor; a: 1 when a base-colour texture is bound.
    base_color: vec4<f32>,
}

// Every instance's, indexed by the draw's instance index (one storage buffer for the scene).
@group(3) @binding(0) var<storage, read> instances: array<Instance>;
@group(3) @binding(1) var base_texture: texture_2d<f32>;
@group(3) @binding(2) var base_sampler: sampler;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) base_color: vec4<f32>,
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @builtin(instance_index) index: u32,
) -> VertexOut {
    let instance = instances[index];
    let world = instance.model * vec4<f32>(position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = (instance.normal * vec4<f32>(normal, 0.0)).xyz;
    out.uv = uv;
    out.base_color = instance.base_color;
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var albedo = in.base_color.rgb;
    if in.base_color.a != 0.0 {
        albedo *= textureSample(base_texture, base_sampler, in.uv).rgb;
    }
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let to_light = light.position.xyz - in.world;
    let r2 = dot(to_light, to_light);
    let r = sqrt(r2);
    let l = to_light / max(r, 1e-20);
    let cos_in = max(dot(n, l), 0.0);
    var radiance = albedo * light.to_local_x.w;
    if cos_in > 0.0 {
        // Offset along the normal by about a shadow texel at this distance, against acne.
        let offset = n * (3.0 * r * shadow.params.x);
        let visibility = shadow_visibility(in.world + offset);
        let irradiance = intensity_towards(-l) * range_window(r) * exp(-frame.medium.x * r)
            / max(r2 + light.extra.y, MIN_DISTANCE_SQUARED) * cos_in * visibility;
        radiance += albedo / PI * irradiance;
    }
    let t = distance(frame.camera.xyz, in.world);
    return vec4<f32>(radiance * exp(-frame.medium.x * t) * frame.camera.w, 1.0);
}
