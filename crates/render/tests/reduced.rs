//! In-scattering at a reduced resolution: the depth downsample and the nearest-depth upsample on the GPU against
//! their CPU twins in `shafts_composite`, and the upsampled image against the full-resolution one.

mod common;

use common::*;
use shafts_composite::downsample::footprint_depth;
use shafts_composite::refine::needs_refinement;
use shafts_composite::upsample::{ReducedImage, upsample_pixel, view_depth};
use shafts_render::{FrameOptions, LightQuality, Method, ScatterResolution};

// Not a multiple of 4, so that the footprints are uneven.
const WIDTH: u32 = 98;
const HEIGHT: u32 = 75;

fn render_sized(
    resolution: ScatterResolution,
    method: Method,
    (width, height): (u32, u32),
) -> (shafts_render::Renderer, FrameOptions) {
    let scene = load("benchmark");
    let mut r = renderer(&gpu(), &scene);
    // Every light at the reduced resolution, even one near the image (at this size the benchmark's spot is within
    // the margin of `light_peak_in_image`), so that the reduced targets hold it all.
    let options = FrameOptions {
        method,
        raymarch_steps: 32,
        scatter_resolution: resolution,
        lights_in_view_at_full: false,
        ..options(&scene)
    };
    r.render(&scene.camera.for_image(width, height), width, height, &options).unwrap();
    (r, options)
}

fn render(resolution: ScatterResolution, method: Method) -> (shafts_render::Renderer, FrameOptions) {
    render_sized(resolution, method, (WIDTH, HEIGHT))
}

fn relative_rmse(got: &[[f32; 4]], want: &[[f32; 4]]) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (g, w) in got.iter().zip(want) {
        for c in 0..3 {
            num += f64::from(g[c] - w[c]).powi(2);
            den += f64::from(w[c]).powi(2);
        }
    }
    (num / den).sqrt()
}

#[test]
fn the_gpu_upsample_matches_its_cpu_twin() {
    let scene = load("benchmark");
    let camera = scene.camera.for_image(WIDTH, HEIGHT);
    let projection = camera.projection_matrix();
    let depth_from_ndc = [projection.z_axis.z, projection.w_axis.z];
    for method in [Method::Raymarch, Method::Planes] {
        for resolution in [ScatterResolution::Half, ScatterResolution::Quarter] {
            let (r, options) = render(resolution, method);
            let what = format!("{} at {}", method.name(), resolution.name());
            let full_depth = r.read_depth().unwrap();
            let Some(reduced) = r.read_reduced().unwrap() else {
                panic!("{what}: the frame kept no reduced targets");
            };
            let divisor = resolution.divisor();
            assert_eq!((reduced.width, reduced.height), (WIDTH.div_ceil(divisor), HEIGHT.div_ceil(divisor)));
            // The reduced depth is exactly the nearest (or, in a checkerboard, farthest) depth of each footprint.
            for y in 0..reduced.height {
                for x in 0..reduced.width {
                    let want = footprint_depth(&full_depth, WIDTH, HEIGHT, divisor, x, y);
                    assert_eq!(reduced.depth[(y * reduced.width + x) as usize], want, "{what}: texel ({x}, {y})");
                }
            }
            let color: Vec<[f32; 3]> = reduced.exposed.iter().map(|c| c.map(|v| v / options.exposure)).collect();
            let image =
                ReducedImage { width: reduced.width, height: reduced.height, color: &color, depth: &reduced.depth };
            let gpu = r.read_scatter().unwrap();
            let (mut diff, mut total, mut silhouettes) = (0.0f64, 0.0f64, 0);
            for y in 0..HEIGHT {
                for x in 0..WIDTH {
                    let i = (y * WIDTH + x) as usize;
                    let want = upsample_pixel(&image, [WIDTH, HEIGHT], x, y, full_depth[i], depth_from_ndc, camera.far);
                    for c in 0..3 {
                        diff += f64::from((gpu[i][c] - want[c]).abs());
                        total += f64::from(want[c].abs());
                    }
                    // Silhouettes, where the upsample leaves the bilinear path: a jump in view depth to the next pixel.
                    if x + 1 < WIDTH {
                        let z = view_depth(full_depth[i], depth_from_ndc, camera.far);
                        let next = view_depth(full_depth[i + 1], depth_from_ndc, camera.far);
                        silhouettes += usize::from((z - next).abs() > 0.2 * z.min(next));
                    }
                }
            }
            assert!(silhouettes > 10, "{what}: the image should have silhouettes ({silhouettes})");
            let mean = diff / total;
            eprintln!("{what}: GPU upsample against the CPU twin, mean relative difference {mean:.2e}");
            assert!(total > 0.0, "{what}: the beam should be in view");
            assert!(mean <= 1e-3, "{what}: mean relative difference {mean:.2e}");
        }
    }
}

#[test]
fn reduced_resolutions_stay_close_to_full_resolution() {
    // The error of a reduced resolution shrinks with the image's size; at 192×144 a quarter is 48×36 texels.
    let size = (192, 144);
    let full = render_sized(ScatterResolution::Full, Method::Raymarch, size).0.read_scatter().unwrap();
    for (resolution, bound) in [(ScatterResolution::Half, 0.02), (ScatterResolution::Quarter, 0.04)] {
        let (r, _) = render_sized(resolution, Method::Raymarch, size);
        let error = relative_rmse(&r.read_scatter().unwrap(), &full);
        eprintln!("{}: relative RMSE against full resolution {error:.4}", resolution.name());
        assert!(error <= bound, "{}: {error:.4} > {bound}", resolution.name());
        assert!(error > 0.0, "{}: a reduced image cannot equal the full one exactly", resolution.name());
    }
}

#[test]
fn the_inline_upsample_of_the_tone_mapping_matches_the_upsample_pass() {
    // I_s kept apart goes through the upsample pass; added to the surfaces it is upsampled inside the tone mapping,
    // and read_linear upsamples it by the CPU twin. The three must agree.
    let scene = load("benchmark");
    let camera = scene.camera.for_image(WIDTH, HEIGHT);
    let mut images = Vec::new();
    for separate_scatter in [true, false] {
        let mut r = renderer(&gpu(), &scene);
        let options = FrameOptions {
            method: Method::Raymarch,
            raymarch_steps: 16,
            scatter_resolution: ScatterResolution::Quarter,
            lights_in_view_at_full: false,
            separate_scatter,
            ..options(&scene)
        };
        let report = r.render(&camera, WIDTH, HEIGHT, &options).unwrap();
        assert!(!report.stats.scatter_pass_skipped);
        images.push((r.read_display().unwrap(), r.read_linear().unwrap()));
    }
    let (apart, inline) = (&images[0], &images[1]);
    let worst = apart.0.iter().zip(&inline.0).flat_map(|(a, b)| (0..3).map(|c| a[c].abs_diff(b[c]))).max().unwrap();
    assert!(worst <= 1, "display images differ by up to {worst} levels");
    let error = relative_rmse(&inline.1, &apart.1);
    assert!(error <= 1e-5, "linear images differ: relative RMSE {error:.2e}");
    let lit = apart.1.iter().filter(|p| p[0] > 0.0).count();
    assert!(lit > (WIDTH * HEIGHT / 4) as usize, "the image should be lit: {lit} pixels");
}

#[test]
fn lights_drawn_at_full_resolution_add_to_the_upsampled_reduced_ones() {
    // The sun-through-windows room at half resolution. Its spot hangs in view, so it is drawn at full resolution
    // (lights_in_view_at_full); the point light is asked to be (LightQuality::full_resolution); the sun is
    // reduced. The frame is the sum of each light's frame alone at its resolution, with I_s kept apart or added to
    // the surfaces.
    let scene = load("sun-through-windows");
    let camera = scene.camera.for_image(WIDTH, HEIGHT);
    assert!(scene.lights[0].light.is_directional(), "light 0 should be the sun");
    assert!(
        shafts_render::light_peak_in_image(&scene.lights[1].light, &camera, [WIDTH, HEIGHT], 2, false),
        "the spot should be in view"
    );
    let quality = |full_resolution| LightQuality {
        method: Method::Raymarch,
        plane_count: 0,
        raymarch_steps: 16,
        piece_angle: None,
        full_resolution,
    };
    let base = FrameOptions {
        scatter_resolution: ScatterResolution::Half,
        lights: vec![quality(false), quality(false), quality(true)],
        refine_edges: false,
        ..options(&scene)
    };
    let gpu = gpu();
    let frame = |scene: &shafts_scene::LoadedScene, options: &FrameOptions| {
        let mut r = renderer(&gpu, scene);
        let report = r.render(&camera, WIDTH, HEIGHT, options).unwrap();
        assert!(!report.stats.scatter_pass_skipped);
        r
    };
    let separate = frame(&scene, &base);
    let (mixed, mixed_linear) = (separate.read_scatter().unwrap(), separate.read_linear().unwrap());
    let inline_linear = frame(&scene, &FrameOptions { separate_scatter: false, ..base.clone() }).read_linear().unwrap();
    let mut sum = vec![[0.0f32; 4]; mixed.len()];
    for (i, resolution) in
        [ScatterResolution::Half, ScatterResolution::Full, ScatterResolution::Full].into_iter().enumerate()
    {
        let mut alone = scene.clone();
        alone.lights = vec![scene.lights[i].clone()];
        let options = FrameOptions { scatter_resolution: resolution, lights: vec![quality(false)], ..base.clone() };
        let scatter = frame(&alone, &options).read_scatter().unwrap();
        assert!(scatter.iter().any(|p| p[0] > 0.0), "light {i} alone lights nothing");
        for (s, p) in sum.iter_mut().zip(&scatter) {
            for c in 0..3 {
                s[c] += p[c];
            }
        }
    }
    let error = relative_rmse(&mixed, &sum);
    assert!(error <= 1e-5, "the mixed frame against the sum of its lights: relative RMSE {error:.2e}");
    let error = relative_rmse(&inline_linear, &mixed_linear);
    assert!(error <= 1e-5, "I_s added to the surfaces against kept apart: relative RMSE {error:.2e}");
    // Every light reduced is another image.
    let all_reduced = FrameOptions { lights: vec![quality(false); 3], lights_in_view_at_full: false, ..base.clone() };
    let reduced = frame(&scene, &all_reduced).read_scatter().unwrap();
    let difference = relative_rmse(&reduced, &mixed);
    assert!(difference > 1e-3, "drawing two lights at full resolution changed nothing: {difference:.2e}");
}

#[test]
fn a_light_is_in_view_where_its_peak_reaches_into_the_image() {
    let scene = load("sun-through-windows");
    let size = [WIDTH, HEIGHT];
    let camera = scene.camera.for_image(WIDTH, HEIGHT);
    let in_view_refined = |position: glam::Vec3, divisor: u32, refines: bool| {
        let light = shafts_model::Light::Point(shafts_model::PointLight { position, ..Default::default() });
        shafts_render::light_peak_in_image(&light, &camera, size, divisor, refines)
    };
    let in_view = |position: glam::Vec3, divisor: u32| in_view_refined(position, divisor, false);
    let ahead = camera.position + camera.forward() * 3.0;
    assert!(in_view(ahead, 2));
    assert!(!in_view(camera.position - camera.forward() * 3.0, 2), "behind the camera");
    assert!(!in_view(camera.position + camera.forward() * (camera.near * 0.5), 2), "before the near plane");
    // Just beyond the right edge of the image: within the margin of a half-resolution target's texels, not beyond.
    let right = camera.orientation * glam::Vec3::X;
    let edge = |texels: f32| {
        let ndc_x = 1.0 + 2.0 * texels / WIDTH as f32;
        let half_width = (0.5 * camera.fov_y).tan() * camera.aspect * 3.0;
        ahead + right * (ndc_x * half_width)
    };
    let margin = shafts_render::IN_VIEW_MARGIN_TEXELS;
    assert!(in_view(edge(0.5 * 2.0 * margin), 2), "inside the margin");
    assert!(!in_view(edge(1.5 * 2.0 * margin), 2), "beyond the margin of half resolution");
    assert!(in_view(edge(1.5 * 2.0 * margin), 4), "but within a quarter resolution's");
    // A frame that refines its edges keeps the narrower margin.
    let refined = shafts_render::REFINED_IN_VIEW_MARGIN_TEXELS;
    assert!(refined < margin);
    assert!(in_view_refined(ahead, 4, true), "in the image");
    assert!(in_view_refined(edge(0.5 * 4.0 * refined), 4, true), "inside the refined margin");
    assert!(!in_view_refined(edge(1.5 * 4.0 * refined), 4, true), "beyond the refined margin");
    assert!(in_view(edge(1.5 * 4.0 * refined), 4), "which is inside the unrefined one");
    assert!(
        !shafts_render::light_peak_in_image(&scene.lights[0].light, &camera, size, 2, false),
        "a directional light has no position"
    );
}

#[test]
fn a_frame_that_refines_its_edges_reduces_a_light_just_outside_the_image() {
    // The sun-through-windows room at 512²: its point light projects 24 pixels right of the image, 6 texels of a
    // quarter resolution. Unrefined it is drawn at full resolution (within 8 texels); refined, with every light
    // ray-marched, at the quarter (beyond 2). A light drawn by the planes keeps the frame from refining, and the
    // point light at full. The spot, in the image, is at full resolution either way.
    let scene = load("sun-through-windows");
    let size = 512;
    let camera = scene.camera.for_image(size, size);
    let lights: Vec<&shafts_model::Light> = scene.lights.iter().map(|l| &l.light).collect();
    assert!(
        matches!(lights[1], shafts_model::Light::Spot(_)) && matches!(lights[2], shafts_model::Light::Point(_)),
        "light 1 should be the spot and 2 the point light"
    );
    let base = FrameOptions {
        method: Method::Raymarch,
        scatter_resolution: ScatterResolution::Quarter,
        refine_edges: false,
        ..options(&scene)
    };
    let at_full = |options: &FrameOptions| options.lights_at_full_resolution(&lights, &camera, [size, size]);
    assert!(!base.refines_edges(&lights, &camera, [size, size]));
    assert_eq!(at_full(&base), [false, true, true]);
    let refined = FrameOptions { refine_edges: true, ..base.clone() };
    assert!(refined.refines_edges(&lights, &camera, [size, size]));
    assert_eq!(at_full(&refined), [false, true, false]);
    let quality = |method| LightQuality {
        method,
        plane_count: 20,
        raymarch_steps: 16,
        piece_angle: None,
        full_resolution: false,
    };
    let sun_by_planes = FrameOptions {
        lights: vec![quality(Method::Planes), quality(Method::Raymarch), quality(Method::Raymarch)],
        ..refined.clone()
    };
    assert!(!sun_by_planes.refines_edges(&lights, &camera, [size, size]), "a reduced light drawn by the planes");
    assert_eq!(at_full(&sun_by_planes), [false, true, true]);
    // The spot drawn by the planes is at full resolution, so the reduced lights are all marched: the frame refines.
    let spot_by_planes = FrameOptions {
        lights: vec![quality(Method::Raymarch), quality(Method::Planes), quality(Method::Raymarch)],
        ..refined
    };
    assert!(spot_by_planes.refines_edges(&lights, &camera, [size, size]));
    assert_eq!(at_full(&spot_by_planes), [false, true, false]);
}

#[test]
fn refined_pixels_take_the_full_resolution_march_and_the_others_the_upsample() {
    // The sun-through-windows room, every light reduced to half resolution and ray-marched. With refine_edges the
    // pixels that shafts_composite::refine::needs_refinement picks (by the CPU twin, from the frame's reduced
    // targets) hold the full-resolution frame's I_s and the others the plain upsample's, with I_s kept apart or
    // added to the surfaces.
    let scene = load("sun-through-windows");
    let (width, height) = (160, 120);
    let camera = scene.camera.for_image(width, height);
    let base = FrameOptions {
        method: Method::Raymarch,
        raymarch_steps: 16,
        scatter_resolution: ScatterResolution::Half,
        lights_in_view_at_full: false,
        refine_edges: false,
        ..options(&scene)
    };
    let gpu = gpu();
    let frame = |options: &FrameOptions| {
        let mut r = renderer(&gpu, &scene);
        let report = r.render(&camera, width, height, options).unwrap();
        assert!(!report.stats.scatter_pass_skipped);
        r
    };
    let full = frame(&FrameOptions { scatter_resolution: ScatterResolution::Full, ..base.clone() });
    let full = full.read_scatter().unwrap();
    let upsampled = frame(&base).read_scatter().unwrap();
    let refined_frame = frame(&FrameOptions { refine_edges: true, ..base.clone() });
    let refined = refined_frame.read_scatter().unwrap();
    let Some(reduced) = refined_frame.read_reduced().unwrap() else {
        panic!("the refined frame kept no reduced targets");
    };
    let image =
        ReducedImage { width: reduced.width, height: reduced.height, color: &reduced.exposed, depth: &reduced.depth };
    let peak = full.iter().map(|p| p[0].max(p[1]).max(p[2])).fold(0.0f32, f32::max);
    assert!(peak > 0.0, "the room should be lit");
    let mut count = 0;
    for y in 0..height {
        for x in 0..width {
            let i = (y * width + x) as usize;
            let refine = needs_refinement(&image, [width, height], x, y);
            count += usize::from(refine);
            let want = if refine { full[i] } else { upsampled[i] };
            for c in 0..3 {
                let difference = (refined[i][c] - want[c]).abs();
                assert!(
                    difference <= 1e-5 * peak,
                    "pixel ({x}, {y}), refined {refine}: {} against {}",
                    refined[i][c],
                    want[c]
                );
            }
        }
    }
    let pixels = (width * height) as usize;
    eprintln!("{count} of {pixels} pixels refined");
    assert!(count > pixels / 50 && count < pixels / 2, "{count} of {pixels} pixels refined");
    let error = relative_rmse(&refined, &full);
    let unrefined = relative_rmse(&upsampled, &full);
    assert!(error < 0.5 * unrefined, "refining should halve the error at least: {error:.6} against {unrefined:.6}");
    // Added to the surfaces, the tone mapping leaves the refined pixels out of its upsample (and read_linear, by
    // the CPU twin, too).
    let apart = refined_frame.read_linear().unwrap();
    let inline = frame(&FrameOptions { refine_edges: true, separate_scatter: false, ..base.clone() });
    let error = relative_rmse(&inline.read_linear().unwrap(), &apart);
    assert!(error <= 1e-5, "I_s added to the surfaces against kept apart: relative RMSE {error:.2e}");
    let worst = (refined_frame.read_display().unwrap().iter().zip(&inline.read_display().unwrap()))
        .flat_map(|(a, b)| (0..3).map(move |c| a[c].abs_diff(b[c])))
        .max()
        .unwrap();
    assert!(worst <= 1, "display images differ by up to {worst} levels");
}
