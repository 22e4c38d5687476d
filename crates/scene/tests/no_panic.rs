//! Arbitrary and mutated bytes fed to every loader: each returns a value or an error, never panics. The fuzz targets
//! in `crates/scene/fuzz` do the same under libFuzzer; these run with the ordinary test suite.

use proptest::prelude::*;
use shafts_scene::ies::IesProfile;
use shafts_scene::source::FileSystem;
use shafts_scene::{LoadOptions, check_source, generate, maps, parse};
use std::path::Path;

fn options() -> LoadOptions {
    LoadOptions { max_map_size: 512, max_texture_size: 512, ..LoadOptions::default() }
}

/// `base` with a few bytes overwritten, inserted or deleted.
fn mutated(base: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let len = base.len().max(1);
    prop::collection::vec((0..len, any::<u8>(), 0u8..3), 1..6).prop_map(move |edits| {
        let mut b = base.clone();
        for (at, byte, op) in edits {
            let at = at.min(b.len());
            match op {
                0 if at < b.len() => b[at] = byte,
                1 => b.insert(at, byte),
                _ if at < b.len() => {
                    b.remove(at);
                }
                _ => b.push(byte),
            }
        }
        b
    })
}

fn ron_seed() -> Vec<u8> {
    shafts_scene::embedded::default_scene_source().as_bytes().to_vec()
}

/// The floor under a sun, so that mutations reach the directional light's import and the fog volume that
/// `Scene::from_gltf` adds for it.
fn sunny_floor() -> generate::GltfBuilder {
    let mut b = generate::floor();
    let sun = b.directional_light("sun", 20.0, [1.0, 0.95, 0.9]);
    b.node(generate::NodeSpec {
        name: "sun".into(),
        light: Some(sun),
        rotation: glam::Quat::from_rotation_x(-1.0),
        ..generate::NodeSpec::default()
    });
    b
}

fn gltf_seed() -> Vec<u8> {
    sunny_floor().to_gltf().into_bytes()
}

/// A scene with a sun, a spot and a point light in a fog volume.
fn sun_ron_seed() -> Vec<u8> {
    let bytes = shafts_scene::embedded::FILES.iter().find(|(p, _)| *p == "scenes/sun-through-windows.ron");
    bytes.map_or_else(Vec::new, |(_, b)| b.to_vec())
}

fn glb_seed() -> Vec<u8> {
    sunny_floor().to_glb()
}

/// Imports, and builds the scene `shafts render model.gltf` would: lights, the fog volume around the scene,
/// camera and medium, which must validate.
fn import(bytes: &[u8], name: &str) -> Result<(), shafts_scene::SceneError> {
    let dir = std::env::temp_dir();
    let path = dir.join(name);
    let (imported, _) = shafts_scene::gltf::import(bytes, &path, &FileSystem, &options())?;
    let (scene, _) = shafts_scene::Scene::from_gltf(&path, name, &imported);
    let sun = scene.lights.iter().any(|l| matches!(l.kind, shafts_scene::LightKind::Directional { .. }));
    let bounded = sun || imported.bounds().is_some_and(|(lo, hi)| lo.is_finite() && hi.is_finite());
    assert!(!bounded || !scene.medium.volumes.is_empty(), "a scene with geometry or a sun comes with a fog volume");
    assert!(scene.medium.medium().validate().is_ok(), "{:?}", scene.medium);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn ron_loader_never_panics(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..200),
        mutated(ron_seed()),
        mutated(sun_ron_seed()),
    ]) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse(&text, Path::new("fuzz.ron"));
        let _ = check_source(&text, Path::new("fuzz.ron"));
    }

    #[test]
    fn ron_text_never_panics(text in "[(){}\\[\\]:,\"'#!a-z0-9._ \n/*-]{0,120}") {
        let _ = check_source(&text, Path::new("fuzz.ron"));
        let wrapped = format!("(version: 1, {text})");
        let _ = check_source(&wrapped, Path::new("fuzz.ron"));
    }

    #[test]
    fn gltf_loader_never_panics(
        bytes in prop_oneof![
            prop::collection::vec(any::<u8>(), 0..200),
            mutated(gltf_seed()),
            mutated(glb_seed()),
            prop::collection::vec(any::<u8>(), 0..64).prop_map(|tail| [b"glTF\x02\0\0\0".as_slice(), &tail].concat()),
        ]
    ) {
        let _ = import(&bytes, "fuzz.gltf");
    }

    #[test]
    fn ies_loader_never_panics(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..200),
        mutated(generate::downlight_ies().into_bytes()),
    ]) {
        if let Ok(profile) = IesProfile::from_bytes(&bytes, Path::new("fuzz.ies")) {
            let map = profile.to_spot_map(0.5, 16);
            prop_assert!(map.peak_candela.is_finite());
            let _ = profile.to_latlong_map(8);
        }
    }

    #[test]
    fn image_loader_never_panics(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..200),
        mutated(maps::encode_png(&shafts_model::IlluminationMap::from_fn(8, 8, |uv| [uv.x; 3])).unwrap()),
        mutated(maps::encode_exr(&shafts_model::IlluminationMap::from_fn(4, 4, |uv| [uv.y; 3])).unwrap()),
    ]) {
        if let Ok((map, _)) = maps::decode_map(&bytes, Path::new("fuzz.png"), 512) {
            prop_assert!(map.width() > 0 && map.width() <= 512);
        }
    }
}

/// Structural edits a byte mutator rarely finds: counts, offsets and indices set to extremes, all errors (but the
/// node that is its own child, which imports with a warning).
#[test]
fn extreme_gltf_numbers_are_errors() {
    let seed = String::from_utf8(gltf_seed()).unwrap();
    for (from, to) in [
        ("\"count\": 4", "\"count\": 0"),
        ("\"count\": 4", "\"count\": 4294967295"),
        ("\"count\": 4", "\"count\": 18446744073709551615"),
        ("\"byteOffset\": 0", "\"byteOffset\": 18446744073709551615"),
        ("\"byteLength\": 48", "\"byteLength\": 18446744073709551615"),
        ("\"type\": \"VEC3\"", "\"type\": \"MAT4\""),
        ("\"indices\": 3", "\"indices\": 0"),
        ("\"mesh\": 0", "\"mesh\": 0, \"matrix\": [1e39, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]"),
        ("\"target\": 34962", "\"target\": 34962, \"byteStride\": 4"),
    ] {
        assert!(seed.contains(from), "{from} not in the seed");
        let edited = seed.replacen(from, to, 1);
        let e = import(edited.as_bytes(), "edited.gltf");
        assert!(e.is_err(), "{to} imported");
    }
    let own_child = seed.replacen("\"mesh\": 0", "\"mesh\": 0, \"children\": [0]", 1);
    let dir = std::env::temp_dir();
    let (g, warnings) =
        shafts_scene::gltf::import(own_child.as_bytes(), &dir.join("c.gltf"), &FileSystem, &options()).unwrap();
    assert_eq!(g.instances.len(), 1);
    assert!(warnings.iter().any(|w| w.kind.to_string().contains("not a tree")));
}
