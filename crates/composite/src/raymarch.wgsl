// The baseline: a per-pixel ray march of the in-scattering integral, as most engines do it. N evenly spaced steps
// over the part of the view ray in front of the scene that is inside the light's bounding sphere and, for a spot,
// its cone — the same volume the planes are limited to, so that the comparison is fair — optionally jittered per
// pixel and frame (interleaved gradient noise).

@group(3) @binding(0) var scene_depth: texture_depth_2d;

// Inside the forward cone of half-angle c about `axis`: |d × axis|² ≤ sin²c |d|² in front of the light. The
// cross-product form keeps f32 precision for narrow cones, where 1 − cos²c would cancel.
fn in_forward_cone(p: vec3<f32>, axis: vec3<f32>, sin2: f32) -> bool {
    let d = p - light.position.xyz;
    let across = cross(d, axis);
    return dot(d, axis) > 0.0 && dot(across, across) <= sin2 * dot(d, d);
}

// The part of [t0, t1] along the ray where it is inside the spot's cone (one interval: the cone is convex), padded
// by 1% against rounding; an empty interval has x > y. The quadratic (d·a)² − cos²c |d|² = 0 of the double cone is
// written as sin²c |d|² − |d × a|² = 0, again so that narrow cones keep their precision.
fn clip_to_cone(origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32) -> vec2<f32> {
    let axis = -light.to_local_z.xyz;
    let one_minus_cos = light.cone.y;
    let sin2 = one_minus_cos * (2.0 - one_minus_cos);
    let w = origin - light.position.xyz;
    let wx = cross(w, axis);
    let dx = cross(dir, axis);
    let a = sin2 * dot(dir, dir) - dot(dx, dx);
    let b = 2.0 * (sin2 * dot(w, dir) - dot(wx, dx));
    let c = sin2 * dot(w, w) - dot(wx, wx);
    var points = array<f32, 4>(t0, t1, t1, t1);
    var n = 2;
    let disc = b * b - 4.0 * a * c;
    if abs(a) > 1e-12 && disc >= 0.0 {
        let q = -0.5 * (b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
        let r0 = q / a;
        let r1 = select(r0, c / q, q != 0.0);
        let lo = min(r0, r1);
        let hi = max(r0, r1);
        if lo > t0 && lo < t1 { points[n] = lo; n += 1; }
        if hi > t0 && hi < t1 { points[n] = hi; n += 1; }
    } else if abs(a) <= 1e-12 && b != 0.0 {
        let r = -c / b;
        if r > t0 && r < t1 { points[n] = r; n += 1; }
    }
    // Sort the (at most four) points.
    for (var i = 0; i < 4; i++) {
        for (var j = i + 1; j < 4; j++) {
            if points[j] < points[i] {
                let tmp = points[i];
                points[i] = points[j];
                points[j] = tmp;
            }
        }
    }
    var start = t1;
    var end = t0;
    for (var i = 0; i < 3; i++) {
        let lo = points[i];
        let hi = points[i + 1];
        if hi > lo && in_forward_cone(origin + dir * (0.5 * (lo + hi)), axis, sin2) {
            start = min(start, lo);
            end = max(end, hi);
        }
    }
    let pad = 0.01 * (end - start);
    return vec2<f32>(max(t0, start - pad), min(t1, end + pad));
}

fn interleaved_gradient_noise(pixel: vec2<f32>, frame_index: f32) -> f32 {
    let p = pixel + 5.588238 * frame_index;
    return fract(52.9829189 * fract(0.06711056 * p.x + 0.00583715 * p.y));
}

@fragment
fn fs_raymarch(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = in.clip.xy;
    let ndc = vec2<f32>(pixel.x / frame.viewport.x * 2.0 - 1.0, 1.0 - pixel.y / frame.viewport.y * 2.0);
    let depth = textureLoad(scene_depth, vec2<i32>(pixel), 0);
    let camera = frame.camera.xyz;
    let ray = frame.ray_centre.xyz + ndc.x * frame.ray_x.xyz + ndc.y * frame.ray_y.xyz;
    let stretch = length(ray);
    let dir = ray / stretch;
    // View depth of the scene (the far plane where nothing was drawn), then distance along the ray.
    let far = frame.viewport.w;
    let denominator = depth + frame.depth_from_ndc.x;
    var view_depth = far;
    if depth < 1.0 && denominator < 0.0 {
        view_depth = min(frame.depth_from_ndc.y / denominator, far);
    }
    var t1 = view_depth * stretch;
    var t0 = 0.0;
    // Clip to the light's bounding sphere.
    let bound = light.extra.w;
    if bound > 0.0 {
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
    if light.position.w == 0.0 && t1 > t0 {
        let clipped = clip_to_cone(camera, dir, t0, t1);
        t0 = clipped.x;
        t1 = clipped.y;
    }
    if t1 <= t0 {
        return vec4<f32>(0.0);
    }
    let steps = frame.march.x;
    let dt = (t1 - t0) / steps;
    var offset = 0.5;
    if frame.march.y != 0.0 {
        offset = interleaved_gradient_noise(pixel, frame.march.z);
    }
    var sum = vec3<f32>(0.0);
    for (var i = 0.0; i < steps; i += 1.0) {
        let p = camera + dir * (t0 + (i + offset) * dt);
        var h = 1.0;
        if light.extra.z != 0.0 {
            h = shadow_visibility_tap(p);
        }
        sum += sample_weight_density(p) * intensity_towards(direction_from_light(p)) * h;
    }
    return vec4<f32>(sum * dt * light.emission.w * frame.camera.w, 1.0);
}
