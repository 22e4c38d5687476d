// The baseline: a per-pixel ray march of the in-scattering integral, as most engines do it. N evenly spaced steps
// over the part of the view ray in front of the scene that is inside the light's bounding sphere and, for a spot,
// its cone — the same volume the planes are limited to, so that the comparison is fair — and inside the fog
// volumes when there are any, optionally jittered per pixel and frame (interleaved gradient noise). A directional
// light is marched over the fog volumes (it lights nothing elsewhere). Its CPU twin is
// shafts_render::auto::ray_march.

@group(3) @binding(0) var scene_depth: texture_depth_2d;

fn interleaved_gradient_noise(pixel: vec2<f32>, frame_index: f32) -> f32 {
    let p = pixel + 5.588238 * frame_index;
    return fract(52.9829189 * fract(0.06711056 * p.x + 0.00583715 * p.y));
}

@fragment
fn fs_raymarch(in: FullscreenOut) -> @location(0) vec4<f32> {
    // The target is the image or a reduced copy of it (the same view in fewer texels): NDC from its own size.
    let pixel = in.clip.xy;
    let size = vec2<f32>(textureDimensions(scene_depth));
    let ndc = vec2<f32>(pixel.x / size.x * 2.0 - 1.0, 1.0 - pixel.y / size.y * 2.0);
    let depth = textureLoad(scene_depth, vec2<i32>(pixel), 0);
    let camera = frame.camera.xyz;
    let ray = frame.ray_centre.xyz + ndc.x * frame.ray_x.xyz + ndc.y * frame.ray_y.xyz;
    let stretch = length(ray);
    let dir = ray / stretch;
    // View depth of the scene (the far plane where nothing was drawn), then distance along the ray.
    var t1 = linear_view_depth(depth, vec3<f32>(frame.depth_from_ndc.xy, frame.viewport.w)) * stretch;
    var t0 = 0.0;
    // Clip to the fog volumes.
    let span = fog_span(camera, dir, t0, t1);
    t0 = span.x;
    t1 = span.y;
    if light_is_directional() {
        return vec4<f32>(march_directional(pixel, camera, dir, t0, t1), 1.0);
    }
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
    let spot_map = shadow.light.w == 1.0;
    let clip_origin = shadow.view_proj[0] * vec4<f32>(camera, 1.0);
    let clip_step = shadow.view_proj[0] * vec4<f32>(dir, 0.0);
    let sigma_t = frame.medium.x;
    let bounded = fog_is_bounded();
    var sum = vec3<f32>(0.0);
    for (var i = 0.0; i < steps; i += 1.0) {
        let t = t0 + (i + offset) * dt;
        var h = 1.0;
        if shadows {
            if spot_map {
                h = shadow_visibility_tap_clip(clip_origin + t * clip_step);
            } else {
                h = shadow_visibility_tap(camera + dir * t);
            }
        }
        let along = t + b;
        let r2 = along * along + h2;
        let r = sqrt(r2);
        var cos_alpha = 1.0;
        if r > 0.0 && t > 0.0 {
            cos_alpha = -along / r;
        }
        var attenuation = exp(-sigma_t * (t + r));
        if bounded {
            let p = camera + dir * t;
            attenuation = fog_density(p) * exp(-sigma_t * fog_optical_length(camera, dir, 0.0, t))
                * fog_transmittance_between(light.position.xyz, p);
        }
        let density = frame.medium.y * phase(cos_alpha) * attenuation * range_window(r)
            / max(r2 + light_radius_squared(), MIN_DISTANCE_SQUARED);
        var local = local_origin + t * local_step;
        if !(r > 0.0) {
            local = vec3<f32>(0.0, 0.0, -1.0);
        }
        sum += density * intensity_towards_local(local) * h;
    }
    return vec4<f32>(sum * dt * light_volumetric_multiplier() * frame_exposure(), 1.0);
}

// A directional light's march over [t0, t1] (already clipped to the fog volumes): σ_s F(α) E Σ density H
// e^{−σ_t τ_view} e^{−σ_t τ_sun} Δt, with α fixed by the ray and the light's direction. The map is orthographic
// and the same one-layer lookup as a spot's.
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
    let sigma_t = frame.medium.x;
    var sum = 0.0;
    for (var i = 0.0; i < steps; i += 1.0) {
        let t = t0 + (i + offset) * dt;
        var h = 1.0;
        if shadows {
            h = shadow_visibility_tap_clip(clip_origin + t * clip_step);
        }
        let p = camera + dir * t;
        sum += h * fog_density(p) * exp(-sigma_t * fog_optical_length(camera, dir, 0.0, t))
            * fog_transmittance_from_infinity(p, travel);
    }
    let scale = frame.medium.y * phase(dot(travel, -dir)) * dt * light_volumetric_multiplier() * frame_exposure();
    return light.emission.rgb * (sum * scale);
}
