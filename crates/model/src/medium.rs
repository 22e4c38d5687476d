//! The participating medium: a uniform fog or haze.

use serde::{Deserialize, Serialize};

/// A homogeneous participating medium.
///
/// `extinction` is σ of the paper (σ_t, per metre): the fraction of light removed per unit length, by absorption and
/// out-scattering together. `scattering` is σ_s, the part of σ that is scattered and so can reach the camera. The
/// paper uses one σ for both (an albedo of one); [`Medium::uniform`] builds that case.
///
/// Physical media have `0 ≤ scattering ≤ extinction`. The math does not need that, and `extinction = 0` with
/// `scattering > 0` is a useful limit in tests: in-scattering with no attenuation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Medium {
    /// σ_t, extinction coefficient in 1/m. Default 0.1.
    pub extinction: f32,
    /// σ_s, scattering coefficient in 1/m. Default 0.1.
    pub scattering: f32,
}

impl Default for Medium {
    fn default() -> Self {
        Self::uniform(0.1)
    }
}

impl Medium {
    /// The paper's medium: extinction and scattering both equal to `sigma` (albedo one).
    pub const fn uniform(sigma: f32) -> Self {
        Self { extinction: sigma, scattering: sigma }
    }

    /// A medium with extinction `sigma` of which a fraction `albedo` (0..=1) scatters.
    pub fn with_albedo(sigma: f32, albedo: f32) -> Self {
        Self { extinction: sigma, scattering: sigma * albedo }
    }

    /// The single-scattering albedo σ_s/σ_t, or 1 in a vacuum.
    pub fn albedo(&self) -> f32 {
        if self.extinction > 0.0 { self.scattering / self.extinction } else { 1.0 }
    }

    /// β(t) = e^{-σt} (eq. 2): the fraction of light that survives a path of `distance` metres.
    pub fn transmittance(&self, distance: f32) -> f32 {
        (-self.extinction * distance.max(0.0)).exp()
    }

    /// [`Medium::transmittance`] in f64.
    pub fn transmittance_f64(&self, distance: f64) -> f64 {
        (-f64::from(self.extinction) * distance.max(0.0)).exp()
    }

    /// Whether the medium adds no in-scattered light at all, so a renderer may skip the scattering pass.
    pub fn scatters(&self) -> bool {
        self.scattering > 0.0
    }

    /// Checks the documented ranges: both coefficients finite and non-negative.
    pub fn validate(&self) -> Result<(), crate::ModelError> {
        for (name, value) in [("extinction", self.extinction), ("scattering", self.scattering)] {
            if !value.is_finite() || value < 0.0 {
                return Err(crate::ModelError::OutOfRange {
                    field: name,
                    value: f64::from(value),
                    expected: "a finite value >= 0",
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transmittance_is_exponential() {
        let m = Medium::uniform(0.5);
        assert!((m.transmittance(2.0) - (-1.0f32).exp()).abs() < 1e-7);
        assert_eq!(m.transmittance(0.0), 1.0);
        assert!((m.transmittance_f64(2.0) - (-1.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn albedo_round_trips() {
        let m = Medium::with_albedo(0.4, 0.25);
        assert!((m.albedo() - 0.25).abs() < 1e-7);
        assert_eq!(Medium::uniform(0.0).albedo(), 1.0);
    }

    #[test]
    fn validate_rejects_negative_and_nan() {
        assert!(Medium::uniform(-1.0).validate().is_err());
        assert!(Medium::uniform(f32::NAN).validate().is_err());
        assert!(Medium::uniform(0.0).validate().is_ok());
    }
}
