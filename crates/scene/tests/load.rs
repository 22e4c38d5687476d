//! Loading scenes with their assets: errors in assets name the asset, the scene file's line:column and the field.

use glam::Vec3;
use shafts_model::IlluminationMap;
use shafts_scene::{
    AssetKind, LightOrigin, LoadOptions, Location, SceneError, generate, load, load_scene, load_with, maps,
    source::FileSystem, validate_file,
};
use std::path::{Path, PathBuf};

struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Self {
        let f = Fixture { dir: tempfile::tempdir().unwrap() };
        f.write("stage.gltf", generate::stage().to_gltf().as_bytes());
        f.write("floor.glb", &generate::floor().to_glb());
        f.write("good.png", &maps::encode_png(&IlluminationMap::from_fn(128, 128, |uv| [uv.x; 3])).unwrap());
        f.write("downlight.ies", generate::downlight_ies().as_bytes());
        f
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    /// A scene with one spot light whose map is `map`, and `geometry`.
    fn scene(&self, map: &str, geometry: &str) -> PathBuf {
        let text = format!(
            "(\n    version: 1,\n    lights: [\n        (\n            map: {map},\n        ),\n    ],\n    geometry: [{geometry}],\n)\n"
        );
        self.write("scene.ron", text.as_bytes())
    }
}

/// The scene location an asset error refers from.
fn referenced(e: &SceneError) -> &Location {
    e.scene_location().unwrap_or_else(|| panic!("no scene location: {e:?}"))
}

#[test]
fn a_good_scene_loads_with_its_assets() {
    let f = Fixture::new();
    let path = f.scene("Image(path: \"good.png\")", "(path: \"stage.gltf\"), (path: \"floor.glb\")");
    let (loaded, warnings) = load(&path).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(loaded.path, path);
    let map = loaded.lights[0].map.as_ref().unwrap();
    assert_eq!((map.width(), map.height()), (128, 128));
    // Meshes of both files, with material indices shifted for the second.
    assert_eq!(loaded.meshes.len(), 11);
    assert_eq!(loaded.materials.len(), 5);
    assert_eq!(loaded.meshes[10].material, Some(4));
    assert_eq!(loaded.gltf_cameras.len(), 1);
}

#[test]
fn geometry_transforms_and_imported_lights() {
    let f = Fixture::new();
    let path = f.scene(
        "None",
        "(path: \"stage.gltf\"), (path: \"stage.gltf\", transform: (translation: (20.0, 0.0, 0.0)), import_lights: true)",
    );
    let (loaded, _) = load(&path).unwrap();
    // One file placed twice: its meshes are shared, its instances doubled.
    assert_eq!(loaded.meshes.len(), 10);
    assert_eq!(loaded.instances.len(), 20);
    assert_eq!(loaded.instances[10].mesh, loaded.instances[0].mesh);
    let (lo, hi) = loaded.bounds().unwrap();
    assert!((lo.x + 6.0).abs() < 1e-5 && (hi.x - 26.0).abs() < 1e-5, "{lo} {hi}");
    // The scene's light, then the second placement's glTF lights, moved with it.
    assert_eq!(loaded.lights.len(), 3);
    assert_eq!(loaded.lights[0].origin, LightOrigin::Scene(0));
    assert_eq!(loaded.lights[1].origin, LightOrigin::Gltf { geometry: 1, light: 0 });
    assert_eq!(loaded.lights[1].name, "key");
    assert!((loaded.lights[1].light.position().unwrap() - Vec3::new(20.0, 5.0, 0.0)).length() < 1e-5);
    assert_eq!(loaded.gltf_cameras.len(), 2);
}

#[test]
fn a_missing_gltf_names_both_files() {
    let f = Fixture::new();
    let path = f.scene("None", "(path: \"nope.gltf\")");
    let e = load(&path).unwrap_err();
    let SceneError::Read { path: missing, .. } = &e else { panic!("{e:?}") };
    assert!(missing.ends_with("nope.gltf"));
    let at = referenced(&e);
    assert_eq!(at.file, path);
    assert_eq!(at.field.as_deref(), Some("geometry[0].path"));
    assert_eq!(at.position.map(|p| (p.line, p.column)), Some((8, 17)), "{e}");
    assert!(e.to_string().contains("referenced at"), "{e}");
}

#[test]
fn a_corrupt_gltf_names_both_files() {
    let f = Fixture::new();
    f.write("broken.gltf", b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [{\"mesh\": 3}]}");
    let e = load(f.scene("None", "(path: \"broken.gltf\")")).unwrap_err();
    let SceneError::Asset { kind: AssetKind::Gltf, location, .. } = &e else { panic!("{e:?}") };
    assert_eq!(location.field.as_deref(), Some("nodes[0].mesh"));
    assert_eq!(referenced(&e).field.as_deref(), Some("geometry[0].path"));
}

#[test]
fn bad_maps_name_the_map_and_the_light() {
    let f = Fixture::new();
    f.write("bad.png", b"\x89PNG\r\n\x1a\n but then nothing sensible");
    let e = load(f.scene("Image(path: \"bad.png\")", "")).unwrap_err();
    assert!(
        matches!(&e, SceneError::Asset { kind: AssetKind::Image, location, .. } if location.file.ends_with("bad.png"))
    );
    let at = referenced(&e);
    assert_eq!(at.field.as_deref(), Some("lights[0].map"));
    assert_eq!(at.position.map(|p| (p.line, p.column)), Some((5, 13)), "{e}");

    let e = load(f.scene("Image(path: \"absent.png\")", "")).unwrap_err();
    assert!(matches!(&e, SceneError::Read { .. }), "{e:?}");
    assert_eq!(referenced(&e).field.as_deref(), Some("lights[0].map"));

    f.write("bad.ies", b"IESNA:LM-63-2002\nTILT=NONE\n1 2 3\n");
    let e = load(f.scene("Ies(path: \"bad.ies\")", "")).unwrap_err();
    assert!(matches!(&e, SceneError::Asset { kind: AssetKind::Ies, .. }), "{e:?}");
    assert_eq!(referenced(&e).field.as_deref(), Some("lights[0].map"));
}

/// A PNG whose header says 0 × 4 texels.
fn zero_width_png() -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(0u32.to_be_bytes());
    ihdr.extend(4u32.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc32(&ihdr).to_be_bytes());
    png.extend(0u32.to_be_bytes());
    png.extend(b"IEND");
    png.extend(crc32(b"IEND").to_be_bytes());
    png
}

#[test]
fn zero_sized_and_oversized_maps_are_errors() {
    let f = Fixture::new();
    f.write("empty.png", &zero_width_png());
    let e = load(f.scene("Image(path: \"empty.png\")", "")).unwrap_err();
    assert!(matches!(&e, SceneError::ImageSize { width: 0, height: 4, .. }), "{e:?}");
    assert!(e.to_string().contains("0x4 illumination map is empty"), "{e}");
    assert_eq!(referenced(&e).field.as_deref(), Some("lights[0].map"));

    // A preset or IES map of no texels is caught with the scene's values.
    for map in ["Preset(preset: SmoothRadial, resolution: 0)", "Ies(path: \"downlight.ies\", resolution: 0)"] {
        let e = load(f.scene(map, "")).unwrap_err();
        assert!(matches!(&e, SceneError::Invalid { .. }), "{e:?}");
        assert_eq!(referenced(&e).field.as_deref(), Some("lights[0].map.resolution"), "{e}");
    }

    // Over the configurable limit: files before they are decoded, presets and IES maps before they are made.
    let small = LoadOptions { max_map_size: 64, ..LoadOptions::default() };
    for map in [
        "Image(path: \"good.png\")",
        "Preset(preset: SmoothRadial, resolution: 65)",
        "Ies(path: \"downlight.ies\", resolution: 100)",
    ] {
        let path = f.scene(map, "");
        let e = load_with(&path, &FileSystem, &small).unwrap_err();
        let SceneError::ImageSize { limit: 64, width, .. } = &e else { panic!("{map}: {e:?}") };
        assert!(*width > 64);
        assert_eq!(referenced(&e).field.as_deref(), Some("lights[0].map"), "{e}");
        assert!(e.to_string().contains("over the 64x64 limit"), "{e}");
        assert!(load(&path).is_ok(), "{map} loads under the default limit");
    }
}

#[test]
fn ies_maps_on_point_and_spot_lights() {
    let f = Fixture::new();
    let text = "(version: 1, lights: [\n  (kind: Point, map: Ies(path: \"downlight.ies\", resolution: 32)),\n  (map: Ies(path: \"downlight.ies\", keep_candela: false, resolution: 32), intensity_candela: 7.0),\n])";
    let path = f.write("ies.ron", text.as_bytes());
    let (loaded, _) = load(&path).unwrap();
    let point = &loaded.lights[0];
    assert_eq!(point.light.emission().x, 1500.0);
    let map = point.map.as_ref().unwrap();
    assert_eq!((map.width(), map.height()), (64, 32));
    // Straight down (the pole of the lat-long map) is the peak, less the 2.8° to the first row's centre at this
    // small size; sideways is dark.
    let down = point.light.intensity_towards(Vec3::NEG_Y, Some(map)).x;
    let first_row = 1500.0 * (std::f32::consts::PI / 64.0).cos().powi(8);
    assert!((down - first_row).abs() < 0.005 * 1500.0, "{down} vs {first_row}");
    assert!(point.light.intensity_towards(Vec3::X, Some(map)).x < 1.0);
    // Without keep_candela, the light's own intensity sets the peak.
    assert_eq!(loaded.lights[1].light.emission().x, 7.0);
}

#[test]
fn validate_file_reports_everything() {
    let f = Fixture::new();
    let text = "(\n  version: 1,\n  medium: (extinction: NaN),\n  lights: [(map: Image(path: \"absent.png\")), (kind: Spot(inner_angle_degrees: 50, outer_angle_degrees: 40))],\n  geometry: [(path: \"nope.gltf\"), (path: \"stage.gltf\")],\n)";
    let path = f.write("many.ron", text.as_bytes());
    let report = validate_file(&path, &LoadOptions::default());
    assert!(!report.is_ok());
    let fields: Vec<String> = report.errors.iter().map(|e| referenced(e).field.clone().unwrap_or_default()).collect();
    assert_eq!(
        fields,
        ["medium.extinction", "lights[1].kind.inner_angle_degrees", "geometry[0].path", "lights[0].map"],
        "{:#?}",
        report.errors
    );
    // The first error is what load reports.
    assert_eq!(load(&path).unwrap_err().to_string(), report.errors[0].to_string());

    let report = validate_file(&f.scene("None", "(path: \"stage.gltf\")"), &LoadOptions::default());
    assert!(report.is_ok() && report.warnings.is_empty(), "{report:?}");
    let report = validate_file(&f.dir.path().join("absent.ron"), &LoadOptions::default());
    assert!(matches!(report.errors[..], [SceneError::Read { .. }]));
}

#[test]
fn in_memory_scenes_load_relative_to_a_path() {
    let f = Fixture::new();
    let (loaded, _) =
        load(f.scene("Preset(preset: HighFrequency(cells: 4), resolution: 32)", "(path: \"stage.gltf\")")).unwrap();
    let mut scene = loaded.scene.clone();
    scene.medium.extinction = 0.3;
    let (again, _) =
        load_scene(scene.clone(), &f.dir.path().join("unsaved.ron"), &FileSystem, &LoadOptions::default()).unwrap();
    assert_eq!(again.medium.extinction, 0.3);
    assert_eq!(again.meshes, loaded.meshes);
    scene.medium.extinction = -1.0;
    let e = load_scene(scene, Path::new("unsaved.ron"), &FileSystem, &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("medium.extinction"), "{e}");
}

#[test]
fn scenes_from_gltf_files() {
    let f = Fixture::new();
    let (imported, _) = shafts_scene::gltf::read(&f.write("s.gltf", generate::stage().to_gltf().as_bytes())).unwrap();
    let (scene, warnings) = shafts_scene::Scene::from_gltf(Path::new("s.gltf"), "s.gltf", &imported);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert!(scene.problems().is_empty(), "{:?}", scene.problems());
    assert_eq!(scene.lights.len(), 2);
    assert_eq!(scene.camera, imported.cameras[0].camera);
    assert_eq!(scene.geometry[0].path, "s.gltf");
    assert!(!scene.geometry[0].import_lights, "the lights are the scene's own, not imported twice");
}

#[test]
fn a_gltf_path_loads_as_a_scene_with_its_lights_and_camera() {
    let f = Fixture::new();
    let path = f.dir.path().join("stage.gltf");
    let (loaded, warnings) = load(&path).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(loaded.path, path);
    assert_eq!(loaded.lights.len(), 2, "the file's spot and point");
    assert_eq!(loaded.meshes.len(), 10);
    assert_eq!(loaded.scene.geometry[0].path, "stage.gltf");
    assert_eq!(loaded.scene.camera, loaded.gltf_cameras[0].camera);
    // The same through the validator.
    let report = validate_file(&path, &LoadOptions::default());
    assert!(report.is_ok(), "{:?}", report.errors);
}

#[test]
fn a_gltf_without_lights_or_camera_gets_a_spot_and_a_framing_camera() {
    let f = Fixture::new();
    let (loaded, warnings) = load(f.dir.path().join("floor.glb")).unwrap();
    let [w] = warnings.as_slice() else { panic!("one warning: {warnings:?}") };
    assert!(matches!(w.kind, shafts_scene::WarningKind::LightAdded { .. }), "{w}");
    assert!(w.to_string().contains("floor.glb: warning: the file has no spot or point light: added a spot"), "{w}");
    let (lo, hi) = loaded.bounds().unwrap();
    let centre = (lo + hi) * 0.5;
    let radius = (hi - lo).length() * 0.5;
    // The spot is above the scene, aimed at its centre, its cone covering it.
    let [light] = loaded.lights.as_slice() else { panic!("{:?}", loaded.lights) };
    let spot = light.light.as_spot().unwrap();
    assert!(spot.position.y > hi.y, "{:?} above {hi}", spot.position);
    assert!(spot.direction().dot((centre - spot.position).normalize()) > 0.9999);
    // The camera sees the whole bounding sphere: the centre straight ahead, at a distance that fits it.
    let view = &loaded.camera;
    let to_centre = centre - view.position;
    assert!(view.forward().dot(to_centre.normalize()) > 0.9999);
    let half_fov = view.fov_y * 0.5;
    assert!((to_centre.length() * half_fov.sin() - radius).abs() < 1e-3 * radius, "{to_centre} for r = {radius}");
    assert!(view.far > to_centre.length() + radius && view.near < to_centre.length() - radius);
    // A floor 10 m or more across keeps the medium thin enough to see through.
    assert!(loaded.medium.extinction * 2.0 * radius <= 1.0 + 1e-5, "{:?}", loaded.medium);
}

#[test]
fn files_that_are_not_ron_say_what_they_are() {
    let f = Fixture::new();
    let cases: [(&str, Vec<u8>, &str, &str); 5] = [
        ("glb.ron", generate::floor().to_glb(), "a binary glTF (.glb) file", "shafts new"),
        ("gltf.ron", generate::floor().to_gltf().into_bytes(), "a glTF (.gltf) JSON file", "shafts new"),
        ("png.ron", std::fs::read(f.dir.path().join("good.png")).unwrap(), "a PNG image", "map: Image"),
        ("ies.ron", generate::downlight_ies().into_bytes(), "an IES photometric profile", "map: Ies"),
        ("exr.ron", maps::encode_exr(&IlluminationMap::uniform(1.0)).unwrap(), "an OpenEXR image", "map: Image"),
    ];
    for (name, bytes, looks, hint) in cases {
        let path = f.write(name, &bytes);
        for e in [load(&path).unwrap_err(), shafts_scene::read(&path).unwrap_err()] {
            let SceneError::NotScene { location, looks_like, .. } = &e else { panic!("{name}: {e:?}") };
            assert_eq!(*looks_like, looks, "{name}");
            assert_eq!(location.position, Some(shafts_scene::Position { line: 1, column: 1 }), "{name}");
            let text = e.to_string();
            assert!(text.contains(&format!("{name}:1:1: not a RON scene file: it looks like {looks}")), "{text}");
            assert!(text.contains(hint) && !text.contains("UTF-8"), "{text}");
        }
        let report = validate_file(&path, &LoadOptions::default());
        assert!(matches!(report.errors.as_slice(), [SceneError::NotScene { .. }]), "{name}: {:?}", report.errors);
    }
}

#[test]
fn gltf_textures_have_their_own_limit() {
    let f = Fixture::new();
    let path = f.scene("None", "(path: \"stage.gltf\")");
    let small = LoadOptions { max_texture_size: 32, ..LoadOptions::default() };
    let e = load_with(&path, &FileSystem, &small).unwrap_err();
    let SceneError::ImageSize { what: "texture", width: 64, height: 64, limit: 32, .. } = &e else { panic!("{e:?}") };
    assert_eq!(referenced(&e).field.as_deref(), Some("images[0]"), "{e}");
    assert!(e.to_string().contains("stage.gltf#images[0]: 64x64 texture is over the 32x32 limit"), "{e}");
}

#[test]
fn error_messages_read_well() {
    let f = Fixture::new();
    f.write("empty.png", &zero_width_png());
    let e = load(f.scene("Image(path: \"empty.png\")", "")).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("empty.png") && text.contains("scene.ron:5:13, field `lights[0].map`"), "{text}");
}
