// The shading model of shafts-model, ported line for line: phase functions, spot falloff, map projections, the
// range window, I(θ,Φ), I_p (eq. 4) and ξ (eq. 7). Passes include it before their own code.
//
// Group 0 holds the frame (camera, medium); group 1 the light and its illumination map.

struct Frame {
    view_proj: mat4x4<f32>,
    // The unnormalised view ray through NDC (x, y) is ray_centre + x ray_x + y ray_y (xyz), one metre deep along
    // `forward`.
    ray_centre: vec4<f32>,
    ray_x: vec4<f32>,
    ray_y: vec4<f32>,
    // x, y: the projection's P[2][2] and P[3][2], so that view depth = y / (ndc depth + x).
    depth_from_ndc: vec4<f32>,
    // xyz: camera position; w: exposure (a linear factor applied before writing HDR targets).
    camera: vec4<f32>,
    // x: σ_t; y: σ_s; z: phase kind (0 Nishita, 1 isotropic, 2 Henyey–Greenstein); w: K or g.
    medium: vec4<f32>,
    // x, y: target size in pixels; z: near; w: far.
    viewport: vec4<f32>,
    // x: unused; y: the ray march's jitter (0 or 1); z: frame index; w: the in-scattering's resolution divisor (1 = full).
    march: vec4<f32>,
    // xyz: the camera's unit forward direction (its local −Z in world space); w: unused.
    forward: vec4<f32>,
    // x: how many fog volumes bound the medium (0: it fills space); yzw: unused.
    fog: vec4<f32>,
    volumes: array<FogVolume, 8>,
}

// A box of medium (shafts_model::FogVolume): xyz of `center` its centre, w its density; `to_unit` the rows of the
// world-to-box rotation divided by the half-extents, so that the box is [−1, 1]³.
struct FogVolume {
    center: vec4<f32>,
    to_unit_x: vec4<f32>,
    to_unit_y: vec4<f32>,
    to_unit_z: vec4<f32>,
}

struct Light {
    // xyz: position (unused for a directional light); w: kind (0 spot, 1 point, 2 directional).
    position: vec4<f32>,
    // Rows of the world-to-light rotation (the inverse of the light's orientation). x.w: the most map texels a
    // sub-piece of the planes' cone-edge integration spans; y.w: the planes' minimum ray distance; z.w: ray-march
    // steps.
    to_local_x: vec4<f32>,
    to_local_y: vec4<f32>,
    to_local_z: vec4<f32>,
    // rgb: intensity × colour, candela; w: volumetric multiplier.
    emission: vec4<f32>,
    // x: 1 − cos(inner); y: 1 − cos(outer); z: tan(outer); w: 1 when a map is bound.
    cone: vec4<f32>,
    // x: range (0 = none); y: radius²; z: 1 when the light casts volumetric shadows; w: bounding distance.
    extra: vec4<f32>,
    // x: the widest piece, radians, of the planes' integration over a stretch under the map's epipolar table
    // (shafts_planes::FragmentStage::piece_angle); yzw: unused.
    planes: vec4<f32>,
    // xyz: the camera's coordinates in the map's epipolar table, homogeneous (uv = xy / z); w: unused
    // (shafts_model::EpipolarTable::epipole).
    epipole: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var<uniform> light: Light;
@group(1) @binding(1) var light_map: texture_2d<f32>;
// Trilinear and clamped to the edges where FILTERED_MAP, nearest (and unused) otherwise.
@group(1) @binding(2) var map_sampler: sampler;
// A spot map's integrals along the lines through the camera's image (shafts_model::EpipolarTable), which the planes
// look up where EPIPOLAR_MAP: a line a texel row, its samples along it, the last line again before the first and
// the first after the last; sampled bilinearly by map_sampler (clamped) where FILTERED_MAP, by four textureLoads
// otherwise.
@group(1) @binding(3) var epipolar_table: texture_2d<f32>;

// The shader variant without an illumination map never fetches one (a uniform map is folded into the emission).
override USE_MAP: bool = true;
// Whether the map is filtered by map_sampler, one textureSampleLevel a lookup, or by four textureLoads a level
// where the device cannot filter Rgba32Float (shafts_composite::uniforms::SharedLayouts::filtered_maps). Both are
// shafts_model::IlluminationMap::sample_lod.
override FILTERED_MAP: bool = true;
// Whether the fog-volume and directional-light terms are compiled into the hot functions (sample_weight_density,
// the planes' geometry factor): the planes' pass leaves them out for a positional light in a medium that fills
// space, where they would cost registers in its inner loops.
override GENERIC_LIGHT: bool = true;

// Whether the light's map is looked up by its epipolar table (shafts_model::EpipolarTable), which the renderer
// writes for a spot with a map where the planes restore their weights per fragment or the ray march draws it.
override EPIPOLAR_MAP: bool = false;

// The light's kind where the pipeline knows it (0 a spot, 1 a point light, 2 a directional light), so that the
// other kinds' code folds away (on lavapipe a branch costs where it is not taken); −1, the default, reads it from
// the `Light` uniform.
override LIGHT_KIND: i32 = -1;
// The number of fog volumes where the pipeline knows it, so that the loops over them unroll and a medium that
// fills space (0) carries none of their code; −1, the default, reads it from the frame (`Frame.fog.x`).
override FOG_VOLUMES: i32 = -1;
// The phase function's kind where the pipeline knows it (0 Nishita, 1 isotropic, 2 Henyey–Greenstein, as
// `Frame.medium.z`); −1, the default, reads it from the frame.
override PHASE_KIND: i32 = -1;

const PI: f32 = 3.14159265358979;

// The `Light` uniform's scalars by name (`uniforms::LightUniform` packs them into the vectors' spare lanes).

fn light_kind() -> f32 {
    if LIGHT_KIND >= 0 {
        return f32(LIGHT_KIND);
    }
    return light.position.w;
}

fn light_is_point() -> bool {
    return light_kind() == 1.0;
}

fn light_is_directional() -> bool {
    return light_kind() == 2.0;
}

// Whether the light has a cone (a spot light).
fn light_has_cone() -> bool {
    return light_kind() == 0.0;
}

// The world direction a light's local −Z points: a spot's axis, a directional light's direction of travel.
fn light_axis() -> vec3<f32> {
    return -light.to_local_z.xyz;
}

// The most texels of the map one sub-piece of the planes' cone-edge integration spans
// (shafts_planes::eval::edge_piece_texels).
fn light_edge_piece_texels() -> f32 {
    return light.to_local_x.w;
}

// The widest piece, radians, of the planes' integration over a stretch under the map's epipolar table.
fn light_stretch_piece_angle() -> f32 {
    return light.planes.x;
}

// The planes' minimum ray distance for the slab geometry factor.
fn light_min_ray_distance() -> f32 {
    return light.to_local_y.w;
}

fn light_raymarch_steps() -> f32 {
    return light.to_local_z.w;
}

fn light_volumetric_multiplier() -> f32 {
    return light.emission.w;
}

// 1 − cos of the inner and the outer cone half-angles, and tan of the outer.
fn light_one_minus_cos_inner() -> f32 {
    return light.cone.x;
}

fn light_one_minus_cos_outer() -> f32 {
    return light.cone.y;
}

fn light_tan_outer() -> f32 {
    return light.cone.z;
}

// glTF's range; 0 for none.
fn light_range() -> f32 {
    return light.extra.x;
}

// ε², the light's radius squared.
fn light_radius_squared() -> f32 {
    return light.extra.y;
}

fn light_casts_volumetric_shadows() -> bool {
    return light.extra.z != 0.0;
}

// The distance beyond which the light contributes nothing; 0 for unbounded.
fn light_bound() -> f32 {
    return light.extra.w;
}

// The linear exposure factor applied before writing HDR targets.
fn frame_exposure() -> f32 {
    return frame.camera.w;
}
const MIN_DISTANCE_SQUARED: f32 = 1e-12;

// F(α) from cos α, clamped (shafts_model::Phase::eval).
fn phase(cos_alpha: f32) -> f32 {
    let c = clamp(cos_alpha, -1.0, 1.0);
    var kind = frame.medium.z;
    if PHASE_KIND >= 0 {
        kind = f32(PHASE_KIND);
    }
    let p = frame.medium.w;
    if kind == 0.0 {
        let x = max((1.0 + c) * 0.5, 0.0);
        let x2 = x * x;
        let x4 = x2 * x2;
        return p * (1.0 + 9.0 * x4 * x4);
    }
    if kind == 1.0 {
        return 1.0 / (4.0 * PI);
    }
    let g2 = p * p;
    let denom = max(1.0 + g2 - 2.0 * p * c, 1.1920929e-7);
    return (1.0 - g2) / (4.0 * PI * denom * sqrt(denom));
}

fn to_light_local(d: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(light.to_local_x.xyz, d), dot(light.to_local_y.xyz, d), dot(light.to_local_z.xyz, d));
}

// glTF's spot falloff on 1 − cos θ (shafts_model::light::spot_falloff); 1 for point lights.
fn angular_factor(local: vec3<f32>) -> f32 {
    if !light_has_cone() {
        return 1.0;
    }
    let lateral = local.x * local.x + local.y * local.y;
    let len = sqrt(lateral + local.z * local.z);
    let forward = -local.z;
    if !(forward > 0.0) {
        return 0.0;
    }
    let omc = lateral / (len * (len + forward));
    let omc_inner = light_one_minus_cos_inner();
    let omc_outer = light_one_minus_cos_outer();
    if omc >= omc_outer {
        return 0.0;
    }
    if omc <= omc_inner {
        return 1.0;
    }
    let s = (omc_outer - omc) / (omc_outer - omc_inner);
    return s * s;
}

// Map coordinates (shafts_model::Light::map_uv): projective for spots, latitude–longitude for points.
// Returns uv in xy and 1 in z when defined, 0 in z behind a spot.
fn map_uv(local: vec3<f32>) -> vec3<f32> {
    if light_has_cone() {
        let forward = -local.z;
        if !(forward > 0.0) {
            return vec3<f32>(0.0);
        }
        let scale = 0.5 / (forward * light_tan_outer());
        return vec3<f32>(0.5 + local.x * scale, 0.5 - local.y * scale, 1.0);
    }
    let theta = atan2(sqrt(local.x * local.x + local.y * local.y), -local.z);
    let phi = atan2(local.y, local.x);
    return vec3<f32>((phi + PI) / (2.0 * PI), theta / PI, 1.0);
}

// Bilinear sample with texel centres at (i + ½)/size, clamped to the edge inside [0, 1]², zero outside
// (shafts_model::IlluminationMap::sample): one filtered lookup where FILTERED_MAP, four loads otherwise.
fn sample_map(uv: vec2<f32>) -> vec3<f32> {
    if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0) {
        return vec3<f32>(0.0);
    }
    if FILTERED_MAP {
        return textureSampleLevel(light_map, map_sampler, uv, 0.0).rgb;
    }
    let size = vec2<i32>(textureDimensions(light_map));
    let p = uv * vec2<f32>(size) - 0.5;
    let p0 = floor(p);
    let f = p - p0;
    let i0 = vec2<i32>(p0);
    let hi = size - 1;
    let a = textureLoad(light_map, clamp(i0, vec2<i32>(0), hi), 0).rgb;
    let b = textureLoad(light_map, clamp(i0 + vec2<i32>(1, 0), vec2<i32>(0), hi), 0).rgb;
    let c = textureLoad(light_map, clamp(i0 + vec2<i32>(0, 1), vec2<i32>(0), hi), 0).rgb;
    let d = textureLoad(light_map, clamp(i0 + vec2<i32>(1, 1), vec2<i32>(0), hi), 0).rgb;
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

// sample_map at mip level `level` of the map's pyramid (shafts_model::IlluminationMap::level).
fn sample_map_level(uv: vec2<f32>, level: i32) -> vec3<f32> {
    if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0) {
        return vec3<f32>(0.0);
    }
    // The level's size from level 0's: lavapipe answers textureDimensions with a level that differs between
    // neighbouring fragments wrongly.
    let base = vec2<i32>(textureDimensions(light_map, 0));
    let size = max(vec2<i32>(base.x >> u32(level), base.y >> u32(level)), vec2<i32>(1));
    let p = uv * vec2<f32>(size) - 0.5;
    let p0 = floor(p);
    let f = p - p0;
    let i0 = vec2<i32>(p0);
    let hi = size - 1;
    let a = textureLoad(light_map, clamp(i0, vec2<i32>(0), hi), level).rgb;
    let b = textureLoad(light_map, clamp(i0 + vec2<i32>(1, 0), vec2<i32>(0), hi), level).rgb;
    let c = textureLoad(light_map, clamp(i0 + vec2<i32>(0, 1), vec2<i32>(0), hi), level).rgb;
    let d = textureLoad(light_map, clamp(i0 + vec2<i32>(1, 1), vec2<i32>(0), hi), level).rgb;
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

// Trilinear: levels ⌊lod⌋ and ⌊lod⌋ + 1 mixed by the fraction, lod clamped to the pyramid
// (shafts_model::IlluminationMap::sample_lod): one filtered lookup where FILTERED_MAP, eight loads otherwise.
fn sample_map_lod(uv: vec2<f32>, lod: f32) -> vec3<f32> {
    let last = f32(textureNumLevels(light_map)) - 1.0;
    let l = clamp(lod, 0.0, last);
    if FILTERED_MAP {
        if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0) {
            return vec3<f32>(0.0);
        }
        return textureSampleLevel(light_map, map_sampler, uv, l).rgb;
    }
    let l0 = floor(l);
    let f = l - l0;
    let a = sample_map_level(uv, i32(l0));
    if f > 0.0 {
        return a + (sample_map_level(uv, i32(l0) + 1) - a) * f;
    }
    return a;
}

// I(θ,Φ) towards a world direction (unit): emission × falloff × map (shafts_model::Light::intensity_towards).
fn intensity_towards(towards: vec3<f32>) -> vec3<f32> {
    return intensity_towards_local(to_light_local(towards));
}

// intensity_towards for a direction already in the light's frame, of any positive length: the falloff and the
// map depend on its direction only.
fn intensity_towards_local(local: vec3<f32>) -> vec3<f32> {
    let factor = angular_factor(local);
    if factor <= 0.0 {
        return vec3<f32>(0.0);
    }
    var modulation = vec3<f32>(1.0);
    if USE_MAP {
        let uv = map_uv(local);
        modulation = select(vec3<f32>(0.0), sample_map(uv.xy), uv.z != 0.0);
    }
    return light.emission.rgb * factor * modulation;
}

// intensity_towards_local with the map looked up at `lod` of its pyramid (shafts_model::Light::intensity_towards_lod).
fn intensity_towards_local_lod(local: vec3<f32>, lod: f32) -> vec3<f32> {
    if !USE_MAP {
        return intensity_towards_local(local);
    }
    let factor = angular_factor(local);
    let uv = map_uv(local);
    if !(factor > 0.0) || uv.z == 0.0 {
        return vec3<f32>(0.0);
    }
    return light.emission.rgb * factor * sample_map_lod(uv.xy, lod);
}

// Texels of the map (level 0) between the map coordinates of world points a and b, the short way across a
// latitude–longitude seam; 0 where either is off the map (shafts_planes::eval::footprint_texels).
fn footprint_texels(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return texels_between(map_uv(to_light_local(a - light.position.xyz)), map_uv(to_light_local(b - light.position.xyz)));
}

// footprint_texels between two map_uv results (z 0 where off the map).
fn texels_between(uv0: vec3<f32>, uv1: vec3<f32>) -> f32 {
    if uv0.z == 0.0 || uv1.z == 0.0 {
        return 0.0;
    }
    var du = uv1.xy - uv0.xy;
    if light_is_point() {
        du.x -= round(du.x);
    }
    return length(du * vec2<f32>(textureDimensions(light_map, 0)));
}

// The fog volumes (shafts_model::volume). Without volumes the medium fills space.

fn fog_volume_count() -> u32 {
    if FOG_VOLUMES >= 0 {
        return u32(FOG_VOLUMES);
    }
    return u32(frame.fog.x);
}

fn fog_is_bounded() -> bool {
    return fog_volume_count() > 0u;
}

// [t_in, t_out] where origin + t dir is inside volume i (the slab method in the unit box); x > y when it misses
// (shafts_model::FogVolume::line_interval).
fn fog_interval(i: u32, origin: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    return fog_unit_interval(fog_to_unit(i, origin - frame.volumes[i].center.xyz), fog_to_unit(i, dir));
}

// [t_in, t_out] where o + t d is inside the unit box [−1, 1]³, the three slabs at once and without a branch (on
// lavapipe a loop over the axes with a branch per axis costs several times more); x > y when it misses. An axis
// that d is parallel to bounds nothing where o lies between its faces and makes a miss elsewhere.
fn fog_unit_interval(o: vec3<f32>, d: vec3<f32>) -> vec2<f32> {
    let parallel = d == vec3<f32>(0.0);
    let safe = select(d, vec3<f32>(1.0), parallel);
    let a = (vec3<f32>(-1.0) - o) / safe;
    let b = (vec3<f32>(1.0) - o) / safe;
    let near = select(min(a, b), vec3<f32>(-3.4e38), parallel);
    let far = select(max(a, b), vec3<f32>(3.4e38), parallel);
    let interval = vec2<f32>(max(near.x, max(near.y, near.z)), min(far.x, min(far.y, far.z)));
    return select(interval, vec2<f32>(1.0, -1.0), any(parallel & (abs(o) > vec3<f32>(1.0))));
}

// An offset or direction in volume i's unit box (its rotation and half-extents undone).
fn fog_to_unit(i: u32, v: vec3<f32>) -> vec3<f32> {
    let f = frame.volumes[i];
    return vec3<f32>(dot(f.to_unit_x.xyz, v), dot(f.to_unit_y.xyz, v), dot(f.to_unit_z.xyz, v));
}

// How much of o + s d, s in [0, limit], lies inside the unit box [−1, 1]³, in units of s (the slab method; with
// limit 1, the fraction of the segment from o to o + d). Its twin is shafts_model::FogVolume::ray_extent, which
// holds fog_to_unit to its twin too.
fn fog_unit_extent(o: vec3<f32>, d: vec3<f32>, limit: f32) -> f32 {
    let s = fog_unit_interval(o, d);
    return max(min(s.y, limit) - max(s.x, 0.0), 0.0);
}

// The density factor at p: 1 without volumes, else the summed density of the volumes holding it
// (shafts_model::FogVolumes::density_at).
fn fog_density(p: vec3<f32>) -> f32 {
    if !fog_is_bounded() {
        return 1.0;
    }
    var sum = 0.0;
    for (var i = 0u; i < fog_volume_count(); i++) {
        let v = frame.volumes[i];
        let rel = p - v.center.xyz;
        let q = vec3<f32>(dot(v.to_unit_x.xyz, rel), dot(v.to_unit_y.xyz, rel), dot(v.to_unit_z.xyz, rel));
        if all(abs(q) <= vec3<f32>(1.0)) {
            sum += v.center.w;
        }
    }
    return sum;
}

// ∫ density dt over origin + t dir (dir unit), t in [t0, t1]; t1 − t0 without volumes
// (shafts_model::FogVolumes::optical_length).
fn fog_optical_length(origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32) -> f32 {
    if !(t1 > t0) {
        return 0.0;
    }
    if !fog_is_bounded() {
        return t1 - t0;
    }
    var sum = 0.0;
    for (var i = 0u; i < fog_volume_count(); i++) {
        let s = fog_interval(i, origin, dir);
        let a = max(s.x, t0);
        let b = min(s.y, t1);
        if b > a {
            sum += frame.volumes[i].center.w * (b - a);
        }
    }
    return sum;
}

// The first entry into and the last exit from the volumes of [t0, t1] along the ray; [t0, t1] without volumes;
// x > y when it misses them (shafts_model::FogVolumes::span).
fn fog_span(origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32) -> vec2<f32> {
    if !fog_is_bounded() {
        return vec2<f32>(t0, t1);
    }
    var span = vec2<f32>(t1, t0);
    for (var i = 0u; i < fog_volume_count(); i++) {
        if !(frame.volumes[i].center.w > 0.0) {
            continue;
        }
        let s = fog_interval(i, origin, dir);
        let a = max(s.x, t0);
        let b = min(s.y, t1);
        if b > a {
            span = vec2<f32>(min(span.x, a), max(span.y, b));
        }
    }
    return span;
}

// e^{−σ_t τ} of the segment from a to b (shafts_model::Medium::transmittance_between).
fn fog_transmittance_between(a: vec3<f32>, b: vec3<f32>) -> f32 {
    let offset = b - a;
    let len = length(offset);
    if !(len > 0.0) {
        return 1.0;
    }
    return exp(-frame.medium.x * fog_optical_length(a, offset / len, 0.0, len));
}

// How much of a directional light travelling along `travel` (unit) reaches p: e^{−σ_t τ} out to infinity; 0 in a
// medium that fills space unless σ_t = 0 (shafts_model::Medium::transmittance_from_infinity).
fn fog_transmittance_from_infinity(p: vec3<f32>, travel: vec3<f32>) -> f32 {
    if frame.medium.x == 0.0 {
        return 1.0;
    }
    if !fog_is_bounded() {
        return 0.0;
    }
    return exp(-frame.medium.x * fog_optical_length(p, -travel, 0.0, 3.4e38));
}

// glTF's range window clamp(1 − (r/range)⁴, 0, 1)².
fn range_window(r: f32) -> f32 {
    if light_range() <= 0.0 {
        return 1.0;
    }
    let x = r / light_range();
    let x2 = x * x;
    let w = clamp(1.0 - x2 * x2, 0.0, 1.0);
    return w * w;
}

// ξ (eq. 7) without Δt: σ_s F(α) e^{−σ(t + r)} w(r) / (r² + ε²) at `point` (shafts_model::sample_weight). Inside
// fog volumes σ_s is the local one and σ(t + r) the paths' optical depth; a directional light has no 1/r².
fn sample_weight_density(point: vec3<f32>) -> f32 {
    let to_point = point - light.position.xyz;
    let to_camera = frame.camera.xyz - point;
    if GENERIC_LIGHT && light_is_directional() {
        if !fog_is_bounded() {
            return 0.0;
        }
        let t = length(to_camera);
        var cos_sun = 1.0;
        if t > 0.0 {
            cos_sun = dot(light_axis(), to_camera) / t;
        }
        return frame.medium.y * fog_density(point) * phase(cos_sun) * fog_transmittance_between(frame.camera.xyz, point)
            * fog_transmittance_from_infinity(point, light_axis());
    }
    if GENERIC_LIGHT && fog_is_bounded() {
        let r = length(to_point);
        let t = length(to_camera);
        var cos_alpha = 1.0;
        if r > 0.0 && t > 0.0 {
            cos_alpha = dot(to_point, to_camera) / (r * t);
        }
        return frame.medium.y * fog_density(point) * phase(cos_alpha) * fog_transmittance_between(frame.camera.xyz, point)
            * fog_transmittance_between(light.position.xyz, point) * range_window(r)
            / max(r * r + light_radius_squared(), MIN_DISTANCE_SQUARED);
    }
    let r2 = dot(to_point, to_point);
    let t2 = dot(to_camera, to_camera);
    let r = sqrt(r2);
    let t = sqrt(t2);
    var cos_alpha = 1.0;
    if r > 0.0 && t > 0.0 {
        cos_alpha = dot(to_point, to_camera) / (r * t);
    }
    return frame.medium.y * phase(cos_alpha) * exp(-frame.medium.x * (t + r)) * range_window(r)
        / max(r2 + light_radius_squared(), MIN_DISTANCE_SQUARED);
}

// The unit direction from the light to `point`, or the light's axis at the light itself and for a directional
// light.
fn direction_from_light(point: vec3<f32>) -> vec3<f32> {
    if light_is_directional() {
        return light_axis();
    }
    let d = point - light.position.xyz;
    let len = length(d);
    if len > 0.0 {
        return d / len;
    }
    return vec3<f32>(-light.to_local_z.x, -light.to_local_z.y, -light.to_local_z.z);
}

// Inside the forward cone of half-angle c about `axis`: |d × axis|² ≤ sin²c |d|² in front of the light. The
// cross-product form keeps f32 precision for narrow cones, where 1 − cos²c would cancel.
fn in_forward_cone(p: vec3<f32>, axis: vec3<f32>, sin2: f32) -> bool {
    let d = p - light.position.xyz;
    let across = cross(d, axis);
    return dot(d, axis) > 0.0 && dot(across, across) <= sin2 * dot(d, d);
}

// The part of [t0, t1] along the ray where it is inside the spot's cone (one interval: the cone is convex), each
// end moved out by pad_fraction of its length; an empty interval has x > y. shafts_planes::clip_to_cone in Rust. The quadratic (d·a)² − cos²c |d|² = 0 of the double cone is
// written as sin²c |d|² − |d × a|² = 0, again so that narrow cones keep their precision.
fn clip_to_cone(origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32, pad_fraction: f32) -> vec2<f32> {
    return clip_to_cone_of(light_one_minus_cos_outer(), origin, dir, t0, t1, pad_fraction);
}

// clip_to_cone for the light's cone of half-angle c, given 1 − cos c (light_one_minus_cos_outer() or light_one_minus_cos_inner()).
fn clip_to_cone_of(one_minus_cos: f32, origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32, pad_fraction: f32)
    -> vec2<f32> {
    let axis = -light.to_local_z.xyz;
    let sin2 = one_minus_cos * (2.0 - one_minus_cos);
    // Both ends inside: so is the whole stretch (the forward cone is convex).
    if in_forward_cone(origin + dir * t0, axis, sin2) && in_forward_cone(origin + dir * t1, axis, sin2) {
        return vec2<f32>(t0, t1);
    }
    let w = origin - light.position.xyz;
    let wx = cross(w, axis);
    let dx = cross(dir, axis);
    let a = sin2 * dot(dir, dir) - dot(dx, dx);
    let b = 2.0 * (sin2 * dot(w, dir) - dot(wx, dx));
    let c = sin2 * dot(w, w) - dot(wx, wx);
    // The roots, clamped to [t0, t1], split it into three stretches (some empty) that are each wholly in or out.
    var p1 = t1;
    var p2 = t1;
    let disc = b * b - 4.0 * a * c;
    if abs(a) > 1e-12 && disc >= 0.0 {
        let q = -0.5 * (b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
        let r0 = q / a;
        let r1 = select(r0, c / q, q != 0.0);
        p1 = clamp(min(r0, r1), t0, t1);
        p2 = clamp(max(r0, r1), t0, t1);
    } else if abs(a) <= 1e-12 && b != 0.0 {
        p1 = clamp(-c / b, t0, t1);
        p2 = p1;
    }
    var start = t1;
    var end = t0;
    if p1 > t0 && in_forward_cone(origin + dir * (0.5 * (t0 + p1)), axis, sin2) {
        start = t0;
        end = p1;
    }
    if p2 > p1 && in_forward_cone(origin + dir * (0.5 * (p1 + p2)), axis, sin2) {
        start = min(start, p1);
        end = p2;
    }
    if t1 > p2 && in_forward_cone(origin + dir * (0.5 * (p2 + t1)), axis, sin2) {
        start = min(start, p2);
        end = t1;
    }
    let pad = pad_fraction * (end - start);
    return vec2<f32>(max(t0, start - pad), min(t1, end + pad));
}

// glTF's metallic-roughness BRDF times n·l, for a punctual light's perpendicular irradiance
// (shafts_model::surface::reflectance): n the unit shading normal, l the unit direction to the light, v to the viewer.
fn surface_reflectance(base: vec3<f32>, metallic: f32, roughness: f32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if !(n_dot_l > 0.0) {
        return vec3<f32>(0.0);
    }
    let n_dot_v = max(dot(n, v), 1e-4);
    let h_sum = l + v;
    let h_len = length(h_sum);
    var h = n;
    if h_len > 1e-6 {
        h = h_sum / h_len;
    }
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
    let rho = clamp(roughness, 0.045, 1.0);
    let alpha = rho * rho;
    let a2 = alpha * alpha;
    let d_denominator = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    let distribution = a2 / (PI * d_denominator * d_denominator);
    let smith = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2) + n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    let visibility = 0.5 / smith;
    let x = 1.0 - v_dot_h;
    let x2 = x * x;
    let schlick = x2 * x2 * x;
    let f0 = vec3<f32>(0.04) + (base - vec3<f32>(0.04)) * metallic;
    let fresnel = f0 + (vec3<f32>(1.0) - f0) * schlick;
    let diffuse = (vec3<f32>(1.0) - fresnel) * (1.0 - metallic) * base / PI;
    return (diffuse + fresnel * distribution * visibility) * n_dot_l;
}

// The line of the epipolar table through map point uv (clamped to the unit square) and the epipole, found once for
// a view ray, all of whose points lie on it (shafts_model::EpipolarTable::line): `valid` false at the epipole.
struct EpipolarLine {
    origin: vec2<f32>,
    // The light's local direction towards the line's start.
    start_direction: vec3<f32>,
    // δ / |δ|²: a point m of the line lies at λ = (m − origin) · step.
    step: vec2<f32>,
    // λ where it starts, and its length to where it leaves the square.
    start: f32,
    length: f32,
    // The table's row coordinate of its exit point.
    row: f32,
    valid: bool,
}

fn epipolar_line(uv: vec2<f32>) -> EpipolarLine {
    var out = EpipolarLine(vec2<f32>(0.0), vec3<f32>(0.0), vec2<f32>(0.0), 0.0, 0.0, 0.0, false);
    let e = light.epipole.xyz;
    let m = clamp(uv, vec2<f32>(0.0), vec2<f32>(1.0));
    var sign = 1.0;
    if e.z < 0.0 {
        sign = -1.0;
    }
    let delta = (m * e.z - e.xy) * sign;
    if !(dot(delta, delta) > 1e-20) {
        return out;
    }
    // The line m + λ δ through the unit square: where it enters (or the epipole, at λ = −1/|e.z|) and leaves.
    var lo = -1e30;
    var hi = 1e30;
    var exit_face = 0u;
    // Per axis: its faces at 0 and 1 (the perimeter's sides 3 and 1 for u, 0 and 2 for v).
    let faces = array<vec2<u32>, 2>(vec2<u32>(3u, 1u), vec2<u32>(0u, 2u));
    for (var axis = 0; axis < 2; axis++) {
        let p = m[axis];
        let d = delta[axis];
        if d == 0.0 {
            continue;
        }
        let to0 = -p / d;
        let to1 = (1.0 - p) / d;
        var near = to1;
        var far = to0;
        var far_face = faces[axis].x;
        if d > 0.0 {
            near = to0;
            far = to1;
            far_face = faces[axis].y;
        }
        lo = max(lo, near);
        if far < hi {
            hi = far;
            exit_face = far_face;
        }
    }
    var at_epipole = -1e30;
    if e.z != 0.0 {
        at_epipole = -1.0 / abs(e.z);
    }
    let start = min(max(lo, at_epipole), 0.0);
    let leave = max(hi, 0.0);
    let exit = m + delta * leave;
    var perimeter = 4.0 - exit.y;
    if exit_face == 0u {
        perimeter = exit.x;
    } else if exit_face == 1u {
        perimeter = 1.0 + exit.y;
    } else if exit_face == 2u {
        perimeter = 3.0 - exit.x;
    }
    perimeter = clamp(perimeter, 0.0, 4.0);
    let rows = f32(textureDimensions(epipolar_table).y) - 2.0;
    out.origin = m;
    out.start_direction = map_direction(m + delta * start);
    out.step = delta / dot(delta, delta);
    out.start = start;
    out.length = leave - start;
    out.row = perimeter / 4.0 * rows - 0.5;
    out.valid = true;
    return out;
}

// The spot's local direction (not normalised) towards map point m: the inverse of map_uv.
fn map_direction(m: vec2<f32>) -> vec3<f32> {
    let tan_outer = light_tan_outer();
    return vec3<f32>((2.0 * m.x - 1.0) * tan_outer, (1.0 - 2.0 * m.y) * tan_outer, -1.0);
}

// The angle seen from the light from the start of `line` to map point uv (shafts_model::EpipolarTable::angle_on).
fn epipolar_angle(line: EpipolarLine, uv: vec2<f32>) -> f32 {
    let d = map_direction(uv);
    return atan2(length(cross(line.start_direction, d)), dot(line.start_direction, d));
}

// T (xyz) and its luminance's first moment M (w) at map point uv (clamped to the unit square) of `line`, bilinear
// between the two nearest lines and samples along them (shafts_model::EpipolarTable::cumulative_on); zero on no
// line.
fn epipolar_cumulative_on(line: EpipolarLine, uv: vec2<f32>) -> vec4<f32> {
    if !line.valid {
        return vec4<f32>(0.0);
    }
    let lambda = dot(clamp(uv, vec2<f32>(0.0), vec2<f32>(1.0)) - line.origin, line.step);
    var along = 1.0;
    if line.length > 0.0 {
        along = clamp((lambda - line.start) / line.length, 0.0, 1.0);
    }
    let size = vec2<f32>(textureDimensions(epipolar_table));
    let rows = size.y - 2.0;
    let columns = size.x;
    let column = along * (columns - 1.0);
    let row = line.row;
    if FILTERED_MAP {
        let uv_table = vec2<f32>((column + 0.5) / columns, (row + 1.5) / (rows + 2.0));
        return textureSampleLevel(epipolar_table, map_sampler, uv_table, 0.0);
    }
    let r0 = floor(row);
    let c0 = min(floor(column), columns - 2.0);
    let fr = row - r0;
    let fc = column - c0;
    // Line k is texel row k + 1.
    let i0 = clamp(i32(r0) + 1, 0, i32(rows) + 1);
    let i1 = min(i0 + 1, i32(rows) + 1);
    let c = i32(c0);
    let near = mix(textureLoad(epipolar_table, vec2<i32>(c, i0), 0),
        textureLoad(epipolar_table, vec2<i32>(c + 1, i0), 0), fc);
    let far = mix(textureLoad(epipolar_table, vec2<i32>(c, i1), 0),
        textureLoad(epipolar_table, vec2<i32>(c + 1, i1), 0), fc);
    return mix(near, far, fr);
}

// A spot's map coordinates of the light-frame point `local` (map_uv's projective branch alone, which lavapipe would
// otherwise run with the latitude–longitude one); the map's centre behind the spot, where no caller looks.
fn spot_map_uv(local: vec3<f32>) -> vec2<f32> {
    let forward = -local.z;
    if !(forward > 0.0) {
        return vec2<f32>(0.5);
    }
    let scale = 0.5 / (forward * light_tan_outer());
    return vec2<f32>(0.5 + local.x * scale, 0.5 - local.y * scale);
}

// spot_map_uv of world point p.
fn map_uv_at(p: vec3<f32>) -> vec2<f32> {
    return spot_map_uv(to_light_local(p - light.position.xyz));
}
