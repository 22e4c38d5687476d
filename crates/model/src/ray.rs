//! View rays and their geometry relative to a light.

use glam::DVec3;

/// A view ray in f64: it starts at the camera `origin`, runs along the unit `direction`, and ends after `length`
/// metres, on a surface or at the far plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// The camera position, metres.
    pub origin: DVec3,
    /// Unit direction.
    pub direction: DVec3,
    /// T, the distance to the surface the ray ends on, metres.
    pub length: f64,
}

impl Ray {
    /// A ray from `origin` through `target`, ending there.
    pub fn between(origin: DVec3, target: DVec3) -> Self {
        let offset = target - origin;
        let length = offset.length();
        Self { origin, direction: if length > 0.0 { offset / length } else { DVec3::NEG_Z }, length }
    }

    /// The point `t` metres along the ray.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.direction * t
    }
}

/// Where a ray passes a light: the quantities of the angular change of variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightGeometry {
    /// b = d·(s − o): distance along the ray to the point nearest the light (negative when that point lies behind
    /// the camera).
    pub along: f64,
    /// h: distance from the light to the ray's line, computed as |(s − o) × d| so that it never cancels.
    pub distance: f64,
    /// Unit vector from the ray's nearest point towards the light, perpendicular to the ray; any perpendicular when
    /// the ray's line passes through the light.
    pub towards_light: DVec3,
}

impl LightGeometry {
    /// The geometry of `ray` relative to a light at `light` (camera-relative arithmetic throughout).
    pub fn new(ray: &Ray, light: DVec3) -> Self {
        let v = light - ray.origin;
        let along = ray.direction.dot(v);
        let distance = v.cross(ray.direction).length();
        let perpendicular = v - along * ray.direction;
        let towards_light = perpendicular.try_normalize().unwrap_or_else(|| ray.direction.any_orthonormal_vector());
        Self { along, distance, towards_light }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_is_stable_far_from_the_light() {
        // Far along the ray, |s−o|² − b² would cancel; the cross product does not.
        let ray = Ray { origin: DVec3::ZERO, direction: DVec3::X, length: 1e7 };
        let g = LightGeometry::new(&ray, DVec3::new(1e6, 1e-3, 0.0));
        assert!((g.distance - 1e-3).abs() < 1e-12);
        assert!((g.along - 1e6).abs() < 1e-9);
        assert!((g.towards_light - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn between_builds_a_unit_ray() {
        let r = Ray::between(DVec3::ZERO, DVec3::new(3.0, 4.0, 0.0));
        assert_eq!(r.length, 5.0);
        assert!((r.at(5.0) - DVec3::new(3.0, 4.0, 0.0)).length() < 1e-12);
    }
}
