//! Every function of `model.wgsl` and of `tonemap.wgsl`, run in a compute shader on the GPU, against its Rust twin
//! (`shafts_model`, and `shafts_planes::eval` for the map footprint), over every phase function, both light kinds
//! with and without a map (projective for the spot, latitude–longitude for the point), a range and a radius.
//!
//! Bound: each function's largest difference over 512 inputs is at most 2e-5 of its largest value over them (f32
//! against f32, so only the order of operations differs), 1e-4 for the map lookups and the BRDF.

mod common;

use glam::{Quat, Vec2, Vec3};
use shafts_composite::uniforms::{FrameBinding, FrameParams, FrameUniform, LightBinding, LightParams, SharedLayouts};
use shafts_model::{IlluminationMap, Light, Medium, Phase, PointLight, SpotLight, SurfaceMaterial};

/// Per input: a world direction (xyz) and cos α (w); a point (xyz) and a distance r (w); map coordinates (xy), a
/// stretch length (z) and a level of detail (w).
const MODEL_PROBE: &str = r#"
struct Input { dir: vec4<f32>, point: vec4<f32>, extra: vec4<f32> }
@group(2) @binding(0) var<storage, read> inputs: array<Input>;
@group(2) @binding(1) var<storage, read_write> outputs: array<vec4<f32>>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&inputs) {
        return;
    }
    let p = inputs[i];
    let d = normalize(p.dir.xyz);
    let local = to_light_local(d);
    let o = i * 9u;
    outputs[o] = vec4<f32>(phase(p.dir.w), range_window(p.point.w), angular_factor(local),
        sample_weight_density(p.point.xyz));
    outputs[o + 1u] = vec4<f32>(map_uv(local), footprint_texels(p.point.xyz, p.point.xyz + d * p.extra.z));
    outputs[o + 2u] = vec4<f32>(intensity_towards(d), 0.0);
    outputs[o + 3u] = vec4<f32>(intensity_towards_local_lod(local * 3.0, p.extra.w), 0.0);
    outputs[o + 4u] = vec4<f32>(sample_map(p.extra.xy), 0.0);
    outputs[o + 5u] = vec4<f32>(sample_map_lod(p.extra.xy, p.extra.w), 0.0);
    let v = normalize(vec3<f32>(p.point.x, abs(p.point.y) + 0.1, p.point.z));
    outputs[o + 6u] = vec4<f32>(surface_reflectance(vec3<f32>(0.9, 0.6, 0.3), p.extra.x, 0.2 + 0.8 * p.extra.y,
        vec3<f32>(0.0, 1.0, 0.0), d, v), 0.0);
    outputs[o + 7u] = vec4<f32>(fog_density(p.point.xyz), fog_optical_length(p.point.xyz, d, 0.0, p.point.w),
        fog_transmittance_from_infinity(p.point.xyz, d), fog_transmittance_between(p.point.xyz, p.point.xyz + d * p.point.w));
    let span = fog_span(p.point.xyz, d, 0.0, p.point.w);
    let unit = fog_to_unit(2u, p.point.xyz - frame.volumes[2u].center.xyz);
    outputs[o + 8u] = vec4<f32>(span, f32(span.y >= span.x), fog_unit_extent(unit, fog_to_unit(2u, d * p.point.w), 1.0));
}
"#;

const TONEMAP_PROBE: &str = r#"
@group(0) @binding(8) var<storage, read> tone_inputs: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> tone_outputs: array<vec4<f32>>;

@compute @workgroup_size(64)
fn probe_tonemap(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&tone_inputs) {
        return;
    }
    let x = tone_inputs[i].xyz;
    tone_outputs[2u * i] = vec4<f32>(aces(x), 0.0);
    tone_outputs[2u * i + 1u] = vec4<f32>(srgb_encode(clamp(x * 0.1, vec3<f32>(0.0), vec3<f32>(1.0))), 0.0);
}
"#;

const INPUTS: usize = 512;

/// A deterministic stream of numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
}

#[derive(Clone, Copy)]
struct Input {
    dir: Vec3,
    cos_alpha: f32,
    point: Vec3,
    r: f32,
    uv: Vec2,
    stretch: f32,
    lod: f32,
}

fn inputs(light: &Light) -> Vec<Input> {
    let mut rng = Lcg(0x5eed_2026);
    (0..INPUTS)
        .map(|i| {
            // Half the directions inside the spot's cone (so the falloff and the map are exercised), half anywhere.
            let dir = if i % 2 == 0 {
                let axis = light.orientation() * Vec3::NEG_Z;
                (axis + Vec3::new(rng.range(-0.7, 0.7), rng.range(-0.7, 0.7), rng.range(-0.7, 0.7))).normalize()
            } else {
                Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize_or(Vec3::X)
            };
            Input {
                dir,
                cos_alpha: rng.range(-1.0, 1.0),
                point: light.position().unwrap_or(Vec3::new(0.0, 3.0, 0.0))
                    + Vec3::new(rng.range(-4.0, 4.0), rng.range(-6.0, 1.0), rng.range(-4.0, 4.0)),
                r: rng.range(0.0, 14.0),
                uv: Vec2::new(rng.range(-0.05, 1.05), rng.range(-0.05, 1.05)),
                stretch: rng.range(0.0, 2.0),
                lod: rng.range(0.0, 6.0),
            }
        })
        .collect()
}

/// A map with detail at every scale, odd-sized so every pyramid level rounds.
fn map(width: u32, height: u32) -> IlluminationMap {
    IlluminationMap::from_fn(width, height, |uv| {
        let checker = if ((uv.x * 13.0).floor() + (uv.y * 7.0).floor()) as i32 % 2 == 0 { 1.0 } else { 0.2 };
        [checker * (0.3 + uv.x), 0.5 + 0.5 * (uv.y * 9.0).sin(), checker]
    })
}

fn storage(device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8], read_write: bool) -> wgpu::Buffer {
    let usage = if read_write {
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC
    } else {
        wgpu::BufferUsages::STORAGE
    };
    shafts_gpu::buffer_with_data(device, queue, "probe", data, usage)
}

fn read_back(gpu: &shafts_gpu::GpuContext, source: &wgpu::Buffer) -> Vec<[f32; 4]> {
    let bytes = shafts_gpu::read_buffer(&gpu.device, &gpu.queue, source).expect("the probe's output reads back");
    bytemuck::cast_slice::<u8, [f32; 4]>(&bytes).to_vec()
}

/// Runs `MODEL_PROBE` for one light and phase, the map looked up by the sampler if `filtered_maps` (and the device
/// can filter `Rgba32Float`) or by loads; returns 9 vec4 per input.
#[allow(clippy::too_many_arguments)]
fn run_model_probe(
    gpu: &shafts_gpu::GpuContext,
    light: &Light,
    map: Option<&IlluminationMap>,
    phase: Phase,
    medium: Medium,
    camera: Vec3,
    inputs: &[Input],
    filtered_maps: bool,
    specialised: bool,
) -> Vec<[f32; 4]> {
    let (device, queue) = (&gpu.device, &gpu.queue);
    let layouts = SharedLayouts::with_map_filtering(device, filtered_maps);
    let frame = FrameBinding::new(device, &layouts);
    let frame_camera = common::camera(camera, light.position().unwrap_or(Vec3::ZERO), 1.0);
    let params = FrameParams { medium, phase, ..FrameParams::default() };
    frame.write(queue, &FrameUniform::new(&frame_camera, &params, 64, 64));
    let binding = LightBinding::new(device, queue, &layouts, map, light.as_spot().is_some());
    binding.write(queue, light, &LightParams::default());
    let probe_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("probe"),
        entries: &[0, 1].map(|b| wgpu::BindGroupLayoutEntry {
            binding: b,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: b == 0 },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }),
    });
    let data: Vec<[f32; 12]> = inputs
        .iter()
        .map(|i| {
            [
                i.dir.x,
                i.dir.y,
                i.dir.z,
                i.cos_alpha,
                i.point.x,
                i.point.y,
                i.point.z,
                i.r,
                i.uv.x,
                i.uv.y,
                i.stretch,
                i.lod,
            ]
        })
        .collect();
    let input_buffer = storage(device, queue, bytemuck::cast_slice(&data), false);
    let output_buffer = storage(device, queue, &vec![0u8; inputs.len() * 9 * 16], true);
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe"),
        layout: &probe_layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: input_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: output_buffer.as_entire_binding() },
        ],
    });
    let source = shafts_gpu::compose_wgsl(&[shafts_composite::MODEL_WGSL, MODEL_PROBE]);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("model probe"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("model probe"),
        bind_group_layouts: &[Some(&layouts.frame), Some(&layouts.light), Some(&probe_layout)],
        immediate_size: 0,
    });
    let mut constants = vec![("USE_MAP", f64::from(u8::from(map.is_some()))), layouts.map_filtering_constant()];
    if specialised {
        // What the renderer's pipelines know as constants: the light's kind, the phase function's and the number of
        // fog volumes (none or one; more are read from the frame).
        let light_kind = match light {
            Light::Spot(_) => 0.0,
            Light::Point(_) => 1.0,
            Light::Directional(_) => 2.0,
        };
        let phase_kind = match phase {
            Phase::Nishita { .. } => 0.0,
            Phase::Isotropic => 1.0,
            Phase::HenyeyGreenstein { .. } => 2.0,
        };
        let volumes = medium.volumes.as_slice().len();
        constants.extend([
            ("LIGHT_KIND", light_kind),
            ("PHASE_KIND", phase_kind),
            ("FOG_VOLUMES", if volumes < 2 { volumes as f64 } else { -1.0 }),
        ]);
    }
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("model probe"),
        layout: Some(&layout),
        module: &module,
        entry_point: Some("probe"),
        compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
        cache: None,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &frame.bind_group, &[]);
        pass.set_bind_group(1, &binding.bind_group, &[]);
        pass.set_bind_group(2, &group, &[]);
        pass.dispatch_workgroups(inputs.len().div_ceil(64) as u32, 1, 1);
    }
    queue.submit([encoder.finish()]);
    read_back(gpu, &output_buffer)
}

/// The largest difference between `gpu` and `cpu`, over the largest |cpu|; a floor of `floor` on the latter.
struct Check {
    name: String,
    worst: f32,
    scale: f32,
}

impl Check {
    fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), worst: 0.0, scale: 0.0 }
    }
    fn add(&mut self, gpu: f32, cpu: f32) {
        assert!(gpu.is_finite(), "{}: GPU gave {gpu} where the CPU gives {cpu}", self.name);
        self.worst = self.worst.max((gpu - cpu).abs());
        self.scale = self.scale.max(cpu.abs());
    }
    fn add3(&mut self, gpu: [f32; 4], cpu: Vec3) {
        for c in 0..3 {
            self.add(gpu[c], cpu[c]);
        }
    }
    fn assert_within(&self, bound: f32) {
        assert!(self.scale > 0.0, "{}: every value was 0, so nothing was compared", self.name);
        let relative = self.worst / self.scale;
        assert!(relative <= bound, "{}: differs by {:.3e} of its largest value {}", self.name, relative, self.scale);
    }
}

#[test]
fn every_model_function_matches_its_rust_twin() {
    let gpu = common::gpu();
    let mut spot = SpotLight::pointing(Vec3::new(0.2, 4.0, -0.3), Vec3::new(0.1, -1.0, 0.2), 35f32.to_radians());
    spot.inner_angle = 20f32.to_radians();
    spot.range = Some(12.0);
    spot.radius = 0.05;
    spot.color = Vec3::new(1.0, 0.8, 0.6);
    let point = PointLight {
        position: Vec3::new(-0.5, 3.0, 0.4),
        orientation: Quat::from_rotation_x(0.4) * Quat::from_rotation_z(0.3),
        intensity: 40.0,
        color: Vec3::new(0.7, 0.9, 1.0),
        range: None,
        radius: 0.0,
    };
    let (spot_map, latlong) = (map(37, 23), map(64, 31));
    let lights: [(&str, Light, Option<&IlluminationMap>); 4] = [
        ("spot", Light::Spot(spot), None),
        ("spot with a projective map", Light::Spot(spot), Some(&spot_map)),
        ("point", Light::Point(point), None),
        ("point with a lat-long map", Light::Point(point), Some(&latlong)),
    ];
    let phases = [
        Phase::nishita_normalized(),
        Phase::Isotropic,
        Phase::HenyeyGreenstein { g: 0.6 },
        Phase::HenyeyGreenstein { g: -0.4 },
    ];
    let medium = Medium { extinction: 0.3, scattering: 0.2, ..Medium::default() };
    let camera = Vec3::new(0.3, 1.2, 6.0);
    // A map is looked up by the sampler where the device can filter `Rgba32Float`, and by loads where it cannot:
    // both against the same twins.
    let filtered_maps = gpu.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE);
    println!("map lookups by the sampler: {filtered_maps}");
    for (light_name, light, map) in &lights {
        let inputs = inputs(light);
        let filterings: &[bool] = if map.is_some() { &[true, false] } else { &[true] };
        let cases = phases.into_iter().flat_map(|phase| filterings.iter().map(move |f| (phase, *f)));
        // Each with the kinds read from the uniforms and with the pipeline's constants for them.
        for ((phase, filtered), specialised) in cases.flat_map(|c| [(c, false), (c, true)]) {
            let out = run_model_probe(&gpu, light, *map, phase, medium, camera, &inputs, filtered, specialised);
            let lookups = if filtered && filtered_maps { "sampler" } else { "loads" };
            let known = if specialised { ", kinds as constants" } else { "" };
            let tag = |f: &str| format!("{f} ({light_name}, {phase:?}, map by {lookups}{known})");
            let mut checks: Vec<Check> = [
                "phase",
                "range_window",
                "angular_factor",
                "sample_weight_density",
                "map_uv",
                "footprint_texels",
                "intensity_towards",
                "intensity_towards_local_lod",
                "sample_map",
                "sample_map_lod",
                "surface_reflectance",
            ]
            .map(|f| Check::new(tag(f)))
            .into_iter()
            .collect();
            let local_of = |d: Vec3| light.orientation().inverse() * d;
            for (k, input) in inputs.iter().enumerate() {
                let o = &out[k * 9..k * 9 + 9];
                let d = input.dir.normalize();
                let local = local_of(d);
                checks[0].add(o[0][0], phase.eval(input.cos_alpha));
                checks[1].add(o[0][1], light.range_window(input.r));
                let falloff = match light {
                    Light::Spot(s) => shafts_model::light::spot_falloff(local.to_array(), s.inner_angle, s.outer_angle),
                    Light::Point(_) | Light::Directional(_) => 1.0,
                };
                checks[2].add(o[0][2], falloff);
                checks[3].add(o[0][3], shafts_model::sample_weight(camera, input.point, light, &medium, &phase, 1.0));
                match light.map_uv(local) {
                    Some(uv) => {
                        checks[4].add(o[1][0], uv.x);
                        checks[4].add(o[1][1], uv.y);
                        assert_eq!(o[1][2], 1.0, "{}: defined", checks[4].name);
                    }
                    None => assert_eq!(o[1][2], 0.0, "{}: undefined behind the spot", checks[4].name),
                }
                checks[6].add3(o[2], light.intensity_towards(d, *map));
                checks[7].add3(o[3], light.intensity_towards_lod(d, *map, input.lod));
                let material = SurfaceMaterial {
                    base_color: [0.9, 0.6, 0.3],
                    metallic: input.uv.x,
                    roughness: 0.2 + 0.8 * input.uv.y,
                    emissive: [0.0; 3],
                };
                let v = Vec3::new(input.point.x, input.point.y.abs() + 0.1, input.point.z).normalize();
                checks[10].add3(o[6], material.reflectance(Vec3::Y, d, v));
                if let Some(m) = map {
                    let b = input.point + d * input.stretch;
                    checks[5].add(o[1][3], shafts_planes::eval::footprint_texels(light, m, input.point, b));
                    checks[8].add3(o[4], m.sample(input.uv));
                    checks[9].add3(o[5], m.sample_lod(input.uv, input.lod));
                }
            }
            let map_checks: &[usize] = if map.is_some() { &[5, 8, 9] } else { &[] };
            for (i, check) in checks.iter().enumerate() {
                let skipped = [5, 8, 9].contains(&i) && !map_checks.contains(&i);
                if skipped {
                    continue;
                }
                let bound = if [4, 5, 7, 8, 9, 10].contains(&i) { 1e-4 } else { 2e-5 };
                check.assert_within(bound);
            }
        }
    }
}

/// The fog-volume functions (`fog_density`, `fog_optical_length`, `fog_transmittance_from_infinity`,
/// `fog_transmittance_between`, `fog_span`, and `fog_unit_extent` with `fog_to_unit` in the rotated box)
/// against `shafts_model::volume` and `Medium`, with three boxes (one rotated, two overlapping), and a directional
/// light's I and falloff.
#[test]
fn the_fog_volume_functions_match_their_rust_twins() {
    use shafts_model::{DirectionalLight, FogVolume, FogVolumes};
    let gpu = common::gpu();
    let volumes = FogVolumes::new(&[
        FogVolume::from_corners(Vec3::new(-3.0, -3.0, -3.0), Vec3::new(2.0, 1.0, 3.0)),
        FogVolume { density: 0.5, ..FogVolume::from_corners(Vec3::new(0.0, -1.0, -1.0), Vec3::new(4.0, 3.5, 2.0)) },
        FogVolume {
            center: Vec3::new(-1.0, 3.0, 0.5),
            orientation: Quat::from_rotation_y(0.6) * Quat::from_rotation_x(0.3),
            half_extents: Vec3::new(1.5, 0.7, 2.0),
            density: 2.0,
        },
    ])
    .unwrap();
    let medium = Medium { extinction: 0.3, scattering: 0.2, volumes };
    let sun = Light::Directional(DirectionalLight {
        orientation: shafts_model::light::orientation_towards(Vec3::new(0.3, -1.0, 0.2)),
        illuminance: 5.0,
        color: Vec3::new(1.0, 0.9, 0.7),
    });
    // Every fifth direction along an axis, parallel to two faces of the axis-aligned boxes: the slab method's
    // zero case, inside those faces and outside them.
    let mut inputs = inputs(&sun);
    let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    for (k, input) in inputs.iter_mut().enumerate().filter(|(k, _)| k % 5 == 0) {
        input.dir = axes[(k / 5) % 6];
    }
    let camera = Vec3::new(0.3, 1.2, 6.0);
    let out = run_model_probe(&gpu, &sun, None, Phase::Isotropic, medium, camera, &inputs, true, false);
    let mut fog = FogChecks::new("");
    let mut fraction = Check::new("fog_unit_extent");
    let (mut inside, mut partly, mut outside) = (0, 0, 0);
    let mut intensity = Check::new("intensity_towards (directional)");
    let (mut parallel_through, mut parallel_past) = (0, 0);
    for (k, input) in inputs.iter().enumerate() {
        let o = &out[k * 9..k * 9 + 9];
        let d = input.dir.normalize();
        let (p, dd, r) = (input.point.as_dvec3(), d.as_dvec3(), f64::from(input.r));
        fog.add(k, o, input, &medium);
        if k % 5 == 0 {
            let through = volumes.optical_length(p, dd, 0.0, r) > 0.0;
            (parallel_through, parallel_past) =
                (parallel_through + usize::from(through), parallel_past + usize::from(!through));
        }
        let share = volumes.as_slice()[2].ray_extent(p, dd * r, 1.0);
        fraction.add(o[8][3], share as f32);
        inside += usize::from(share == 1.0);
        partly += usize::from(share > 0.0 && share < 1.0);
        outside += usize::from(share == 0.0);
        intensity.add3(o[2], sun.intensity_towards(d, None));
    }
    assert!(fog.hits > 50 && fog.misses > 50, "the inputs cover both cases: {} hits, {} misses", fog.hits, fog.misses);
    assert!(
        parallel_through > 5 && parallel_past > 5,
        "directions along an axis through the fog ({parallel_through}) and past it ({parallel_past})"
    );
    assert!(
        inside > 0 && partly > 10 && outside > 10,
        "segments wholly ({inside}), partly ({partly}) and not ({outside}) in the rotated box"
    );
    fraction.assert_within(2e-5);
    fog.assert_within(2e-5);
    intensity.assert_within(2e-5);
}

/// The fog functions' outputs of the model probe (`fog_density`, `fog_optical_length`,
/// `fog_transmittance_from_infinity`, `fog_transmittance_between` and `fog_span`) against their twins, and how
/// many inputs' segments meet the fog (a span) and how many miss it.
struct FogChecks {
    functions: Vec<Check>,
    span: Check,
    hits: usize,
    misses: usize,
}

impl FogChecks {
    /// The checks, their names followed by `tag`.
    fn new(tag: &str) -> Self {
        let names =
            ["fog_density", "fog_optical_length", "fog_transmittance_from_infinity", "fog_transmittance_between"];
        Self {
            functions: names.map(|n| Check::new(format!("{n}{tag}"))).into(),
            span: Check::new(format!("fog_span{tag}")),
            hits: 0,
            misses: 0,
        }
    }

    /// Input `k`'s outputs `o` in `medium`.
    fn add(&mut self, k: usize, o: &[[f32; 4]], input: &Input, medium: &Medium) {
        let (p, dd, r) = (input.point.as_dvec3(), input.dir.normalize().as_dvec3(), f64::from(input.r));
        self.functions[0].add(o[7][0], medium.volumes.density_at(p) as f32);
        self.functions[1].add(o[7][1], medium.volumes.optical_length(p, dd, 0.0, r) as f32);
        self.functions[2].add(o[7][2], medium.transmittance_from_infinity(p, dd) as f32);
        self.functions[3].add(o[7][3], medium.transmittance_between(p, p + dd * r) as f32);
        match medium.volumes.span(p, dd, 0.0, r) {
            Some([a, b]) => {
                assert_eq!(o[8][2], 1.0, "fog_span: the GPU misses a span the CPU finds at input {k}");
                self.span.add(o[8][0], a as f32);
                self.span.add(o[8][1], b as f32);
                self.hits += 1;
            }
            None => {
                // A span the CPU finds empty may be a sliver in f32.
                assert!(o[8][2] == 0.0 || o[8][1] - o[8][0] < 1e-4, "fog_span: a span the CPU does not find");
                self.misses += 1;
            }
        }
    }

    fn assert_within(&self, bound: f32) {
        for check in &self.functions {
            check.assert_within(bound);
        }
        self.span.assert_within(bound);
    }
}

/// The fog-volume functions in a medium of one rotated box with the pipeline's constant for it (`FOG_VOLUMES` 1,
/// as the renderer's pipelines set it), and a spot light's kind as a constant, against their twins.
#[test]
fn the_fog_volume_functions_of_one_volume_match_their_rust_twins_with_the_count_a_constant() {
    use shafts_model::{FogVolume, FogVolumes};
    let gpu = common::gpu();
    let volumes = FogVolumes::new(&[FogVolume {
        center: Vec3::new(-0.5, 2.0, 0.5),
        orientation: Quat::from_rotation_y(0.6) * Quat::from_rotation_x(0.3),
        half_extents: Vec3::new(3.0, 2.0, 3.5),
        density: 1.5,
    }])
    .unwrap();
    let medium = Medium { extinction: 0.3, scattering: 0.2, volumes };
    let spot = Light::Spot(SpotLight {
        position: Vec3::new(0.0, 3.0, 0.0),
        orientation: shafts_model::light::orientation_towards(Vec3::new(0.2, -1.0, 0.1)),
        inner_angle: 0.3,
        outer_angle: 0.5,
        intensity: 20.0,
        color: Vec3::ONE,
        range: None,
        radius: 0.0,
    });
    let inputs = inputs(&spot);
    let camera = Vec3::new(0.3, 1.2, 6.0);
    let out = run_model_probe(&gpu, &spot, None, Phase::Isotropic, medium, camera, &inputs, true, true);
    let mut fog = FogChecks::new(" (one volume, FOG_VOLUMES 1)");
    for (k, input) in inputs.iter().enumerate() {
        fog.add(k, &out[k * 9..k * 9 + 9], input, &medium);
    }
    assert!(fog.hits > 50 && fog.misses > 20, "the inputs cover both cases: {} hits, {} misses", fog.hits, fog.misses);
    fog.assert_within(2e-5);
}

#[test]
fn the_tone_curve_matches_its_rust_twin() {
    let gpu = common::gpu();
    let (device, queue) = (&gpu.device, &gpu.queue);
    let mut rng = Lcg(7);
    let inputs: Vec<[f32; 4]> =
        (0..INPUTS).map(|_| [rng.range(0.0, 12.0), rng.range(0.0, 1.0), rng.range(0.0, 0.05), 0.0]).collect();
    let input_buffer = storage(device, queue, bytemuck::cast_slice(&inputs), false);
    let output_buffer = storage(device, queue, &vec![0u8; INPUTS * 2 * 16], true);
    let source = shafts_gpu::compose_wgsl(&[&shafts_composite::tonemap::source(), TONEMAP_PROBE]);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("tonemap probe"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("tonemap probe"),
        layout: None,
        module: &module,
        entry_point: Some("probe_tonemap"),
        compilation_options: Default::default(),
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("tonemap probe"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 8, resource: input_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 9, resource: output_buffer.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(INPUTS.div_ceil(64) as u32, 1, 1);
    }
    queue.submit([encoder.finish()]);
    let out = read_back(&gpu, &output_buffer);
    let (mut aces, mut srgb) = (Check::new("aces"), Check::new("srgb_encode"));
    for (k, x) in inputs.iter().enumerate() {
        for c in 0..3 {
            aces.add(out[2 * k][c], shafts_model::display::aces(x[c]));
            srgb.add(out[2 * k + 1][c], shafts_model::display::srgb_encode((x[c] * 0.1).clamp(0.0, 1.0)));
        }
    }
    aces.assert_within(2e-6);
    srgb.assert_within(2e-5);
}
