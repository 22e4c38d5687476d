//! Phase functions: how much of the light arriving at a point is scattered towards the camera.
//!
//! # Angle convention
//!
//! The phase angle α is the angle between the light's direction of travel at the point P (from the light towards P)
//! and the direction from P towards the camera. α = 0 is forward scattering: the light keeps going straight into the
//! camera. Every function here takes `cos α`, never α, so no `acos` is ever needed (see `docs/model.md`, "Float32 traps").

use num_traits::Float;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// K = 1/(8π): the constant that makes Nishita's phase function integrate to one over the sphere.
pub const NISHITA_NORMALIZED_K: f32 = (1.0 / (8.0 * PI)) as f32;

/// A phase function F(α).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Phase {
    /// Nishita's fit to Mie scattering in haze, after Gibbons: F(α) = K (1 + 9 cos¹⁶(α/2)) (eq. 3).
    ///
    /// The paper uses K as a free brightness constant (20 to 30 in its Figure 6). `K = 1/(8π)`
    /// ([`Phase::nishita_normalized`]) makes F a normalised phase function.
    Nishita {
        /// K, the constant factor. Dimensionless, ≥ 0.
        k: f32,
    },
    /// Isotropic scattering, F = 1/(4π).
    Isotropic,
    /// Henyey–Greenstein, F = (1 − g²) / (4π (1 + g² − 2g cos α)^{3/2}); normalised.
    HenyeyGreenstein {
        /// Asymmetry g in (−1, 1): positive scatters forward, negative backward, zero is isotropic.
        g: f32,
    },
}

impl Default for Phase {
    fn default() -> Self {
        Self::nishita_normalized()
    }
}

impl Phase {
    /// Nishita's phase function with the normalising K = 1/(8π).
    pub const fn nishita_normalized() -> Self {
        Self::Nishita { k: NISHITA_NORMALIZED_K }
    }

    /// F(α) for `cos_alpha` = cos α, in f32 or f64. `cos_alpha` is clamped to [−1, 1] first.
    pub fn eval<F: Float>(&self, cos_alpha: F) -> F {
        let one = F::one();
        let c = cos_alpha.max(-one).min(one);
        let four_pi = F::from(4.0 * PI).unwrap_or(one);
        match *self {
            Phase::Nishita { k } => {
                let k = F::from(k).unwrap_or(F::zero());
                k * (one + F::from(9.0).unwrap_or(one) * nishita_lobe(c))
            }
            Phase::Isotropic => one / four_pi,
            Phase::HenyeyGreenstein { g } => {
                let g = F::from(g).unwrap_or(F::zero());
                let g2 = g * g;
                // 1 + g² − 2gc ≥ (1 − |g|)² > 0 for |g| < 1, so the power is finite.
                let denom = (one + g2 - (g + g) * c).max(F::epsilon());
                (one - g2) / (four_pi * denom * denom.sqrt())
            }
        }
    }

    /// Whether the function is normalised (integrates to one over the sphere).
    pub fn is_normalized(&self) -> bool {
        match *self {
            Phase::Nishita { k } => (k - NISHITA_NORMALIZED_K).abs() <= NISHITA_NORMALIZED_K * 1e-6,
            Phase::Isotropic | Phase::HenyeyGreenstein { .. } => true,
        }
    }

    /// The largest value F takes over all angles: an upper bound used by culling and by the stress tests.
    pub fn max_value(&self) -> f64 {
        match *self {
            Phase::Nishita { k } => 10.0 * f64::from(k),
            Phase::Isotropic => 1.0 / (4.0 * PI),
            Phase::HenyeyGreenstein { g } => {
                let g = f64::from(g).abs();
                (1.0 + g) / (4.0 * PI * (1.0 - g).powi(2))
            }
        }
    }

    /// Checks the documented ranges: K finite and ≥ 0, |g| < 1.
    pub fn validate(&self) -> Result<(), crate::ModelError> {
        match *self {
            Phase::Nishita { k } if !(k.is_finite() && k >= 0.0) => {
                Err(crate::ModelError::OutOfRange { field: "k", value: f64::from(k), expected: "a finite value >= 0" })
            }
            Phase::HenyeyGreenstein { g } if !(g.is_finite() && g.abs() < 1.0) => {
                Err(crate::ModelError::OutOfRange { field: "g", value: f64::from(g), expected: "a value in (-1, 1)" })
            }
            _ => Ok(()),
        }
    }
}

/// cos¹⁶(α/2) computed as ((1 + cos α)/2)⁸, which needs no `acos` and is exact at both ends.
pub fn nishita_lobe<F: Float>(cos_alpha: F) -> F {
    let one = F::one();
    let half = F::from(0.5).unwrap_or(one);
    let x = ((one + cos_alpha.max(-one).min(one)) * half).max(F::zero());
    let x2 = x * x;
    let x4 = x2 * x2;
    x4 * x4
}

/// ∫₀^ξ cos¹⁶ u du, by the reduction formula ∫cosⁿ = cosⁿ⁻¹ sin / n + (n−1)/n ∫cosⁿ⁻².
///
/// With the angular variable of [`crate::reference`] (α = 2ξ), this makes the unattenuated Nishita integral
/// elementary; the planes crate uses it for exact slab weights.
pub fn cos16_antiderivative(xi: f64) -> f64 {
    let (s, c) = xi.sin_cos();
    // I_0 = ξ, I_n = c^{n-1} s / n + (n-1)/n I_{n-2}.
    let mut integral = xi;
    let mut c_pow = c; // c^{n-1} for n = 2
    let mut n = 2;
    while n <= 16 {
        let nf = f64::from(n);
        integral = c_pow * s / nf + (nf - 1.0) / nf * integral;
        c_pow *= c * c;
        n += 2;
    }
    integral
}

/// ∫_{ξ0}^{ξ1} F(2ξ) dξ in closed form, for the Nishita and isotropic functions; `None` for Henyey–Greenstein.
pub fn angular_integral(phase: &Phase, xi0: f64, xi1: f64) -> Option<f64> {
    match *phase {
        Phase::Nishita { k } => {
            Some(f64::from(k) * ((xi1 - xi0) + 9.0 * (cos16_antiderivative(xi1) - cos16_antiderivative(xi0))))
        }
        Phase::Isotropic => Some((xi1 - xi0) / (4.0 * PI)),
        Phase::HenyeyGreenstein { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bilby::AdaptiveIntegrator;

    fn sphere_integral(phase: Phase) -> f64 {
        // ∫ F dω = 2π ∫_{-1}^{1} F(μ) dμ.
        let r = AdaptiveIntegrator::default()
            .with_rel_tol(1e-12)
            .with_abs_tol(1e-14)
            .with_max_evals(200_000)
            .integrate(-1.0, 1.0, |mu| phase.eval(mu))
            .unwrap();
        2.0 * PI * r.value
    }

    #[test]
    fn normalized_phase_functions_integrate_to_one() {
        for phase in [
            Phase::nishita_normalized(),
            Phase::Isotropic,
            Phase::HenyeyGreenstein { g: 0.0 },
            Phase::HenyeyGreenstein { g: 0.6 },
            Phase::HenyeyGreenstein { g: -0.3 },
            Phase::HenyeyGreenstein { g: 0.95 },
        ] {
            let total = sphere_integral(phase);
            assert!((total - 1.0).abs() < 1e-7, "{phase:?} integrates to {total}");
            assert!(phase.is_normalized());
        }
    }

    #[test]
    fn nishita_lobe_matches_cos16_half_angle() {
        for i in 0..=100 {
            let alpha = PI * f64::from(i) / 100.0;
            let direct = (alpha / 2.0).cos().powi(16);
            assert!((nishita_lobe(alpha.cos()) - direct).abs() < 1e-14);
        }
    }

    #[test]
    fn nishita_peaks_forward() {
        let p = Phase::Nishita { k: 1.0 };
        assert_eq!(p.eval(1.0f64), 10.0);
        assert_eq!(p.eval(-1.0f64), 1.0);
        assert!(p.eval(0.9f32) > p.eval(0.0f32));
        // Out-of-range cosines, as f32 dot products produce, are clamped.
        assert_eq!(p.eval(1.0000001f32), 10.0);
    }

    #[test]
    fn henyey_greenstein_g_sign_sets_the_lobe() {
        let fwd = Phase::HenyeyGreenstein { g: 0.5 };
        assert!(fwd.eval(1.0f64) > fwd.eval(-1.0f64));
        let back = Phase::HenyeyGreenstein { g: -0.5 };
        assert!(back.eval(1.0f64) < back.eval(-1.0f64));
        assert!((fwd.eval(1.0f64) - fwd.max_value()).abs() < 1e-12);
    }

    #[test]
    fn cos16_antiderivative_matches_quadrature() {
        for &x in &[0.1, 0.5, 1.0, 1.5, std::f64::consts::FRAC_PI_2] {
            let q =
                AdaptiveIntegrator::default().with_rel_tol(1e-14).integrate(0.0, x, |u: f64| u.cos().powi(16)).unwrap();
            assert!((cos16_antiderivative(x) - q.value).abs() < 1e-13, "x = {x}");
        }
        // ∫₀^{π/2} cos¹⁶ = (15!!/16!!) π/2.
        let wallis = 6435.0 / 65536.0 * PI;
        assert!((cos16_antiderivative(PI / 2.0) - wallis).abs() < 1e-14);
    }

    #[test]
    fn validate_catches_bad_parameters() {
        assert!(Phase::HenyeyGreenstein { g: 1.0 }.validate().is_err());
        assert!(Phase::Nishita { k: -1.0 }.validate().is_err());
        assert!(Phase::Nishita { k: f32::INFINITY }.validate().is_err());
        assert!(Phase::Isotropic.validate().is_ok());
    }
}
