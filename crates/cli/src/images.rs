//! Writing images: linear radiance to OpenEXR, display images to PNG, and the renderer's tone curve for images
//! that do not come from the GPU's display target; reading linear OpenEXR back.

use anyhow::{Context, Result, bail};
use shafts_model::display::{aces, srgb_encode};
use std::path::Path;

/// What an output path asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit sRGB PNG: a display image.
    Png,
    /// 32-bit float OpenEXR: linear, scene-referred radiance.
    Exr,
}

impl ImageFormat {
    /// The format of `path` from its extension (`.png` or `.exr`, any case).
    ///
    /// # Errors
    ///
    /// Any other extension.
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Self::Png),
            Some("exr") => Ok(Self::Exr),
            _ => bail!("{}: the output must end in .png or .exr", path.display()),
        }
    }
}

/// A linear, scene-referred colour to an 8-bit display colour the way the renderer's display image is made without
/// bloom: multiplied by `exposure` (the scene's 2^exposure_ev), negative values clamped to 0, the ACES fit, sRGB.
/// Non-finite values come out magenta, so that they are seen.
pub fn display_pixel(linear: [f32; 3], exposure: f32) -> [u8; 4] {
    if !linear.iter().all(|c| c.is_finite()) {
        return [255, 0, 255, 255];
    }
    let q = |c: f32| (srgb_encode(aces((c * exposure).max(0.0))) * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
    [q(linear[0]), q(linear[1]), q(linear[2]), 255]
}

/// Writes RGBA8 pixels, row by row from the top, as a PNG ([`shafts_scene::image_file::write_png`]: atomically),
/// creating its folder.
///
/// # Errors
///
/// A size that does not match, or an I/O or encoding error.
pub fn write_png(path: &Path, width: u32, height: u32, pixels: &[[u8; 4]]) -> Result<()> {
    create_parent(path)?;
    Ok(shafts_scene::image_file::write_png(path, width, height, pixels)?)
}

/// Writes linear RGB radiance, row by row from the top, as a 32-bit float OpenEXR
/// ([`shafts_scene::image_file::write_exr`]: atomically), creating its folder.
///
/// # Errors
///
/// A size that does not match, or an I/O or encoding error.
pub fn write_exr(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]]) -> Result<()> {
    create_parent(path)?;
    Ok(shafts_scene::image_file::write_exr(path, width, height, pixels)?)
}

/// Writes linear radiance to `path`: as an EXR, or as a PNG through [`display_pixel`] with `exposure`.
///
/// # Errors
///
/// As [`write_png`] and [`write_exr`], and an extension other than `.png` or `.exr`.
pub fn write_linear(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]], exposure: f32) -> Result<()> {
    match ImageFormat::of(path)? {
        ImageFormat::Exr => write_exr(path, width, height, pixels),
        ImageFormat::Png => {
            let display: Vec<[u8; 4]> = pixels.iter().map(|p| display_pixel(*p, exposure)).collect();
            write_png(path, width, height, &display)
        }
    }
}

/// Creates the directory `path` will be written in.
pub(crate) fn create_parent(path: &Path) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    }
    Ok(())
}

/// Reads an OpenEXR file as linear RGB: width, height and pixels row by row from the top.
///
/// # Errors
///
/// A file that cannot be read or is not an image.
pub fn read_exr(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>)> {
    let image = image::open(path).with_context(|| format!("{}: not a readable image", path.display()))?.to_rgb32f();
    Ok((image.width(), image.height(), image.pixels().map(|p| p.0).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_curve_is_monotonic_and_saturates() {
        assert_eq!(display_pixel([0.0; 3], 1.0), [0, 0, 0, 255]);
        assert_eq!(display_pixel([1e6; 3], 1.0), [255, 255, 255, 255]);
        let mut last = 0;
        for i in 0..200 {
            let v = display_pixel([i as f32 * 0.02, 0.0, 0.0], 1.0)[0];
            assert!(v >= last);
            last = v;
        }
        assert_eq!(display_pixel([f32::NAN, 0.0, 0.0], 1.0), [255, 0, 255, 255]);
        // sRGB of 0.5 linear is 0.7354; ACES(x) = 0.5 at x = 0.35633.
        assert!((srgb_encode(0.5f32) - 0.735_357).abs() < 1e-5);
        assert!((aces(0.356_33f32) - 0.5).abs() < 1e-4);
    }

    #[test]
    fn formats_come_from_the_extension() {
        assert_eq!(ImageFormat::of(Path::new("a/b.PNG")).unwrap(), ImageFormat::Png);
        assert_eq!(ImageFormat::of(Path::new("b.exr")).unwrap(), ImageFormat::Exr);
        assert!(ImageFormat::of(Path::new("b.jpg")).is_err());
        assert!(ImageFormat::of(Path::new("b")).is_err());
    }
}
