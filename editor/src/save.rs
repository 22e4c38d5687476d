//! Saving: the scene with its painted maps, rendered images, and the automation's screenshot.

use crate::document::{Document, Source, rewrite_paths};
use crate::viewport::RenderedImage;
use shafts_scene::MapRef;
use shafts_scene::source::relative_to;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Saves `doc` to `path`: first every painted map, as EXR beside the scene; then the scene file, atomically (a
/// failed save leaves the previous file intact). Moving the scene to another folder rewrites its relative asset
/// paths so they still name the same files; a scene from the embedded assets gets copies of the files it uses beside
/// it. Returns the maps written.
pub fn save_document(doc: &mut Document, path: &Path) -> Result<Vec<PathBuf>, String> {
    let old_base = doc.asset_path();
    let same_file = doc.path.as_deref() == Some(path);
    let mut scene = doc.scene.clone();

    // Relative references, rebased onto the new file's folder.
    let new_dir = parent(path);
    let mut mapping: HashMap<String, String> = HashMap::new();
    let mut references: Vec<String> = scene.geometry.iter().map(|g| g.path.clone()).collect();
    for (light, state) in scene.lights.iter().zip(&doc.maps) {
        if let MapRef::Image { path } | MapRef::Ies { path, .. } = &light.map
            && !state.unsaved
        {
            references.push(path.clone());
        }
    }
    if !same_file {
        for reference in references {
            if reference.trim().is_empty() || mapping.contains_key(&reference) {
                continue;
            }
            let old = shafts_scene::source::resolve(&old_base, &reference);
            let new = match doc.source {
                Source::Embedded if !old.is_absolute() => copy_embedded(doc.source, &old, &new_dir)?,
                Source::FileSystem | Source::Embedded => relative_to(&old, &new_dir),
            };
            mapping.insert(reference, new);
        }
    }
    let rewrite = |p: &str| mapping.get(p).cloned();
    rewrite_paths(&mut scene, &rewrite);

    // Painted maps: beside the scene, named after it.
    let mut written = Vec::new();
    for (i, state) in doc.maps.iter().enumerate() {
        if !state.unsaved {
            continue;
        }
        let Some(pixels) = &state.pixels else { continue };
        let relative = match (&scene.lights[i].map, same_file) {
            (MapRef::Image { path }, true) => path.clone(),
            _ => crate::maps::painted_map_path(Some(path), &scene.lights, i),
        };
        let file = shafts_scene::source::resolve(path, &relative);
        if let Some(dir) = file.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create the folder: {e}", dir.display()))?;
        }
        shafts_scene::maps::write_map(pixels, &file).map_err(|e| e.to_string())?;
        scene.lights[i].map = MapRef::Image { path: relative };
        written.push(file);
    }

    shafts_scene::save(&scene, path).map_err(|e| e.to_string())?;

    // The document now is what is on disk.
    for (light, state) in scene.lights.iter().zip(doc.maps.iter_mut()) {
        state.source = light.map.clone();
        state.unsaved = false;
    }
    if doc.source == Source::FileSystem {
        doc.rewrite_history_paths(&rewrite);
    }
    doc.scene = scene;
    doc.mark_saved(path.to_path_buf());
    doc.touch();
    Ok(written)
}

fn parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Copies an embedded asset into `dir` under its own file name (or a numbered one when a different file has that
/// name) and returns the name.
fn copy_embedded(source: Source, embedded: &Path, dir: &Path) -> Result<String, String> {
    let bytes = source
        .get()
        .read(embedded, 1 << 30)
        .map_err(|e| format!("{}: cannot read the embedded asset: {e}", embedded.display()))?;
    let name = embedded.file_name().map_or_else(|| "asset".into(), |n| n.to_string_lossy().into_owned());
    let (stem, ext) = match name.rsplit_once('.') {
        Some((s, e)) => (s.to_owned(), format!(".{e}")),
        None => (name.clone(), String::new()),
    };
    let mut n = 1;
    loop {
        let candidate = if n == 1 { name.clone() } else { format!("{stem}-{n}{ext}") };
        let target = dir.join(&candidate);
        match std::fs::read(&target) {
            Ok(existing) if existing == *bytes => return Ok(candidate),
            Ok(_) => n += 1,
            Err(_) => {
                shafts_scene::file::atomic_write(&target, |f| std::io::Write::write_all(f, &bytes))
                    .map_err(|e| e.to_string())?;
                return Ok(candidate);
            }
        }
    }
}

/// Writes a rendered image: PNG for display images, OpenEXR (32-bit float) for linear ones; atomically.
pub fn write_image(image: &RenderedImage, path: &Path) -> Result<(), String> {
    let written = match image {
        RenderedImage::Display { width, height, rgba } => {
            shafts_scene::image_file::write_png(path, *width, *height, rgba.as_chunks::<4>().0)
        }
        RenderedImage::Linear { width, height, rgb } => shafts_scene::image_file::write_exr(path, *width, *height, rgb),
    };
    written.map_err(|e| e.to_string())
}

/// How much an image varies: the standard deviation of its luminance, 0..255, over `region` (pixels) or all of it.
pub fn luminance_spread(rgba: &[u8], width: usize, region: Option<[usize; 4]>) -> f64 {
    let height = rgba.len() / 4 / width.max(1);
    let [x0, y0, x1, y1] = region.unwrap_or([0, 0, width, height]);
    let (mut sum, mut sum2, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for y in y0..y1.min(height) {
        for x in x0..x1.min(width) {
            let p = &rgba[(y * width + x) * 4..][..3];
            let l = 0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2]);
            sum += l;
            sum2 += l * l;
            n += 1.0;
        }
    }
    if n == 0.0 { 0.0 } else { (sum2 / n - (sum / n).powi(2)).max(0.0).sqrt() }
}

/// Writes the window's screenshot as PNG, after checking it is not blank and that the viewport region (`viewport`,
/// in pixels: x0, y0, x1, y1) shows an image rather than a flat fill. Returns a description.
pub fn write_screenshot(image: &egui::ColorImage, path: &Path, viewport: Option<[usize; 4]>) -> Result<String, String> {
    let [width, height] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_srgba_unmultiplied()).collect();
    let whole = luminance_spread(&rgba, width, None);
    if whole < 1.0 {
        return Err(format!("the {width}×{height} screenshot is blank (luminance spread {whole:.2})"));
    }
    let view = viewport.map(|r| luminance_spread(&rgba, width, Some(r)));
    if let Some(v) = view
        && v < 1.0
    {
        return Err(format!("the viewport in the screenshot is a flat fill (luminance spread {v:.2})"));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    shafts_scene::image_file::write_png(path, width as u32, height as u32, rgba.as_chunks::<4>().0)
        .map_err(|e| e.to_string())?;
    Ok(format!(
        "{}: {width}×{height}, luminance spread {whole:.1} (viewport {})",
        path.display(),
        view.map_or_else(|| "n/a".into(), |v| format!("{v:.1}"))
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_tells_flat_from_varied() {
        let flat = vec![40u8; 4 * 16];
        assert!(luminance_spread(&flat, 4, None) < 1e-3);
        let mut varied = flat.clone();
        varied[0..3].copy_from_slice(&[255, 255, 255]);
        assert!(luminance_spread(&varied, 4, None) > 10.0);
        assert!(luminance_spread(&varied, 4, Some([1, 1, 4, 4])) < 1e-3);
    }

    #[test]
    fn blank_screenshots_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.png");
        let blank = egui::ColorImage::new([8, 8], vec![egui::Color32::BLACK; 64]);
        assert!(write_screenshot(&blank, &path, None).is_err());
        assert!(!path.exists());
        let mut pixels = vec![egui::Color32::BLACK; 64];
        pixels[9] = egui::Color32::WHITE;
        let varied = egui::ColorImage::new([8, 8], pixels);
        assert!(write_screenshot(&varied, &path, Some([0, 0, 8, 8])).is_ok());
        assert!(image::open(&path).is_ok());
    }
}
