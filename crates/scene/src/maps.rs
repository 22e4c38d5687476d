//! Illumination maps: image import and export, procedural presets, and a measure of high-frequency content.
//!
//! # Colour
//!
//! Maps are linear-RGB f32 ([`IlluminationMap`]). Integer images (8- or 16-bit PNG, JPEG) are taken to be sRGB
//! encoded, as PNG and JPEG files are unless tagged otherwise, and decoded with the sRGB transfer function; float
//! images (OpenEXR, Radiance HDR) are linear and read as they are. Alpha is ignored (with a warning when it is not
//! opaque). Negative texels, which filtered EXR files can hold, clamp to 0; NaN or infinite texels are an error.
//!
//! Writing: PNG is 8-bit, sRGB-encoded, values clipped to [0, 1] (greyscale when the map is monochrome); EXR is
//! 32-bit float linear RGB, lossless.
//!
//! # Aliasing
//!
//! The sampling planes see a map only where they cut the beam, so fine detail in the map aliases between planes (the
//! paper's Figure 4: smooth maps work, high-frequency maps do not). [`high_frequency_fraction`] measures how much of
//! a map's contrast lies above [`ALIAS_CUTOFF_CYCLES`]; the loader warns above [`DEFAULT_ALIAS_THRESHOLD`].

use crate::error::{AssetKind, Location, SceneError, Warning, WarningKind};
use crate::schema::MapPreset;
use glam::Vec2;
use image::{DynamicImage, ImageFormat};
use shafts_model::IlluminationMap;
use std::io::Cursor;
use std::path::Path;

/// The spatial frequency, in cycles across the map, above which [`high_frequency_fraction`] counts contrast as
/// high-frequency. A pattern of 8 cycles across the cone already puts only a few planes in each bright streak at the
/// paper's settings (n = 40 planes over a beam a few metres deep).
pub const ALIAS_CUTOFF_CYCLES: f64 = 8.0;

/// The high-frequency fraction above which the loader warns that a map will alias. It lies between the paper's
/// "reasonable" map (a window gobo, about 0.3) and its "bad" one (a fine checkerboard, above 0.9).
pub const DEFAULT_ALIAS_THRESHOLD: f32 = 0.5;

/// The resolution the frequency measure works at: maps are box-filtered down to at most this many texels a side.
const ANALYSIS_SIZE: u32 = 128;

/// sRGB-encoded value in [0, 1] to linear ([`shafts_model::display::srgb_decode`]).
pub fn srgb_to_linear(v: f32) -> f32 {
    shafts_model::display::srgb_decode(v)
}

/// Linear value to sRGB-encoded, clamped to [0, 1] ([`shafts_model::display::srgb_encode`]).
pub fn linear_to_srgb(v: f32) -> f32 {
    shafts_model::display::srgb_encode(v)
}

/// Decodes an image file's bytes into a linear map. `path` names the file in errors; `max_size` is the largest
/// width and height accepted (larger images fail with [`SceneError::ImageSize`] before they are decoded).
pub fn decode_map(bytes: &[u8], path: &Path, max_size: u32) -> Result<(IlluminationMap, Vec<Warning>), SceneError> {
    let (image, warnings) = decode_image(bytes, path, max_size, "illumination map")?;
    let map = linear_map_from_image(&image).map_err(|message| bad_image(path, message))?;
    Ok((map, warnings))
}

/// Reads an image file into a linear map: [`decode_map`] on the file's bytes.
pub fn read_map(path: &Path, max_size: u32) -> Result<(IlluminationMap, Vec<Warning>), SceneError> {
    let bytes = std::fs::read(path).map_err(|e| SceneError::read(path, e))?;
    decode_map(&bytes, path, max_size)
}

pub(crate) fn bad_image(path: &Path, message: impl Into<String>) -> SceneError {
    SceneError::asset(AssetKind::Image, Location::file(path), message)
}

/// Decodes PNG, JPEG, EXR or HDR bytes, checking the size before decoding.
pub(crate) fn decode_image(
    bytes: &[u8],
    path: &Path,
    max_size: u32,
    what: &'static str,
) -> Result<(DynamicImage, Vec<Warning>), SceneError> {
    let reader = || -> Result<image::ImageReader<Cursor<&[u8]>>, SceneError> {
        let mut r = image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| bad_image(path, e.to_string()))?;
        if r.format().is_none() {
            let by_extension = path.extension().and_then(ImageFormat::from_extension);
            match by_extension {
                Some(f) => r.set_format(f),
                None => return Err(bad_image(path, "not a PNG, JPEG, EXR or HDR image")),
            }
        }
        Ok(r)
    };
    // PNG decoders reject a zero width or height as a format error; say what it is.
    let (width, height) = match png_header_size(bytes) {
        Some((w, h)) if w == 0 || h == 0 => (w, h),
        _ => reader()?.into_dimensions().map_err(|e| image_error(path, e, what, max_size))?,
    };
    if width == 0 || height == 0 || width > max_size || height > max_size {
        return Err(SceneError::ImageSize {
            path: path.to_path_buf(),
            referenced_from: None,
            what,
            width,
            height,
            limit: max_size,
        });
    }
    let mut r = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(max_size);
    limits.max_image_height = Some(max_size);
    // Room for the decoded image at 16 bytes a texel, plus the decoder's own buffers.
    limits.max_alloc = Some(u64::from(width) * u64::from(height) * 32 + (64 << 20));
    r.limits(limits);
    let image = r.decode().map_err(|e| image_error(path, e, what, max_size))?;
    let mut warnings = Vec::new();
    if image.color().has_alpha() && !alpha_is_opaque(&image) {
        warnings.push(Warning { location: Location::file(path), kind: WarningKind::AlphaIgnored });
    }
    Ok((image, warnings))
}

/// The width and height in a PNG's IHDR chunk, if `bytes` starts like a PNG.
fn png_header_size(bytes: &[u8]) -> Option<(u32, u32)> {
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") || bytes.get(12..16)? != b"IHDR" {
        return None;
    }
    let word = |at: usize| Some(u32::from_be_bytes(bytes.get(at..at + 4)?.try_into().ok()?));
    Some((word(16)?, word(20)?))
}

fn image_error(path: &Path, e: image::ImageError, what: &'static str, max_size: u32) -> SceneError {
    match e {
        image::ImageError::Limits(_) => SceneError::ImageSize {
            path: path.to_path_buf(),
            referenced_from: None,
            what,
            width: max_size.saturating_add(1),
            height: max_size.saturating_add(1),
            limit: max_size,
        },
        image::ImageError::Parameter(p) if p.to_string().contains("dimension") => {
            bad_image(path, format!("invalid (zero or inconsistent) image dimensions: {p}"))
        }
        other => bad_image(path, other.to_string()),
    }
}

fn alpha_is_opaque(image: &DynamicImage) -> bool {
    match image {
        DynamicImage::ImageLumaA8(i) => i.pixels().all(|p| p.0[1] == u8::MAX),
        DynamicImage::ImageRgba8(i) => i.pixels().all(|p| p.0[3] == u8::MAX),
        DynamicImage::ImageLumaA16(i) => i.pixels().all(|p| p.0[1] == u16::MAX),
        DynamicImage::ImageRgba16(i) => i.pixels().all(|p| p.0[3] == u16::MAX),
        DynamicImage::ImageRgba32F(i) => i.pixels().all(|p| p.0[3] >= 1.0),
        _ => true,
    }
}

/// Converts a decoded image to a linear map: sRGB decoding for integer formats, as-is for float formats.
fn linear_map_from_image(image: &DynamicImage) -> Result<IlluminationMap, String> {
    let (width, height) = (image.width(), image.height());
    let texels: Vec<[f32; 3]> = match image {
        DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_) => {
            let rgb = image.to_rgb32f();
            let mut out = Vec::with_capacity(rgb.len() / 3);
            for p in rgb.pixels() {
                if p.0.iter().any(|v| !v.is_finite()) {
                    return Err(format!("texel value {:?} is not finite", p.0));
                }
                out.push(p.0.map(|v| v.max(0.0)));
            }
            out
        }
        DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_)
        | DynamicImage::ImageRgb8(_)
        | DynamicImage::ImageRgba8(_) => {
            let lut: Vec<f32> = (0..=255u8).map(|v| srgb_to_linear(f32::from(v) / 255.0)).collect();
            image.to_rgb8().pixels().map(|p| p.0.map(|v| lut[usize::from(v)])).collect()
        }
        _ => image.to_rgb16().pixels().map(|p| p.0.map(|v| srgb_to_linear(f32::from(v) / 65535.0))).collect(),
    };
    IlluminationMap::new(width, height, texels).map_err(|e| e.to_string())
}

/// The map as an 8-bit sRGB PNG (greyscale when monochrome); values above 1 are clipped.
pub fn encode_png(map: &IlluminationMap) -> Result<Vec<u8>, image::ImageError> {
    let to_u8 = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
    if map.is_monochrome() {
        let data: Vec<u8> = map.texels().iter().map(|t| to_u8(t[0])).collect();
        crate::image_file::encode_png(&data, map.width(), map.height(), image::ExtendedColorType::L8)
    } else {
        let data: Vec<u8> = map.texels().iter().flat_map(|t| t.map(to_u8)).collect();
        crate::image_file::encode_png(&data, map.width(), map.height(), image::ExtendedColorType::Rgb8)
    }
}

/// The map as a linear 32-bit float RGB OpenEXR file.
pub fn encode_exr(map: &IlluminationMap) -> Result<Vec<u8>, image::ImageError> {
    crate::image_file::encode_exr(map.texels(), map.width(), map.height())
}

/// Writes a map atomically as PNG or EXR, chosen by the extension (`.png`, `.exr`).
pub fn write_map(map: &IlluminationMap, path: &Path) -> Result<(), SceneError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let encoded = match ext.as_deref() {
        Some("png") => encode_png(map),
        Some("exr") => encode_exr(map),
        _ => {
            return Err(SceneError::Encode {
                path: path.to_path_buf(),
                message: "illumination maps are written as .png (sRGB, 8-bit) or .exr (linear float)".into(),
            });
        }
    }
    .map_err(|e| SceneError::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    crate::file::atomic_write(path, |f| std::io::Write::write_all(f, &encoded))
}

/// A procedural map, `resolution` × `resolution` texels (at least 1), in the spot's projective square: the outer
/// cone is the inscribed circle, ρ = 2|uv − ½| is 1 on it. Edges are anti-aliased by 4×4 supersampling.
pub fn preset(preset: &MapPreset, resolution: u32) -> IlluminationMap {
    let n = resolution.max(1);
    match *preset {
        MapPreset::Uniform => IlluminationMap::from_fn(n, n, |_| [1.0; 3]),
        MapPreset::SmoothRadial => IlluminationMap::from_fn(n, n, |uv| {
            let rho2 = (2.0 * uv - Vec2::ONE).length_squared();
            let v = if rho2 < 1.0 { (1.0 - rho2).powi(2) } else { 0.0 };
            [v; 3]
        }),
        MapPreset::Window { panes_x, panes_y, bar_width, softness } => {
            let (px, py) = (panes_x.max(1) as f32, panes_y.max(1) as f32);
            let half = 0.5 * bar_width.clamp(0.0, 0.5);
            let soft = softness.max(0.0);
            // Distance to the nearest bar centre line (frame included), in map widths.
            let bar = move |x: f32, panes: f32| {
                let cell = x * panes;
                let d = (cell - cell.round()).abs() / panes;
                if soft > 0.0 { 1.0 - smoothstep(half - 0.5 * soft, half + 0.5 * soft, d) } else { f32::from(d < half) }
            };
            supersampled(n, move |uv| 1.0 - bar(uv.x, px).max(bar(uv.y, py)))
        }
        MapPreset::HighFrequency { cells } => {
            let c = cells.max(1) as f32;
            supersampled(n, move |uv| {
                let (i, j) = ((uv.x * c).floor() as i64, (uv.y * c).floor() as i64);
                f32::from((i + j).rem_euclid(2) == 0)
            })
        }
    }
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// An `n` × `n` monochrome map whose texels average `f` over a 4×4 grid of points inside each texel.
fn supersampled(n: u32, f: impl Fn(Vec2) -> f32) -> IlluminationMap {
    const S: u32 = 4;
    let texel = 1.0 / n as f32;
    IlluminationMap::from_fn(n, n, |centre| {
        let corner = centre - Vec2::splat(0.5 * texel);
        let mut sum = 0.0;
        for sy in 0..S {
            for sx in 0..S {
                let offset = Vec2::new(sx as f32 + 0.5, sy as f32 + 0.5) * (texel / S as f32);
                sum += f(corner + offset);
            }
        }
        [sum / (S * S) as f32; 3]
    })
}

/// The fraction of a map's contrast energy (its variance) at spatial frequencies above [`ALIAS_CUTOFF_CYCLES`]
/// cycles across the map, in [0, 1]: 0 for a constant or smooth map, near 1 for fine patterns.
///
/// The map's luminance is box-filtered down to at most 128 × 128 texels and transformed with an orthonormal 2-D
/// DCT-II (whose even extension avoids the false edges a DFT's wrap-around would add); the energy of coefficients
/// whose frequency √(f_x² + f_y²) exceeds the cutoff, over the energy of all but the constant term, is the result.
/// Contrast finer than 64 cycles across is averaged away first and so counts as neither.
pub fn high_frequency_fraction(map: &IlluminationMap) -> f32 {
    high_frequency_fraction_above(map, ALIAS_CUTOFF_CYCLES)
}

/// [`high_frequency_fraction`] with another cutoff, in cycles across the map.
pub fn high_frequency_fraction_above(map: &IlluminationMap, cutoff_cycles: f64) -> f32 {
    let (w, h) = (map.width(), map.height());
    let (nx, ny) = (w.min(ANALYSIS_SIZE) as usize, h.min(ANALYSIS_SIZE) as usize);
    // Box-filter the luminance to nx × ny.
    let lum = |t: &[f32; 3]| 0.2126 * f64::from(t[0]) + 0.7152 * f64::from(t[1]) + 0.0722 * f64::from(t[2]);
    let texels = map.texels();
    let mut small = vec![0.0f64; nx * ny];
    for j in 0..ny {
        let (y0, y1) = span(j, ny, h as usize);
        for i in 0..nx {
            let (x0, x1) = span(i, nx, w as usize);
            let mut sum = 0.0;
            for y in y0..y1 {
                for t in &texels[y * w as usize + x0..y * w as usize + x1] {
                    sum += lum(t);
                }
            }
            small[j * nx + i] = sum / ((x1 - x0) * (y1 - y0)) as f64;
        }
    }
    let coeffs = dct2(&small, nx, ny);
    let (mut total, mut high) = (0.0, 0.0);
    for ky in 0..ny {
        for kx in 0..nx {
            if kx == 0 && ky == 0 {
                continue;
            }
            let e = coeffs[ky * nx + kx].powi(2);
            total += e;
            // DCT-II index k is k/2 cycles across the map.
            let f = (0.25 * (kx * kx + ky * ky) as f64).sqrt();
            if f > cutoff_cycles {
                high += e;
            }
        }
    }
    let mean2 = coeffs[0].powi(2).max(f64::MIN_POSITIVE);
    // A map whose variation is negligible next to its mean is smooth, whatever its rounding noise.
    if total <= 1e-12 * mean2 { 0.0 } else { (high / total) as f32 }
}

/// The input range that output texel `i` of `n` averages, out of `len` texels.
fn span(i: usize, n: usize, len: usize) -> (usize, usize) {
    let start = i * len / n;
    let end = ((i + 1) * len / n).max(start + 1).min(len);
    (start, end)
}

/// Separable orthonormal DCT-II of an `nx` × `ny` row-major image.
fn dct2(data: &[f64], nx: usize, ny: usize) -> Vec<f64> {
    let basis = |n: usize| -> Vec<f64> {
        let mut b = vec![0.0; n * n];
        for k in 0..n {
            let scale = if k == 0 { (1.0 / n as f64).sqrt() } else { (2.0 / n as f64).sqrt() };
            for i in 0..n {
                b[k * n + i] = scale * (std::f64::consts::PI / n as f64 * (i as f64 + 0.5) * k as f64).cos();
            }
        }
        b
    };
    let (bx, by) = (basis(nx), basis(ny));
    let mut rows = vec![0.0; nx * ny];
    for j in 0..ny {
        let row = &data[j * nx..(j + 1) * nx];
        for k in 0..nx {
            rows[j * nx + k] = row.iter().zip(&bx[k * nx..(k + 1) * nx]).map(|(a, b)| a * b).sum();
        }
    }
    let mut out = vec![0.0; nx * ny];
    for k in 0..ny {
        for i in 0..nx {
            out[k * nx + i] = (0..ny).map(|j| rows[j * nx + i] * by[k * ny + j]).sum();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window() -> MapPreset {
        MapPreset::Window { panes_x: 3, panes_y: 3, bar_width: 0.06, softness: 0.01 }
    }

    #[test]
    fn srgb_round_trips() {
        for i in 0..=255u8 {
            let v = f32::from(i) / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(v)) - v).abs() < 1e-5);
        }
        assert_eq!(srgb_to_linear(1.0), 1.0);
        assert!((srgb_to_linear(0.5) - 0.214).abs() < 1e-3);
        assert_eq!(linear_to_srgb(2.0), 1.0);
    }

    #[test]
    fn presets_have_their_shape() {
        let uniform = preset(&MapPreset::Uniform, 8);
        assert!(uniform.is_constant() && uniform.max_value() == 1.0);

        let radial = preset(&MapPreset::SmoothRadial, 64);
        let centre = radial.sample(Vec2::splat(0.5)).x;
        assert!(centre > 0.99, "{centre}");
        assert!(radial.sample(Vec2::new(0.5, 0.75)).x < centre);
        // Zero outside the cone's inscribed circle, and symmetric.
        assert_eq!(radial.sample(Vec2::new(0.02, 0.02)).x, 0.0);
        let (a, b) = (radial.sample(Vec2::new(0.3, 0.5)).x, radial.sample(Vec2::new(0.5, 0.3)).x);
        assert!((a - b).abs() < 1e-6);

        let win = preset(&window(), 300);
        // Mid-pane bright, on a bar dark, on the frame dark.
        assert!(win.sample(Vec2::new(1.0 / 6.0, 0.5)).x > 0.99);
        assert!(win.sample(Vec2::new(1.0 / 3.0, 0.5)).x < 0.01);
        assert!(win.sample(Vec2::new(0.5, 0.001)).x < 0.01);

        let checker = preset(&MapPreset::HighFrequency { cells: 8 }, 64);
        let texel = |x: i64, y: i64| checker.texel(x, y)[0];
        assert_eq!(texel(0, 0), 1.0);
        assert_eq!(texel(8, 0), 0.0);
        assert_eq!(texel(8, 8), 1.0);
        let mean = checker.texels().iter().map(|t| t[0]).sum::<f32>() / checker.texels().len() as f32;
        assert!((mean - 0.5).abs() < 1e-6);
    }

    #[test]
    fn frequency_measure_orders_the_figure_4_maps() {
        let smooth = high_frequency_fraction(&preset(&MapPreset::SmoothRadial, 256));
        let medium = high_frequency_fraction(&preset(&window(), 256));
        let high = high_frequency_fraction(&preset(&MapPreset::HighFrequency { cells: 32 }, 256));
        assert_eq!(high_frequency_fraction(&preset(&MapPreset::Uniform, 256)), 0.0);
        assert!(smooth < 0.01, "smooth {smooth}");
        assert!(medium > 0.05 && medium < DEFAULT_ALIAS_THRESHOLD, "medium {medium}");
        assert!(high > 0.9, "high {high}");
    }

    #[test]
    fn frequency_measure_finds_a_pure_grating_on_the_right_side_of_the_cutoff() {
        // A cosine of f cycles across: all its energy is at f.
        let grating =
            |f: f32| IlluminationMap::from_fn(128, 128, move |uv| [1.0 + (std::f32::consts::TAU * f * uv.x).cos(); 3]);
        assert!(high_frequency_fraction(&grating(4.0)) < 0.05);
        assert!(high_frequency_fraction(&grating(16.0)) > 0.95);
        // A linear ramp is smooth even though its ends differ (no wrap-around edge).
        let ramp = IlluminationMap::from_fn(200, 100, |uv| [uv.x; 3]);
        assert!(high_frequency_fraction(&ramp) < 0.01);
    }

    #[test]
    fn png_and_exr_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let map = IlluminationMap::from_fn(17, 9, |uv| [uv.x, uv.y, 0.25 * (uv.x + uv.y)]);
        let png = dir.path().join("m.png");
        write_map(&map, &png).unwrap();
        let (back, warnings) = read_map(&png, 64).unwrap();
        assert!(warnings.is_empty());
        assert_eq!((back.width(), back.height()), (17, 9));
        for (a, b) in map.texels().iter().zip(back.texels()) {
            for c in 0..3 {
                // 8-bit sRGB quantisation: at most half a step, in encoded space.
                assert!((linear_to_srgb(a[c]) - linear_to_srgb(b[c])).abs() <= 0.5 / 255.0 + 1e-6);
            }
        }
        let hdr = IlluminationMap::from_fn(5, 4, |uv| [40.0 * uv.x, 0.001, uv.y]);
        let exr = dir.path().join("m.exr");
        write_map(&hdr, &exr).unwrap();
        let (back, _) = read_map(&exr, 64).unwrap();
        assert_eq!(back.texels(), hdr.texels());
        assert!(matches!(write_map(&hdr, &dir.path().join("m.bmp")), Err(SceneError::Encode { .. })));
    }

    #[test]
    fn eight_bit_maps_are_srgb_decoded() {
        let png = crate::image_file::encode_png(&[0, 128, 255, 188], 2, 2, image::ExtendedColorType::L8).unwrap();
        let (map, _) = decode_map(&png, Path::new("grey.png"), 16).unwrap();
        assert_eq!(map.texel(0, 0)[0], 0.0);
        assert!((map.texel(1, 0)[0] - 0.2158).abs() < 1e-3);
        assert_eq!(map.texel(0, 1)[0], 1.0);
        assert!((map.texel(1, 1)[0] - 0.5).abs() < 0.01);
        assert!(map.is_monochrome());
    }

    #[test]
    fn size_limits_and_corrupt_files_are_errors() {
        let big = encode_png(&IlluminationMap::from_fn(40, 20, |_| [0.5; 3])).unwrap();
        match decode_map(&big, Path::new("big.png"), 32) {
            Err(SceneError::ImageSize { width: 40, height: 20, limit: 32, .. }) => {}
            other => panic!("{other:?}"),
        }
        let e = decode_map(&big[..big.len() / 2], Path::new("cut.png"), 64).unwrap_err();
        assert!(matches!(e, SceneError::Asset { kind: AssetKind::Image, .. }), "{e:?}");
        assert!(e.to_string().contains("cut.png"));
        let e = decode_map(b"definitely not an image", Path::new("x.dat"), 64).unwrap_err();
        assert!(e.to_string().contains("not a PNG, JPEG, EXR or HDR image"), "{e}");
    }

    #[test]
    fn alpha_is_reported() {
        let png = crate::image_file::encode_png(&[255, 255, 255, 10], 1, 1, image::ExtendedColorType::Rgba8).unwrap();
        let (_, warnings) = decode_map(&png, Path::new("a.png"), 4).unwrap();
        assert_eq!(warnings.len(), 1);
        assert_eq!(warnings[0].kind, WarningKind::AlphaIgnored);
    }
}
