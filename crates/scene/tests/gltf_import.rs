//! glTF import: meshes, materials and textures, node transforms, cameras and lights, warnings and errors.

use glam::{Quat, Vec3};
use shafts_scene::gltf::{ImportedGltf, import, read};
use shafts_scene::source::FileSystem;
use shafts_scene::{Aim, AssetKind, LightKind, LoadOptions, SceneError, Warning, WarningKind, generate};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn stage() -> (ImportedGltf, Vec<Warning>) {
    let dir = tempfile::tempdir().unwrap();
    read(&write(dir.path(), "stage.gltf", generate::stage().to_gltf().as_bytes())).unwrap()
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn the_stage_imports_whole() {
    let (g, warnings) = stage();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(g.meshes.len(), 10);
    assert_eq!(g.instances.len(), 10);
    assert_eq!(g.materials.len(), 4);
    let names: Vec<&str> = g.instances.iter().map(|i| i.node.as_str()).collect();
    assert_eq!(names[..3], ["floor", "back wall", "pillar 1"]);
    assert!(names.contains(&"statue head"));
    for m in &g.meshes {
        assert_eq!(m.positions.len(), m.normals.len(), "{}", m.name);
        assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
        assert!(m.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    }
    let (lo, hi) = g.bounds().unwrap();
    assert!(close(lo, Vec3::new(-6.0, 0.0, -6.0)) && close(hi, Vec3::new(6.0, 6.0, 6.0)), "{lo} {hi}");

    // The floor's base colour: factor and an embedded checker texture with its texture coordinates.
    let floor = &g.meshes[g.instances[0].mesh];
    let material = &g.materials[floor.material.unwrap()];
    assert_eq!(material.name, "floor");
    assert_eq!(material.base_color_factor.x, 0.8);
    let texture = &g.textures[material.base_color_texture.unwrap()];
    assert_eq!((texture.width, texture.height), (64, 64));
    assert_eq!(&texture.rgba8[..4], &[214, 214, 214, 255]);
    let linear = texture.linear_rgba(0, 0).unwrap();
    assert!((linear.x - shafts_scene::maps::srgb_to_linear(214.0 / 255.0)).abs() < 1e-6);
    assert_eq!(floor.tex_coords.len(), floor.positions.len());
    // Front faces point up.
    let [a, b, c] = g.world_triangles().next().unwrap();
    assert!((b - a).cross(c - a).y > 0.0);
}

#[test]
fn stage_lights_and_camera_carry_over() {
    let (g, _) = stage();
    assert_eq!(g.lights.len(), 2);
    let key = &g.lights[0].settings;
    assert_eq!(key.name, "key");
    match key.kind {
        LightKind::Spot { inner_angle_degrees, outer_angle_degrees } => {
            assert!((inner_angle_degrees - 24.0).abs() < 1e-4 && (outer_angle_degrees - 30.0).abs() < 1e-4);
        }
        other => panic!("key is a spot, not {other:?}"),
    }
    assert_eq!(key.intensity_candela, 100.0);
    assert_eq!(key.color, Vec3::new(1.0, 0.95, 0.85));
    assert!(close(key.position, Vec3::new(0.0, 5.0, 0.0)));
    let model = key.model_light();
    let spot = model.as_spot().unwrap();
    assert!(close(spot.direction(), Vec3::NEG_Y), "{}", spot.direction());
    assert!((spot.outer_angle - 30f32.to_radians()).abs() < 1e-6);
    let fill = &g.lights[1].settings;
    assert_eq!((fill.kind, fill.intensity_candela), (LightKind::Point, 5.0));

    assert_eq!(g.cameras.len(), 1);
    let cam = &g.cameras[0];
    assert_eq!(cam.name, "view");
    assert!((cam.camera.fov_y_degrees - 45.0).abs() < 1e-4);
    assert_eq!((cam.camera.near, cam.camera.far), (0.05, 100.0));
    let view = cam.camera.view(1.0);
    assert!(close(view.position, Vec3::new(0.0, 1.6, 7.0)));
    let towards = (Vec3::new(0.0, 2.0, 0.0) - view.position).normalize();
    assert!(close(view.forward(), towards), "{} vs {towards}", view.forward());
}

#[test]
fn glb_and_gltf_import_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let (from_gltf, _) = read(&write(dir.path(), "s.gltf", generate::stage().to_gltf().as_bytes())).unwrap();
    let (from_glb, warnings) = read(&write(dir.path(), "s.glb", &generate::stage().to_glb())).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(from_glb, from_gltf);
}

/// A triangle without normals in an external buffer, under a rotated parent, with a camera and lights on the way
/// and a few unsupported features.
const HAND_WRITTEN: &str = r#"{
  "asset": {"version": "2.0"},
  "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_clearcoat"],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "spot", "name": "spot", "intensity": 250, "color": [1, 0.5, 0.25], "range": 20,
     "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.6}},
    {"type": "point", "intensity": 40},
    {"type": "directional", "name": "sun", "intensity": 3},
    {"type": "spot", "name": "wide", "spot": {"innerConeAngle": 1.0, "outerConeAngle": 1.5707964}}
  ]}},
  "scene": 0,
  "scenes": [{"nodes": [0, 3, 4]}],
  "nodes": [
    {"name": "rig", "translation": [1, 0, 0], "rotation": [0, 0.70710677, 0, 0.70710677], "children": [1, 2]},
    {"name": "head", "translation": [0, 2, 0], "camera": 0, "extensions": {"KHR_lights_punctual": {"light": 0}}},
    {"name": "sun", "extensions": {"KHR_lights_punctual": {"light": 2}}},
    {"name": "tri", "mesh": 0, "scale": [2, 2, 2], "camera": 1},
    {"name": "bulb", "translation": [0, 3, 0], "extensions": {"KHR_lights_punctual": {"light": 1}},
     "children": [5]},
    {"name": "wide", "extensions": {"KHR_lights_punctual": {"light": 3}}}
  ],
  "cameras": [
    {"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 50, "aspectRatio": 1.5}},
    {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}
  ],
  "meshes": [{"name": "tri", "primitives": [
    {"attributes": {"POSITION": 0}},
    {"attributes": {"POSITION": 0}, "mode": 0}
  ]}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "buffers": [{"byteLength": 36, "uri": "tri%20angle.bin"}]
}"#;

fn triangle_bytes() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn hand_written(dir: &Path) -> PathBuf {
    write(dir, "tri angle.bin", &triangle_bytes());
    write(dir, "hand.gltf", HAND_WRITTEN.as_bytes())
}

#[test]
fn node_transforms_cameras_and_lights_compose() {
    let dir = tempfile::tempdir().unwrap();
    let (g, warnings) = read(&hand_written(dir.path())).unwrap();

    // The camera and the spot share the rotated, translated node: at (1, 2, 0), looking along −X.
    assert_eq!(g.cameras.len(), 1);
    let cam = &g.cameras[0];
    assert!((cam.camera.fov_y_degrees - 0.8f32.to_degrees()).abs() < 1e-4);
    assert_eq!(cam.aspect_ratio, Some(1.5));
    assert_eq!(cam.camera.far, 50.0);
    let view = cam.camera.view(1.0);
    assert!(close(view.position, Vec3::new(1.0, 2.0, 0.0)), "{}", view.position);
    assert!(close(view.forward(), Vec3::NEG_X), "{}", view.forward());

    let spot = g.lights.iter().find(|l| l.settings.name == "spot").unwrap();
    assert_eq!(spot.index, 0);
    let s = &spot.settings;
    assert_eq!((s.intensity_candela, s.color, s.range), (250.0, Vec3::new(1.0, 0.5, 0.25), Some(20.0)));
    let model = s.model_light();
    let m = model.as_spot().unwrap();
    assert!((m.inner_angle - 0.3).abs() < 1e-6 && (m.outer_angle - 0.6).abs() < 1e-6, "{m:?}");
    assert!(close(m.position, Vec3::new(1.0, 2.0, 0.0)));
    assert!(close(m.direction(), Vec3::NEG_X), "{}", m.direction());
    assert!(matches!(s.aim, Aim::Orientation(q) if (q.length() - 1.0).abs() < 1e-6));

    let bulb = g.lights.iter().find(|l| l.index == 1).unwrap();
    assert_eq!((bulb.settings.kind, bulb.settings.intensity_candela), (LightKind::Point, 40.0));
    assert_eq!(bulb.settings.name, "bulb");
    assert!(close(bulb.settings.position, Vec3::new(0.0, 3.0, 0.0)));
    // A 90° cone is narrowed to just under 90°, the model's limit; the inner angle follows glTF's value.
    let wide = g.lights.iter().find(|l| l.settings.name == "wide").unwrap();
    assert!(close(wide.settings.position, Vec3::new(0.0, 3.0, 0.0)));
    match wide.settings.kind {
        LightKind::Spot { inner_angle_degrees, outer_angle_degrees } => {
            assert!(outer_angle_degrees < 90.0 && outer_angle_degrees > 89.0);
            assert!((inner_angle_degrees - 1f32.to_degrees()).abs() < 1e-3);
        }
        other => panic!("wide is a spot, not {other:?}"),
    }
    assert!(wide.settings.model_light().validate().is_ok());
    assert_eq!(g.lights.len(), 4, "the directional light is imported");
    let sun = g.lights.iter().find(|l| l.settings.name == "sun").unwrap();
    assert_eq!(sun.settings.kind, LightKind::Directional { illuminance_lux: 3.0 });
    let model = sun.settings.model_light();
    assert!(model.is_directional() && model.validate().is_ok());
    assert_eq!(model.emission(), Vec3::splat(3.0), "lux, as glTF gives it");

    // The triangle has no normals: flat ones are made. The points primitive is skipped.
    assert_eq!(g.meshes.len(), 1);
    let tri = &g.meshes[0];
    assert_eq!(tri.indices, vec![0, 1, 2]);
    assert!(tri.normals.iter().all(|n| close(*n, Vec3::Z)));
    assert_eq!(tri.material, None);
    let world: Vec<[Vec3; 3]> = g.world_triangles().collect();
    assert_eq!(world.len(), 1);
    assert!(close(world[0][1], Vec3::new(2.0, 0.0, 0.0)));

    let features: Vec<String> = warnings.iter().map(|w| w.kind.to_string()).collect();
    for expected in ["KHR_materials_clearcoat", "orthographic", "primitive mode Points", "90°"] {
        assert!(features.iter().any(|f| f.contains(expected)), "no warning about {expected}: {features:#?}");
    }
    assert!(warnings.iter().all(|w| w.location.file.ends_with("hand.gltf")));
    let clearcoat = warnings.iter().find(|w| w.kind.to_string().contains("clearcoat")).unwrap();
    assert!(matches!(clearcoat.kind, WarningKind::UnsupportedGltfFeature { .. }));
}

#[test]
fn strips_fans_sparse_and_quantised_accessors() {
    // Four u8-normalised positions of a unit square, as a strip and as a fan, plus a sparse accessor that moves
    // one vertex.
    let mut bin: Vec<u8> = vec![0, 0, 0, 0, 255, 0, 0, 0, 0, 255, 0, 0, 255, 255, 0, 0];
    bin.extend([2u8, 0, 0, 0]); // sparse index 2 (u8), padded
    bin.extend([0.0f32, 2.0, 0.0].iter().flat_map(|v| v.to_le_bytes())); // its new value
    bin.extend([0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()));
    let json = r#"{
      "asset": {"version": "2.0"},
      "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [
        {"attributes": {"POSITION": 0}, "mode": 5},
        {"attributes": {"POSITION": 0}, "mode": 6},
        {"attributes": {"POSITION": 1}}
      ]}],
      "accessors": [
        {"bufferView": 0, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC3",
         "byteOffset": 0, "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 2, 0],
         "sparse": {"count": 1, "indices": {"bufferView": 1, "componentType": 5121},
                    "values": {"bufferView": 2}}}
      ],
      "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": 16, "byteStride": 4},
        {"buffer": 0, "byteOffset": 16, "byteLength": 1},
        {"buffer": 0, "byteOffset": 20, "byteLength": 12},
        {"buffer": 0, "byteOffset": 32, "byteLength": 36}
      ],
      "buffers": [{"byteLength": 68, "uri": "q.bin"}]
    }"#;
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "q.bin", &bin);
    let (g, warnings) = read(&write(dir.path(), "q.gltf", json.as_bytes())).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(g.meshes.len(), 3);
    let strip = &g.meshes[0];
    assert_eq!(strip.triangle_count(), 2);
    // Normalised u8: 255 is 1.0.
    assert!(strip.positions.contains(&Vec3::new(1.0, 1.0, 0.0)));
    // Both strip triangles face the same way: the strip's alternating winding is undone.
    assert!(strip.normals.iter().all(|n| close(*n, Vec3::Z)), "{:?}", strip.normals);
    // The fan turns around its first vertex.
    let fan = &g.meshes[1];
    assert_eq!(fan.triangle_count(), 2);
    let corner = |t: usize, k: usize| fan.positions[fan.indices[3 * t + k] as usize];
    assert_eq!((corner(0, 0), corner(1, 0)), (Vec3::ZERO, Vec3::ZERO));
    assert_eq!((corner(0, 2), corner(1, 1)), (Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)));
    let sparse = &g.meshes[2];
    assert!(sparse.positions.contains(&Vec3::new(0.0, 2.0, 0.0)));
    assert!(!sparse.positions.contains(&Vec3::new(0.0, 1.0, 0.0)));
}

fn gltf_error(dir: &Path, name: &str, bytes: &[u8]) -> SceneError {
    let p = write(dir, name, bytes);
    import(bytes, &p, &FileSystem, &LoadOptions::default()).unwrap_err()
}

#[test]
fn bad_files_are_errors_with_their_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();

    let e = read(&d.join("missing.gltf")).unwrap_err();
    assert!(matches!(&e, SceneError::Read { path, .. } if path.ends_with("missing.gltf")), "{e:?}");

    // Malformed JSON: line and column.
    let e = gltf_error(d, "bad.gltf", b"{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [,]\n}");
    let SceneError::Asset { kind: AssetKind::Gltf, location, .. } = &e else { panic!("{e:?}") };
    assert_eq!(location.position.map(|p| p.line), Some(3), "{e}");
    assert!(e.to_string().contains("bad.gltf:3:"), "{e}");

    // A dangling index: the JSON path of the field.
    let dangling = HAND_WRITTEN.replace("\"mesh\": 0,", "\"mesh\": 7,");
    let e = gltf_error(d, "dangling.gltf", dangling.as_bytes());
    let SceneError::Asset { location, .. } = &e else { panic!("{e:?}") };
    assert_eq!(location.field.as_deref(), Some("nodes[3].mesh"), "{e}");

    // A missing external buffer names the buffer and where the glTF refers to it.
    let e = gltf_error(d, "nobuf.gltf", HAND_WRITTEN.as_bytes());
    let SceneError::Read { path, referenced_from, .. } = &e else { panic!("{e:?}") };
    assert!(path.ends_with("tri angle.bin"));
    assert_eq!(referenced_from.as_ref().unwrap().field.as_deref(), Some("buffers[0].uri"));

    // A short buffer, an accessor past its view, an out-of-range index.
    write(d, "tri angle.bin", &triangle_bytes()[..20]);
    let e = gltf_error(d, "short.gltf", HAND_WRITTEN.as_bytes());
    assert!(e.to_string().contains("byteLength"), "{e}");
    write(d, "tri angle.bin", &triangle_bytes());
    let past = HAND_WRITTEN.replace("\"count\": 3,", "\"count\": 4,");
    let e = gltf_error(d, "past.gltf", past.as_bytes());
    assert!(e.to_string().contains("meshes[0].primitives[0].attributes.POSITION"), "{e}");
    let mut bin = triangle_bytes();
    bin.extend([0u8, 0, 1, 0, 9, 0]);
    write(d, "idx.bin", &bin);
    let indexed = HAND_WRITTEN
        .replace(
            "\"bufferViews\": [{\"buffer\": 0, \"byteLength\": 36}]",
            "\"bufferViews\": [{\"buffer\": 0, \"byteLength\": 36}, {\"buffer\": 0, \"byteOffset\": 36, \"byteLength\": 6}]",
        )
        .replace("\"buffers\": [{\"byteLength\": 36, \"uri\": \"tri%20angle.bin\"}]", "\"buffers\": [{\"byteLength\": 42, \"uri\": \"idx.bin\"}]")
        .replace("{\"attributes\": {\"POSITION\": 0}},", "{\"attributes\": {\"POSITION\": 0}, \"indices\": 1},")
        .replace(
            "\"max\": [1, 1, 0]}],",
            "\"max\": [1, 1, 0]}, {\"bufferView\": 1, \"componentType\": 5123, \"count\": 3, \"type\": \"SCALAR\"}],",
        );
    let e = gltf_error(d, "idx.gltf", indexed.as_bytes());
    assert!(e.to_string().contains("index 9 is out of range for 3 vertices"), "{e}");
    assert!(e.to_string().contains("meshes[0].primitives[0].indices"), "{e}");

    // A truncated GLB, and bytes that are no glTF at all.
    let glb = generate::sphere().to_glb();
    let e = gltf_error(d, "cut.glb", &glb[..glb.len() / 2]);
    assert!(matches!(e, SceneError::Asset { kind: AssetKind::Gltf, .. }), "{e:?}");
    let e = gltf_error(d, "noise.glb", b"glTF\x02\0\0\0\xff\xff\xff\xff");
    assert!(matches!(e, SceneError::Asset { kind: AssetKind::Gltf, .. }), "{e:?}");
    let e = gltf_error(
        d,
        "png.gltf",
        &shafts_scene::maps::encode_png(&shafts_model::IlluminationMap::uniform(1.0)).unwrap(),
    );
    assert!(matches!(e, SceneError::Asset { kind: AssetKind::Gltf, .. }), "{e:?}");
}

#[test]
fn a_position_attribute_naming_a_missing_accessor_is_an_error() {
    // Found by the gltf_import fuzz target: gltf-json's validation indexes the accessor list without a check.
    let json = r#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}"#;
    let dir = tempfile::tempdir().unwrap();
    let e = gltf_error(dir.path(), "noacc.gltf", json.as_bytes());
    let SceneError::Asset { kind: AssetKind::Gltf, location, .. } = &e else { panic!("{e:?}") };
    assert_eq!(location.field.as_deref(), Some("meshes[0].primitives[0].attributes.POSITION"), "{e}");
}

#[test]
fn a_corrupt_texture_is_an_error_naming_the_image() {
    let mut b = generate::GltfBuilder::new();
    let mat = b.material("m", [1.0; 4], Some(b"\x89PNG\r\n\x1a\nnot really"));
    let mesh = b.mesh("plane", &generate::MeshData::plane(1.0, 1.0, 1.0), mat);
    b.node(generate::NodeSpec { mesh: Some(mesh), ..Default::default() });
    let dir = tempfile::tempdir().unwrap();
    let e = read(&write(dir.path(), "t.gltf", b.to_gltf().as_bytes())).unwrap_err();
    let SceneError::Asset { kind: AssetKind::Image, referenced_from, .. } = &e else { panic!("{e:?}") };
    assert_eq!(referenced_from.as_ref().unwrap().field.as_deref(), Some("images[0]"), "{e}");
    assert!(e.to_string().contains("t.gltf#images[0]"), "{e}");
}

#[test]
fn a_cyclic_node_graph_does_not_hang() {
    let cyclic = HAND_WRITTEN.replace("\"children\": [5]}", "\"children\": [5, 4]}");
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tri angle.bin", &triangle_bytes());
    let p = write(dir.path(), "cycle.gltf", cyclic.as_bytes());
    // gltf's validation lets the cycle through; the importer places each node once and says so.
    let (g, warnings) = read(&p).unwrap();
    assert_eq!(g.lights.len(), 4);
    assert!(warnings.iter().any(|w| w.kind.to_string().contains("not a tree")), "{warnings:?}");
}

#[test]
fn transforms_move_everything() {
    let (mut g, _) = stage();
    let t = glam::Mat4::from_rotation_translation(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), Vec3::X * 10.0);
    g.transform(t);
    assert!(close(g.lights[0].settings.position, Vec3::new(10.0, 5.0, 0.0)));
    let view = g.cameras[0].camera.view(1.0);
    assert!(close(view.position, Vec3::new(17.0, 1.6, 0.0)), "{}", view.position);
    assert!(view.forward().x < -0.9, "{}", view.forward());
}
