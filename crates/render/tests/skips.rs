//! Skipping what a scene does not need, verified by counting passes and draws.

mod common;

use common::*;
use glam::Vec3;
use shafts_model::{IlluminationMap, Light};
use shafts_render::Method;

const SIZE: u32 = 64;

#[test]
fn shadow_maps_are_drawn_once_and_reused_while_nothing_moves() {
    let gpu = gpu();
    let scene = load("benchmark");
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    let options = options(&scene);
    let first = r.render(&camera, SIZE, SIZE, &options).unwrap().stats;
    assert_eq!((first.shadow_maps_rendered, first.shadow_maps_reused), (1, 0), "{first:?}");
    assert!(first.shadow_draws >= 1);
    let second = r.render(&camera, SIZE, SIZE, &options).unwrap().stats;
    assert_eq!((second.shadow_maps_rendered, second.shadow_maps_reused, second.shadow_draws), (0, 1, 0), "{second:?}");
    // Moving the camera does not invalidate the map; moving the light does.
    let mut moved = camera;
    moved.position.x += 0.5;
    assert_eq!(r.render(&moved, SIZE, SIZE, &options).unwrap().stats.shadow_maps_reused, 1);
    let mut edited = scene.clone();
    let Light::Spot(s) = &mut edited.lights[0].light else {
        panic!("the benchmark scene's light is a spot");
    };
    s.position.x += 0.2;
    r.set_scene(&edited).unwrap();
    assert_eq!(r.render(&camera, SIZE, SIZE, &options).unwrap().stats.shadow_maps_rendered, 1);
}

#[test]
fn no_shadow_pass_without_casters_in_the_volume() {
    let gpu = gpu();
    let mut scene = load("benchmark");
    // Aim the spot at the sky: nothing is in its cone.
    let Light::Spot(s) = &mut scene.lights[0].light else {
        panic!("the benchmark scene's light is a spot");
    };
    s.orientation = shafts_model::light::orientation_towards(Vec3::Y);
    let mut r = renderer(&gpu, &scene);
    let stats = r.render(&scene.camera.for_image(SIZE, SIZE), SIZE, SIZE, &options(&scene)).unwrap().stats;
    assert_eq!((stats.shadow_maps_rendered, stats.shadow_maps_skipped, stats.shadow_draws), (0, 1, 0), "{stats:?}");
}

#[test]
fn no_scattering_pass_without_scattering_or_out_of_view() {
    let gpu = gpu();
    let mut scene = load("benchmark");
    let camera = scene.camera.for_image(SIZE, SIZE);
    for method in [Method::Planes, Method::PlanesFragment, Method::Raymarch] {
        let options = shafts_render::FrameOptions { method, ..options(&scene) };
        let mut r = renderer(&gpu, &scene);
        let lit = r.render(&camera, SIZE, SIZE, &options).unwrap().stats;
        assert!(!lit.scatter_pass_skipped && lit.scatter_draws == 1, "{method:?}: {lit:?}");

        // σ = 0: nothing scatters.
        let mut clear = scene.clone();
        clear.medium = shafts_model::Medium::uniform(0.0);
        r.set_scene(&clear).unwrap();
        let stats = r.render(&camera, SIZE, SIZE, &options).unwrap().stats;
        assert!(stats.scatter_pass_skipped && stats.scatter_draws == 0 && stats.planes_drawn == 0, "{stats:?}");
        assert!(r.read_scatter().unwrap().iter().all(|p| p[0] == 0.0));

        // The light's volume behind the camera.
        let mut away = camera;
        away.orientation = glam::Quat::from_rotation_y(std::f32::consts::PI) * camera.orientation;
        away.position = Vec3::new(0.0, 1.5, 30.0);
        r.set_scene(&scene).unwrap();
        let mut bounded = scene.clone();
        let Light::Spot(s) = &mut bounded.lights[0].light else {
            panic!("the benchmark scene's light is a spot");
        };
        s.range = Some(8.0);
        r.set_scene(&bounded).unwrap();
        let stats = r.render(&away, SIZE, SIZE, &options).unwrap().stats;
        assert!(stats.scatter_pass_skipped && stats.scatter_skipped == 1, "{method:?}: {stats:?}");
    }
    scene.lights.clear();
    let mut r = renderer(&gpu, &scene);
    let stats = r.render(&camera, SIZE, SIZE, &options(&scene)).unwrap().stats;
    assert!(stats.scatter_pass_skipped && stats.shadow_maps_rendered == 0);
}

#[test]
fn a_uniform_map_is_not_fetched() {
    let gpu = gpu();
    let mut scene = load("benchmark");
    let camera = scene.camera.for_image(SIZE, SIZE);
    scene.lights[0].map = Some(IlluminationMap::uniform(0.5));
    let mut r = renderer(&gpu, &scene);
    let uniform = r.render(&camera, SIZE, SIZE, &options(&scene)).unwrap();
    assert_eq!(uniform.stats.map_fetches, 0);
    let halved: f32 = r.read_scatter().unwrap().iter().map(|p| p[0]).sum();
    scene.lights[0].map = None;
    r.set_scene(&scene).unwrap();
    r.render(&camera, SIZE, SIZE, &options(&scene)).unwrap();
    let full: f32 = r.read_scatter().unwrap().iter().map(|p| p[0]).sum();
    assert!((halved / full - 0.5).abs() < 1e-3, "the folded map must still scale the light: {halved} vs {full}");
    scene.lights[0].map = Some(IlluminationMap::from_fn(16, 16, |uv| [uv.x; 3]));
    r.set_scene(&scene).unwrap();
    assert_eq!(r.render(&camera, SIZE, SIZE, &options(&scene)).unwrap().stats.map_fetches, 1);
}

#[test]
fn planes_are_limited_to_the_light_volume() {
    let gpu = gpu();
    let scene = load("benchmark");
    let mut r = renderer(&gpu, &scene);
    let planes = shafts_render::FrameOptions { method: shafts_render::Method::Planes, ..options(&scene) };
    let stats = r.render(&scene.camera.for_image(SIZE, SIZE), SIZE, SIZE, &planes).unwrap().stats;
    assert!(stats.planes_drawn > 0, "{stats:?}");
    assert!(stats.quads_culled > 0, "quads outside the cone should be culled: {stats:?}");
}

#[test]
fn gpu_errors_are_values() {
    let gpu = gpu();
    let scene = load("benchmark");
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    let too_wide = gpu.device.limits().max_texture_dimension_2d + 1;
    assert!(r.render(&camera, too_wide, 1, &options(&scene)).is_err());
    assert!(r.render(&camera, 0, 4, &options(&scene)).is_err());
    // The renderer still works afterwards.
    assert!(r.render(&camera, SIZE, SIZE, &options(&scene)).is_ok());
}

#[test]
fn a_cone_blocked_by_the_floor_ends_there() {
    // The default scene's spot has no range; without a bound its planes would spread over the whole frustum and
    // only a few would meet the visible beam. The shadow map bounds the cone at the floor.
    let gpu = gpu();
    let (scene, _) = shafts_scene::embedded::default_scene().unwrap();
    let mut r = renderer(&gpu, &scene);
    let planes = shafts_render::FrameOptions { method: shafts_render::Method::Planes, ..options(&scene) };
    let stats = r.render(&scene.camera.for_image(SIZE, SIZE), SIZE, SIZE, &planes).unwrap().stats;
    let count = scene.render.plane_count;
    assert!(stats.planes_drawn * 4 >= count * 3, "{} of {count} planes drawn: {stats:?}", stats.planes_drawn);
    // Without volumetric shadows the medium below the floor is lit too, so no bound applies.
    let mut open = scene.clone();
    open.lights[0].casts_volumetric_shadows = false;
    r.set_scene(&open).unwrap();
    let unbounded = r.render(&scene.camera.for_image(SIZE, SIZE), SIZE, SIZE, &planes).unwrap().stats;
    assert!(unbounded.planes_drawn < stats.planes_drawn, "{unbounded:?}");
}
