//! Light sources: spot and point lights with glTF's conventions, and the projective mapping of illumination maps.
//!
//! # Conventions
//!
//! A light's local frame follows glTF `KHR_lights_punctual`: the light shines down its local −Z axis, local +X is
//! the map's right and local +Y the map's up. `orientation` rotates local into world space. For a direction `d` in
//! the local frame, θ is its angle from −Z (0 on the axis) and Φ its azimuth, `atan2(y, x)`, from +X towards +Y.
//!
//! - A spot light maps directions to its illumination map by perspective projection (a projective texture) whose
//!   square circumscribes the outer cone: `u = ½ + ½ tanθ cosΦ / tanθ_outer`, `v = ½ − ½ tanθ sinΦ / tanθ_outer`,
//!   so `v` grows downwards like image rows.
//! - A point light uses a latitude–longitude map: `u = (Φ + π) / 2π`, `v = θ / π`.
//! - A directional light (the sun) has no position and no map: parallel rays along its local −Z.
//!
//! Intensity is in candela for spot and point lights and illuminance in lux for a directional light, as glTF has
//! them; colour is a linear-RGB factor; angles are radians; distances metres.

use crate::ModelError;
use crate::map::IlluminationMap;
use glam::{DQuat, DVec2, DVec3, Quat, Vec2, Vec3};
use num_traits::Float;
use serde::{Deserialize, Serialize};

/// A spot light, as glTF `KHR_lights_punctual` describes one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpotLight {
    /// Position in world space, metres.
    pub position: Vec3,
    /// Rotation from the light's local frame (shining down −Z) into world space.
    pub orientation: Quat,
    /// Half-angle, radians, inside which the light has full intensity. 0 ≤ inner ≤ outer.
    pub inner_angle: f32,
    /// Half-angle, radians, outside which the light is dark. 0 < outer < π/2.
    pub outer_angle: f32,
    /// Luminous intensity on the axis, candela.
    pub intensity: f32,
    /// Linear-RGB colour factor.
    pub color: Vec3,
    /// Distance, metres, beyond which the light has no effect (glTF's smooth window); `None` for unlimited.
    pub range: Option<f32>,
    /// Regularisation radius ε, metres: the inverse square law becomes 1/(r² + ε²). 0 is an ideal point source.
    pub radius: f32,
}

impl Default for SpotLight {
    fn default() -> Self {
        Self::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians())
    }
}

impl SpotLight {
    /// A spot light at `position` shining along `direction` with outer half-angle `outer_angle` (radians), an
    /// inner half-angle of 80% of it, 100 cd of white light, unlimited range.
    pub fn pointing(position: Vec3, direction: Vec3, outer_angle: f32) -> Self {
        Self {
            position,
            orientation: orientation_towards(direction),
            inner_angle: 0.8 * outer_angle,
            outer_angle,
            intensity: 100.0,
            color: Vec3::ONE,
            range: None,
            radius: 0.0,
        }
    }

    /// The world-space direction of the cone's axis.
    pub fn direction(&self) -> Vec3 {
        self.orientation * Vec3::NEG_Z
    }

    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        check_common(self.position, self.orientation, self.intensity, self.color, self.range, self.radius)?;
        let half_pi = std::f32::consts::FRAC_PI_2;
        if !(self.outer_angle > 0.0 && self.outer_angle < half_pi) {
            return Err(out_of_range("outer_angle", self.outer_angle, "an angle in (0, π/2) radians"));
        }
        if !(self.inner_angle >= 0.0 && self.inner_angle <= self.outer_angle) {
            return Err(out_of_range("inner_angle", self.inner_angle, "an angle in [0, outer_angle] radians"));
        }
        Ok(())
    }
}

/// A point light that shines in all directions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointLight {
    /// Position in world space, metres.
    pub position: Vec3,
    /// Rotation of the latitude–longitude map's frame (its pole is local −Z).
    pub orientation: Quat,
    /// Luminous intensity, candela.
    pub intensity: f32,
    /// Linear-RGB colour factor.
    pub color: Vec3,
    /// Distance, metres, beyond which the light has no effect; `None` for unlimited.
    pub range: Option<f32>,
    /// Regularisation radius ε, metres, as for [`SpotLight::radius`].
    pub radius: f32,
}

impl Default for PointLight {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.0, 3.0, 0.0),
            orientation: Quat::IDENTITY,
            intensity: 100.0,
            color: Vec3::ONE,
            range: None,
            radius: 0.0,
        }
    }
}

/// A light infinitely far away, such as the sun: parallel rays along its local −Z (glTF's `directional`).
///
/// It lights the medium only inside fog volumes: in a medium that fills space its light would cross an infinite
/// path before arriving.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DirectionalLight {
    /// Rotation from the light's local frame (shining down −Z) into world space.
    pub orientation: Quat,
    /// Illuminance on a surface facing the light, lux.
    pub illuminance: f32,
    /// Linear-RGB colour factor.
    pub color: Vec3,
}

impl Default for DirectionalLight {
    /// Straight down, 10 lux of white light.
    fn default() -> Self {
        Self { orientation: orientation_towards(Vec3::NEG_Y), illuminance: 10.0, color: Vec3::ONE }
    }
}

impl DirectionalLight {
    /// The world-space direction the light travels.
    pub fn direction(&self) -> Vec3 {
        self.orientation * Vec3::NEG_Z
    }
}

/// Any light shafts can render.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Light {
    /// A cone of light.
    Spot(SpotLight),
    /// An omnidirectional light.
    Point(PointLight),
    /// Parallel light from infinitely far away.
    Directional(DirectionalLight),
}

impl From<DirectionalLight> for Light {
    fn from(light: DirectionalLight) -> Self {
        Self::Directional(light)
    }
}

impl From<SpotLight> for Light {
    fn from(light: SpotLight) -> Self {
        Self::Spot(light)
    }
}

impl From<PointLight> for Light {
    fn from(light: PointLight) -> Self {
        Self::Point(light)
    }
}

impl Light {
    /// Position in world space; `None` for a directional light, which has none.
    pub fn position(&self) -> Option<Vec3> {
        match self {
            Light::Spot(s) => Some(s.position),
            Light::Point(p) => Some(p.position),
            Light::Directional(_) => None,
        }
    }

    /// Rotation from the local frame into world space.
    pub fn orientation(&self) -> Quat {
        match self {
            Light::Spot(s) => s.orientation,
            Light::Point(p) => p.orientation,
            Light::Directional(d) => d.orientation,
        }
    }

    /// The direction of the light's local −Z in world space: a spot's axis, a point light's map pole, the
    /// direction a directional light travels.
    pub fn axis(&self) -> Vec3 {
        self.orientation() * Vec3::NEG_Z
    }

    /// Intensity times colour per channel: candela for spot and point lights, lux for a directional light.
    pub fn emission(&self) -> Vec3 {
        match self {
            Light::Spot(s) => s.intensity * s.color,
            Light::Point(p) => p.intensity * p.color,
            Light::Directional(d) => d.illuminance * d.color,
        }
    }

    /// The range cut-off, if any.
    pub fn range(&self) -> Option<f32> {
        match self {
            Light::Spot(s) => s.range,
            Light::Point(p) => p.range,
            Light::Directional(_) => None,
        }
    }

    /// The regularisation radius ε.
    pub fn radius(&self) -> f32 {
        match self {
            Light::Spot(s) => s.radius,
            Light::Point(p) => p.radius,
            Light::Directional(_) => 0.0,
        }
    }

    /// The spot light, if this is one.
    pub fn as_spot(&self) -> Option<&SpotLight> {
        match self {
            Light::Spot(s) => Some(s),
            _ => None,
        }
    }

    /// Whether this is a directional light.
    pub fn is_directional(&self) -> bool {
        matches!(self, Light::Directional(_))
    }

    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            Light::Spot(s) => s.validate(),
            Light::Point(p) => check_common(p.position, p.orientation, p.intensity, p.color, p.range, p.radius),
            Light::Directional(d) => check_common(Vec3::ZERO, d.orientation, d.illuminance, d.color, None, 0.0)
                .map_err(|e| match e {
                    ModelError::OutOfRange { field: "intensity", value, .. } => {
                        out_of_range("illuminance", value as f32, "a finite value >= 0 lux")
                    }
                    other => other,
                }),
        }
    }

    /// Unit direction from the light towards `point` (for a directional light, its direction of travel) and the
    /// distance (infinite for a directional light). At the light itself: its axis and 0.
    pub fn towards_f64(&self, point: DVec3) -> (DVec3, f64) {
        match self.position() {
            Some(position) => {
                let offset = point - position.as_dvec3();
                let r = offset.length();
                if r > 0.0 { (offset / r, r) } else { (self.orientation_f64() * DVec3::NEG_Z, 0.0) }
            }
            None => (self.orientation_f64() * DVec3::NEG_Z, f64::INFINITY),
        }
    }

    /// Angular attenuation for a local-frame direction: the cone's smooth falloff for a spot, 1 otherwise.
    pub fn angular_factor(&self, local: Vec3) -> f32 {
        match self {
            Light::Spot(s) => spot_falloff(local.to_array(), s.inner_angle, s.outer_angle),
            Light::Point(_) | Light::Directional(_) => 1.0,
        }
    }

    /// [`Light::angular_factor`] in f64.
    pub fn angular_factor_f64(&self, local: DVec3) -> f64 {
        match self {
            Light::Spot(s) => spot_falloff(local.to_array(), f64::from(s.inner_angle), f64::from(s.outer_angle)),
            Light::Point(_) | Light::Directional(_) => 1.0,
        }
    }

    /// Illumination-map coordinates of a local-frame direction, or `None` where the map does not reach (behind a
    /// spot light; everywhere for a directional light, which takes no map).
    pub fn map_uv(&self, local: Vec3) -> Option<Vec2> {
        let uv = match self {
            Light::Spot(s) => spot_uv(local.to_array(), s.outer_angle.tan()),
            Light::Point(_) => latlong_uv(local.to_array()),
            Light::Directional(_) => None,
        };
        uv.map(|[u, v]| Vec2::new(u, v))
    }

    /// [`Light::map_uv`] in f64.
    pub fn map_uv_f64(&self, local: DVec3) -> Option<DVec2> {
        let uv = match self {
            Light::Spot(s) => spot_uv(local.to_array(), f64::from(s.outer_angle).tan()),
            Light::Point(_) => latlong_uv(local.to_array()),
            Light::Directional(_) => None,
        };
        uv.map(|[u, v]| DVec2::new(u, v))
    }

    /// I(θ,Φ) towards the world-space direction `towards` (from the light), in candela per channel:
    /// emission × falloff × map.
    pub fn intensity_towards(&self, towards: Vec3, map: Option<&IlluminationMap>) -> Vec3 {
        let local = self.orientation().inverse() * towards;
        let factor = self.angular_factor(local);
        if factor <= 0.0 {
            return Vec3::ZERO;
        }
        let modulation = match map {
            Some(map) => self.map_uv(local).map_or(Vec3::ZERO, |uv| map.sample(uv)),
            None => Vec3::ONE,
        };
        self.emission() * factor * modulation
    }

    /// [`Light::intensity_towards`] with the map looked up at `lod` of its mip pyramid
    /// ([`IlluminationMap::sample_lod`]), for a lookup that stands for a footprint of 2^lod texels.
    pub fn intensity_towards_lod(&self, towards: Vec3, map: Option<&IlluminationMap>, lod: f32) -> Vec3 {
        let local = self.orientation().inverse() * towards;
        let factor = self.angular_factor(local);
        if factor <= 0.0 {
            return Vec3::ZERO;
        }
        let modulation = match map {
            Some(map) => self.map_uv(local).map_or(Vec3::ZERO, |uv| map.sample_lod(uv, lod)),
            None => Vec3::ONE,
        };
        self.emission() * factor * modulation
    }

    /// [`Light::intensity_towards`] in f64.
    pub fn intensity_towards_f64(&self, towards: DVec3, map: Option<&IlluminationMap>) -> DVec3 {
        let local = self.orientation().as_dquat().inverse() * towards;
        let factor = self.angular_factor_f64(local);
        if factor <= 0.0 {
            return DVec3::ZERO;
        }
        let modulation = match map {
            Some(map) => self.map_uv_f64(local).map_or(DVec3::ZERO, |uv| map.sample_f64(uv)),
            None => DVec3::ONE,
        };
        self.emission().as_dvec3() * factor * modulation
    }

    /// glTF's smooth range window, clamp(1 − (r/range)⁴, 0, 1)²; 1 without a range.
    pub fn range_window<F: Float>(&self, distance: F) -> F {
        match self.range() {
            Some(range) => {
                let x = distance / F::from(range).unwrap_or(F::infinity());
                let x2 = x * x;
                let w = (F::one() - x2 * x2).max(F::zero()).min(F::one());
                w * w
            }
            None => F::one(),
        }
    }

    /// The light's orientation in f64.
    pub fn orientation_f64(&self) -> DQuat {
        self.orientation().as_dquat()
    }
}

/// The rotation that turns local −Z onto `direction`, keeping local +Y as close to world +Y as it can (world −Z
/// when the direction is vertical).
pub fn orientation_towards(direction: Vec3) -> Quat {
    let forward = direction.try_normalize().unwrap_or(Vec3::NEG_Z);
    let up_hint = if forward.y.abs() > 0.999 { Vec3::NEG_Z } else { Vec3::Y };
    let right = forward.cross(up_hint).normalize();
    let up = right.cross(forward);
    Quat::from_mat3(&glam::Mat3::from_cols(right, up, -forward)).normalize()
}

/// (θ, Φ) of a local-frame direction: its angle from −Z and its azimuth from +X towards +Y, radians.
pub fn direction_angles<F: Float>([x, y, z]: [F; 3]) -> (F, F) {
    ((x * x + y * y).sqrt().atan2(-z), y.atan2(x))
}

/// 1 − cos θ for a local direction, computed without cancellation: (x² + y²) / (|d| (|d| − z)).
fn one_minus_cos<F: Float>([x, y, z]: [F; 3]) -> Option<F> {
    let lateral = x * x + y * y;
    let len = (lateral + z * z).sqrt();
    let forward = -z;
    (forward > F::zero()).then(|| lateral / (len * (len + forward)))
}

/// glTF's spot falloff, squared linear in cos θ between the outer (0) and inner (1) angles; a step when they
/// coincide. Computed on 1 − cos θ = 2 sin²(θ/2) so that cones of a fraction of a degree keep their precision.
pub fn spot_falloff<F: Float>(local: [F; 3], inner_angle: F, outer_angle: F) -> F {
    let Some(omc) = one_minus_cos(local) else {
        return F::zero();
    };
    let two = F::one() + F::one();
    let half = F::one() / two;
    let omc_inner = two * (inner_angle * half).sin().powi(2);
    let omc_outer = two * (outer_angle * half).sin().powi(2);
    if omc >= omc_outer {
        F::zero()
    } else if omc <= omc_inner {
        F::one()
    } else {
        let s = (omc_outer - omc) / (omc_outer - omc_inner);
        s * s
    }
}

/// The spot's projective mapping; `None` behind the light.
pub fn spot_uv<F: Float>([x, y, z]: [F; 3], tan_outer: F) -> Option<[F; 2]> {
    let forward = -z;
    let half = F::from(0.5)?;
    (forward > F::zero()).then(|| {
        let scale = half / (forward * tan_outer);
        [half + x * scale, half - y * scale]
    })
}

/// The point light's latitude–longitude mapping.
pub fn latlong_uv<F: Float>(local: [F; 3]) -> Option<[F; 2]> {
    let (theta, phi) = direction_angles(local);
    let pi = F::from(std::f64::consts::PI)?;
    Some([(phi + pi) / (pi + pi), theta / pi])
}

fn out_of_range(field: &'static str, value: f32, expected: &'static str) -> ModelError {
    ModelError::OutOfRange { field, value: f64::from(value), expected }
}

fn check_common(
    position: Vec3,
    orientation: Quat,
    intensity: f32,
    color: Vec3,
    range: Option<f32>,
    radius: f32,
) -> Result<(), ModelError> {
    if !position.is_finite() {
        return Err(out_of_range("position", f32::NAN, "finite coordinates"));
    }
    if !orientation.is_finite() || (orientation.length() - 1.0).abs() > 1e-3 {
        return Err(out_of_range("orientation", orientation.length(), "a unit quaternion"));
    }
    if !(intensity.is_finite() && intensity >= 0.0) {
        return Err(out_of_range("intensity", intensity, "a finite value >= 0 candela"));
    }
    if let Some(bad) = color.to_array().into_iter().find(|c| !(c.is_finite() && *c >= 0.0)) {
        return Err(out_of_range("color", bad, "finite channels >= 0"));
    }
    if let Some(range) = range
        && !(range.is_finite() && range > 0.0)
    {
        return Err(out_of_range("range", range, "a finite value > 0 metres"));
    }
    if !(radius.is_finite() && radius >= 0.0) {
        return Err(out_of_range("radius", radius, "a finite value >= 0 metres"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    #[test]
    fn pointing_aims_local_minus_z() {
        for dir in [Vec3::NEG_Y, Vec3::X, Vec3::new(1.0, -2.0, 0.5).normalize(), Vec3::Y] {
            let s = SpotLight::pointing(Vec3::ZERO, dir, 0.5);
            assert!((s.direction() - dir).length() < 1e-5, "{dir}");
        }
    }

    #[test]
    fn falloff_is_one_inside_zero_outside_smooth_between() {
        let s = Light::Spot(SpotLight { inner_angle: 0.2, outer_angle: 0.4, ..SpotLight::default() });
        let at = |theta: f32| s.angular_factor(Vec3::new(theta.sin(), 0.0, -theta.cos()));
        assert_eq!(at(0.0), 1.0);
        assert_eq!(at(0.19), 1.0);
        assert_eq!(at(0.41), 0.0);
        assert_eq!(at(2.0), 0.0);
        let mid = at(0.3);
        assert!(mid > 0.0 && mid < 1.0);
        // glTF's formula: squared linear in cos θ.
        let expected = ((0.3f32.cos() - 0.4f32.cos()) / (0.2f32.cos() - 0.4f32.cos())).powi(2);
        assert!((mid - expected).abs() < 1e-4, "{mid} vs {expected}");
    }

    #[test]
    fn tiny_cones_keep_their_shape() {
        let outer = 0.1f32.to_radians();
        let s = Light::Spot(SpotLight { inner_angle: 0.5 * outer, outer_angle: outer, ..SpotLight::default() });
        let at = |theta: f32| s.angular_factor(Vec3::new(theta.sin(), 0.0, -theta.cos()));
        assert_eq!(at(0.4 * outer), 1.0);
        assert_eq!(at(1.01 * outer), 0.0);
        let mid = at(0.75 * outer);
        assert!(mid > 0.1 && mid < 0.5, "{mid}");
    }

    #[test]
    fn projective_mapping_matches_angles() {
        let s = SpotLight { outer_angle: 0.6, ..SpotLight::default() };
        let light = Light::Spot(s);
        // On the axis: the map's centre.
        let c = light.map_uv(Vec3::NEG_Z).unwrap();
        assert!((c - Vec2::splat(0.5)).length() < 1e-6);
        // At the outer angle towards +X: the right edge; towards +Y: the top edge.
        let right = light.map_uv(Vec3::new(0.6f32.sin(), 0.0, -0.6f32.cos())).unwrap();
        assert!((right - Vec2::new(1.0, 0.5)).length() < 1e-5);
        let top = light.map_uv(Vec3::new(0.0, 0.6f32.sin(), -0.6f32.cos())).unwrap();
        assert!((top - Vec2::new(0.5, 0.0)).length() < 1e-5);
        assert!(light.map_uv(Vec3::Z).is_none());
        // The documented formula in (θ, Φ).
        let (theta, phi) = (0.3f32, 1.0f32);
        let d = [theta.sin() * phi.cos(), theta.sin() * phi.sin(), -theta.cos()];
        let (t2, p2) = direction_angles(d);
        assert!((t2 - theta).abs() < 1e-6 && (p2 - phi).abs() < 1e-6);
        let uv = light.map_uv(Vec3::from(d)).unwrap();
        let k = 0.5 * theta.tan() / 0.6f32.tan();
        assert!((uv - Vec2::new(0.5 + k * phi.cos(), 0.5 - k * phi.sin())).length() < 1e-5);
    }

    #[test]
    fn latlong_covers_the_sphere() {
        let p = Light::Point(PointLight::default());
        let pole = p.map_uv(Vec3::NEG_Z).unwrap();
        assert!(pole.y.abs() < 1e-6);
        let anti = p.map_uv(Vec3::Z).unwrap();
        assert!((anti.y - 1.0).abs() < 1e-6);
        let side = p.map_uv(Vec3::X).unwrap();
        assert!((side - Vec2::new(0.5, 0.5)).length() < 1e-6);
        let _ = PI;
    }

    #[test]
    fn intensity_combines_emission_falloff_and_map() {
        let mut s = SpotLight::pointing(Vec3::ZERO, Vec3::NEG_Z, 0.5);
        s.intensity = 200.0;
        s.color = Vec3::new(1.0, 0.5, 0.25);
        let light = Light::Spot(s);
        let map = IlluminationMap::uniform(0.5);
        let i = light.intensity_towards(Vec3::NEG_Z, Some(&map));
        assert!((i - Vec3::new(100.0, 50.0, 25.0)).length() < 1e-3);
        let i64 = light.intensity_towards_f64(DVec3::NEG_Z, Some(&map));
        assert!((i64.as_vec3() - i).length() < 1e-3);
        assert_eq!(light.intensity_towards(Vec3::Z, None), Vec3::ZERO);
    }

    #[test]
    fn range_window_follows_gltf() {
        let light = Light::Point(PointLight { range: Some(2.0), ..PointLight::default() });
        assert_eq!(light.range_window(0.0f64), 1.0);
        assert_eq!(light.range_window(2.5f64), 0.0);
        assert!((light.range_window(1.0f64) - (1.0 - 1.0 / 16.0f64).powi(2)).abs() < 1e-15);
    }

    #[test]
    fn validate_rejects_bad_cones() {
        let mut s = SpotLight::default();
        s.inner_angle = s.outer_angle + 0.1;
        assert!(s.validate().is_err());
        s = SpotLight::default();
        s.outer_angle = std::f32::consts::FRAC_PI_2;
        assert!(s.validate().is_err());
        s = SpotLight::default();
        s.intensity = f32::NAN;
        assert!(s.validate().is_err());
        assert!(SpotLight::default().validate().is_ok());
    }
}
