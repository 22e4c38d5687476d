//! The sample assets: up to date with their generator, loadable from disk and from the binary, and what they claim.

use glam::{Vec3, Vec4Swizzles};
use shafts_model::Light;
use shafts_scene::{
    LoadedScene, PhaseSettings, PlaneSpacing, SlabWeights, WarningKind, embedded, generate, load, maps,
};
use std::path::{Path, PathBuf};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

fn scene(name: &str) -> LoadedScene {
    let (loaded, _) = load(assets().join(format!("scenes/{name}.ron"))).unwrap_or_else(|e| panic!("{name}: {e}"));
    loaded
}

#[test]
fn generated_assets_are_up_to_date() {
    let regenerate = "regenerate with `cargo run -p shafts-scene --example generate_assets`";
    for (relative, bytes) in generate::generated_assets() {
        let path = assets().join(&relative);
        let committed = std::fs::read(&path).unwrap_or_else(|e| panic!("{relative}: {e}; {regenerate}"));
        if relative.ends_with(".png") {
            // Compare pixels, not encoder output.
            let a = maps::decode_map(&bytes, &path, 4096).unwrap().0;
            let b = maps::decode_map(&committed, &path, 4096).unwrap().0;
            assert_eq!(a, b, "{relative} is stale; {regenerate}");
        } else if relative.ends_with(".gltf") {
            let src = shafts_scene::source::FileSystem;
            let opts = shafts_scene::LoadOptions::default();
            let a = shafts_scene::gltf::import(&bytes, &path, &src, &opts).unwrap().0;
            let b = shafts_scene::gltf::import(&committed, &path, &src, &opts).unwrap().0;
            assert_eq!(a, b, "{relative} is stale; {regenerate}");
        } else {
            assert_eq!(bytes, committed, "{relative} is stale; {regenerate}");
        }
    }
}

#[test]
fn every_bundled_scene_loads_from_disk_and_from_the_binary() {
    let names: Vec<&str> = embedded::scene_names().collect();
    for expected in
        ["default", "figure6a", "figure6b", "figure6c", "benchmark", "no-occluder", "light-in-view", "camera-in-cone"]
    {
        assert!(names.contains(&expected), "{expected} is not embedded");
    }
    let on_disk: Vec<String> = std::fs::read_dir(assets().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().trim_end_matches(".ron").to_string())
        .collect();
    for name in &on_disk {
        assert!(names.contains(&name.as_str()), "scenes/{name}.ron is not embedded");
    }
    for name in names {
        let (mut from_binary, warnings) = embedded::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (from_disk, disk_warnings) = load(assets().join(format!("scenes/{name}.ron"))).unwrap();
        assert_eq!(warnings.len(), disk_warnings.len(), "{name}");
        from_binary.path = from_disk.path.clone();
        assert_eq!(from_binary, from_disk, "{name}");
        assert!(from_disk.triangle_count() > 0, "{name}");
        assert!(!from_disk.lights.is_empty(), "{name}");
        for l in &from_disk.lights {
            l.light.validate().unwrap();
        }
        // Only the high-frequency map warns.
        let expected = usize::from(name == "figure6c");
        assert_eq!(warnings.len(), expected, "{name}: {warnings:?}");
    }
}

#[test]
fn the_default_scene_needs_no_file_system() {
    let (loaded, warnings) = LoadedScene::default_embedded().unwrap();
    assert!(warnings.is_empty());
    assert_eq!(loaded.scene, shafts_scene::parse(embedded::default_scene_source(), Path::new("d.ron")).unwrap());
    assert_eq!(loaded.path, Path::new("scenes/default.ron"));
    assert_eq!(loaded.meshes.len(), 10);
    assert_eq!(loaded.textures.len(), 1);
    assert!(loaded.lights[0].map.as_ref().unwrap().width() == generate::MAP_RESOLUTION);
}

#[test]
fn figure_6_rows_have_the_papers_parameters() {
    // (name, n, quads, σ, K, Δt)
    for (name, n, quads, sigma, k, dt) in [
        ("figure6a", 40, 30, 0.5, 30.0, 0.07),
        ("figure6b", 55, 10, 0.2, 25.0, 0.05),
        ("figure6c", 40, 20, 0.1, 20.0, 0.1),
    ] {
        let s = scene(name);
        let r = &s.render;
        assert_eq!(r.plane_count, n, "{name}");
        assert_eq!(r.quad_grid, (quads, quads), "{name}");
        assert_eq!(r.plane_spacing, PlaneSpacing::Uniform { delta_t: dt }, "{name}");
        assert_eq!(r.slab_weights, SlabWeights::PointSampled, "{name}");
        assert_eq!((s.medium.extinction, s.medium.scattering), (sigma, sigma), "{name}");
        // The paper folds σ into K: σ_s · k = K.
        let PhaseSettings::Nishita { k: ours } = s.scene.medium.phase else { panic!("{name}: not Nishita") };
        assert!((s.medium.scattering * ours - k).abs() < 1e-4, "{name}: σ_s k = {}", s.medium.scattering * ours);
    }
}

#[test]
fn the_figure_4_maps_go_from_smooth_to_aliasing() {
    let threshold = maps::DEFAULT_ALIAS_THRESHOLD;
    let measure = |file: &str| {
        let path = assets().join("maps").join(file);
        let (map, warnings) = maps::read_map(&path, 4096).unwrap();
        assert!(warnings.is_empty());
        assert_eq!((map.width(), map.height()), (256, 256));
        (maps::high_frequency_fraction(&map), map.smooth_scale())
    };
    let (smooth, medium, high) = (measure("smooth.png"), measure("medium.png"), measure("high-frequency.png"));
    assert!(smooth.0 < medium.0 && medium.0 < threshold && high.0 > threshold, "{smooth:?} {medium:?} {high:?}");
    // The planes' cone-edge integration may take longer pieces of the smooth map only.
    assert_eq!((smooth.1, medium.1, high.1), (4, 1, 1));
    let (c, warnings) = embedded::load("figure6c").unwrap();
    assert!(matches!(warnings[0].kind, WarningKind::MapMayAlias { .. }));
    assert_eq!(warnings[0].location.field.as_deref(), Some("lights[0].map"));
    assert!(c.lights[0].high_frequency > threshold);
}

#[test]
fn the_benchmark_scene_is_the_peers() {
    let s = scene("benchmark");
    assert_eq!(s.render.image_size, (512, 512));
    assert_eq!(s.camera.position, Vec3::new(0.0, 1.5, 6.0));
    let towards = (Vec3::new(0.0, 1.2, 0.0) - s.camera.position).normalize();
    assert!((s.camera.forward() - towards).length() < 1e-6);
    let spot = *s.lights[0].light.as_spot().unwrap();
    assert_eq!(spot.position, Vec3::new(0.0, 5.0, 0.0));
    assert!((spot.direction() - Vec3::NEG_Y).length() < 1e-6);
    assert!((spot.outer_angle - 30f32.to_radians()).abs() < 1e-6);
    assert!(s.lights[0].casts_volumetric_shadows);
    // A floor, and a sphere of radius 0.5 centred at (0, 2.5, 0).
    assert_eq!(s.instances.len(), 2);
    let sphere = &s.instances[1];
    let points: Vec<Vec3> =
        s.meshes[sphere.mesh].positions.iter().map(|p| sphere.world_from_local.transform_point3(*p)).collect();
    for p in &points {
        assert!(((*p - Vec3::new(0.0, 2.5, 0.0)).length() - 0.5).abs() < 1e-5, "{p}");
    }
    let floor = &s.instances[0];
    assert!(s.meshes[floor.mesh].positions.iter().all(|p| floor.world_from_local.transform_point3(*p).y == 0.0));
}

fn to_light_local(light: &Light, p: Vec3) -> Vec3 {
    light.orientation().inverse() * (p - light.position().unwrap())
}

#[test]
fn validation_scenes_are_what_they_say() {
    // No occluder: all geometry is the floor, below the light.
    let s = scene("no-occluder");
    for inst in &s.instances {
        for p in &s.meshes[inst.mesh].positions {
            assert_eq!(inst.world_from_local.transform_point3(*p).y, 0.0);
        }
    }

    // The light is in view: it projects inside the image, in front of the camera.
    let s = scene("light-in-view");
    let (w, h) = s.render.image_size;
    let clip = s.camera.for_image(w, h).view_projection() * s.lights[0].light.position().unwrap().extend(1.0);
    let ndc = clip.xyz() / clip.w;
    assert!(clip.w > 0.0 && ndc.x.abs() < 0.9 && ndc.y.abs() < 0.9 && (0.0..1.0).contains(&ndc.z), "{ndc}");
    assert!(s.lights[0].light.radius() > 0.0);

    // The camera is inside the cone.
    let s = scene("camera-in-cone");
    let light = &s.lights[0].light;
    let local = to_light_local(light, s.camera.position);
    assert!(light.angular_factor(local) > 0.0, "camera outside the cone: {local}");
    assert!(s.triangle_count() > 0);
}

#[test]
fn the_stage_puts_the_statue_in_the_beam() {
    let s = scene("default");
    let light = &s.lights[0].light;
    let head = s.instances.iter().find(|i| i.node == "statue head").unwrap();
    let centre = head.world_from_local.transform_point3(
        s.meshes[head.mesh].positions.iter().sum::<Vec3>() / s.meshes[head.mesh].positions.len() as f32,
    );
    assert!(light.angular_factor(to_light_local(light, centre)) == 1.0);
    let pillars = s.instances.iter().filter(|i| i.node.starts_with("pillar")).count();
    assert_eq!(pillars, 4);
    assert!(s.instances.iter().any(|i| i.node == "back wall"));
    // Base colour factors arrive in linear RGBA.
    let wall = &s.materials[s.meshes[s.instances[1].mesh].material.unwrap()];
    assert_eq!(wall.base_color_factor.xyz(), Vec3::new(0.55, 0.5, 0.45));
}

#[test]
fn the_ies_scene_keeps_the_profiles_candela() {
    let s = scene("ies-downlight");
    let l = &s.lights[0];
    let spot = l.light.as_spot().unwrap();
    // The profile's peak, 1500 cd, replaces the light's intensity.
    assert_eq!(spot.intensity, 1500.0);
    let map = l.map.as_ref().unwrap();
    // On the axis the map is 1 but for the texels' and the table's interpolation, half a texel (0.2°) from the
    // axis: the light gives the measured 1500 cd.
    let on_axis = l.light.intensity_towards(spot.direction(), Some(map)).x;
    assert!((on_axis - 1500.0).abs() < 0.002 * 1500.0, "{on_axis}");
    // 20° off the axis, the table's 1500 cos⁸ 20°.
    let off = shafts_model::light::orientation_towards(Vec3::NEG_Y)
        * Vec3::new(20f32.to_radians().sin(), 0.0, -20f32.to_radians().cos());
    let want = 1500.0 * 20f32.to_radians().cos().powi(8);
    let got = l.light.intensity_towards(off, Some(map)).x;
    assert!((got - want).abs() < 0.01 * 1500.0, "{got} vs {want}");
}
