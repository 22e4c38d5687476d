//! Frame-level behaviour: several lights sum, point lights shine and cast shadow volumes, bloom touches only the
//! display image, and timings come back.

mod common;

use common::*;
use glam::Vec3;
use shafts_model::{Light, PointLight};
use shafts_render::Method;

const SIZE: u32 = 48;

fn scatter_sum(pixels: &[[f32; 4]]) -> f64 {
    pixels.iter().map(|p| f64::from(p[0])).sum()
}

#[test]
fn lights_add_up() {
    let gpu = gpu();
    let mut both = load("benchmark");
    let mut second = both.lights[0].clone();
    let Light::Spot(s) = &mut second.light else {
        panic!("the benchmark scene's light is a spot");
    };
    s.position = Vec3::new(1.5, 5.0, 0.0);
    s.color = Vec3::new(1.0, 0.5, 0.2);
    both.lights.push(second.clone());
    let camera = both.camera.for_image(SIZE, SIZE);
    for method in [Method::Planes, Method::Raymarch] {
        let options = shafts_render::FrameOptions { method, ..options(&both) };
        let mut r = renderer(&gpu, &both);
        r.render(&camera, SIZE, SIZE, &options).unwrap();
        let together = r.read_scatter().unwrap();
        let mut parts = Vec::new();
        for keep in 0..2 {
            let mut one = both.clone();
            one.lights = vec![both.lights[keep].clone()];
            r.set_scene(&one).unwrap();
            r.render(&camera, SIZE, SIZE, &options).unwrap();
            parts.push(r.read_scatter().unwrap());
        }
        let (a, b, ab) = (scatter_sum(&parts[0]), scatter_sum(&parts[1]), scatter_sum(&together));
        assert!(a > 0.0 && b > 0.0);
        assert!(((a + b) / ab - 1.0).abs() < 1e-4, "{method:?}: {a} + {b} vs {ab}");
    }
}

#[test]
fn point_lights_scatter_and_cast_shadow_volumes() {
    let gpu = gpu();
    let mut scene = load("benchmark");
    scene.lights[0].light = Light::Point(PointLight { position: Vec3::new(0.0, 4.0, 0.0), ..PointLight::default() });
    let camera = scene.camera.for_image(SIZE, SIZE);
    // The planes: a 32-step ray march of a point light overshoots next to the light by more than the shadow
    // takes away (the benchmark scene's own method, tested against the reference elsewhere).
    for method in [Method::Planes] {
        for resolution in [shafts_render::ScatterResolution::Full, shafts_render::ScatterResolution::Quarter] {
            let mut scene = scene.clone();
            let mut r = renderer(&gpu, &scene);
            let frame = shafts_render::FrameOptions { method, scatter_resolution: resolution, ..options(&scene) };
            let report = r.render(&camera, SIZE, SIZE, &frame).unwrap();
            assert_eq!(report.stats.shadow_maps_rendered, 1, "{:?}", report.stats);
            let shadowed = scatter_sum(&r.read_scatter().unwrap());
            scene.lights[0].casts_volumetric_shadows = false;
            r.set_scene(&scene).unwrap();
            r.render(&camera, SIZE, SIZE, &frame).unwrap();
            let open = scatter_sum(&r.read_scatter().unwrap());
            eprintln!("{method:?} at {resolution:?}: shadowed {shadowed} open {open}");
            assert!(
                shadowed > 0.0 && shadowed < 0.99 * open,
                "{method:?} at {resolution:?}: the sphere should cut a shadow volume: {shadowed} vs {open}"
            );
        }
    }
}

#[test]
fn bloom_changes_only_the_display_image() {
    let gpu = gpu();
    let scene = load("light-in-view");
    let camera = scene.camera.for_image(SIZE, SIZE);
    let mut r = renderer(&gpu, &scene);
    let plain = options(&scene);
    r.render(&camera, SIZE, SIZE, &shafts_render::FrameOptions { bloom: 0.0, ..plain.clone() }).unwrap();
    let (linear, display) = (r.read_linear().unwrap(), r.read_display().unwrap());
    r.render(&camera, SIZE, SIZE, &shafts_render::FrameOptions { bloom: 0.5, ..plain.clone() }).unwrap();
    let (linear_bloom, display_bloom) = (r.read_linear().unwrap(), r.read_display().unwrap());
    assert_eq!(linear, linear_bloom);
    assert_ne!(display, display_bloom);
}

#[test]
fn timings_come_back_when_measured() {
    let gpu = gpu();
    let scene = load("benchmark");
    let camera = scene.camera.for_image(SIZE, SIZE);
    let mut r = renderer(&gpu, &scene);
    let report =
        r.render(&camera, SIZE, SIZE, &shafts_render::FrameOptions { measure: true, ..options(&scene) }).unwrap();
    assert!(report.cpu_ms > 0.0);
    if gpu.has_timestamps() {
        let names: Vec<&str> = report.passes.iter().map(|p| p.name).collect();
        assert!(names.contains(&"surface") && names.contains(&"scatter"), "{names:?}");
        assert!(report.passes.iter().all(|p| p.milliseconds.is_finite() && p.milliseconds >= 0.0));
        assert!(report.gpu_ms().is_some());
    } else {
        // Without timestamp queries the report says so rather than inventing figures.
        assert!(report.passes.is_empty() && report.gpu_ms().is_none(), "{:?}", report.passes);
    }
}

/// The editor sets the scene again on every frame of a drag. A light whose map is unchanged keeps its textures
/// and its shadow map; the frame must still be the one a fresh renderer draws, after a move, after a new map and
/// after new geometry.
#[test]
fn a_scene_set_again_renders_as_a_fresh_renderer_does() {
    let gpu = gpu();
    let first = load("default");
    assert!(first.lights[0].map.as_ref().is_some_and(|m| !m.is_constant()), "the default scene's light has a map");
    let camera = first.camera.for_image(SIZE, SIZE);
    let options = options(&first);
    let mut moved = first.clone();
    let Light::Spot(s) = &mut moved.lights[0].light else {
        panic!("the default scene's light is a spot");
    };
    s.position += Vec3::new(0.6, -0.4, 0.3);
    let mut remapped = moved.clone();
    remapped.lights[0].map = Some(shafts_model::IlluminationMap::from_fn(8, 8, |uv| {
        let v = if (uv.x * 4.0).floor() as i32 % 2 == 0 { 1.0 } else { 0.25 };
        [v, v, v]
    }));
    // The same number of instances with the same transforms, all of the first one's mesh: a shadow map that
    // knew its casters by index and transform alone would not see that the others are gone.
    let mut reshaped = remapped.clone();
    let first_mesh = reshaped.instances[0].mesh;
    assert!(reshaped.instances.iter().any(|i| i.mesh != first_mesh), "the default scene has several meshes");
    for instance in &mut reshaped.instances {
        instance.mesh = first_mesh;
    }
    let mut kept = renderer(&gpu, &first);
    kept.render(&camera, SIZE, SIZE, &options).unwrap();
    let before = kept.read_linear().unwrap();
    for (name, scene) in [("moved", &moved), ("a new map", &remapped), ("new geometry", &reshaped)] {
        kept.set_scene(scene).unwrap();
        kept.render(&camera, SIZE, SIZE, &options).unwrap();
        let mut fresh = renderer(&gpu, scene);
        fresh.render(&camera, SIZE, SIZE, &options).unwrap();
        let (again, new) = (kept.read_linear().unwrap(), fresh.read_linear().unwrap());
        assert_ne!(again, before, "{name}: the frame changed");
        assert_eq!(again, new, "{name}: the kept renderer's frame is the fresh renderer's");
        assert_eq!(kept.read_scatter().unwrap(), fresh.read_scatter().unwrap(), "{name}: I_s");
    }
}

/// Relative RMSE of the channels of `got` against `want`.
fn relative_rmse(got: &[[f32; 4]], want: &[[f32; 4]]) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (g, w) in got.iter().zip(want) {
        for c in 0..3 {
            num += (f64::from(g[c]) - f64::from(w[c])).powi(2);
            den += f64::from(w[c]).powi(2);
        }
    }
    (num / den.max(1e-300)).sqrt()
}

/// One uniform slab plane of 10×10 with the inverse square restored per fragment, on `scene`'s options.
fn one_slab_plane(scene: &shafts_scene::LoadedScene) -> shafts_render::FrameOptions {
    let mut planes = shafts_render::FrameOptions { method: Method::Planes, ..options(scene) };
    planes.planes.spacing = shafts_planes::Spacing::Uniform { count: 1 };
    planes.planes.grid = [10, 10];
    planes.planes.weights = shafts_planes::WeightMode::Slab;
    planes.planes.inverse_square_per_fragment = true;
    planes.planes.vertex_at_light = true;
    planes
}

/// A 512-step march without jitter, on `scene`'s options: what few planes are measured against.
fn fine_march(scene: &shafts_scene::LoadedScene) -> shafts_render::FrameOptions {
    shafts_render::FrameOptions {
        method: Method::Raymarch,
        raymarch_steps: 512,
        raymarch_jitter: false,
        ..options(scene)
    }
}

#[test]
fn one_plane_under_a_map_table_ends_each_stretch_at_the_surface() {
    // Figure 6b's stage in its spot's beam, without shadow volumes: under the map's epipolar table each fragment's
    // stretch ends at the surface it is drawn over, so that one plane (one slab for the whole beam) keeps the light
    // in front of the stage and none behind it, as a fine ray march does. A plane in the middle of its slab, depth
    // tested as a whole, is off by the light of the slab's part on the wrong side of the surface: 56.5% here.
    let mut scene = load("figure6b");
    scene.lights[0].casts_volumetric_shadows = false;
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    r.render(&camera, SIZE, SIZE, &one_slab_plane(&scene)).unwrap();
    let got = r.read_scatter().unwrap();
    r.render(&camera, SIZE, SIZE, &fine_march(&scene)).unwrap();
    let want = r.read_scatter().unwrap();
    let error = relative_rmse(&got, &want);
    eprintln!("one plane against a 512-step march: {:.3}%", 100.0 * error);
    assert!(error <= 0.02, "one plane against a 512-step march: {:.3}%", 100.0 * error);
}

#[test]
fn narrower_pieces_let_one_plane_follow_the_shadows_under_a_map_table() {
    // The default scene's spot, its map and the statue's shadow volume: one slab plane under the map's epipolar
    // table integrates each stretch in pieces, one H a piece. The plane count sets the pieces' width unless
    // PlaneSettings::piece_angle does; narrower pieces follow the shadow volumes more closely, against a fine march
    // with the same shadow map.
    let scene = load("default");
    assert!(scene.lights[0].casts_volumetric_shadows && scene.lights[0].map.is_some());
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    r.render(&camera, SIZE, SIZE, &fine_march(&scene)).unwrap();
    let want = r.read_scatter().unwrap();
    let mut planes = one_slab_plane(&scene);
    let mut errors = Vec::new();
    for angle in [None, Some(0.16), Some(0.03)] {
        planes.planes.piece_angle = angle;
        r.render(&camera, SIZE, SIZE, &planes).unwrap();
        let error = relative_rmse(&r.read_scatter().unwrap(), &want);
        eprintln!("one plane, pieces {angle:?} rad, against a 512-step march: {:.3}%", 100.0 * error);
        errors.push(error);
    }
    // One plane's own width is 0.16 rad (shafts_planes::eval::stretch_piece_angle).
    assert_eq!(errors[0], errors[1], "{errors:?}");
    assert!(errors[2] <= 0.5 * errors[1], "{errors:?}");
    // A scene sets it in degrees.
    let settings = shafts_scene::RenderSettings { piece_angle_degrees: Some(2.0), ..scene.render.clone() };
    let from_scene = shafts_render::FrameOptions::from_settings(&settings).planes.piece_angle;
    assert_eq!(from_scene, Some(2f32.to_radians()));
    assert_eq!(shafts_render::FrameOptions::from_settings(&scene.render).planes.piece_angle, None);
}

#[test]
fn a_light_that_becomes_a_spot_gets_room_for_its_falloffs_table() {
    // The benchmark scene's spot, first as a point light: its binding then has no room for a spot's falloff table.
    // Made a spot again, one slab plane (whose fragments integrate by that table) must draw what a renderer given
    // the spot from the start draws.
    let gpu = gpu();
    let spot = load("benchmark");
    let mut point = spot.clone();
    point.lights[0].light = Light::Point(PointLight { position: Vec3::new(0.0, 5.0, 0.0), ..PointLight::default() });
    let camera = spot.camera.for_image(SIZE, SIZE);
    let options = one_slab_plane(&spot);
    let mut fresh = renderer(&gpu, &spot);
    fresh.render(&camera, SIZE, SIZE, &options).unwrap();
    let want = fresh.read_scatter().unwrap();
    let mut r = renderer(&gpu, &point);
    r.render(&camera, SIZE, SIZE, &options).unwrap();
    r.set_scene(&spot).unwrap();
    r.render(&camera, SIZE, SIZE, &options).unwrap();
    let got = r.read_scatter().unwrap();
    let (a, b) = (scatter_sum(&got), scatter_sum(&want));
    assert!(b > 0.0 && ((a / b) - 1.0).abs() < 1e-5, "after the change {a}, from the start {b}");
}
