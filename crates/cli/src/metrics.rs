//! Error of a rendered image against the reference.
//!
//! Over every pixel and linear-RGB channel whose reference value is finite:
//!
//! - **relative RMSE** = √(Σ (x − r)²) / √(Σ r²): the RMS error as a fraction of the reference's RMS value;
//! - **maximum error** = max |x − r| / max r: the worst pixel, as a fraction of the reference's peak;
//! - **PSNR** = 20 log₁₀(max r / RMSE) dB, the peak being the reference's.
//!
//! A non-finite value in the tested image makes every figure infinite (PSNR −∞): such an image is wrong, not
//! slightly wrong.

use glam::DVec3;
use serde::Serialize;

/// Error figures of one image against its reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorMetrics {
    /// √(Σ (x − r)²) / √(Σ r²).
    pub rel_rmse: f64,
    /// max |x − r| / max r.
    pub max_error: f64,
    /// 20 log₁₀(max r / RMSE), dB.
    pub psnr_db: f64,
    /// Pixels compared.
    pub compared: usize,
    /// Pixels left out because the reference is not finite there (a ray through an ideal point light).
    pub skipped: usize,
    /// Non-finite values in the tested image.
    pub non_finite: usize,
}

/// Compares `test` (RGBA or RGB, only RGB used) with `reference`, pixel by pixel.
///
/// # Panics
///
/// If the two have different lengths.
pub fn compare<const N: usize>(test: &[[f32; N]], reference: &[DVec3]) -> ErrorMetrics {
    compare_excluding(test, reference, &[])
}

/// [`compare`], leaving out the pixels where `exclude` is true (`exclude` may be shorter than the images, or
/// empty); they count as skipped.
///
/// # Panics
///
/// If `test` and `reference` have different lengths.
pub fn compare_excluding<const N: usize>(test: &[[f32; N]], reference: &[DVec3], exclude: &[bool]) -> ErrorMetrics {
    assert_eq!(test.len(), reference.len(), "images of different sizes");
    let (mut err2, mut ref2, mut peak, mut worst) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut compared, mut skipped, mut non_finite, mut values) = (0, 0, 0, 0usize);
    for (i, (x, r)) in test.iter().zip(reference).enumerate() {
        if !r.is_finite() || exclude.get(i).copied().unwrap_or(false) {
            skipped += 1;
            continue;
        }
        compared += 1;
        for c in 0..3.min(N) {
            let v = f64::from(x[c]);
            if !v.is_finite() {
                non_finite += 1;
                continue;
            }
            let d = v - r[c];
            err2 += d * d;
            ref2 += r[c] * r[c];
            peak = peak.max(r[c].abs());
            worst = worst.max(d.abs());
            values += 1;
        }
    }
    if non_finite > 0 {
        return ErrorMetrics {
            rel_rmse: f64::INFINITY,
            max_error: f64::INFINITY,
            psnr_db: f64::NEG_INFINITY,
            compared,
            skipped,
            non_finite,
        };
    }
    let ratio = |a: f64, b: f64| {
        if a == 0.0 {
            0.0
        } else if b == 0.0 {
            f64::INFINITY
        } else {
            a / b
        }
    };
    let rmse = (err2 / values.max(1) as f64).sqrt();
    ErrorMetrics {
        rel_rmse: ratio(err2.sqrt(), ref2.sqrt()),
        max_error: ratio(worst, peak),
        psnr_db: if rmse == 0.0 {
            f64::INFINITY
        } else if peak == 0.0 {
            f64::NEG_INFINITY
        } else {
            20.0 * (peak / rmse).log10()
        },
        compared,
        skipped,
        non_finite,
    }
}

/// Where `test` differs from `reference`, as display pixels: per pixel the mean over the RGB channels of
/// x − r, as a fraction of the reference's RMS value over the image; red where positive, blue where negative, at
/// full strength from 0.1 (so that a pixel off by 10% of a typical value saturates). Black where they agree,
/// white where either is not finite.
pub fn difference_image<const N: usize>(test: &[[f32; N]], reference: &[DVec3]) -> Vec<[u8; 4]> {
    let finite: Vec<f64> = reference.iter().filter(|r| r.is_finite()).map(|r| r.length_squared() / 3.0).collect();
    let rms = (finite.iter().sum::<f64>() / finite.len().max(1) as f64).sqrt();
    let scale = if rms > 0.0 { 1.0 / (0.1 * rms) } else { 0.0 };
    test.iter()
        .zip(reference)
        .map(|(x, r)| {
            let d = (0..3.min(N)).map(|c| f64::from(x[c]) - r[c]).sum::<f64>() / 3.0;
            if !d.is_finite() {
                return [255; 4];
            }
            let level = ((d.abs() * scale).min(1.0) * 255.0).round() as u8;
            if d > 0.0 { [level, 0, 0, 255] } else { [0, 0, level, 255] }
        })
        .collect()
}

/// `shafts compare`: the figures of one EXR against another, printed and returned.
///
/// # Errors
///
/// A file that cannot be read, or images of different sizes.
pub fn compare_files(args: &crate::args::CompareArgs) -> anyhow::Result<ErrorMetrics> {
    let (w, h, image) = crate::images::read_exr(&args.image)?;
    let (rw, rh, reference) = crate::images::read_exr(&args.reference)?;
    if (w, h) != (rw, rh) {
        anyhow::bail!(
            "{} is {w}×{h} but the reference {} is {rw}×{rh}: render both at one size",
            args.image.display(),
            args.reference.display()
        );
    }
    let reference: Vec<DVec3> = reference.iter().map(|p| glam::Vec3::from_array(*p).as_dvec3()).collect();
    let m = compare(&image, &reference);
    if let Some(path) = &args.difference {
        crate::images::write_png(path, w, h, &difference_image(&image, &reference))?;
    }
    println!(
        "{} against {} ({w}×{h}): relative RMSE {:.3}%, maximum error {:.3}%, PSNR {:.1} dB ({} pixels compared, {} \
         skipped, {} non-finite)",
        args.image.display(),
        args.reference.display(),
        100.0 * m.rel_rmse,
        100.0 * m.max_error,
        m.psnr_db,
        m.compared,
        m.skipped,
        m.non_finite
    );
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_match_hand_computation() {
        let reference = [DVec3::new(1.0, 2.0, 2.0), DVec3::ZERO, DVec3::INFINITY];
        let test = [[1.0f32, 2.0, 3.0, 1.0], [0.0, 0.0, 0.0, 1.0], [5.0, 5.0, 5.0, 1.0]];
        let m = compare(&test, &reference);
        assert_eq!((m.compared, m.skipped, m.non_finite), (2, 1, 0));
        // One error of 1 over six values; Σr² = 9.
        assert!((m.rel_rmse - 1.0 / 3.0).abs() < 1e-12);
        assert!((m.max_error - 0.5).abs() < 1e-12);
        assert!((m.psnr_db - 20.0 * (2.0 / (1.0f64 / 6.0).sqrt()).log10()).abs() < 1e-9);
        assert_eq!(compare(&test[..2], &reference[..2]).rel_rmse, m.rel_rmse);
        let exact = compare(&[[1.0f32, 2.0, 2.0]], &reference[..1]);
        assert_eq!((exact.rel_rmse, exact.max_error, exact.psnr_db), (0.0, 0.0, f64::INFINITY));
        let nan = compare(&[[f32::NAN, 2.0, 2.0]], &reference[..1]);
        assert!(nan.rel_rmse.is_infinite() && nan.non_finite == 1);
        let masked = compare_excluding(&test[..2], &reference[..2], &[true]);
        assert_eq!((masked.rel_rmse, masked.compared, masked.skipped), (0.0, 1, 1));
    }

    #[test]
    fn the_difference_image_shows_the_sign_and_size_of_the_error() {
        // The reference's RMS value is 1: a difference of 0.04 is 40% strength, 0.2 saturates.
        let reference = [DVec3::ONE; 4];
        let test = [[1.0f32; 3], [1.04; 3], [0.8; 3], [f32::NAN; 3]];
        let pixels = difference_image(&test, &reference);
        assert_eq!(pixels, vec![[0, 0, 0, 255], [102, 0, 0, 255], [0, 0, 255, 255], [255; 4]]);
    }
}
