// Bloom after Jimenez (SIGGRAPH 2014, "Next generation post-processing in Call of Duty"): a 13-tap downsample
// chain, then a 3×3 tent upsample added back up the chain. No threshold: it is energy-conserving when mixed.

struct BloomParams {
    // xy: one source texel in uv; z: 1 when the second source is added (the first, full-resolution level).
    texel: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: BloomParams;
@group(0) @binding(1) var source_a: texture_2d<f32>;
@group(0) @binding(2) var source_b: texture_2d<f32>;
@group(0) @binding(3) var linear_sampler: sampler;

fn fetch(uv: vec2<f32>) -> vec3<f32> {
    var c = textureSampleLevel(source_a, linear_sampler, uv, 0.0).rgb;
    if params.texel.z != 0.0 {
        c += textureSampleLevel(source_b, linear_sampler, uv, 0.0).rgb;
    }
    return c;
}

@fragment
fn fs_downsample(in: FullscreenOut) -> @location(0) vec4<f32> {
    let t = params.texel.xy;
    let uv = in.uv;
    let a = fetch(uv + t * vec2<f32>(-2.0, -2.0));
    let b = fetch(uv + t * vec2<f32>(0.0, -2.0));
    let c = fetch(uv + t * vec2<f32>(2.0, -2.0));
    let d = fetch(uv + t * vec2<f32>(-2.0, 0.0));
    let e = fetch(uv);
    let f = fetch(uv + t * vec2<f32>(2.0, 0.0));
    let g = fetch(uv + t * vec2<f32>(-2.0, 2.0));
    let h = fetch(uv + t * vec2<f32>(0.0, 2.0));
    let i = fetch(uv + t * vec2<f32>(2.0, 2.0));
    let j = fetch(uv + t * vec2<f32>(-1.0, -1.0));
    let k = fetch(uv + t * vec2<f32>(1.0, -1.0));
    let l = fetch(uv + t * vec2<f32>(-1.0, 1.0));
    let m = fetch(uv + t * vec2<f32>(1.0, 1.0));
    var color = e * 0.125 + (a + c + g + i) * 0.03125 + (b + d + f + h) * 0.0625 + (j + k + l + m) * 0.125;
    return vec4<f32>(max(color, vec3<f32>(0.0)), 1.0);
}

@fragment
fn fs_upsample(in: FullscreenOut) -> @location(0) vec4<f32> {
    let t = params.texel.xy;
    let uv = in.uv;
    var c = fetch(uv) * 4.0;
    c += (fetch(uv + vec2<f32>(-t.x, 0.0)) + fetch(uv + vec2<f32>(t.x, 0.0))
        + fetch(uv + vec2<f32>(0.0, -t.y)) + fetch(uv + vec2<f32>(0.0, t.y))) * 2.0;
    c += fetch(uv + vec2<f32>(-t.x, -t.y)) + fetch(uv + vec2<f32>(t.x, -t.y))
        + fetch(uv + vec2<f32>(-t.x, t.y)) + fetch(uv + vec2<f32>(t.x, t.y));
    return vec4<f32>(c / 16.0, 1.0);
}
