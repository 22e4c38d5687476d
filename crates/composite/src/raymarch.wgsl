// The baseline: a per-pixel ray march of the in-scattering integral, as most engines do it. N evenly spaced steps
// over the part of the view ray in front of the scene that is inside the light's bounding sphere and, for a spot,
// its cone — the same volume the planes are limited to, so that the comparison is fair — and inside the fog
// volumes when there are any, optionally jittered per pixel and frame (interleaved gradient noise). A directional
// light is marched over the fog volumes (it lights nothing elsewhere), in its own entry point: where H changes
// between two of its steps the edge is placed by bisection (edge_correction), and where two steps agree but the
// map's depth range pyramid says H may change between them, or in the half-steps at the ends, STRETCH_TAPS taps
// measure it (stretch_correction), so that the shadows of window frames and table legs thinner than a step are
// not missed. Its CPU twin is shafts_render::auto::ray_march.

@group(3) @binding(0) var scene_depth: texture_depth_2d;

fn interleaved_gradient_noise(pixel: vec2<f32>, frame_index: f32) -> f32 {
    let p = pixel + 5.588238 * frame_index;
    return fract(52.9829189 * fract(0.06711056 * p.x + 0.00583715 * p.y));
}

// Bisection taps that place a shadow edge found between two steps (raymarch::EDGE_BISECTIONS).
override EDGE_BISECTIONS: f32 = 4.0;
// Taps across a stretch between two steps that agree but whose footprint in a one-layer map holds an edge
// (raymarch::STRETCH_TAPS).
override STRETCH_TAPS: f32 = 8.0;
// A spot or point light's march in a medium bounded by fog volumes: the pipeline that sets the volumes up once per
// pixel. fs_raymarch's other pipeline, for a medium that fills space, carries none of it.
override BOUNDED_MEDIUM: bool = false;
// With BOUNDED_MEDIUM, a medium of one fog volume that holds the light (shafts_model::FogVolumes::only_one_holds):
// the way to the light from any point of the volume lies in it, a box being convex, and the points outside it
// have no density, so τ towards the light is the density times r, without the slab method at each step.
override LIGHT_IN_ONLY_VOLUME: bool = false;
// A point light's march, whose shadow map has six layers; a spot's has one, looked up from clip coordinates
// stepped along the ray.
override CUBE_SHADOWS: bool = false;
// Whether each unjittered step takes the mean of the map over its stretch's footprint in it (step_intensity): a
// point light's latitude–longitude map, which has no epipolar table (shafts_render::auto::ray_march).
override FOOTPRINT_MEAN: bool = false;

// The most lookups of step_intensity.
const STEP_MAX_TAPS: f32 = 64.0;

// I over one step's stretch, from a to b in the light's frame (affine in t), whose map coordinates are `texels`
// texels apart (texels_between): I towards the step's point `local` where that is at most one, otherwise the mean
// of K = min(⌈texels⌉, STEP_MAX_TAPS) lookups evenly spaced over the stretch, each at lod log₂(texels / K), so
// that together they cover its footprint (the planes' stretch_intensity, whose weighting the step's density at
// its point stands for here; shafts_render::auto::ray_march).
fn step_intensity(local: vec3<f32>, a: vec3<f32>, b: vec3<f32>, texels: f32) -> vec3<f32> {
    if !(texels > 1.0) {
        return intensity_towards_local(local);
    }
    let taps = min(ceil(texels), STEP_MAX_TAPS);
    let lod = log2(texels / taps);
    var sum = vec3<f32>(0.0);
    for (var k = 0.0; k < taps; k += 1.0) {
        sum += intensity_towards_local_lod(mix(a, b, (k + 0.5) / taps), lod);
    }
    return sum / taps;
}


// H at ray parameter t in the directional light's map, from the clip coordinates stepped along the ray.
fn march_visibility(clip_origin: vec4<f32>, clip_step: vec4<f32>, t: f32) -> f32 {
    return shadow_visibility_tap_clip(clip_origin + t * clip_step);
}

// Between two steps at ta and tb, with H = ha and hb: where `edge` (H changes between them), the point where H
// crosses their mean, placed by EDGE_BISECTIONS taps; otherwise the lit fraction of the stretch, from
// STRETCH_TAPS taps at the midpoints of equal parts of it (stretch_visibility). One loop of taps for both, so that
// a SIMD batch with either runs as many taps as the longer needs, not both bodies.
fn march_edge_or_stretch(clip_origin: vec4<f32>, clip_step: vec4<f32>, ta: f32, tb: f32, ha: f32, hb: f32,
                         edge: bool) -> f32 {
    let middle = 0.5 * (ha + hb);
    var lo = ta;
    var hi = tb;
    var lit = 0.0;
    let taps = select(STRETCH_TAPS, EDGE_BISECTIONS, edge);
    for (var k = 0.0; k < taps; k += 1.0) {
        let t = select(ta + (k + 0.5) / STRETCH_TAPS * (tb - ta), 0.5 * (lo + hi), edge);
        let h = march_visibility(clip_origin, clip_step, t);
        lit += h;
        // Where H at t is on ha's side, the edge lies beyond t.
        let beyond = (h > middle) == (ha > middle);
        lo = select(lo, t, beyond);
        hi = select(t, hi, beyond);
    }
    return select(lit / STRETCH_TAPS, 0.5 * (lo + hi), edge);
}

// The midpoint sum gives each step the H of its sample over its whole stretch [t0 + i dt, t0 + (i + 1) dt]. Where
// H changes between steps i − 1 and i, the edge lies at `edge`, not at the stretches' boundary t0 + i dt: the
// stretch between the two belongs to the other side. This is that correction, in units of the sum (× dt later),
// with the integrand there taken as the mean of the two steps'.
fn edge_correction(edge: f32, boundary: f32, dt: f32, ha: f32, hb: f32) -> f32 {
    return (ha - hb) * (edge - boundary) / dt;
}

// The lit fraction of the stretch between two steps at ta and tb, from STRETCH_TAPS taps at the midpoints of equal
// parts of it.
fn stretch_visibility(clip_origin: vec4<f32>, clip_step: vec4<f32>, ta: f32,
                      tb: f32) -> f32 {
    var lit = 0.0;
    for (var k = 0.0; k < STRETCH_TAPS; k += 1.0) {
        lit += march_visibility(clip_origin, clip_step, ta + (k + 0.5) / STRETCH_TAPS * (tb - ta));
    }
    return lit / STRETCH_TAPS;
}

// The correction, in units of the sum, for a stretch [ta, tb] between two steps that splits at `boundary` into the
// steps' shares (H = ha and hb) but is lit by `fraction` of its length.
fn stretch_correction(fraction: f32, ta: f32, tb: f32, boundary: f32, dt: f32, ha: f32, hb: f32) -> f32 {
    return (fraction * (tb - ta) - ha * (boundary - ta) - hb * (tb - boundary)) / dt;
}

// The pixel's view ray: its direction and the part of it in front of the scene and inside the fog volumes.
struct ViewRay {
    dir: vec3<f32>,
    t0: f32,
    t1: f32,
}

fn view_ray(pixel: vec2<f32>) -> ViewRay {
    // The target is the image or a reduced copy of it (the same view in fewer texels): NDC from its own size.
    let size = vec2<f32>(textureDimensions(scene_depth));
    let ndc = vec2<f32>(pixel.x / size.x * 2.0 - 1.0, 1.0 - pixel.y / size.y * 2.0);
    let depth = textureLoad(scene_depth, vec2<i32>(pixel), 0);
    let ray = frame.ray_centre.xyz + ndc.x * frame.ray_x.xyz + ndc.y * frame.ray_y.xyz;
    let stretch = length(ray);
    let dir = ray / stretch;
    // View depth of the scene (the far plane where nothing was drawn), then distance along the ray, clipped to the
    // fog volumes.
    let t1 = linear_view_depth(depth, vec3<f32>(frame.depth_from_ndc.xy, frame.viewport.w)) * stretch;
    let span = fog_span(frame.camera.xyz, dir, 0.0, t1);
    return ViewRay(dir, span.x, span.y);
}

// A fog volume as a spot or point light's march sees it, set up once per pixel: its density, the view ray's
// interval in it, and the ray and the light in its unit box.
struct MarchVolume {
    view_in: vec2<f32>,
    weight: f32,
    origin: vec3<f32>,
    step: vec3<f32>,
    light: vec3<f32>,
}

fn march_volume(k: u32, camera: vec3<f32>, dir: vec3<f32>) -> MarchVolume {
    let v = frame.volumes[k];
    return MarchVolume(fog_interval(k, camera, dir), v.center.w, fog_to_unit(k, camera - v.center.xyz),
        fog_to_unit(k, dir), fog_to_unit(k, light.position.xyz - v.center.xyz));
}

// The volume's share at ray parameter t, r from the light: its density there (fog_density) and its part of τ
// along the view ray to t and from the light (fog_optical_length, fog_transmittance_between).
fn march_volume_at(v: MarchVolume, t: f32, r: f32) -> vec2<f32> {
    let density = select(0.0, v.weight, t >= v.view_in.x && t <= v.view_in.y);
    var towards_light = r;
    if !LIGHT_IN_ONLY_VOLUME {
        let o = v.origin + t * v.step;
        towards_light = r * fog_unit_extent(o, v.light - o, 1.0);
    }
    let tau = v.weight * (max(min(v.view_in.y, t) - max(v.view_in.x, 0.0), 0.0) + towards_light);
    return vec2<f32>(density, tau);
}

// A spot or point light's march.
@fragment
fn fs_raymarch(in: FullscreenOut) -> @location(0) vec4<f32> {
        let pixel = in.clip.xy;
    let view = view_ray(pixel);
    let camera = frame.camera.xyz;
    let dir = view.dir;
    var t0 = view.t0;
    var t1 = view.t1;
    // Clip to the light's bounding sphere.
    let bound = light_bound();
    if bound > 0.0 && t1 > t0 {
        let oc = camera - light.position.xyz;
        let b = dot(oc, dir);
        let c = dot(oc, oc) - bound * bound;
        let disc = b * b - c;
        if disc <= 0.0 {
            return vec4<f32>(0.0);
        }
        let s = sqrt(disc);
        t0 = max(t0, -b - s);
        t1 = min(t1, -b + s);
    }
    if light_has_cone() && t1 > t0 {
        let clipped = clip_to_cone(camera, dir, t0, t1, 0.01);
        t0 = clipped.x;
        t1 = clipped.y;
    }
    if t1 <= t0 {
        return vec4<f32>(0.0);
    }
    let steps = max(light_raymarch_steps(), 1.0);
    let dt = (t1 - t0) / steps;
    var offset = 0.5;
    if frame.march.y != 0.0 {
        offset = interleaved_gradient_noise(pixel, frame.march.z);
    }
    // Along the ray p = camera + t dir, everything the integrand needs is affine or quadratic in t, so it is set up
    // once per pixel: with w = camera − light, r² = (t + b)² + h² (h from the cross product, which does not cancel
    // next to the light), cos α = −(t + b)/r, the direction from the light in its own frame R w + t R dir, and the
    // point's clip coordinates in a spot's shadow map C w + t C dir. The terms are those of sample_weight_density
    // and intensity_towards.
    let w = camera - light.position.xyz;
    let b = dot(w, dir);
    let across = cross(w, dir);
    let h2 = dot(across, across);
    let local_origin = to_light_local(w);
    let local_step = to_light_local(dir);
    let shadows = light_casts_volumetric_shadows() && shadow.light.w != 0.0;
    let clip_origin = shadow.view_proj[0] * vec4<f32>(camera, 1.0);
    let clip_step = shadow.view_proj[0] * vec4<f32>(dir, 0.0);
    var cube: ShadowCubeRay;
    if CUBE_SHADOWS {
        cube = shadow_cube_ray(camera, dir);
    }
    let sigma_t = frame.medium.x;
    // With fog volumes, per volume and once per pixel: the view ray's interval in it (its density and τ along the
    // view ray at any t), and the ray and the light in its unit box (τ from the light by the slab method). The
    // per-step sums are fog_density, fog_optical_length and fog_transmittance_between on these.
    var count = 0u;
    // The first volume in variables of its own, the others in an array: on lavapipe, indexing a function's array
    // costs a gather per step, which the common case of one volume does without.
    var first_volume: MarchVolume;
    var more_volumes: array<MarchVolume, 7>;
    if BOUNDED_MEDIUM {
        count = fog_volume_count();
        first_volume = march_volume(0u, camera, dir);
        for (var k = 1u; k < count; k++) {
            more_volumes[k - 1u] = march_volume(k, camera, dir);
        }
    }
    // With a spot's epipolar table, each step takes the exact integral of I over its stretch
    // [t0 + i dt, t0 + (i + 1) dt] in the angle a = atan2(t + b, h) seen from the light, ΔT along the one line of
    // the table the ray maps onto, and the step's density per unit angle, density · dt/da = density r² / h, whose
    // 1/r² the angle absorbs; where the ray passes within twice the light's radius of its centre, the density
    // times the mean ΔT / Δa (shafts_render::auto::ray_march).
    var line = EpipolarLine(vec2<f32>(0.0), vec3<f32>(0.0), vec2<f32>(0.0), 0.0, 0.0, 0.0, false);
    var previous_table = vec4<f32>(0.0);
    var previous_angle = 0.0;
    let h_ray = sqrt(h2);
    let by_angle = h2 > 4.0 * max(light_radius_squared(), MIN_DISTANCE_SQUARED);
    if USE_MAP && EPIPOLAR_MAP {
        line = epipolar_line(spot_map_uv(local_origin + (0.5 * (t0 + t1)) * local_step));
        previous_table = epipolar_cumulative_on(line, spot_map_uv(local_origin + t0 * local_step));
        previous_angle = atan2(t0 + b, h_ray);
    }
    // The map coordinates of the start of step i's stretch [t0 + i dt, t0 + (i + 1) dt].
    var stretch_start_uv = vec3<f32>(0.0);
    if USE_MAP && FOOTPRINT_MEAN {
        stretch_start_uv = map_uv(local_origin + t0 * local_step);
    }
    var sum = vec3<f32>(0.0);
    for (var i = 0.0; i < steps; i += 1.0) {
        let t = t0 + (i + offset) * dt;
        var h = 1.0;
        if shadows {
            var at: vec4<f32>;
            if CUBE_SHADOWS {
                at = shadow_cube_ray_lookup(cube, w + dir * t, t);
            } else {
                at = shadow_lookup_clip(clip_origin + t * clip_step, 0u);
            }
            h = shadow_tap_at(at);
        }
        let along = t + b;
        let r2 = along * along + h2;
        let r = sqrt(r2);
        var cos_alpha = 1.0;
        if r > 0.0 && t > 0.0 {
            cos_alpha = -along / r;
        }
        var attenuation: f32;
        if BOUNDED_MEDIUM {
            // On lavapipe a loop costs each step even where it makes no trips: with one volume, FOG_VOLUMES makes
            // this one's count a constant.
            var medium = march_volume_at(first_volume, t, r);
            for (var k = 1u; k < count; k++) {
                medium += march_volume_at(more_volumes[k - 1u], t, r);
            }
            attenuation = medium.x * exp(-sigma_t * medium.y);
        } else {
            attenuation = exp(-sigma_t * (t + r));
        }
        let density = frame.medium.y * phase(cos_alpha) * attenuation * range_window(r)
            / max(r2 + light_radius_squared(), MIN_DISTANCE_SQUARED);
        if USE_MAP && EPIPOLAR_MAP {
            let end = t0 + (i + 1.0) * dt;
            let next = epipolar_cumulative_on(line, spot_map_uv(local_origin + end * local_step));
            let angle = atan2(end + b, h_ray);
            let integral = abs(next.xyz - previous_table.xyz);
            var per_step = density / max(angle - previous_angle, 1e-12);
            if by_angle {
                per_step = density * r2 / (h_ray * dt);
            }
            sum += per_step * light.emission.rgb * integral * h;
            previous_table = next;
            previous_angle = angle;
        } else {
            var local = local_origin + t * local_step;
            if !(r > 0.0) {
                local = vec3<f32>(0.0, 0.0, -1.0);
            }
            if USE_MAP && FOOTPRINT_MEAN {
                let start = local_origin + (t0 + i * dt) * local_step;
                let end = start + dt * local_step;
                let stretch_end_uv = map_uv(end);
                // A jittered step keeps its point lookup, as under a spot: the mean of I times the density at a
                // random point of the stretch is biased where both vary, which a point lookup is not.
                let texels = select(texels_between(stretch_start_uv, stretch_end_uv), 0.0, frame.march.y != 0.0);
                stretch_start_uv = stretch_end_uv;
                sum += density * step_intensity(local, start, end, texels) * h;
            } else {
                sum += density * intensity_towards_local(local) * h;
            }
        }
    }
    return vec4<f32>(sum * dt * light_volumetric_multiplier() * frame_exposure(), 1.0);
}

// A directional light's march, in a pipeline of its own so that the spot and point lights' shader does not carry
// its per-pixel set-up.
@fragment
fn fs_raymarch_directional(in: FullscreenOut) -> @location(0) vec4<f32> {
    let view = view_ray(in.clip.xy);
    return vec4<f32>(march_directional(in.clip.xy, frame.camera.xyz, view.dir, view.t0, view.t1), 1.0);
}

// A fog volume as a directional light's march sees it, set up once per pixel: its density and the view ray's
// interval in it (τ_view at any t), and, per axis of its unit box, the distances towards the sun from the ray's
// point at t to the slab's two faces, nearer and farther, each affine in t (entry + t slope, exit + t slope), so
// that τ_sun from that point (fog_unit_extent towards the sun, the slab method) costs no division per step.
struct SunVolume {
    view_in: vec2<f32>,
    weight: f32,
    entry: vec3<f32>,
    exit: vec3<f32>,
    slope: vec3<f32>,
}

fn sun_volume(k: u32, camera: vec3<f32>, dir: vec3<f32>, travel: vec3<f32>) -> SunVolume {
    let v = frame.volumes[k];
    let origin = fog_to_unit(k, camera - v.center.xyz);
    let step = fog_to_unit(k, dir);
    // The way to the sun in the unit box; a component of (nearly) zero as a tiny one, whose slab then holds the
    // whole way or none of it, as the slab method's zero case has it.
    let toward = -fog_to_unit(k, travel);
    let inverse = 1.0 / select(toward, vec3<f32>(1e-20), abs(toward) < vec3<f32>(1e-20));
    let a = (vec3<f32>(-1.0) - origin) * inverse;
    let b = (vec3<f32>(1.0) - origin) * inverse;
    return SunVolume(fog_interval(k, camera, dir), v.center.w, min(a, b), max(a, b), -step * inverse);
}

// The first volume apart from the others, as in fs_raymarch.
var<private> sun_first_volume: SunVolume;
var<private> sun_more_volumes: array<SunVolume, 7>;

// The volume's share at ray parameter t of a directional light's march: its density there and its part of τ
// along the view ray to t and towards the sun (fog_optical_length, fog_transmittance_from_infinity).
fn sun_volume_at(v: SunVolume, t: f32) -> vec2<f32> {
    let density = select(0.0, v.weight, t >= v.view_in.x && t <= v.view_in.y);
    let along = max(min(v.view_in.y, t) - max(v.view_in.x, 0.0), 0.0);
    let entry = v.entry + t * v.slope;
    let exit = v.exit + t * v.slope;
    let towards_sun = max(min(min(exit.x, exit.y), exit.z) - max(max(max(entry.x, entry.y), entry.z), 0.0), 0.0);
    return vec2<f32>(density, v.weight * (along + towards_sun));
}

// One step of a directional light's march at ray parameter t: the map lookup, H and the integrand
// density · e^{−σ_t (τ_view + τ_sun)}.
struct SunStep {
    at: vec4<f32>,
    h: f32,
    f: f32,
}

fn sun_step(t: f32, clip_origin: vec4<f32>, clip_step: vec4<f32>, shadows: bool) -> SunStep {
    var out = SunStep(vec4<f32>(0.0, 0.0, 0.0, -1.0), 1.0, 0.0);
    if shadows {
        out.at = shadow_lookup_clip(clip_origin + t * clip_step, 0u);
        out.h = shadow_tap_at(out.at);
    }
    let count = fog_volume_count();
    var medium = vec2<f32>(0.0);
    if count > 0u {
        medium = sun_volume_at(sun_first_volume, t);
    }
    // With one volume FOG_VOLUMES makes this loop's count a constant: on lavapipe a loop costs each step even
    // where it makes no trips.
    for (var k = 1u; k < count; k++) {
        medium += sun_volume_at(sun_more_volumes[k - 1u], t);
    }
    out.f = medium.x * exp(-frame.medium.x * medium.y);
    if count == 0u {
        // A medium that fills space: no light arrives from the sun through it unless it does not attenuate
        // (fog_transmittance_from_infinity).
        out.f = select(0.0, 1.0, frame.medium.x == 0.0);
    }
    return out;
}

// A directional light's march over [t0, t1] (already clipped to the fog volumes): σ_s F(α) E Σ density H
// e^{−σ_t τ_view} e^{−σ_t τ_sun} Δt, with α fixed by the ray and the light's direction. The map is orthographic
// and the same one-layer lookup as a spot's.
//
// The steps go in chunks of 32. Each step notes in the chunk's bit mask whether its stretch from the step before
// needs an edge or a stretch correction, and a loop over the set bits makes them, computing those two steps
// again. A branch costs its whole body on every invocation where the fragments of a SIMD batch execute both sides
// (lavapipe), and a loop runs only as often as its busiest lane needs: the corrections cost where they are made.
fn march_directional(pixel: vec2<f32>, camera: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32) -> vec3<f32> {
    if !(t1 > t0) {
        return vec3<f32>(0.0);
    }
    let steps = max(light_raymarch_steps(), 1.0);
    let dt = (t1 - t0) / steps;
    var offset = 0.5;
    if frame.march.y != 0.0 {
        offset = interleaved_gradient_noise(pixel, frame.march.z);
    }
    let travel = light_axis();
    let shadows = light_casts_volumetric_shadows() && shadow.light.w != 0.0;
    let clip_origin = shadow.view_proj[0] * vec4<f32>(camera, 1.0);
    let clip_step = shadow.view_proj[0] * vec4<f32>(dir, 0.0);
    // The map is orthographic, so every step's stretch spans the same map texels, and the half-steps at the ends
    // fewer: one level of the depth range pyramid serves them all (with a margin for rounding).
    let stride = abs(0.5 * dt * clip_step.xy) * (1.0 / shadow.params.x);
    let range_level = shadow_range_level(1.001 * max(stride.x, stride.y) + 2.0);
    for (var k = 0u; k < fog_volume_count(); k++) {
        let v = sun_volume(k, camera, dir, travel);
        if k == 0u {
            sun_first_volume = v;
        } else {
            sun_more_volumes[k - 1u] = v;
        }
    }
    var sum = 0.0;
    var first = SunStep(vec4<f32>(0.0), 0.0, 0.0);
    var previous = first;
    var previous_t = t0;
    for (var chunk = 0.0; chunk < steps; chunk += 32.0) {
        let end = min(chunk + 32.0, steps);
        var corrections = 0u;
        for (var i = chunk; i < end; i += 1.0) {
            let t = t0 + (i + offset) * dt;
            let step = sun_step(t, clip_origin, clip_step, shadows);
            sum += step.h * step.f;
            let edge = abs(step.h - previous.h) > 0.5;
            if i > 0.0 && shadows && (edge || shadow_lookups_may_change_at(previous.at, step.at, range_level)) {
                corrections |= 1u << u32(i - chunk);
            }
            if i == 0.0 {
                first = step;
            }
            previous = step;
            previous_t = t;
        }
        for (var bits = corrections; bits != 0u; bits &= bits - 1u) {
            let i = chunk + f32(firstTrailingBit(bits));
            let ta = t0 + (i - 1.0 + offset) * dt;
            let tb = t0 + (i + offset) * dt;
            let a = sun_step(ta, clip_origin, clip_step, shadows);
            let b = sun_step(tb, clip_origin, clip_step, shadows);
            let mean = 0.5 * (a.f + b.f);
            let edge = abs(b.h - a.h) > 0.5;
            let found = march_edge_or_stretch(clip_origin, clip_step, ta, tb, a.h, b.h, edge);
            let boundary = t0 + i * dt;
            sum += mean * select(stretch_correction(found, ta, tb, boundary, dt, a.h, b.h),
                edge_correction(found, boundary, dt, a.h, b.h), edge);
        }
    }
    if shadows {
        // The half-steps before the first step (bit 0) and after the last (bit 1), each one step's share, in one
        // loop over those that need it.
        let first_t = t0 + offset * dt;
        let start_changes =
            shadow_lookups_may_change_at(shadow_lookup_clip(clip_origin + t0 * clip_step, 0u), first.at, range_level);
        let end_changes =
            shadow_lookups_may_change_at(previous.at, shadow_lookup_clip(clip_origin + t1 * clip_step, 0u), range_level);
        for (var ends = select(0u, 1u, start_changes) | select(0u, 2u, end_changes); ends != 0u; ends &= ends - 1u) {
            let last = firstTrailingBit(ends) == 1u;
            let ta = select(t0, previous_t, last);
            let tb = select(first_t, t1, last);
            let fraction = stretch_visibility(clip_origin, clip_step, ta, tb);
            sum += select(first.f, previous.f, last) * stretch_correction(fraction, ta, tb, select(t0, t1, last), dt,
                select(0.0, previous.h, last), select(first.h, 0.0, last));
        }
    }
    let scale = frame.medium.y * phase(dot(travel, -dir)) * dt * light_volumetric_multiplier() * frame_exposure();
    return light.emission.rgb * (sum * scale);
}
