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

// G for this fragment's stretch of view ray: the 1/r² and slab length that vary fastest near the light, and for
// slab weights under a Nishita or isotropic phase the phase too (shafts_planes::geometry_factor). The slab form's
// min ray distance is in light.to_local_y.w. Slab weights under a spot integrate G over the part of the stretch
// inside the cone only, and sample I and H at that part's midpoint when the plane's point is outside the cone
// (shafts_planes::fragment_sample): a ray crossing the beam near its apex between two planes keeps its light.
struct FragmentSample {
    point: vec3<f32>,
    g: f32,
}

fn fragment_sample(world: vec3<f32>, slab: vec2<f32>) -> FragmentSample {
    var out = FragmentSample(world, 0.0);
    let v = world - frame.camera.xyz;
    let t = length(v);
    let z = dot(v, frame.forward.xyz);
    if !(z > 0.0) {
        return out;
    }
    let stretch = t / z;
    if GEOMETRY == 1u {
        let d = world - light.position.xyz;
        out.g = (slab.y - slab.x) * stretch / max(dot(d, d) + light.extra.y, MIN_DISTANCE_SQUARED);
        return out;
    }
    let d = v / t;
    var t0 = slab.x * stretch;
    var t1 = slab.y * stretch;
    if light.position.w == 0.0 {
        let clipped = clip_to_cone(frame.camera.xyz, d, t0, t1, 0.0);
        if !(clipped.y > clipped.x) {
            return out;
        }
        t0 = clipped.x;
        t1 = clipped.y;
        let one_minus_cos = light.cone.y;
        if !in_forward_cone(world, -light.to_local_z.xyz, one_minus_cos * (2.0 - one_minus_cos)) {
            out.point = frame.camera.xyz + d * (0.5 * (t0 + t1));
        }
    }
    out.g = slab_geometry(d, t0, t1);
    return out;
}

// G of slab weights over [t0, t1] along the view ray with unit direction d.
fn slab_geometry(d: vec3<f32>, t0: f32, t1: f32) -> f32 {
    let w = light.position.xyz - frame.camera.xyz;
    let b = dot(d, w);
    let c = cross(w, d);
    let hp = max(sqrt(dot(c, c) + light.extra.y), light.to_local_y.w);
    let u0 = (t0 - b) / hp;
    let u1 = (t1 - b) / hp;
    let width = atan2(u1 - u0, 1.0 + u0 * u1);
    let kind = frame.medium.z;
    if kind == 2.0 {
        return width / hp;
    }
    let xi0 = 0.7853982 + 0.5 * atan(u0);
    return 2.0 * slab_phase_integral(kind, frame.medium.w, xi0, 0.5 * width) / hp;
}

// ∫₀^ξ cos¹⁶ by the reduction formula I_n = cⁿ⁻¹s/n + (n − 1)/n I_{n−2}.
fn cos16_antiderivative(xi: f32) -> f32 {
    let s = sin(xi);
    let c = cos(xi);
    var integral = xi;
    var c_pow = c;
    for (var n = 2.0; n <= 16.0; n += 2.0) {
        integral = c_pow * s / n + (n - 1.0) / n * integral;
        c_pow *= c * c;
    }
    return integral;
}

// ∫ F(2ξ) dξ over [ξ0, ξ0 + width]: closed form from a width of 0.05, 3-point Gauss–Legendre below.
fn slab_phase_integral(kind: f32, k: f32, xi0: f32, width: f32) -> f32 {
    if kind == 1.0 {
        return width / (4.0 * 3.1415927);
    }
    if width >= 0.05 {
        return k * (width + 9.0 * (cos16_antiderivative(xi0 + width) - cos16_antiderivative(xi0)));
    }
    let mid = xi0 + 0.5 * width;
    let half = 0.5 * width;
    let lobe = vec3<f32>(
        pow16(cos(mid - 0.7745967 * half)),
        pow16(cos(mid)),
        pow16(cos(mid + 0.7745967 * half)),
    );
    return k * half * dot(vec3<f32>(0.5555556, 0.8888889, 0.5555556), vec3<f32>(1.0) + 9.0 * lobe);
}

fn pow16(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    return x8 * x8;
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
    var point = in.world;
    var xi = in.weight;
    if !FRAGMENT_WEIGHTS && GEOMETRY != 0u {
        let sample = fragment_sample(in.world, in.slab);
        point = sample.point;
        xi *= sample.g;
    }
    let intensity = intensity_towards(direction_from_light(point));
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
        h = shadow_visibility_tap(point);
    }
    return vec4<f32>(intensity * (xi * h * light.emission.w * frame.camera.w), 1.0);
}
