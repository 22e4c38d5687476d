//! From linear radiance to a display colour: Narkowicz's fit to the ACES filmic curve and the sRGB transfer
//! functions, as the renderer's `tonemap.wgsl` applies them (these are its twins), and as images and textures are
//! encoded and decoded everywhere in shafts.

use num_traits::Float;

fn c<F: Float>(v: f64) -> F {
    F::from(v).unwrap_or_else(F::zero)
}

/// Narkowicz's fit to the ACES filmic curve, x (2.51x + 0.03) / (x (2.43x + 0.59) + 0.14), clamped to [0, 1]; for
/// x ≥ 0.
pub fn aces<F: Float>(x: F) -> F {
    let (a, b, cc, d, e) = (c::<F>(2.51), c::<F>(0.03), c::<F>(2.43), c::<F>(0.59), c::<F>(0.14));
    ((x * (a * x + b)) / (x * (cc * x + d) + e)).max(F::zero()).min(F::one())
}

/// The sRGB transfer function: a linear value, clamped to [0, 1] (NaN to 0), to its encoding in [0, 1]. Computed in
/// f64, so that 1 encodes to exactly 1 in f32 too.
pub fn srgb_encode<F: Float>(linear: F) -> F {
    let v = linear.to_f64().filter(|v| !v.is_nan()).map_or(0.0, |v| v.clamp(0.0, 1.0));
    c(if v <= 0.003_130_8 { v * 12.92 } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 })
}

/// The inverse of [`srgb_encode`]: an encoded value in [0, 1] to linear (computed in f64).
pub fn srgb_decode<F: Float>(encoded: F) -> F {
    let v = encoded.to_f64().unwrap_or(0.0);
    c(if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_aces_is_a_monotone_curve_into_0_1() {
        for i in 0..=1000 {
            let v = f64::from(i) / 1000.0;
            assert!((srgb_decode(srgb_encode(v)) - v).abs() < 1e-12, "{v}");
        }
        assert_eq!(srgb_encode(2.0f32), 1.0);
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        assert!((srgb_decode(0.5f64) - 0.214_041).abs() < 1e-6);
        let mut last = 0.0f32;
        for i in 1..=2000 {
            let y = aces(i as f32 * 0.01);
            assert!(y >= last && y <= 1.0, "{y}");
            last = y;
        }
        assert_eq!(aces(0.0f32), 0.0);
        assert_eq!(aces(1e6f32), 1.0);
    }
}
