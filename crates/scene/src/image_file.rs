//! Image files out: PNG (8-bit) and OpenEXR (32-bit float RGB), encoded in memory and written atomically. The
//! workspace's one image writer: illumination maps, the command line's renders and references, and the editor's
//! saved images all go through it.

use crate::error::SceneError;
use image::{ExtendedColorType, ImageEncoder};
use std::path::Path;

/// Encodes 8-bit pixels (`color` says how many channels: `L8`, `Rgb8`, `Rgba8`), row by row from the top, as PNG.
///
/// # Errors
///
/// The encoder's, among them a `data` length that does not match the size.
pub fn encode_png(
    data: &[u8],
    width: u32,
    height: u32,
    color: ExtendedColorType,
) -> Result<Vec<u8>, image::ImageError> {
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(data, width, height, color)?;
    Ok(out)
}

/// Encodes linear RGB, row by row from the top, as a lossless 32-bit float OpenEXR.
///
/// # Errors
///
/// The encoder's, among them a pixel count that does not match the size.
pub fn encode_exr(rgb: &[[f32; 3]], width: u32, height: u32) -> Result<Vec<u8>, image::ImageError> {
    let mut out = std::io::Cursor::new(Vec::new());
    let data: Vec<u8> = rgb.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    image::codecs::openexr::OpenExrEncoder::new(&mut out).write_image(
        &data,
        width,
        height,
        ExtendedColorType::Rgb32F,
    )?;
    Ok(out.into_inner())
}

/// Writes RGBA8 pixels, row by row from the top, to `path` as a PNG, atomically.
///
/// # Errors
///
/// [`SceneError::Encode`] for pixels that do not fill `width`×`height`; [`SceneError::Write`] when the file cannot
/// be written (the previous file, if any, is intact).
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[[u8; 4]]) -> Result<(), SceneError> {
    check_size(path, rgba.len(), width, height)?;
    let encoded = encode_png(rgba.as_flattened(), width, height, ExtendedColorType::Rgba8)
        .map_err(|e| SceneError::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    crate::file::atomic_write(path, |f| std::io::Write::write_all(f, &encoded))
}

/// Writes linear RGB, row by row from the top, to `path` as a 32-bit float OpenEXR, atomically.
///
/// # Errors
///
/// As [`write_png`].
pub fn write_exr(path: &Path, width: u32, height: u32, rgb: &[[f32; 3]]) -> Result<(), SceneError> {
    check_size(path, rgb.len(), width, height)?;
    let encoded = encode_exr(rgb, width, height)
        .map_err(|e| SceneError::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    crate::file::atomic_write(path, |f| std::io::Write::write_all(f, &encoded))
}

fn check_size(path: &Path, pixels: usize, width: u32, height: u32) -> Result<(), SceneError> {
    if pixels as u64 == u64::from(width) * u64::from(height) && pixels > 0 {
        return Ok(());
    }
    Err(SceneError::Encode {
        path: path.to_path_buf(),
        message: format!("{pixels} pixels for a {width}×{height} image"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_round_trip_and_wrong_sizes_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let rgba = [[10u8, 20, 30, 255], [40, 50, 60, 128]];
        let png = dir.path().join("a.png");
        write_png(&png, 2, 1, &rgba).unwrap();
        let back = image::open(&png).unwrap().to_rgba8();
        assert_eq!(back.as_raw().as_slice(), rgba.as_flattened());
        let rgb = [[0.25f32, 1.5, 1e-3], [4.0, 0.0, 0.5]];
        let exr = dir.path().join("a.exr");
        write_exr(&exr, 1, 2, &rgb).unwrap();
        let back = image::open(&exr).unwrap().to_rgb32f();
        assert_eq!(back.as_raw().as_slice(), rgb.as_flattened());
        let err = write_png(&dir.path().join("b.png"), 3, 1, &rgba).unwrap_err();
        assert!(
            matches!(err, SceneError::Encode { .. }) && err.to_string().contains("2 pixels for a 3×1 image"),
            "{err}"
        );
        assert!(!dir.path().join("b.png").exists(), "nothing is written");
    }
}
