//! Every command on the sample scenes at small sizes, through the library functions the binary calls.
//!
//! GPU tests need an adapter (lavapipe in CI); without one they fail with the GPU error, which names
//! `mesa-vulkan-drivers`.

use glam::DVec3;
use shafts_cli::args::{
    BenchArgs, Cli, CompareArgs, NewArgs, QualityArgs, ReferenceArgs, RenderArgs, StressLevel, ValidateArgs,
};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering};
use shafts_model::{SphereOccluder, Visibility};
use shafts_reference::{Reference, ReferenceOptions, ShadowRays};
use shafts_render::{FrameOptions, Method, Renderer};
use shafts_tests::{compare, exr, gpu, ok, scene_file};
use std::path::{Path, PathBuf};

/// A sample scene, its camera at `w`×`h`, its reference there, and a renderer holding it.
fn scene_with_reference(
    name: &str,
    w: u32,
    h: u32,
) -> (shafts_scene::LoadedScene, shafts_planes::Camera, shafts_reference::ReferenceImage, Renderer) {
    let scene = ok(shafts_cli::scenes::load(&scene_file(name)));
    let camera = scene.camera.for_image(w, h);
    let reference = ok(Reference::new(&scene, ReferenceOptions::default()).render(&camera, w, h));
    let mut renderer = Renderer::new(gpu(), wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene).unwrap();
    (scene, camera, reference, renderer)
}

fn render_args(scene: &str, output: PathBuf) -> RenderArgs {
    RenderArgs {
        scene: scene_file(scene),
        output,
        width: Some(40),
        height: Some(30),
        method: None,
        scatter_only: false,
        timings: false,
        frames: 5,
        quality: QualityArgs::default(),
        auto: None,
    }
}

#[test]
fn render_takes_quality_flags_and_prints_timings() {
    use clap::Parser;
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("q.png");
    let cli = Cli::try_parse_from([
        "shafts",
        "render",
        "benchmark",
        "-o",
        png.to_str().unwrap(),
        "--method",
        "raymarch",
        "--steps",
        "12",
        "--planes",
        "7",
        "--grid",
        "6x5",
        "--weights",
        "point",
        "--piece-angle",
        "3.5",
        "--shadow-map",
        "128",
        "--scatter-resolution",
        "quarter",
        "--timings",
        "--frames",
        "2",
        // Large enough that the spot, above the image, is more than 8 quarter-resolution texels away from it
        // (shafts_render::light_peak_in_image) and is drawn at the quarter resolution.
        "--width",
        "320",
        "--height",
        "240",
    ])
    .unwrap_or_else(|e| panic!("{e}"));
    let shafts_cli::args::Command::Render(args) = cli.command else { panic!("not a render command") };
    let mut options = FrameOptions::default();
    args.quality.apply(&mut options);
    assert_eq!(options.raymarch_steps, 12);
    assert_eq!(options.planes.spacing, shafts_planes::Spacing::Uniform { count: 7 });
    assert_eq!(options.planes.grid, [6, 5]);
    assert_eq!(options.planes.weights, shafts_planes::WeightMode::Point);
    assert_eq!(options.planes.piece_angle, Some(3.5f32.to_radians()));
    assert_eq!(options.shadow_resolution, 128);
    assert_eq!(options.scatter_resolution, shafts_render::ScatterResolution::Quarter);
    let out = ok(shafts_cli::render::render(&args));
    // One warm-up frame, then the timed ones: the reported frame is a timed one, drawn at a quarter resolution
    // and upsampled inside the tone mapping; with I_s written alone, by a pass of its own.
    let names: Vec<&str> = out.report.passes.iter().map(|p| p.name).collect();
    for pass in ["surface", "downsample", "scatter", "tonemap"] {
        assert!(names.contains(&pass), "{pass} not timed: {names:?}");
    }
    let table = shafts_cli::render::timings_table(std::slice::from_ref(&out.report));
    assert!(table.contains("downsample") && table.contains("GPU total"), "{table}");
    let alone = ok(shafts_cli::render::render(&RenderArgs { scatter_only: true, ..args.clone() }));
    assert!(alone.report.passes.iter().any(|p| p.name == "upsample"), "{:?}", alone.report.passes);
    for bad in [
        ["--grid", "0"],
        ["--scatter-resolution", "eighth"],
        ["--weights", "fragment"],
        ["--piece-angle", "0"],
        ["--piece-angle", "45"],
    ] {
        let mut argv = vec!["shafts", "render", "benchmark", "-o", "x.png"];
        argv.extend(bad);
        assert!(Cli::try_parse_from(argv).is_err(), "{bad:?} should be refused");
    }
}

#[test]
fn render_writes_display_pngs_and_linear_exrs() {
    let dir = tempfile::tempdir().unwrap();
    for scene in ["benchmark", "figure6a", "light-in-view"] {
        for method in [Method::Planes, Method::PlanesFragment, Method::Raymarch] {
            let tag = format!("{scene}-{method:?}");
            let png = dir.path().join(format!("{tag}.png"));
            let out =
                ok(shafts_cli::render::render(&RenderArgs { method: Some(method), ..render_args(scene, png.clone()) }));
            assert_eq!(out.report.stats.lights, 1);
            let display = image::open(&png).unwrap().to_rgba8();
            assert_eq!(display.dimensions(), (40, 30));
            let luma: Vec<u8> = display.pixels().map(|p| p[1]).collect();
            assert!(luma.iter().max() > luma.iter().min(), "{tag}: a flat image");

            let linear = dir.path().join(format!("{tag}.exr"));
            let scatter = dir.path().join(format!("{tag}-scatter.exr"));
            ok(shafts_cli::render::render(&RenderArgs { method: Some(method), ..render_args(scene, linear.clone()) }));
            ok(shafts_cli::render::render(&RenderArgs {
                method: Some(method),
                scatter_only: true,
                ..render_args(scene, scatter.clone())
            }));
            let (w, h, l) = exr(&linear);
            let (_, _, s) = exr(&scatter);
            assert_eq!((w, h, l.len(), s.len()), (40, 30, 1200, 1200));
            let mut scatter_sum = 0.0;
            for (a, b) in l.iter().zip(&s) {
                for c in 0..3 {
                    assert!(a[c].is_finite() && b[c].is_finite() && b[c] >= 0.0, "{tag}");
                    // I_c = I_o β + I_s, and I_o β ≥ 0.
                    assert!(a[c] >= b[c] * (1.0 - 1e-5) - 1e-7, "{tag}: linear {} below scatter {}", a[c], b[c]);
                }
                scatter_sum += f64::from(b[1]);
            }
            assert!(scatter_sum > 0.0, "{tag}: no in-scattering");
        }
    }
    // A scatter-only PNG is I_s through the display curve: darker than the full display image, never brighter.
    let full = dir.path().join("full.png");
    let only = dir.path().join("only.png");
    ok(shafts_cli::render::render(&render_args("benchmark", full.clone())));
    ok(shafts_cli::render::render(&RenderArgs { scatter_only: true, ..render_args("benchmark", only.clone()) }));
    let (full, only) = (image::open(full).unwrap().to_rgba8(), image::open(only).unwrap().to_rgba8());
    let (sf, so): (u64, u64) =
        full.pixels().zip(only.pixels()).fold((0, 0), |(a, b), (p, q)| (a + u64::from(p[1]), b + u64::from(q[1])));
    assert!(so > 0 && so < sf, "scatter-only {so} vs full {sf}");
    // Built-in scene names work, bad extensions are refused before any work.
    let named = dir.path().join("named.png");
    ok(shafts_cli::render::render(&RenderArgs { scene: "default".into(), ..render_args("default", named.clone()) }));
    assert!(named.exists());
    assert!(shafts_cli::render::render(&render_args("benchmark", dir.path().join("x.jpg"))).is_err());
}

#[test]
fn gltf_files_render_as_they_come_and_become_scene_files() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("models")).unwrap();
    let glb = dir.path().join("models/floor.glb");
    std::fs::write(&glb, shafts_scene::generate::floor().to_glb()).unwrap();

    // `shafts render model.glb`: the made-up spot and camera, against `shafts reference` on the same file.
    let (w, h) = (32, 24);
    let exr_path = dir.path().join("floor.exr");
    let out = ok(shafts_cli::render::render(&RenderArgs {
        scene: glb.clone(),
        scatter_only: true,
        width: Some(w),
        height: Some(h),
        ..render_args("default", exr_path.clone())
    }));
    assert_eq!(out.report.stats.lights, 1, "the spot added over a file without lights");
    let (_, _, gpu_scatter) = exr(&exr_path);
    let reference_path = dir.path().join("floor-reference.exr");
    let truth = ok(shafts_cli::reference::reference(&ReferenceArgs {
        scene: glb.clone(),
        output: reference_path.clone(),
        width: Some(w),
        height: Some(h),
        scatter_only: true,
        tolerance: 1e-5,
        visibility_samples: 32,
    }))
    .image
    .scatter;
    assert!(truth.iter().filter(|p| p.y > 0.0).count() > (w * h / 10) as usize, "the beam is in view");
    let error = compare(&gpu_scatter, &truth);
    assert!(error.rel_rmse < 0.02, "I_s of the glb scene at its default settings: {error:?}");

    // `shafts new model.glb -o scene.ron`: the same scene as RON, its path to the file relative to the RON's.
    std::fs::create_dir(dir.path().join("scenes")).unwrap();
    let ron = dir.path().join("scenes/floor.ron");
    let written = ok(shafts_cli::scenes::new_scene(&NewArgs { input: glb.clone(), output: ron.clone() }));
    assert_eq!(written.geometry[0].path, "../models/floor.glb");
    let (reloaded, _) = shafts_scene::load(&ron).unwrap();
    let (direct, _) = shafts_scene::load(&glb).unwrap();
    assert_eq!(reloaded.lights, direct.lights);
    assert_eq!(reloaded.camera, direct.camera);
    assert_eq!(reloaded.triangle_count(), direct.triangle_count());
    // Only glTF files make scenes; a failed `new` leaves the old file as it was.
    let before = std::fs::read(&ron).unwrap();
    let e = shafts_cli::scenes::new_scene(&NewArgs { input: ron.clone(), output: ron.clone() }).unwrap_err();
    assert!(format!("{e:#}").contains("not a glTF file"), "{e:#}");
    let broken = dir.path().join("models/broken.glb");
    std::fs::write(&broken, b"glTF\x02\0\0\0").unwrap();
    assert!(shafts_cli::scenes::new_scene(&NewArgs { input: broken, output: ron.clone() }).is_err());
    assert_eq!(std::fs::read(&ron).unwrap(), before);

    // A binary glTF named as a scene says what it is and what to do, not "not valid UTF-8".
    let misnamed = dir.path().join("room.ron");
    std::fs::copy(&glb, &misnamed).unwrap();
    let e =
        shafts_cli::render::render(&RenderArgs { scene: misnamed, ..render_args("default", dir.path().join("x.png")) })
            .unwrap_err();
    let text = format!("{e:#}");
    assert!(
        text.contains("room.ron:1:1: not a RON scene file: it looks like a binary glTF") && text.contains("shafts new"),
        "{text}"
    );
}

/// A glossy, textured floor under a spot light and a textured emissive box beside the beam, as a glTF file.
fn glossy_scene() -> Vec<u8> {
    use shafts_scene::generate::{GltfBuilder, MeshData, NodeSpec, checker_png};
    let mut b = GltfBuilder::new();
    let floor = b.material("glossy floor", [0.9, 0.7, 0.5, 1.0], Some(&checker_png(4, 8)));
    b.set_surface(floor, 0.3, 0.35, [0.0; 3]);
    let glow = b.material("glow", [0.2, 0.2, 0.2, 1.0], None);
    b.set_surface(glow, 0.0, 0.8, [2.0, 1.0, 0.5]);
    b.set_emissive_texture(glow, &checker_png(2, 4));
    let place = |b: &mut GltfBuilder, name: &str, data: MeshData, material: usize| {
        let mesh = b.mesh(name, &data, material);
        b.node(NodeSpec { name: name.into(), mesh: Some(mesh), ..NodeSpec::default() });
    };
    place(&mut b, "floor", MeshData::plane(8.0, 8.0, 2.0), floor);
    place(&mut b, "glow", MeshData::cuboid(glam::Vec3::new(-3.2, 0.5, -1.5), glam::Vec3::splat(0.4)), glow);
    let spot = b.spot_light("spot", 60.0, [1.0, 1.0, 1.0], 28f32.to_radians(), 35f32.to_radians());
    b.node(NodeSpec {
        name: "spot".into(),
        light: Some(spot),
        translation: glam::Vec3::new(0.0, 4.0, 0.0),
        rotation: glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        ..NodeSpec::default()
    });
    let camera = b.camera("view", 60f32.to_radians(), 0.05, 50.0);
    let eye = glam::Vec3::new(0.0, 2.0, 3.5);
    b.node(NodeSpec {
        name: "camera".into(),
        camera: Some(camera),
        translation: eye,
        rotation: shafts_model::light::orientation_towards(glam::Vec3::new(0.0, 0.0, 0.5) - eye),
        ..NodeSpec::default()
    });
    b.to_glb()
}

#[test]
fn glossy_and_emissive_surfaces_agree_with_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("glossy.glb");
    std::fs::write(&path, glossy_scene()).unwrap();
    let (scene, warnings) = shafts_scene::load(&path).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let (w, h) = (48, 36);
    let camera = scene.camera.for_image(w, h);
    let options = ReferenceOptions { visibility_samples: 16, ..ReferenceOptions::default() };
    let tracer = Reference::new(&scene, options);
    let reference = ok(tracer.render(&camera, w, h));
    let mut renderer = Renderer::new(gpu(), wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene).unwrap();
    let frame = FrameOptions { separate_scatter: true, ..FrameOptions::from_settings(&scene.render) };
    renderer.render(&camera, w, h, &frame).unwrap();
    let (linear, scatter) = (renderer.read_linear().unwrap(), renderer.read_scatter().unwrap());
    let gpu_surface: Vec<[f32; 3]> =
        linear.iter().zip(&scatter).map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]]).collect();
    // Away from silhouettes, where the rasteriser's sub-pixel precision decides what a pixel shows.
    let edges = tracer.silhouettes(&camera, w, h, 0.5);
    let keep = |i: &usize| !edges[*i];
    let pick = |v: &[[f32; 3]]| -> Vec<[f32; 3]> { (0..v.len()).filter(keep).map(|i| v[i]).collect() };
    let pick_truth: Vec<DVec3> = (0..reference.surface.len()).filter(keep).map(|i| reference.surface[i]).collect();
    let surface = compare(&pick(&gpu_surface), &pick_truth);
    assert!(surface.rel_rmse < 2e-3, "surface term: {surface:?}");
    // The highlight and the emission are there. The brightest a Lambert floor could be is E c/π under the light, E
    // = 60 cd / (4 m)², c the base colour's red times the checker's light squares (sRGB 214/255, 0.672 linear).
    let brightest = pick_truth.iter().map(|c| c.x).fold(0.0, f64::max);
    let lit_floor = 60.0 / 16.0 * 0.9 * 0.672 / std::f64::consts::PI;
    assert!(brightest > 1.5 * lit_floor, "a specular highlight: {brightest} against Lambert {lit_floor}");
    // The box's orange (2, 1, 0.5): redder than the floor's base colour (0.9, 0.7, 0.5) can be.
    let glowing = pick_truth.iter().filter(|c| c.x > 0.2 && c.z < 0.3 * c.x).count();
    assert!(glowing > 15, "the emissive box: {glowing} pixels");
}

#[test]
fn reference_writes_the_ground_truth_and_agrees_with_the_renderer() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (24, 18);
    let args = |output: PathBuf, scatter_only| ReferenceArgs {
        scene: scene_file("no-occluder"),
        output,
        width: Some(w),
        height: Some(h),
        scatter_only,
        tolerance: 1e-6,
        visibility_samples: 64,
    };
    let linear_path = dir.path().join("reference.exr");
    let scatter_path = dir.path().join("reference-scatter.exr");
    let out = ok(shafts_cli::reference::reference(&args(linear_path.clone(), false)));
    ok(shafts_cli::reference::reference(&args(scatter_path.clone(), true)));
    assert_eq!(out.image.stats.not_converged, 0);
    assert!(out.image.stats.hits > 0);
    let (ew, eh, linear) = exr(&linear_path);
    let (_, _, scatter) = exr(&scatter_path);
    assert_eq!((ew, eh), (w, h));
    assert!(scatter.iter().any(|p| p[1] > 0.0));
    for (l, s) in linear.iter().zip(&scatter) {
        assert!(l[1] >= s[1] && s[1] >= 0.0);
    }
    let png = dir.path().join("reference.png");
    ok(shafts_cli::reference::reference(&args(png.clone(), false)));
    assert_eq!(image::open(png).unwrap().to_rgba8().dimensions(), (w, h));

    // The renderer against it. The floor's surface term is the same model: it agrees to f32 precision.
    let scene = ok(shafts_cli::scenes::load(&scene_file("no-occluder")));
    let reference = out.image;
    let mut renderer = Renderer::new(gpu(), wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene).unwrap();
    let camera = scene.camera.for_image(w, h);
    let options = FrameOptions {
        separate_scatter: true,
        method: Method::Raymarch,
        raymarch_steps: 512,
        ..FrameOptions::from_settings(&scene.render)
    };
    renderer.render(&camera, w, h, &options).unwrap();
    let gpu_linear = renderer.read_linear().unwrap();
    let gpu_scatter = renderer.read_scatter().unwrap();
    let gpu_surface: Vec<[f32; 3]> =
        gpu_linear.iter().zip(&gpu_scatter).map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]]).collect();
    let surface = compare(&gpu_surface, &reference.surface);
    assert!(surface.rel_rmse < 1e-4, "surface term: {surface:?}");
    // A 512-step ray march of an unshadowed beam is close to the ground truth.
    let scatter = compare(&gpu_scatter, &reference.scatter);
    assert!(scatter.rel_rmse < 0.02, "I_s: {scatter:?}");
    // And a coarse one is measurably worse: the metric sees the difference.
    let coarse = FrameOptions { raymarch_steps: 2, ..options };
    renderer.render(&camera, w, h, &coarse).unwrap();
    let worse = compare(&renderer.read_scatter().unwrap(), &reference.scatter);
    assert!(worse.rel_rmse > 2.0 * scatter.rel_rmse, "{worse:?} vs {scatter:?}");
}

#[test]
fn the_light_in_view_scenes_are_accurate_at_their_own_settings() {
    // The bench measures the 1% at 512² (docs/benchmarks.md); here a smaller image, where the few pixels
    // beside the light weigh more, against the bounds measured at this size.
    let (w, h) = (96, 96);
    for (name, bound) in [("forward-scatter", 0.01), ("light-in-view", 0.01)] {
        let (scene, camera, reference, mut renderer) = scene_with_reference(name, w, h);
        // The scene's own settings, `quality: Auto` included.
        let (own, _) = shafts_render::scene_options(&scene, &camera, w, h);
        let frame = FrameOptions { separate_scatter: true, ..own };
        renderer.render(&camera, w, h, &frame).unwrap();
        let error = compare(&renderer.read_scatter().unwrap(), &reference.scatter);
        eprintln!("{name} at {w}×{h}, its own settings: I_s relative RMSE {:.3}%", 100.0 * error.rel_rmse);
        assert!(error.rel_rmse <= bound, "{name}: {error:?}");
    }
}

#[test]
fn ray_cast_visibility_matches_the_exact_sphere() {
    // The benchmark scene's sphere (radius 0.5 at (0, 2.5, 0)) as triangles, against the exact ball.
    let scene = ok(shafts_cli::scenes::load(&scene_file("benchmark")));
    let reference = Reference::new(&scene, ReferenceOptions::default());
    let light = scene.lights[0].light.position().unwrap().as_dvec3();
    let rays = ShadowRays { tracer: reference.tracer(), light: &scene.lights[0].light };
    let exact = SphereOccluder { light, center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
    let (mut agree, mut total) = (0, 0);
    for i in 0..40 {
        for j in 0..40 {
            let p = DVec3::new(-2.0 + 0.1 * f64::from(i), 0.01 + 0.05 * f64::from(j), 0.3);
            total += 1;
            agree += usize::from(rays.is_lit(p) == exact.is_lit(p));
        }
    }
    // Only points within the tessellation's few millimetres of the shadow cone's surface may differ.
    assert!(agree as f64 >= 0.98 * total as f64, "{agree} of {total}");
    assert!(!rays.is_lit(DVec3::new(0.0, 1.0, 0.0)) && rays.is_lit(DVec3::new(2.0, 1.0, 0.0)));
    // I_s along rays through the shadow volume, by ray casting and by the exact transitions.
    let lit = LitMedium { light: &scene.lights[0].light, map: None, medium: scene.medium, phase: scene.phase };
    let settings = ReferenceSettings { visibility_samples: 128, ..ReferenceSettings::default() };
    for y in [0.5, 1.0, 1.5] {
        let ray = shafts_model::Ray::between(DVec3::new(-3.0, y, 2.0), DVec3::new(3.0, y, -2.0));
        let a = in_scattering(&ray, &lit, &rays, &settings).unwrap().value.x;
        let b = in_scattering(&ray, &lit, &exact, &settings).unwrap().value.x;
        let open = in_scattering(&ray, &lit, &shafts_model::Unoccluded, &settings).unwrap().value.x;
        assert!(b < 0.95 * open, "the ray at y = {y} does cross the shadow");
        assert!((a - b).abs() <= 0.01 * b, "y = {y}: ray cast {a} vs exact {b}");
    }
}

#[test]
fn validate_reports_the_position_and_field_of_each_error() {
    let all: Vec<PathBuf> = shafts_scene::embedded::scene_names().map(scene_file).collect();
    assert!(all.len() >= 9);
    let report = shafts_cli::validate::validate(&ValidateArgs { scenes: all });
    assert!(report.is_ok(), "{:?}", report.errors);
    assert!(report.warnings.iter().any(|w| w.contains("figure6c.ron") && w.contains("lights[0].map")));

    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.ron");
    std::fs::write(
        &broken,
        "(\n    version: 1,\n    medium: (\n        extinction: -0.5,\n    ),\n    lights: [(kind: Spot(inner_angle_degrees: 40, outer_angle_degrees: 30))],\n)\n",
    )
    .unwrap();
    let report = shafts_cli::validate::validate(&ValidateArgs { scenes: vec![broken.clone()] });
    assert!(!report.is_ok());
    let text = report.errors.join("\n");
    let file = broken.display().to_string();
    // Positions point at the offending field: line 4 column 9, line 6 column 26.
    assert!(text.contains(&format!("{file}:4:9, field `medium.extinction`")), "{text}");
    assert!(text.contains(&format!("{file}:6:26, field `lights[0].kind.inner_angle_degrees`")), "{text}");
    assert!(report.errors.len() >= 2, "every error, not the first: {text}");

    let syntax = dir.path().join("syntax.ron");
    std::fs::write(&syntax, "(\n    version: 1,\n    camera: (fov_y_degrees: 45.0,, ),\n)\n").unwrap();
    let report = shafts_cli::validate::validate(&ValidateArgs { scenes: vec![syntax.clone()] });
    assert!(report.errors.iter().any(|e| e.starts_with(&format!("{}:3:", syntax.display()))), "{:?}", report.errors);

    let missing = dir.path().join("missing-asset.ron");
    std::fs::write(&missing, "(version: 1, geometry: [(path: \"nowhere.gltf\")])\n").unwrap();
    let report = shafts_cli::validate::validate(&ValidateArgs { scenes: vec![missing] });
    assert!(
        report.errors.iter().any(|e| e.contains("nowhere.gltf") && e.contains("geometry[0].path")),
        "{:?}",
        report.errors
    );

    // Through the command line: a non-zero exit.
    use clap::Parser;
    let code = shafts_cli::run(Cli::parse_from(["shafts", "validate", broken.to_str().unwrap()])).unwrap();
    assert_eq!(code, std::process::ExitCode::FAILURE);
}

#[test]
fn bench_writes_its_table_plot_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let report = ok(shafts_cli::bench::bench(&BenchArgs {
        quick: true,
        out: out.clone(),
        scenes: vec![scene_file("benchmark")],
        width: Some(20),
        height: Some(16),
        frames: Some(1),
        in_process: true,
        worker_reference: None,
        worker_range: None,
        worker_out: None,
    }));
    for file in ["bench.csv", "bench.json", "pareto.png", "bench.md"] {
        assert!(out.join(file).exists(), "{file}");
    }
    let csv = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    assert_eq!(csv.lines().count(), report.rows.len() + 1);
    for method in ["planes", "planes-fragment", "raymarch"] {
        assert!(report.rows.iter().any(|r| r.config.method == method));
    }
    for r in &report.rows {
        assert!(r.cpu_ms > 0.0 && r.scatter.rel_rmse.is_finite() && r.linear.rel_rmse.is_finite(), "{r:?}");
        assert_eq!(r.scatter.compared, 20 * 16);
    }
    // More ray-march steps are far better: 64 against 8.
    let rm = |steps| report.rows.iter().find(|r| r.config.steps == Some(steps) && r.config.jitter == Some(false));
    assert!(rm(64).unwrap().scatter.rel_rmse < rm(8).unwrap().scatter.rel_rmse);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), report.rows.len());
    assert!(json["memory"]["figures"].as_array().unwrap().len() >= 3);
    let plot = image::open(out.join("pareto.png")).unwrap().to_rgb8();
    assert!(plot.width() >= 600 && plot.height() >= 400);
    // Text and three colours of fronts are drawn: far from a blank canvas.
    let ink = plot.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    assert!(ink > 5000, "{ink} non-white pixels");
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(md.contains("### benchmark") && md.contains("raymarch") && md.contains("MiB"));
    let scene = &report.scenes[0];
    assert!(scene.equal_error.is_some());
    for resolution in ["full", "half", "quarter"] {
        assert!(report.rows.iter().any(|r| r.config.resolution == resolution), "{resolution}");
    }
    // Each method's fastest setting at 1% is one of its measured rows, at or under the target.
    for (method, best) in &scene.fastest.methods {
        let faster_than =
            |time: f64| report.rows.iter().filter(move |r| r.config.method == *method && r.time_ms() < time);
        match best {
            Some(f) => {
                assert!(f.error <= 0.01, "{method} {}: {}", f.label, f.error);
                let row = report.rows.iter().find(|r| r.config.method == *method && r.config.label == f.label).unwrap();
                assert_eq!(row.time_ms(), f.time_ms);
                assert!(faster_than(f.time_ms).all(|r| r.scatter.rel_rmse > 0.01), "{method}: a faster row reaches 1%");
            }
            None => assert!(faster_than(f64::INFINITY).all(|r| r.scatter.rel_rmse > 0.01), "{method} reaches 1%"),
        }
    }
    assert!(scene.fastest.line().contains("fastest at I_s <= 1%"));
    let own = scene.own_cost.as_ref().expect("the scene's own setting is measured");
    assert!(own.ratio >= 1.0 && own.fastest_ms <= own.time_ms, "{}", own.line());
    assert_eq!(scene.equal_error_away.is_some(), scene.near_light_pixels > 0);
    for r in &report.rows {
        // Leaving pixels out can only shrink the compared set.
        assert_eq!(r.scatter_away.compared + r.scatter_away.skipped, r.scatter.compared + r.scatter.skipped);
    }
    assert!(report.memory.figures.iter().all(|f| f.bytes > f.targets_bytes));
}

/// The reduced sweep passes with no failure at all (`KNOWN_FAILURES` belong to the full sweep).
#[test]
fn the_reduced_stress_sweep_passes() {
    let report = ok(shafts_cli::stress::run_level(&gpu(), StressLevel::Test));
    let cases = ok(shafts_cli::stress::cases(StressLevel::Test));
    assert_eq!(report.renders.len(), 4 * cases.len());
    for variant in shafts_cli::stress::Variant::ALL {
        assert!(report.renders.iter().any(|r| r.variant == variant));
        assert!(report.convergence.iter().any(|c| c.variant == variant && !c.errors.is_empty()));
    }
    // The sweep really renders something to check: most cases have in-scattering.
    assert!(report.renders.iter().filter(|r| r.max_scatter > 0.0).count() > report.renders.len() / 2);
    let failures: Vec<&str> = report.failures.iter().map(|f| f.line.as_str()).collect();
    assert!(failures.is_empty(), "stress failures:\n{}", failures.join("\n"));
}

#[test]
fn compare_measures_an_exr_against_its_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (image, reference) = (dir.path().join("image.exr"), dir.path().join("reference.exr"));
    // A reference, and the same image 10% brighter on every other pixel.
    let (w, h) = (8u32, 4u32);
    let truth: Vec<[f32; 3]> = (0..w * h).map(|i| [1.0 + i as f32, 2.0, 0.5]).collect();
    let brighter: Vec<[f32; 3]> =
        truth.iter().enumerate().map(|(i, p)| if i % 2 == 0 { p.map(|c| c * 1.1) } else { *p }).collect();
    shafts_cli::images::write_exr(&reference, w, h, &truth).unwrap();
    shafts_cli::images::write_exr(&image, w, h, &brighter).unwrap();
    let difference = dir.path().join("difference.png");
    let m = ok(shafts_cli::metrics::compare_files(&CompareArgs {
        image,
        reference: reference.clone(),
        difference: Some(difference.clone()),
    }));
    let shown = image::open(&difference).unwrap().to_rgba8();
    assert_eq!(shown.dimensions(), (w, h));
    // Red on the brighter pixels, black on the others.
    assert!(shown.pixels().enumerate().all(|(i, p)| (p[0] > 0) == (i % 2 == 0) && p[2] == 0), "{shown:?}");
    let (mut err2, mut ref2) = (0.0f64, 0.0f64);
    for (i, p) in truth.iter().enumerate() {
        for &c in p {
            ref2 += f64::from(c).powi(2);
            if i % 2 == 0 {
                err2 += (0.1 * f64::from(c)).powi(2);
            }
        }
    }
    let want = (err2 / ref2).sqrt();
    assert!((m.rel_rmse - want).abs() < 1e-5 * want, "{} against {want}", m.rel_rmse);
    assert_eq!((m.compared, m.skipped, m.non_finite), (32, 0, 0));
    // Images of different sizes: an error that names both and their sizes.
    let small = dir.path().join("small.exr");
    shafts_cli::images::write_exr(&small, 4, 4, &truth[..16]).unwrap();
    let error = shafts_cli::metrics::compare_files(&CompareArgs { image: small, reference, difference: None })
        .unwrap_err()
        .to_string();
    assert!(error.contains("small.exr") && error.contains("4×4") && error.contains("8×4"), "{error}");
}

#[test]
fn command_lines_parse() {
    use clap::Parser;
    let cli =
        Cli::parse_from(["shafts", "render", "a.ron", "-o", "b.exr", "--method", "planes-fragment", "--scatter-only"]);
    match cli.command {
        shafts_cli::args::Command::Render(a) => {
            assert_eq!(a.method, Some(Method::PlanesFragment));
            assert!(a.scatter_only && a.width.is_none());
        }
        other => panic!("{other:?}"),
    }
    let cli = Cli::parse_from(["shafts", "bench", "--quick", "--out", "d", "x.ron", "y.ron"]);
    assert!(matches!(cli.command, shafts_cli::args::Command::Bench(ref b) if b.quick && b.scenes.len() == 2));
    let cli = Cli::parse_from(["shafts", "compare", "a.exr", "b.exr"]);
    assert!(matches!(cli.command, shafts_cli::args::Command::Compare(ref c) if c.reference == Path::new("b.exr")));
    let cli = Cli::parse_from(["shafts", "stress", "--quick"]);
    assert!(matches!(cli.command, shafts_cli::args::Command::Stress(ref s) if s.level() == StressLevel::Quick));
    assert!(Cli::try_parse_from(["shafts", "validate"]).is_err());
    let cli = Cli::parse_from(["shafts", "new", "room.glb", "-o", "room.ron"]);
    assert!(matches!(cli.command, shafts_cli::args::Command::New(ref n) if n.output == Path::new("room.ron")));
    assert!(Cli::try_parse_from(["shafts", "new", "room.glb"]).is_err(), "the output is required");
    let cli = Cli::parse_from(["shafts", "render", "a.ron", "-o", "b.exr", "--auto", "0.02"]);
    assert!(matches!(cli.command, shafts_cli::args::Command::Render(ref a) if a.auto == Some(0.02)));
    // Auto chooses the method and its knobs: naming them too is an error, as is a target out of range.
    for bad in [["--auto", "0.02", "--method", "raymarch"], ["--auto", "0.02", "--steps", "8"], ["--auto", "2", "", ""]]
    {
        let args: Vec<&str> =
            ["shafts", "render", "a.ron", "-o", "b.exr"].into_iter().chain(bad).filter(|a| !a.is_empty()).collect();
        assert!(Cli::try_parse_from(&args).is_err(), "{args:?}");
    }
}

#[test]
fn auto_quality_meets_its_target_against_the_reference() {
    // The plan's prediction, checked as the bench checks it: the measured I_s error of the chosen setting against
    // the reference stays within the target, and a tighter target buys a costlier plan that is more accurate.
    let (w, h) = (96, 96);
    for name in ["benchmark", "light-in-view"] {
        let (scene, camera, reference, mut renderer) = scene_with_reference(name, w, h);
        let base = FrameOptions { separate_scatter: true, ..FrameOptions::from_settings(&scene.render) };
        let mut measured = Vec::new();
        for target in [0.03, 0.005] {
            let plan = shafts_render::auto::plan(&scene, &camera, w, h, &base, target);
            assert!(plan.met, "{name}: {}", plan.summary());
            assert_eq!(plan.lights.len(), scene.lights.len());
            renderer.render(&camera, w, h, &plan.options).unwrap();
            let error = compare(&renderer.read_scatter().unwrap(), &reference.scatter).rel_rmse;
            eprintln!("{name} at {w}×{h}: {} ; measured {:.3}%", plan.summary(), 100.0 * error);
            assert!(error <= target, "{name}: {} measured {error}", plan.summary());
            measured.push((plan.predicted_cost_ms, error));
        }
        assert!(measured[1].0 > measured[0].0, "{name}: a tighter target should cost more: {measured:?}");
        assert!(measured[1].1 < measured[0].1, "{name}: and be more accurate: {measured:?}");
    }
}

#[test]
fn render_with_auto_prints_its_plan() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = render_args("benchmark", dir.path().join("auto.png"));
    args.auto = Some(0.02);
    let out = ok(shafts_cli::render::render(&args));
    assert_eq!((out.width, out.height), (40, 30));
    let plan = out.plan.expect("--auto makes a plan");
    assert!(plan.starts_with("predicted ") && plan.contains("target 2.00%"), "{plan}");
    // Without it, the scene's own Manual settings: no plan.
    let out = ok(shafts_cli::render::render(&render_args("benchmark", dir.path().join("manual.png"))));
    assert!(out.plan.is_none());
}
