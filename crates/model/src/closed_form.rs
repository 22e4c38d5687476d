//! Closed forms of the in-scattering integral in special cases: test oracles for the reference integrator and for
//! the plane sums.
//!
//! Every ray here is described by the quantities of [`crate::LightGeometry`]: `b`, the distance along the ray to the
//! point nearest the light, `h`, the light's distance from the ray's line, and `length` T.

use crate::phase::cos16_antiderivative;
use std::f64::consts::{FRAC_PI_4, PI};

/// ∫₀^T dt / r², r² = (t − b)² + h²: the unattenuated, isotropic integral, [atan((T−b)/h) + atan(b/h)] / h,
/// written with one `atan2` so that it stays right when the ray passes the light (the one-`atan` rewrite is off by
/// π there). Infinite only when h = 0 and the light lies on the segment.
pub fn unattenuated_inverse_square(b: f64, h: f64, length: f64) -> f64 {
    let denominator = h * h - b * (length - b);
    if h > 0.0 {
        (length * h).atan2(denominator) / h
    } else if denominator > 0.0 {
        length / denominator
    } else {
        f64::INFINITY
    }
}

/// The angular variable's limits (ξ₀, ξ₁) for a ray: t − b = h tan(2ξ − π/2), so ξ₀ = π/4 + ½ atan(−b/h) and
/// ξ₁ = π/4 + ½ atan((T − b)/h). Requires h > 0.
pub fn angular_limits(b: f64, h: f64, length: f64) -> (f64, f64) {
    (FRAC_PI_4 + 0.5 * (-b / h).atan(), FRAC_PI_4 + 0.5 * ((length - b) / h).atan())
}

/// ∫₀^T F(α) / r² dt for Nishita's F = K (1 + 9 cos¹⁶(α/2)), with no attenuation: in the angular variable it is
/// (2K/h) [ξ₁ − ξ₀ + 9 (C(ξ₁) − C(ξ₀))], C the antiderivative of cos¹⁶. Requires h > 0.
pub fn unattenuated_nishita(b: f64, h: f64, length: f64, k: f64) -> f64 {
    let (xi0, xi1) = angular_limits(b, h, length);
    2.0 * k / h * ((xi1 - xi0) + 9.0 * (cos16_antiderivative(xi1) - cos16_antiderivative(xi0)))
}

/// Sun, Ramamoorthi, Narasimhan & Nayar (2005)'s special function F(u, v) = ∫₀^v e^{−u tan ξ} dξ, evaluated by
/// adaptive quadrature to 1e-14.
pub fn sun_special_function(u: f64, v: f64) -> f64 {
    if v <= 0.0 {
        return -sun_special_function(u, -v);
    }
    bilby::AdaptiveIntegrator::default()
        .with_pair(bilby::GKPair::G10K21)
        .with_rel_tol(1e-14)
        .with_abs_tol(1e-300)
        .with_max_evals(100_000)
        .integrate(0.0, v, |xi: f64| (-u * xi.tan()).exp())
        .map(|r| r.value)
        .unwrap_or(f64::NAN)
}

/// Sun et al. 2005: single scattering from an isotropic point light of `intensity` (candela) in a homogeneous
/// medium with σ_s = σ_t = `sigma`, isotropic phase, along a ray of `length` whose origin is `d_sv` from the light
/// and whose direction makes angle `gamma` with the direction to the light.
///
/// L = A₀ [F(A₁, ξ₁) − F(A₁, γ/2)], T_sv = σ D_sv, A₀ = σ² I₀ e^{−T_sv cos γ} / (2π T_sv sin γ),
/// A₁ = T_sv sin γ, ξ₁ = π/4 + ½ atan((σT − T_sv cos γ) / (T_sv sin γ)). Requires σ > 0 and 0 < γ < π.
///
/// The difference of F values cancels catastrophically when A₁ is large, and e^{−T_sv cos γ} overflows when the
/// light is far behind the camera, so both are evaluated together as one integral over [γ/2, ξ₁] of
/// e^{−T_sv cos γ − A₁ tan ξ}.
pub fn sun_point_light(sigma: f64, intensity: f64, d_sv: f64, gamma: f64, length: f64) -> f64 {
    let t_sv = sigma * d_sv;
    let (sin_g, cos_g) = gamma.sin_cos();
    let a0 = sigma * sigma * intensity / (2.0 * PI * t_sv * sin_g);
    let a1 = t_sv * sin_g;
    let xi1 = FRAC_PI_4 + 0.5 * ((sigma * length - t_sv * cos_g) / (t_sv * sin_g)).atan();
    let difference = bilby::AdaptiveIntegrator::default()
        .with_pair(bilby::GKPair::G10K21)
        .with_rel_tol(1e-14)
        .with_abs_tol(1e-300)
        .with_max_evals(100_000)
        .integrate(gamma / 2.0, xi1, |xi: f64| (-t_sv * cos_g - a1 * xi.tan()).exp())
        .map(|r| r.value)
        .unwrap_or(f64::NAN);
    a0 * difference
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_square_matches_the_two_atan_form_and_its_limits() {
        let (b, h, t) = (2.0f64, 0.5f64, 3.0f64);
        let two_atan = (((t - b) / h).atan() + (b / h).atan()) / h;
        assert!((unattenuated_inverse_square(b, h, t) - two_atan).abs() < 1e-14);
        // Passing the light closely: the naive one-atan form would lose π.
        let (b, h, t) = (1.0f64, 1e-3f64, 2.0f64);
        let two_atan = (((t - b) / h).atan() + (b / h).atan()) / h;
        assert!((unattenuated_inverse_square(b, h, t) / two_atan - 1.0).abs() < 1e-12);
        assert!(unattenuated_inverse_square(b, h, t) > 3000.0);
        // h = 0 with the light behind the camera: ∫ dt / (t − b)².
        assert!((unattenuated_inverse_square(-1.0, 0.0, 1.0) - 0.5).abs() < 1e-15);
        assert!(unattenuated_inverse_square(0.5, 0.0, 1.0).is_infinite());
    }

    #[test]
    fn sun_function_limits() {
        assert!((sun_special_function(0.0, 1.0) - 1.0).abs() < 1e-14);
        assert!(sun_special_function(5.0, 1.0) < 1.0 / 5.0 + 1e-12);
    }
}
