// The surface pass: the first term of eq. (1), I_o β(T) (shafts_model::surface). Each light's pass adds its light
// reflected by glTF's metallic-roughness BRDF, shadowed and masked by its map, attenuated by the medium on the way
// in (e^{−σr}) and on the way to the camera (β(T)); the first light's pass also adds the ambient term and emission.

struct Instance {
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    // rgb: linear base colour factor; a: 1 when a base-colour texture is bound.
    base_color: vec4<f32>,
    // x: metallic; y: roughness; z: 1 when an emissive texture is bound; w: unused.
    surface: vec4<f32>,
    // rgb: emitted radiance factor; a: unused.
    emissive: vec4<f32>,
}

// The pass of the first light adds what belongs to no light, the ambient term and emission, and keeps β(T) in the
// target's alpha; the later lights' passes leave β(T) to their blend, which multiplies their colour by that alpha
// (surface::LATER_LIGHT_BLEND), so that the fog towards the camera is traced once a pixel.
override FIRST_LIGHT: bool = false;
// A directional light's pass, and a spot or point light's: each carries its own kind's code alone (on lavapipe a
// branch costs where it is not taken).
override DIRECTIONAL: bool = false;
// Whether the draws may have textures: the untextured instances are drawn with a pipeline that samples none.
override TEXTURED: bool = true;
// shafts_model::surface::AMBIENT.
override AMBIENT: f32 = 0.02;

// Every instance's, indexed by the draw's instance index (one storage buffer for the scene).
@group(3) @binding(0) var<storage, read> instances: array<Instance>;
@group(3) @binding(1) var base_texture: texture_2d<f32>;
@group(3) @binding(2) var base_sampler: sampler;
@group(3) @binding(3) var emissive_texture: texture_2d<f32>;

struct VertexOut {
    // Invariant: the depth pass and the light passes compute the same depth, compared LessEqual.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) base_color: vec4<f32>,
    @location(4) @interpolate(flat) surface: vec4<f32>,
    @location(5) @interpolate(flat) emissive: vec4<f32>,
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
    out.surface = instance.surface;
    out.emissive = instance.emissive;
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var albedo = in.base_color.rgb;
    if TEXTURED {
        if in.base_color.a != 0.0 {
            albedo *= textureSample(base_texture, base_sampler, in.uv).rgb;
        }
    }
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    var to_light = light.position.xyz - in.world;
    if DIRECTIONAL {
        to_light = -light_axis();
    }
    let r2 = dot(to_light, to_light);
    let r = sqrt(r2);
    let l = to_light / max(r, 1e-20);
    let v = normalize(frame.camera.xyz - in.world);
    var radiance = vec3<f32>(0.0);
    if FIRST_LIGHT {
        var emission = in.emissive.rgb;
        if TEXTURED {
            if in.surface.z != 0.0 {
                emission *= textureSample(emissive_texture, base_sampler, in.uv).rgb;
            }
        }
        radiance = albedo * AMBIENT + emission;
    }
    // What arrives from the light unshadowed, and where to look its shadow up, per light kind; then one filtered
    // lookup and one BRDF for either (a SIMD batch runs every branch any of its fragments takes, on lavapipe).
    var irradiance: vec3<f32>;
    var offset: vec3<f32>;
    if DIRECTIONAL {
        // A directional light's orthographic map: offset by about three of its texels (params.z: its width).
        offset = n * (3.0 * shadow.params.z * shadow.params.x);
        irradiance = light.emission.rgb * fog_transmittance_from_infinity(in.world, light_axis());
    } else {
        // Offset along the normal by about a shadow texel at this distance, against acne.
        offset = n * (3.0 * r * shadow.params.x);
        var transmittance = exp(-frame.medium.x * r);
        if fog_is_bounded() {
            transmittance = fog_transmittance_between(light.position.xyz, in.world);
        }
        irradiance = intensity_towards(-l) * range_window(r) * transmittance
            / max(r2 + light_radius_squared(), MIN_DISTANCE_SQUARED);
    }
    if dot(n, l) > 0.0 {
        let visibility = shadow_visibility(in.world + offset);
        radiance += surface_reflectance(albedo, in.surface.x, in.surface.y, n, l, v) * irradiance * visibility;
    }
    if !FIRST_LIGHT {
        return vec4<f32>(radiance * frame_exposure(), 0.0);
    }
    var view_transmittance = exp(-frame.medium.x * distance(frame.camera.xyz, in.world));
    if fog_is_bounded() {
        view_transmittance = fog_transmittance_between(frame.camera.xyz, in.world);
    }
    return vec4<f32>(radiance * view_transmittance * frame_exposure(), view_transmittance);
}
