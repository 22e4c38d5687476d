//! The participating medium: a uniform fog or haze, everywhere or inside fog volumes.

use crate::volume::FogVolumes;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A homogeneous participating medium, filling all of space or only its [`FogVolumes`].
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
    /// Where the medium is; [`FogVolumes::EVERYWHERE`] (the default) for all of space. Inside volumes both
    /// coefficients are scaled by the summed density of the volumes at the point.
    #[serde(default)]
    pub volumes: FogVolumes,
}

impl Default for Medium {
    fn default() -> Self {
        Self::uniform(0.1)
    }
}

impl Medium {
    /// The paper's medium: extinction and scattering both equal to `sigma` (albedo one).
    pub const fn uniform(sigma: f32) -> Self {
        Self { extinction: sigma, scattering: sigma, volumes: FogVolumes::EVERYWHERE }
    }

    /// A medium with extinction `sigma` of which a fraction `albedo` (0..=1) scatters.
    pub fn with_albedo(sigma: f32, albedo: f32) -> Self {
        Self { extinction: sigma, scattering: sigma * albedo, volumes: FogVolumes::EVERYWHERE }
    }

    /// This medium limited to `volumes`.
    pub fn within(self, volumes: FogVolumes) -> Self {
        Self { volumes, ..self }
    }

    /// e^{−σ_t · optical length} along the segment from `a` to `b`, with the volumes' densities.
    pub fn transmittance_between(&self, a: DVec3, b: DVec3) -> f64 {
        let tau = f64::from(self.extinction) * self.volumes.optical_length_between(a, b);
        if tau > 0.0 { (-tau).exp() } else { 1.0 }
    }

    /// e^{−σ_t · optical length} from `point` towards −`light_direction` out to infinity: how much of a
    /// directional light reaches the point. 0 in a medium that fills space (unless σ_t = 0).
    pub fn transmittance_from_infinity(&self, point: DVec3, light_direction: DVec3) -> f64 {
        let tau = f64::from(self.extinction) * self.volumes.optical_length(point, -light_direction, 0.0, f64::INFINITY);
        if self.extinction == 0.0 { 1.0 } else { (-tau).exp() }
    }

    /// σ_s at `point`.
    pub fn scattering_at(&self, point: DVec3) -> f64 {
        f64::from(self.scattering) * self.volumes.density_at(point)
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
        self.volumes.as_slice().iter().try_for_each(crate::FogVolume::validate)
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
