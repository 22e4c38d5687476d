//! Shadow-map visibility on a real adapter (lavapipe in CI) against exact visibility from a sphere, for a spot and
//! a point light; the WGSL lookups against their CPU twins (`shafts_shadow::lookup`, `shafts_shadow::range`); and
//! the skip/reuse decisions.

use glam::{Mat4, Vec3};
use shafts_gpu::{GpuContext, GpuMesh, MeshVertex};
use shafts_model::{Light, PointLight, SphereOccluder, SpotLight, Visibility};
use shafts_shadow::{ShadowCaster, ShadowMap, ShadowPass, ShadowSettings, VISIBILITY_WGSL};
use wgpu::util::DeviceExt;

fn gpu() -> GpuContext {
    GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

fn uv_sphere(device: &wgpu::Device, queue: &wgpu::Queue, radius: f32) -> GpuMesh {
    let (rings, segments) = (32u32, 64u32);
    let mut vertices = Vec::new();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = std::f32::consts::TAU * s as f32 / segments as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            vertices.push(MeshVertex { position: (n * radius).to_array(), normal: n.to_array(), uv: [0.0; 2] });
        }
    }
    let mut indices = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let a = r * (segments + 1) + s;
            let b = a + segments + 1;
            indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    GpuMesh::new(device, queue, "sphere", &vertices, &indices)
}

const PROBE: &str = r#"
@group(0) @binding(0) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> results: array<f32>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&points) {
        results[id.x] = shadow_visibility(points[id.x].xyz);
    }
}
"#;

/// `shadow_segment_may_change` for the stretch between each pair of world points (0 or 1), then
/// `shadow_lookups_may_change_at` for it at a level twice as coarse as its own (as a march picks one for all its
/// stretches).
const SEGMENT_PROBE: &str = r#"
@group(0) @binding(0) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> results: array<f32>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&points) / 2u {
        let a = shadow.view_proj[0] * vec4<f32>(points[2u * id.x].xyz, 1.0);
        let b = shadow.view_proj[0] * vec4<f32>(points[2u * id.x + 1u].xyz, 1.0);
        results[2u * id.x] = select(0.0, 1.0, shadow_segment_may_change(a, b));
        let la = shadow_lookup_clip(a, 0u);
        let lb = shadow_lookup_clip(b, 0u);
        let extent = (max(la.xy, lb.xy) - min(la.xy, lb.xy)) / shadow.params.x + vec2<f32>(2.0);
        let coarser = shadow_range_level(2.0 * max(extent.x, extent.y));
        results[2u * id.x + 1u] = select(0.0, 1.0, shadow_lookups_may_change_at(la, lb, coarser));
    }
}
"#;

/// Evaluates `shadow_visibility` at `points` on the GPU.
fn probe(gpu: &GpuContext, pass: &ShadowPass, map: &ShadowMap, points: &[Vec3]) -> Vec<f32> {
    run_probe(gpu, pass, map, PROBE, points, points.len())
}

/// Runs `shader`'s `probe` entry point over `points`, with `count` results.
fn run_probe(
    gpu: &GpuContext,
    pass: &ShadowPass,
    map: &ShadowMap,
    shader: &str,
    points: &[Vec3],
    count: usize,
) -> Vec<f32> {
    run_probe_with(gpu, pass, map, shader, points, count, &[])
}

/// [`run_probe`] with the pipeline's override `constants`.
fn run_probe_with(
    gpu: &GpuContext,
    pass: &ShadowPass,
    map: &ShadowMap,
    shader: &str,
    points: &[Vec3],
    count: usize,
    constants: &[(&str, f64)],
) -> Vec<f32> {
    let device = &gpu.device;
    let source = shafts_gpu::compose_wgsl(&[VISIBILITY_WGSL, shader]);
    shafts_gpu::validate_wgsl(&source).unwrap();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("probe"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout0 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[0, 1].map(|binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: binding == 0 },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: Some(&device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&layout0), None, Some(pass.lookup_layout())],
            immediate_size: 0,
        })),
        module: &module,
        entry_point: Some("probe"),
        compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
        cache: None,
    });
    let data: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 1.0]).collect();
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&data),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = 4 * count.max(1) as u64;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let group0 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &layout0,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut cpass = encoder.begin_compute_pass(&Default::default());
        cpass.set_pipeline(&pipeline);
        cpass.set_bind_group(0, &group0, &[]);
        cpass.set_bind_group(2, map.bind_group(), &[]);
        cpass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    let bytes = shafts_gpu::read_buffer(device, &gpu.queue, &output).expect("the visibility probe reads back");
    bytemuck::cast_slice::<u8, f32>(&bytes).to_vec()
}

fn test_points() -> Vec<Vec3> {
    let mut points = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            for y in [0.0f32, 1.0, 2.2] {
                points.push(Vec3::new(i as f32 * 0.1 - 2.0, y, j as f32 * 0.1 - 2.0));
            }
        }
    }
    points
}

fn check(light: Light, settings: ShadowSettings, min_agreement: f64) {
    let gpu = gpu();
    let pass = ShadowPass::new(&gpu.device);
    let sphere = uv_sphere(&gpu.device, &gpu.queue, 0.5);
    let center = Vec3::new(0.0, 2.5, 0.0);
    let casters = [ShadowCaster { mesh: &sphere, transform: Mat4::from_translation(center), id: 7 }];
    let mut map = pass.create_map(&gpu.device, &gpu.queue, &light, settings);
    let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &casters, &[]);
    assert!(plan.render && plan.draws >= 1, "{plan:?}");
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pass.record(&mut encoder, &map, &casters, &plan, None);
    gpu.queue.submit([encoder.finish()]);

    let exact = SphereOccluder { light: light.position().unwrap().as_dvec3(), center: center.as_dvec3(), radius: 0.5 };
    let points = test_points();
    let got = probe(&gpu, &pass, &map, &points);
    let mut agree = 0usize;
    let mut shadowed = 0usize;
    for (p, h) in points.iter().zip(&got) {
        assert!(h.is_finite() && (0.0..=1.0).contains(h));
        let lit = exact.is_lit(p.as_dvec3());
        shadowed += usize::from(!lit);
        // PCF softens a texel or two at the edge: count a match when the filtered value is on the right side.
        if (lit && *h > 0.5) || (!lit && *h < 0.5) {
            agree += 1;
        }
    }
    let fraction = agree as f64 / points.len() as f64;
    assert!(shadowed > 50, "the test should cover the shadow ({shadowed} points)");
    assert!(fraction >= min_agreement, "{fraction} of points agree with exact visibility");
}

#[test]
fn spot_shadow_matches_exact_visibility() {
    let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()));
    check(light, ShadowSettings { resolution: 512, ..Default::default() }, 0.995);
}

#[test]
fn point_shadow_matches_exact_visibility() {
    let light = Light::Point(PointLight { position: Vec3::new(0.3, 5.0, -0.2), ..PointLight::default() });
    check(light, ShadowSettings { resolution: 256, ..Default::default() }, 0.99);
}

#[test]
fn maps_are_skipped_without_casters_and_reused_while_still() {
    let gpu = gpu();
    let pass = ShadowPass::new(&gpu.device);
    let sphere = uv_sphere(&gpu.device, &gpu.queue, 0.5);
    let spot = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 0.3);
    let light = Light::Spot(spot);
    let mut map =
        pass.create_map(&gpu.device, &gpu.queue, &light, ShadowSettings { resolution: 64, ..Default::default() });
    let outside = [ShadowCaster { mesh: &sphere, transform: Mat4::from_translation(Vec3::new(6.0, 1.0, 0.0)), id: 1 }];
    let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &outside, &[]);
    assert!(plan.no_casters && !plan.render);
    let inside = [ShadowCaster { mesh: &sphere, transform: Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0)), id: 1 }];
    assert!(pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &inside, &[]).render);
    let again = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &inside, &[]);
    assert!(again.reused && !again.render);
    let moved = [ShadowCaster { mesh: &sphere, transform: Mat4::from_translation(Vec3::new(0.1, 2.0, 0.0)), id: 1 }];
    assert!(pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &moved, &[]).render);
    let turned = Light::Spot(SpotLight {
        orientation: shafts_model::light::orientation_towards(Vec3::new(0.1, -1.0, 0.0)),
        ..spot
    });
    assert!(pass.prepare(&gpu.device, &gpu.queue, &mut map, &turned, &moved, &[]).render);
}

#[test]
fn shaders_validate() {
    shafts_gpu::validate_wgsl(include_str!("../src/depth.wgsl")).unwrap();
    shafts_gpu::validate_wgsl(&shafts_gpu::compose_wgsl(&[VISIBILITY_WGSL, PROBE])).unwrap();
    shafts_gpu::validate_wgsl(&shafts_gpu::compose_wgsl(&[VISIBILITY_WGSL, SEGMENT_PROBE])).unwrap();
    shafts_gpu::validate_wgsl(include_str!("../src/range.wgsl")).unwrap();
}

#[test]
fn occlusion_radius_bounds_a_blocked_cone() {
    let gpu = gpu();
    let pass = ShadowPass::new(&gpu.device);
    let corners = [[-20.0f32, 0.0, -20.0], [20.0, 0.0, -20.0], [20.0, 0.0, 20.0], [-20.0, 0.0, 20.0]];
    let vertices: Vec<MeshVertex> =
        corners.iter().map(|p| MeshVertex { position: *p, normal: [0.0, 1.0, 0.0], uv: [0.0; 2] }).collect();
    let floor = GpuMesh::new(&gpu.device, &gpu.queue, "floor", &vertices, &[0, 2, 1, 0, 3, 2]);
    let casters = [ShadowCaster { mesh: &floor, transform: Mat4::IDENTITY, id: 1 }];
    let outer = 30f32.to_radians();
    let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, outer));
    let mut map =
        pass.create_map(&gpu.device, &gpu.queue, &light, ShadowSettings { resolution: 128, ..Default::default() });
    let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &casters, &[]);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pass.record(&mut encoder, &map, &casters, &plan, None);
    gpu.queue.submit([encoder.finish()]);
    let r = shafts_shadow::occlusion_radius(&gpu.device, &gpu.queue, &map, &light)
        .unwrap()
        .expect("the floor blocks the cone");
    // The cone's rim meets the floor at 5 / cos 30° ≈ 5.77 m; the bound must cover it, and not by much.
    let rim = 5.0 / outer.cos();
    assert!(r >= rim && r < rim * 1.1, "{r} vs {rim}");

    // A cone that escapes past the floor's edge has no bound.
    let wide = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::new(1.0, -0.2, 0.0), 0.5));
    let mut map =
        pass.create_map(&gpu.device, &gpu.queue, &wide, ShadowSettings { resolution: 64, ..Default::default() });
    let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &wide, &casters, &[]);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pass.record(&mut encoder, &map, &casters, &plan, None);
    gpu.queue.submit([encoder.finish()]);
    assert_eq!(shafts_shadow::occlusion_radius(&gpu.device, &gpu.queue, &map, &wide).unwrap(), None);
}

#[test]
fn the_depth_range_pyramid_and_its_segment_test_match_their_cpu_twins() {
    // The sun straight down on a sphere over a large one (a ground), a 200² map (not a power of two, so the last
    // texel of some levels takes an odd one left over).
    let gpu = gpu();
    let pass = ShadowPass::new(&gpu.device);
    let sphere = uv_sphere(&gpu.device, &gpu.queue, 0.5);
    let light = Light::Directional(shafts_model::DirectionalLight::default());
    let resolution = 200;
    let ground = Mat4::from_translation(Vec3::new(0.0, -6.0, 0.0)) * Mat4::from_scale(Vec3::splat(12.0));
    let casters = [
        ShadowCaster { mesh: &sphere, transform: Mat4::from_translation(Vec3::new(0.2, 2.5, 0.0)), id: 7 },
        ShadowCaster { mesh: &sphere, transform: ground, id: 8 },
    ];
    let mut map = pass.create_map(&gpu.device, &gpu.queue, &light, ShadowSettings { resolution, ..Default::default() });
    let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &casters, &[]);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pass.record(&mut encoder, &map, &casters, &plan, None);
    gpu.queue.submit([encoder.finish()]);

    let depths = shafts_gpu::read_depth32(&gpu.device, &gpu.queue, map.texture()).unwrap();
    let pyramid = shafts_shadow::depth_range_pyramid(&depths, resolution);
    assert_eq!(pyramid.len() as u32, shafts_shadow::DepthRange::levels(resolution));
    assert_eq!(pyramid.last().map(Vec::len), Some(1));
    let dilated = shafts_shadow::range::dilated(&pyramid);
    for (texture, levels, what) in
        [(map.depth_range().texture(), &pyramid, "pyramid"), (map.depth_range().dilated_texture(), &dilated, "dilated")]
    {
        for (k, level) in levels.iter().enumerate() {
            let got = shafts_gpu::read_rg32f(&gpu.device, &gpu.queue, texture, k as u32).unwrap();
            let got: Vec<(f32, f32)> = got.iter().map(|r| (r[0], r[1])).collect();
            assert_eq!(&got, level, "{what} level {k}");
        }
    }
    // Dilation widens every texel's range except the last's of the top level.
    assert!(dilated[0].iter().zip(&pyramid[0]).all(|(d, p)| d.0 <= p.0 && d.1 >= p.1));
    assert!(dilated[0].iter().zip(&pyramid[0]).any(|(d, p)| d.0 < p.0 || d.1 > p.1));
    let (least, greatest) = pyramid.last().unwrap()[0];
    assert!(least < greatest, "the spheres at their depths: {least} {greatest}");

    // Stretches between random points above the ground: the GPU and the CPU twin decide alike, both answers occur, and
    // a stretch said not to change has one visibility all along it (nearest-texel comparisons on the CPU).
    let mut points = Vec::new();
    let mut seed = 12345u32;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    for _ in 0..2000 {
        let a = Vec3::new(next() * 3.0 - 1.5, next() * 3.0, next() * 3.0 - 1.5);
        let b = a + Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 0.6;
        points.extend([a, b]);
    }
    let got = run_probe(&gpu, &pass, &map, SEGMENT_PROBE, &points, points.len());
    let view_proj = map.view_projections()[0];
    let to_map = |p: Vec3| {
        let n = view_proj.project_point3(p);
        Vec3::new(0.5 + 0.5 * n.x, 0.5 - 0.5 * n.y, n.z.min(0.999_999))
    };
    let inside = |m: Vec3| m.x >= 0.0 && m.x <= 1.0 && m.y >= 0.0 && m.y <= 1.0 && m.z >= 0.0;
    let lit = |m: Vec3| {
        let res = resolution as f32;
        let (x, y) = ((m.x * res).floor().min(res - 1.0) as usize, (m.y * res).floor().min(res - 1.0) as usize);
        depths[y * resolution as usize + x] >= m.z
    };
    let (mut agree, mut compared, mut changing, mut still, mut coarser_only) = (0, 0, 0, 0, 0);
    for (pair, answers) in points.chunks(2).zip(got.chunks(2)) {
        let (g, coarse) = (&answers[0], answers[1]);
        // A coarser level covers more: it says "may change" wherever the stretch's own level does.
        assert!(coarse >= *g, "the coarser level misses a change: {} {}", pair[0], pair[1]);
        coarser_only += usize::from(coarse > *g);
        let (a, b) = (to_map(pair[0]), to_map(pair[1]));
        if !(inside(a) && inside(b)) {
            assert_eq!(*g, 1.0, "a stretch leaving the map may change");
            continue;
        }
        let cpu = shafts_shadow::range::segment_may_change(&pyramid, resolution, a, b);
        compared += 1;
        agree += usize::from(cpu == (*g == 1.0));
        if cpu {
            changing += 1;
        } else {
            still += 1;
            let first = lit(a);
            for k in 1..=32 {
                let m = a.lerp(b, k as f32 / 32.0);
                assert_eq!(lit(m), first, "a stretch said not to change does: {a} {b}");
            }
        }
    }
    assert!(changing > 50 && still > 50, "both answers should occur: {changing} {still}");
    assert!(coarser_only > 0, "the coarser level should say more stretches may change");
    assert!(agree as f64 >= 0.995 * compared as f64, "{agree} of {compared} agree");
}

/// Each point's `shadow_lookup` (uv, depth, layer; layer −1 outside the map), `shadow_visibility_tap`,
/// `shadow_tap_at` of the lookup (the ray march's tap), `shadow_visibility` (the surfaces' filter), and
/// `shadow_cube_ray_lookup` of the point on a ray to it from a fixed origin (the point light's march).
const LOOKUP_PROBE: &str = r#"
@group(0) @binding(0) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> results: array<f32>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&points) {
        let world = points[id.x].xyz;
        let at = shadow_lookup(world);
        results[11u * id.x] = at.x;
        results[11u * id.x + 1u] = at.y;
        results[11u * id.x + 2u] = at.z;
        results[11u * id.x + 3u] = at.w;
        results[11u * id.x + 4u] = shadow_visibility_tap(world);
        results[11u * id.x + 5u] = shadow_tap_at(at);
        results[11u * id.x + 6u] = shadow_visibility(world);
        let origin = vec3<f32>(-1.3, 0.4, 2.1);
        let t = length(world - origin);
        let ray = shadow_cube_ray(origin, (world - origin) / t);
        let along = shadow_cube_ray_lookup(ray, world - shadow.light.xyz, t);
        results[11u * id.x + 7u] = along.x;
        results[11u * id.x + 8u] = along.y;
        results[11u * id.x + 9u] = along.z;
        results[11u * id.x + 10u] = along.w;
    }
}
"#;

#[test]
fn six_layer_lookups_and_taps_match_their_cpu_twins() {
    let gpu = gpu();
    for pcf_radius in [0, 1, 2] {
        check_lookups(&gpu, pcf_radius);
    }
}

/// [`six_layer_lookups_and_taps_match_their_cpu_twins`] with the surfaces' filter of radius `pcf_radius`.
fn check_lookups(gpu: &GpuContext, pcf_radius: u32) {
    use shafts_shadow::lookup::{filtered_tap, lookup, pcf_visibility};
    let pass = ShadowPass::new(&gpu.device);
    let position = Vec3::new(0.3, 2.0, -0.2);
    let light = Light::Point(PointLight { position, ..PointLight::default() });
    let sphere = uv_sphere(&gpu.device, &gpu.queue, 0.35);
    // One caster on each side of the light, a little off the axes, so that every cube face holds a shadow.
    let tilt = Vec3::new(0.13, 0.07, -0.11);
    let centers = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z].map(|d| position + d * 1.1 + tilt);
    let casters: Vec<ShadowCaster<'_>> = centers
        .iter()
        .enumerate()
        .map(|(i, c)| ShadowCaster { mesh: &sphere, transform: Mat4::from_translation(*c), id: i as u64 })
        .collect();
    let settings = ShadowSettings { resolution: 128, pcf_radius };
    let mut map = pass.create_map(&gpu.device, &gpu.queue, &light, settings);
    let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &casters, &[]);
    assert!(plan.render && plan.draws >= 6, "{plan:?}");
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pass.record(&mut encoder, &map, &casters, &plan, None);
    gpu.queue.submit([encoder.finish()]);

    // Points on a Fibonacci sphere of directions around the light, at four distances (in front of, among and
    // behind the casters).
    let directions = 1500;
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    let mut points = Vec::new();
    for k in 0..directions {
        let y = 1.0 - 2.0 * (k as f32 + 0.5) / directions as f32;
        let r = (1.0 - y * y).sqrt();
        let d = Vec3::new(r * (golden * k as f32).cos(), y, r * (golden * k as f32).sin());
        points.extend([0.6f32, 1.6, 2.5, 3.5].map(|t| position + d * t));
    }
    let got = run_probe(gpu, &pass, &map, LOOKUP_PROBE, &points, 11 * points.len());
    // A pipeline with the radius as a constant (PCF_RADIUS, the surfaces') filters exactly as one that reads it.
    let fixed = [("PCF_RADIUS", f64::from(pcf_radius))];
    let got_fixed = run_probe_with(gpu, &pass, &map, LOOKUP_PROBE, &points, 11 * points.len(), &fixed);
    assert_eq!(got, got_fixed, "radius {pcf_radius}: PCF_RADIUS changes a lookup");
    let layers: Vec<Vec<f32>> = (0..6)
        .map(|l| shafts_gpu::read_depth32_layer(&gpu.device, &gpu.queue, map.texture(), l).expect("the map reads back"))
        .collect();
    let resolution = map.settings().resolution;

    let (mut compared, mut far_off, mut total_difference) = (0usize, 0usize, 0.0f64);
    let (mut filtered_far_off, mut filtered_difference, mut partly_lit) = (0usize, 0.0f64, 0usize);
    let (mut marched_compared, mut marched_other_face) = (0usize, 0usize);
    let mut lit_per_layer = [[0usize; 2]; 6];
    for (p, g) in points.iter().zip(got.chunks_exact(11)) {
        assert_eq!(g[5], g[4], "{p}: shadow_tap_at of the lookup is shadow_visibility_tap");
        // Directions on a face's edge may go to either face in f32: leave them out.
        let mut a = (*p - position).abs().to_array();
        a.sort_by(f32::total_cmp);
        if a[2] - a[1] < 1e-4 * a[2] {
            continue;
        }
        let cpu = lookup(map.view_projections(), Some(position), *p);
        // The march's lookup along a ray: the same layer, and the same place up to its rounding.
        if g[10] != g[3] {
            marched_other_face += 1;
        } else if g[3] >= 0.0 {
            marched_compared += 1;
            let near = (g[7] - g[0]).abs() < 2e-5 && (g[8] - g[1]).abs() < 2e-5 && (g[9] - g[2]).abs() < 2e-6;
            assert!(near, "{p}: the march's lookup {:?} against shadow_lookup's {:?}", &g[7..11], &g[0..4]);
        }
        let Some(at) = cpu else {
            assert!(g[3] < 0.0, "{p}: outside the map on the CPU, inside on the GPU ({g:?})");
            assert_eq!(g[4], 1.0, "{p}: outside the map is lit");
            assert_eq!(g[6], 1.0, "{p}: outside the map is lit to the filter too");
            continue;
        };
        assert_eq!(g[3], at.layer as f32, "{p}: the layer");
        assert!((g[0] - at.uv.x).abs() < 2e-5 && (g[1] - at.uv.y).abs() < 2e-5, "{p}: uv {g:?} against {at:?}");
        assert!((g[2] - at.depth).abs() < 2e-6, "{p}: depth {} against {}", g[2], at.depth);
        let tap = filtered_tap(&layers[at.layer as usize], resolution, &at);
        let difference = f64::from((g[4] - tap).abs());
        compared += 1;
        total_difference += difference;
        far_off += usize::from(difference > 1.0 / 16.0);
        lit_per_layer[at.layer as usize][usize::from(tap > 0.5)] += 1;
        let filtered = pcf_visibility(&layers[at.layer as usize], resolution, &at, pcf_radius);
        let difference = f64::from((g[6] - filtered).abs());
        filtered_difference += difference;
        filtered_far_off += usize::from(difference > 1.0 / 16.0);
        partly_lit += usize::from(filtered > 0.05 && filtered < 0.95);
    }
    assert!(compared > 4000, "{compared} points compared");
    // lavapipe agrees to 1e-11 on average. Other hardware quantises its filter weights (Vulkan asks for 4 bits of
    // sub-texel precision at least), and a depth within an ulp of a texel's may compare either way.
    let mean = total_difference / compared as f64;
    assert!(mean < 1e-4, "mean |GPU − CPU| of the filtered tap {mean}");
    assert!(far_off * 500 <= compared, "{far_off} of {compared} taps differ by more than 1/16");
    let mean = filtered_difference / compared as f64;
    assert!(mean < 1e-4, "radius {pcf_radius}: mean |GPU − CPU| of the surfaces' filter {mean}");
    assert!(filtered_far_off * 500 <= compared, "radius {pcf_radius}: {filtered_far_off} of {compared} differ by 1/16");
    assert!(partly_lit > 40, "radius {pcf_radius}: {partly_lit} points on a filtered shadow edge");
    assert!(
        marched_compared > 4000 && marched_other_face == 0,
        "{marched_compared}, {marched_other_face} on another face"
    );
    for (layer, [shadowed, lit]) in lit_per_layer.iter().enumerate() {
        assert!(*shadowed >= 30 && *lit >= 30, "layer {layer}: {shadowed} shadowed and {lit} lit points");
    }
}

/// A UV sphere's world-space triangles under `transform`, as [`uv_sphere`] builds it.
fn uv_sphere_triangles(radius: f32, transform: Mat4) -> Vec<[Vec3; 3]> {
    let (rings, segments) = (32u32, 64u32);
    let vertex = |r: u32, s: u32| {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        let phi = std::f32::consts::TAU * s as f32 / segments as f32;
        transform.transform_point3(Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()) * radius)
    };
    let mut triangles = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (vertex(r, s), vertex(r + 1, s), vertex(r, s + 1), vertex(r + 1, s + 1));
            triangles.extend([[a, b, c], [c, b, d]]);
        }
    }
    triangles
}

#[test]
fn the_cpu_map_matches_the_caster_pass_and_its_taps_the_gpus() {
    // A sphere over a large one (a ground) from a spot, a point light (six layers, the ground around it) and the
    // sun: the map drawn on the CPU (`shafts_shadow::raster`) against the one the caster pass draws, texel by texel,
    // and the CPU map's taps against `shadow_visibility_tap` on the GPU's map.
    let gpu = gpu();
    let pass = ShadowPass::new(&gpu.device);
    let sphere = uv_sphere(&gpu.device, &gpu.queue, 0.5);
    let small = Mat4::from_translation(Vec3::new(0.2, 2.5, 0.0));
    let ground = Mat4::from_translation(Vec3::new(0.0, -6.0, 0.0)) * Mat4::from_scale(Vec3::splat(6.5));
    // A dome around everything puts the spot inside a caster's bounds: its map's near plane is then a hair from the
    // light, and the dome's triangles behind the light are clipped there.
    let dome = Mat4::from_scale(Vec3::splat(40.0));
    let spot = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()));
    let cases = [
        (spot, vec![small, ground]),
        (
            Light::Point(PointLight { position: Vec3::new(0.3, 4.0, -0.2), ..PointLight::default() }),
            vec![small, ground],
        ),
        (Light::Directional(shafts_model::DirectionalLight::default()), vec![small, ground]),
        (spot, vec![small, ground, dome]),
    ];
    let resolution = 200;
    for (light, transforms) in cases {
        let casters: Vec<ShadowCaster<'_>> = transforms
            .iter()
            .enumerate()
            .map(|(i, t)| ShadowCaster { mesh: &sphere, transform: *t, id: 7 + i as u64 })
            .collect();
        let triangles: Vec<[Vec3; 3]> = transforms.iter().flat_map(|t| uv_sphere_triangles(0.5, *t)).collect();
        let settings = ShadowSettings { resolution, ..Default::default() };
        let mut map = pass.create_map(&gpu.device, &gpu.queue, &light, settings);
        let plan = pass.prepare(&gpu.device, &gpu.queue, &mut map, &light, &casters, &[]);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        pass.record(&mut encoder, &map, &casters, &plan, None);
        gpu.queue.submit([encoder.finish()]);

        let bounds: Vec<shafts_shadow::CasterBounds> = casters.iter().map(shafts_shadow::CasterBounds::of).collect();
        let projection = shafts_shadow::map_projection(&light, &bounds, &[], resolution)
            .unwrap_or_else(|| panic!("{light:?}: the casters meet the light"));
        assert_eq!(&projection.view_projs[..map.view_projections().len()], map.view_projections(), "{light:?}");
        let cpu = shafts_shadow::CpuShadowMap::new(&light, projection, &triangles, resolution);
        assert_eq!(cpu.layers().len(), map.view_projections().len(), "{light:?}");
        let texels = (resolution * resolution) as usize;
        let (mut same, mut covered) = (0usize, 0usize);
        for (l, layer) in cpu.layers().iter().enumerate() {
            let gpu_depths = shafts_gpu::read_depth32_layer(&gpu.device, &gpu.queue, map.texture(), l as u32).unwrap();
            assert_eq!(gpu_depths.len(), texels, "{light:?}");
            for (c, g) in layer.iter().zip(&gpu_depths) {
                covered += usize::from(*g < 1.0);
                // The rasterisers may round the depth plane differently; a covered texel's depth agrees to a few
                // units of the 32-bit float.
                same += usize::from((c - g).abs() <= 1e-5 * g.max(1e-3));
            }
        }
        let total = texels * cpu.layers().len();
        assert!(covered > total / 100, "{light:?}: the casters should cover the map ({covered} of {total})");
        assert!(same as f64 >= 0.998 * total as f64, "{light:?}: {same} of {total} texels agree");

        // Taps at points between and around the spheres.
        let points = test_points();
        let got = run_probe(&gpu, &pass, &map, TAP_PROBE, &points, points.len());
        let agree = points.iter().zip(&got).filter(|(p, g)| (cpu.tap(**p) - **g).abs() <= 0.02).count();
        let shadowed = got.iter().filter(|g| **g < 0.5).count();
        assert!(shadowed > 50, "{light:?}: the points should reach the shadow ({shadowed})");
        assert!(agree as f64 >= 0.998 * points.len() as f64, "{light:?}: {agree} of {} taps agree", points.len());

        // A pipeline that knows the map has one layer (SHADOW_ONE_LAYER, the surfaces') looks up, taps and
        // filters exactly as one that reads the layers from the map.
        if map.layers() == 1 {
            let general = run_probe(&gpu, &pass, &map, LOOKUP_PROBE, &points, 11 * points.len());
            let one_layer = run_probe_with(
                &gpu,
                &pass,
                &map,
                LOOKUP_PROBE,
                &points,
                11 * points.len(),
                &[("SHADOW_ONE_LAYER", 1.0)],
            );
            assert_eq!(general, one_layer, "{light:?}: SHADOW_ONE_LAYER changes a lookup");
            let filtered = general.chunks_exact(11).filter(|g| g[6] > 0.05 && g[6] < 0.95).count();
            assert!(filtered > 10, "{light:?}: points on the filter's shadow edge ({filtered})");
        } else {
            assert_eq!(map.layers(), 6, "{light:?}: a point light's map has six layers");
        }
    }
}

/// `shadow_visibility_tap` at each point.
const TAP_PROBE: &str = r#"
@group(0) @binding(0) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> results: array<f32>;

@compute @workgroup_size(64)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&points) {
        results[id.x] = shadow_visibility_tap(points[id.x].xyz);
    }
}
"#;
