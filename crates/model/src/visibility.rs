//! Visibility H: whether a point in the medium sees the light. It is what cuts shadow volumes into the beam.

use crate::ray::Ray;
use glam::DVec3;

/// Visibility of points from the light, for the reference integrator.
///
/// The integrator needs to know where H changes along a ray, so that it can split the integral there (an unsplit
/// shadow edge costs several percent of error). An implementation that knows the transitions exactly reports them
/// from [`Visibility::transitions`]; otherwise the integrator finds them by sampling [`Visibility::is_lit`] and
/// bisecting, which can miss shadows thinner than the sample spacing.
pub trait Visibility {
    /// Whether `point` (world space, metres) is lit: the segment from it to the light is unobstructed.
    fn is_lit(&self, point: DVec3) -> bool;

    /// Pushes onto `out` every ray parameter in `(t0, t1)` where H may change, and returns `true`; or returns
    /// `false` (the default) when the transitions are unknown. Extra parameters where H does not change are
    /// harmless.
    fn transitions(&self, _ray: &Ray, _t0: f64, _t1: f64, _out: &mut Vec<f64>) -> bool {
        false
    }
}

/// Nothing casts shadows: H = 1 everywhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct Unoccluded;

impl Visibility for Unoccluded {
    fn is_lit(&self, _point: DVec3) -> bool {
        true
    }

    fn transitions(&self, _ray: &Ray, _t0: f64, _t1: f64, _out: &mut Vec<f64>) -> bool {
        true
    }
}

/// Any `Fn(DVec3) -> bool` is a visibility whose transitions are found by sampling.
impl<F: Fn(DVec3) -> bool> Visibility for F {
    fn is_lit(&self, point: DVec3) -> bool {
        self(point)
    }
}

/// An opaque ball in front of a light, with exact shadow transitions: a test oracle for shadowed rays.
#[derive(Clone, Copy, Debug)]
pub struct SphereOccluder {
    /// The light's position.
    pub light: DVec3,
    /// The ball's centre.
    pub center: DVec3,
    /// The ball's radius.
    pub radius: f64,
}

impl Visibility for SphereOccluder {
    fn is_lit(&self, point: DVec3) -> bool {
        // Does the segment light → point meet the ball? Minimise |light + s (point − light) − centre| on s ∈ [0, 1].
        let seg = point - self.light;
        let len2 = seg.length_squared();
        let s = if len2 > 0.0 { ((self.center - self.light).dot(seg) / len2).clamp(0.0, 1.0) } else { 0.0 };
        (self.light + seg * s - self.center).length_squared() > self.radius * self.radius
    }

    fn transitions(&self, ray: &Ray, t0: f64, t1: f64, out: &mut Vec<f64>) -> bool {
        // H changes where the ray crosses the ball's surface or the tangent cone from the light.
        let w = ray.origin - self.center;
        push_quadratic_roots(
            ray.direction.length_squared(),
            2.0 * w.dot(ray.direction),
            w.length_squared() - self.radius * self.radius,
            t0,
            t1,
            out,
        );
        let axis_vec = self.center - self.light;
        let dist = axis_vec.length();
        if dist > self.radius {
            let axis = axis_vec / dist;
            let cos2 = 1.0 - (self.radius / dist).powi(2);
            push_cone_roots(ray, self.light, axis, cos2, t0, t1, out);
        }
        true
    }
}

/// Roots of a t² + b t + c = 0 inside (t0, t1), computed without cancellation.
pub(crate) fn push_quadratic_roots(a: f64, b: f64, c: f64, t0: f64, t1: f64, out: &mut Vec<f64>) {
    let mut push = |t: f64| {
        if t.is_finite() && t > t0 && t < t1 {
            out.push(t);
        }
    };
    if a.abs() <= 1e-300 {
        if b != 0.0 {
            push(-c / b);
        }
        return;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return;
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q != 0.0 {
        push(q / a);
        push(c / q);
    } else {
        push(0.0);
    }
}

/// Parameters where `ray` crosses the double cone with apex `apex`, unit `axis` and cos² of its half-angle `cos2`.
pub(crate) fn push_cone_roots(ray: &Ray, apex: DVec3, axis: DVec3, cos2: f64, t0: f64, t1: f64, out: &mut Vec<f64>) {
    // ((w + t d)·a)² = cos² |w + t d|²
    let w = ray.origin - apex;
    let (wa, da) = (w.dot(axis), ray.direction.dot(axis));
    let a = da * da - cos2 * ray.direction.length_squared();
    let b = 2.0 * (wa * da - cos2 * w.dot(ray.direction));
    let c = wa * wa - cos2 * w.length_squared();
    push_quadratic_roots(a, b, c, t0, t1, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_shadow_is_behind_the_ball() {
        let occ = SphereOccluder { light: DVec3::new(0.0, 5.0, 0.0), center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
        assert!(!occ.is_lit(DVec3::ZERO));
        assert!(occ.is_lit(DVec3::new(2.0, 0.0, 0.0)));
        assert!(occ.is_lit(DVec3::new(0.0, 4.0, 0.0)));
        assert!(!occ.is_lit(DVec3::new(0.0, 2.4, 0.0)));
    }

    #[test]
    fn sphere_transitions_bracket_the_shadow() {
        let occ = SphereOccluder { light: DVec3::new(0.0, 5.0, 0.0), center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
        // A horizontal ray at y = 0 crosses the shadow cone at |x| = 5 tan(asin(R / 2.5)).
        let ray = Ray { origin: DVec3::new(-3.0, 0.0, 0.0), direction: DVec3::X, length: 6.0 };
        let mut out = Vec::new();
        assert!(occ.transitions(&ray, 0.0, 6.0, &mut out));
        out.sort_by(f64::total_cmp);
        let half = 5.0 * (0.2f64).asin().tan();
        assert_eq!(out.len(), 2);
        assert!((out[0] - (3.0 - half)).abs() < 1e-12 && (out[1] - (3.0 + half)).abs() < 1e-12);
        assert!(occ.is_lit(ray.at(out[0] - 1e-9)) && !occ.is_lit(ray.at(out[0] + 1e-9)));
    }

    #[test]
    fn quadratic_roots_are_accurate() {
        let mut out = Vec::new();
        push_quadratic_roots(1.0, -1e8, 1.0, 0.0, f64::INFINITY, &mut out);
        out.sort_by(f64::total_cmp);
        assert!((out[0] - 1e-8).abs() < 1e-20 && (out[1] - 1e8).abs() < 1e-4);
    }
}
