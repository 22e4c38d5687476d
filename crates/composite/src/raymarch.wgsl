// The baseline: a per-pixel ray march of the in-scattering integral, as most engines do it. N evenly spaced steps
// over the part of the view ray in front of the scene that is inside the light's bounding sphere and, for a spot,
// its cone — the same volume the planes are limited to, so that the comparison is fair — optionally jittered per
// pixel and frame (interleaved gradient noise).

@group(3) @binding(0) var scene_depth: texture_depth_2d;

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
        let clipped = clip_to_cone(camera, dir, t0, t1, 0.01);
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
