//! The sample assets, built into the binary, so that the default scene loads from any directory.

use crate::error::{SceneError, Warning};
use crate::loaded::{LoadOptions, LoadedScene};
use crate::source::{AssetSource, normalize, too_large};
use std::borrow::Cow;
use std::io;
use std::path::Path;

macro_rules! assets {
    ($($path:literal),* $(,)?) => {
        &[$(($path, include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/", $path)))),*]
    };
}

/// Every embedded file: its path under `assets/` and its bytes.
pub static FILES: &[(&str, &[u8])] = assets![
    "scenes/default.ron",
    "scenes/figure6a.ron",
    "scenes/figure6b.ron",
    "scenes/figure6c.ron",
    "scenes/benchmark.ron",
    "scenes/no-occluder.ron",
    "scenes/light-in-view.ron",
    "scenes/forward-scatter.ron",
    "scenes/camera-in-cone.ron",
    "scenes/ies-downlight.ron",
    "scenes/sun-through-windows.ron",
    "gltf/stage.gltf",
    "gltf/floor.gltf",
    "gltf/sphere.gltf",
    "gltf/room.gltf",
    "maps/smooth.png",
    "maps/medium.png",
    "maps/high-frequency.png",
    "ies/downlight.ies",
];

/// The embedded assets as an [`AssetSource`]: paths are looked up under `assets/` after removing `.` and `..`
/// lexically, so `scenes/../gltf/stage.gltf` is `gltf/stage.gltf`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Embedded;

impl AssetSource for Embedded {
    fn read(&self, path: &Path, max_bytes: u64) -> io::Result<Cow<'static, [u8]>> {
        let key = normalize(path);
        let bytes = FILES.iter().find(|(p, _)| *p == key).map(|(_, b)| *b).ok_or_else(|| {
            io::Error::new(io::ErrorKind::NotFound, format!("`{key}` is not among the embedded assets"))
        })?;
        if bytes.len() as u64 > max_bytes {
            return Err(too_large(bytes.len() as u64, max_bytes));
        }
        Ok(Cow::Borrowed(bytes))
    }
}

/// The names of the embedded scenes (`default`, `figure6a`, …), for [`load`].
pub fn scene_names() -> impl Iterator<Item = &'static str> {
    FILES.iter().filter_map(|(p, _)| p.strip_prefix("scenes/")?.strip_suffix(".ron"))
}

/// The path of an embedded scene, as [`Embedded`] resolves it.
pub fn scene_path(name: &str) -> String {
    format!("scenes/{name}.ron")
}

/// Loads an embedded scene by name, with its assets; needs no file system.
pub fn load(name: &str) -> Result<(LoadedScene, Vec<Warning>), SceneError> {
    crate::loaded::load_with(Path::new(&scene_path(name)), &Embedded, &LoadOptions::default())
}

/// Loads the default scene (the stage under a spot light, `assets/scenes/default.ron`) with no file system access.
pub fn default_scene() -> Result<(LoadedScene, Vec<Warning>), SceneError> {
    load("default")
}

/// The default scene file's text.
pub fn default_scene_source() -> &'static str {
    let bytes = FILES.iter().find(|(p, _)| *p == "scenes/default.ron").map_or(&[][..], |(_, b)| *b);
    // The file is UTF-8 (a test parses it).
    std::str::from_utf8(bytes).unwrap_or("")
}

impl LoadedScene {
    /// The default scene with its assets, from the copies embedded in the binary: [`default_scene`].
    pub fn default_embedded() -> Result<(LoadedScene, Vec<Warning>), SceneError> {
        default_scene()
    }
}
