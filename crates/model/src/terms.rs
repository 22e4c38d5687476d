//! The paper's per-point terms: the light arriving at a point (eq. 4) and the per-vertex weight ξ (eq. 7).
//!
//! The paper's eqs. (5)–(7) fold the σ of eq. (1) into the phase constant K. Here it stays explicit: ξ carries the
//! scattering coefficient σ_s, so that a normalised phase function gives physical radiance.

use crate::map::IlluminationMap;
use crate::{Light, Medium, Phase};
use glam::{DVec3, Vec3};

/// The smallest r² + ε² the f32 terms divide by, m² (a micrometre squared): it keeps a vertex placed exactly on
/// an ideal point light finite.
pub const MIN_DISTANCE_SQUARED: f32 = 1e-12;

/// I_p (eq. 4): the light arriving at `point`, I(θ,Φ) e^{-σr} w(r) / (r² + ε²), per channel.
///
/// w is the range window and ε the light's radius. Visibility H is not included. Inside fog volumes σr is the
/// optical depth of the segment from the light ([`Medium::transmittance_between`]); a directional light brings
/// its illuminance attenuated along its ray from outside the volumes ([`Medium::transmittance_from_infinity`]).
pub fn incident_radiance(light: &Light, map: Option<&IlluminationMap>, medium: &Medium, point: Vec3) -> Vec3 {
    let Some(position) = light.position() else {
        let survive = medium.transmittance_from_infinity(point.as_dvec3(), light.axis().as_dvec3()) as f32;
        return light.emission() * survive;
    };
    let offset = point - position;
    let r2 = offset.length_squared();
    let r = r2.sqrt();
    let towards = if r > 0.0 { offset / r } else { light.axis() };
    let radius = light.radius();
    let transmittance = if medium.volumes.is_bounded() {
        medium.transmittance_between(position.as_dvec3(), point.as_dvec3()) as f32
    } else {
        (-medium.extinction * r).exp()
    };
    light.intensity_towards(towards, map) * transmittance * light.range_window(r)
        / (r2 + radius * radius).max(MIN_DISTANCE_SQUARED)
}

/// [`incident_radiance`] in f64.
pub fn incident_radiance_f64(light: &Light, map: Option<&IlluminationMap>, medium: &Medium, point: DVec3) -> DVec3 {
    let Some(position) = light.position() else {
        let survive = medium.transmittance_from_infinity(point, light.axis().as_dvec3());
        return light.emission().as_dvec3() * survive;
    };
    let position = position.as_dvec3();
    let offset = point - position;
    let r2 = offset.length_squared();
    let r = r2.sqrt();
    let towards = if r > 0.0 { offset / r } else { light.orientation_f64() * DVec3::NEG_Z };
    let radius = f64::from(light.radius());
    let transmittance = if medium.volumes.is_bounded() {
        medium.transmittance_between(position, point)
    } else {
        (-f64::from(medium.extinction) * r).exp()
    };
    light.intensity_towards_f64(towards, map) * transmittance * light.range_window(r)
        / (r2 + radius * radius).max(1e-300)
}

/// ξ (eq. 7): σ_s F(α) e^{-σ(t + r)} w(r) / (r² + ε²) · Δt at `point`, seen from `camera`.
///
/// Multiplied by I(θ,Φ) (without distance terms, [`Light::intensity_towards`]) and by the visibility H, it is one
/// plane's contribution to a pixel (eq. 6). The exponent stays combined, so it cannot overflow however large σ·t.
/// Inside fog volumes σ_s is the local one and σ(t + r) the optical depth of both paths; a directional light has
/// no 1/r² and its path runs to the edge of the volumes.
pub fn sample_weight(camera: Vec3, point: Vec3, light: &Light, medium: &Medium, phase: &Phase, dt: f32) -> f32 {
    let Some(position) = light.position().filter(|_| !medium.volumes.is_bounded()) else {
        return sample_weight_f64(camera.as_dvec3(), point.as_dvec3(), light, medium, phase, f64::from(dt)) as f32;
    };
    // A medium that fills space, in f32 as the GPU passes compute it.
    let to_point = point - position;
    let to_camera = camera - point;
    let (r2, t2) = (to_point.length_squared(), to_camera.length_squared());
    let (r, t) = (r2.sqrt(), t2.sqrt());
    let cos_alpha = if r > 0.0 && t > 0.0 { to_point.dot(to_camera) / (r * t) } else { 1.0 };
    let radius = light.radius();
    medium.scattering * phase.eval(cos_alpha) * (-medium.extinction * (t + r)).exp() * light.range_window(r)
        / (r2 + radius * radius).max(MIN_DISTANCE_SQUARED)
        * dt
}

/// [`sample_weight`] in f64.
pub fn sample_weight_f64(camera: DVec3, point: DVec3, light: &Light, medium: &Medium, phase: &Phase, dt: f64) -> f64 {
    let to_camera = camera - point;
    let t = to_camera.length();
    let (towards, r) = light.towards_f64(point);
    let cos_alpha = if r > 0.0 && t > 0.0 { towards.dot(to_camera) / t } else { 1.0 };
    let sigma_t = f64::from(medium.extinction);
    let bounded = medium.volumes.is_bounded();
    let Some(position) = light.position() else {
        if !bounded {
            return 0.0;
        }
        let tau = sigma_t * medium.volumes.optical_length_between(camera, point);
        return medium.scattering_at(point)
            * phase.eval(cos_alpha)
            * (-tau).exp()
            * medium.transmittance_from_infinity(point, towards)
            * dt;
    };
    let radius = f64::from(light.radius());
    let (sigma_s, attenuation) = if bounded {
        let tau = medium.volumes.optical_length_between(camera, point)
            + medium.volumes.optical_length_between(position.as_dvec3(), point);
        (medium.scattering_at(point), (-sigma_t * tau).exp())
    } else {
        (f64::from(medium.scattering), (-sigma_t * (t + r)).exp())
    };
    sigma_s * phase.eval(cos_alpha) * attenuation * light.range_window(r)
        / (r * r + radius * radius).max(f64::from(MIN_DISTANCE_SQUARED))
        * dt
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PointLight, SpotLight};

    #[test]
    fn incident_radiance_is_inverse_square_and_attenuated() {
        let light = Light::Point(PointLight { position: Vec3::ZERO, intensity: 4.0, ..PointLight::default() });
        let m = Medium::uniform(0.5);
        let e = incident_radiance(&light, None, &m, Vec3::new(2.0, 0.0, 0.0));
        assert!((e.x - 4.0 / 4.0 * (-1.0f32).exp()).abs() < 1e-6);
        let e64 = incident_radiance_f64(&light, None, &m, DVec3::new(2.0, 0.0, 0.0));
        assert!((e64.x - (-1.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn sample_weight_matches_eq7() {
        let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 1.0, 0.0), Vec3::NEG_Y, 0.5));
        let m = Medium::uniform(0.2);
        let phase = Phase::Nishita { k: 2.0 };
        let camera = Vec3::new(0.0, 0.0, 3.0);
        let point = Vec3::ZERO;
        // r = 1, t = 3; light travels down (−Y), camera is along +Z: α = 90°.
        let xi = sample_weight(camera, point, &light, &m, &phase, 0.1);
        let expected = 0.2 * 2.0 * (1.0 + 9.0 * 0.5f32.powi(8)) * (-0.2f32 * 4.0).exp() * 0.1;
        assert!((xi - expected).abs() < 1e-7 * expected.max(1.0), "{xi} vs {expected}");
        let xi64 = sample_weight_f64(camera.as_dvec3(), point.as_dvec3(), &light, &m, &phase, 0.1);
        assert!(((xi64 as f32) - xi).abs() < 1e-6 * xi);
    }

    #[test]
    fn weight_at_the_light_is_finite() {
        let light = Light::Point(PointLight { position: Vec3::ZERO, ..PointLight::default() });
        let xi = sample_weight(Vec3::Z, Vec3::ZERO, &light, &Medium::uniform(1.0), &Phase::Isotropic, 1.0);
        assert!(xi.is_finite() && xi > 0.0);
        let e = incident_radiance(&light, None, &Medium::uniform(1.0), Vec3::ZERO);
        assert!(e.is_finite());
    }
}
