// The paper's method: sampling planes parallel to the image plane, drawn nearest first with additive blending and
// depth-tested against the scene. Per fragment: I(θ,Φ) (projective map × cone falloff × emission) × H (shadow
// map) × ξ, where ξ is the Gouraud-interpolated vertex weight or, in the fragment-weight variant, eq. (7)
// evaluated here (the paper's "programmable shaders" future work). This is shafts_planes::shade_fragment.

override FRAGMENT_WEIGHTS: bool = false;
// How the vertex weights were stored (shafts_planes::FragmentStage): 0 as is; 1 (point) or 2 (slab) divided by
// the geometry factor G, which each fragment restores (shafts_planes::geometry_factor).
override GEOMETRY: u32 = 0u;

struct PlaneIn {
    @location(0) position: vec3<f32>,
    @location(1) weight: f32,
    @location(2) slab: vec2<f32>,
    @location(3) plane: u32,
}

struct PlaneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) weight: f32,
    @location(2) @interpolate(flat) slab: vec2<f32>,
}

// G for this fragment's stretch of view ray: the 1/r² and slab length that vary fastest near the light.
// The slab form's min ray distance is in light.to_local_y.w.
fn geometry_factor(world: vec3<f32>, slab: vec2<f32>) -> f32 {
    let v = world - frame.camera.xyz;
    let t = length(v);
    let z = dot(v, frame.forward.xyz);
    if !(z > 0.0) {
        return 0.0;
    }
    let stretch = t / z;
    let eps2 = light.extra.y;
    if GEOMETRY == 1u {
        let d = world - light.position.xyz;
        return (slab.y - slab.x) * stretch / max(dot(d, d) + eps2, MIN_DISTANCE_SQUARED);
    }
    let d = v / t;
    let w = light.position.xyz - frame.camera.xyz;
    let b = dot(d, w);
    let c = cross(w, d);
    let hp = max(sqrt(dot(c, c) + eps2), light.to_local_y.w);
    let u0 = (slab.x * stretch - b) / hp;
    let u1 = (slab.y * stretch - b) / hp;
    return atan2(u1 - u0, 1.0 + u0 * u1) / hp;
}

@vertex
fn vs_plane(in: PlaneIn) -> PlaneOut {
    var out: PlaneOut;
    out.clip = frame.view_proj * vec4<f32>(in.position, 1.0);
    out.world = in.position;
    out.weight = in.weight;
    out.slab = in.slab;
    return out;
}

@fragment
fn fs_plane(in: PlaneOut) -> @location(0) vec4<f32> {
    let intensity = intensity_towards(direction_from_light(in.world));
    var xi = in.weight;
    if !FRAGMENT_WEIGHTS && GEOMETRY != 0u {
        xi *= geometry_factor(in.world, in.slab);
    }
    if FRAGMENT_WEIGHTS {
        let v = in.world - frame.camera.xyz;
        let z = dot(v, frame.forward.xyz);
        xi = 0.0;
        if z > 0.0 {
            let dt = (in.slab.y - in.slab.x) * length(v) / z;
            xi = sample_weight_density(in.world) * dt;
        }
    }
    var h = 1.0;
    if light.extra.z != 0.0 {
        h = shadow_visibility_tap(in.world);
    }
    return vec4<f32>(intensity * (xi * h * light.emission.w * frame.camera.w), 1.0);
}
