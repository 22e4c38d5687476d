//! Finding the scene a command names: a file on disk, or one of the sample scenes built into the binary.

use crate::args::NewArgs;
use anyhow::{Result, anyhow};
use shafts_scene::source::relative_to;
use shafts_scene::{LoadedScene, Scene, Warning};
use std::path::{Path, PathBuf};

/// Loads `scene`: a RON or glTF file if the path exists, else a built-in sample scene by name (`benchmark`,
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

/// `shafts new`: writes the scene that the glTF file `args.input` opens as ([`Scene::from_gltf`]) to
/// `args.output` as RON, atomically, its path to the glTF file relative to the output's directory. Warnings (a
/// light added, unsupported glTF features) go to stderr. Returns the scene written.
///
/// # Errors
///
/// An input that is not a glTF file or does not load, or an output that cannot be written (the old file, if any,
/// stays as it was).
pub fn new_scene(args: &NewArgs) -> Result<Scene> {
    if !shafts_scene::is_gltf_path(&args.input) {
        return Err(anyhow!(
            "{}: not a glTF file: `shafts new` makes a scene from a .gltf or .glb file",
            args.input.display()
        ));
    }
    let (loaded, warnings) = shafts_scene::load(&args.input)?;
    for w in &warnings {
        eprintln!("{w}");
    }
    let mut scene = loaded.scene;
    let output_dir = absolute_parent(&args.output);
    for g in &mut scene.geometry {
        g.path = relative_to(&shafts_scene::source::resolve(&args.input, &g.path), &output_dir);
    }
    shafts_scene::save(&scene, &args.output)?;
    println!("wrote {} ({} light(s), around {})", args.output.display(), scene.lights.len(), args.input.display());
    Ok(scene)
}

fn absolute_parent(path: &Path) -> PathBuf {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf())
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
