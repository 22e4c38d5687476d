//! Finding the scene a command names: a file on disk, or one of the sample scenes built into the binary.

use anyhow::{Result, anyhow};
use shafts_scene::{LoadedScene, Warning};
use std::path::Path;

/// Loads `scene`: a RON file if the path exists, else a built-in sample scene by name (`benchmark`,
/// `figure6a`, …, with or without `.ron`). Warnings are printed to stderr.
///
/// # Errors
///
/// The scene's first problem, with file, line:column and field; or a name that is neither a file nor a sample.
pub fn load(scene: &Path) -> Result<LoadedScene> {
    let (loaded, warnings) = load_with_warnings(scene)?;
    for w in &warnings {
        eprintln!("{w}");
    }
    Ok(loaded)
}

/// [`load`], returning the warnings instead of printing them.
///
/// # Errors
///
/// As [`load`].
pub fn load_with_warnings(scene: &Path) -> Result<(LoadedScene, Vec<Warning>)> {
    if scene.exists() {
        return Ok(shafts_scene::load(scene)?);
    }
    let name = scene.to_str().map(|s| s.strip_suffix(".ron").unwrap_or(s)).unwrap_or_default();
    if shafts_scene::embedded::scene_names().any(|n| n == name) {
        return Ok(shafts_scene::embedded::load(name)?);
    }
    let names: Vec<&str> = shafts_scene::embedded::scene_names().collect();
    Err(anyhow!("{}: no such file, nor a built-in scene ({})", scene.display(), names.join(", ")))
}

/// A short name for a scene in tables: the file stem.
pub fn short_name(scene: &LoadedScene) -> String {
    scene.path.file_stem().map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned())
}

/// The scene's image size, or the overrides.
pub fn image_size(scene: &LoadedScene, width: Option<u32>, height: Option<u32>) -> (u32, u32) {
    let (w, h) = scene.render.image_size;
    (width.unwrap_or(w).max(1), height.unwrap_or(h).max(1))
}
