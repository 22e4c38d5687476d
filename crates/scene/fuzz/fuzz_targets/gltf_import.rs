//! The glTF importer (JSON and GLB): any input gives an import or an error, and an import gives a scene whose
//! medium validates, with a fog volume when the file has a directional light. External files are never read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shafts_scene::LoadOptions;
use shafts_scene::source::AssetSource;
use std::borrow::Cow;
use std::path::Path;

struct NoFiles;

impl AssetSource for NoFiles {
    fn read(&self, _: &Path, _: u64) -> std::io::Result<Cow<'static, [u8]>> {
        Err(std::io::ErrorKind::NotFound.into())
    }
}

fuzz_target!(|data: &[u8]| {
    let options = LoadOptions { max_texture_size: 1024, max_map_size: 1024, ..LoadOptions::default() };
    if let Ok((imported, _)) = shafts_scene::gltf::import(data, Path::new("fuzz.gltf"), &NoFiles, &options) {
        for m in &imported.meshes {
            assert_eq!(m.positions.len(), m.normals.len());
            assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
            assert_eq!(m.indices.len() % 3, 0);
        }
        assert!(imported.instances.iter().all(|i| i.mesh < imported.meshes.len()));
        let (scene, _) = shafts_scene::Scene::from_gltf(Path::new("fuzz.gltf"), "fuzz.gltf", &imported);
        let sun = scene.lights.iter().any(|l| matches!(l.kind, shafts_scene::LightKind::Directional { .. }));
        let bounded = sun || imported.bounds().is_some_and(|(lo, hi)| lo.is_finite() && hi.is_finite());
        assert!(!bounded || !scene.medium.volumes.is_empty());
        assert!(scene.medium.medium().validate().is_ok());
    }
});
