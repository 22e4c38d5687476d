//! The f64 reference integrator: the ground truth behind every error figure in shafts.
//!
//! It evaluates the in-scattering term of eq. (1) along one view ray,
//!
//! I_s = ∫₀^T σ_s F(α) H I(θ,Φ) w(r) e^{−σ(t + r)} / (r² + ε²) dt,
//!
//! with adaptive Gauss–Kronrod quadrature ([`bilby`]) in the angular variable of `docs/model.md`: with b
//! and h the ray's [`LightGeometry`] and h' = √(h² + ε²), substitute t − b = h' tan(2ξ − π/2). Then
//! dt / (r² + ε²) = (2/h') dξ exactly, the integrand is bounded however close the ray passes the light, and for an
//! ideal point light (ε = 0) the phase angle is exactly α = 2ξ and t + r = b + h tan ξ.
//!
//! The integral is split wherever the integrand has a kink or a jump: where the ray crosses the spot's inner and
//! outer cones or the range sphere, and where visibility H changes. Pieces outside the cone or in shadow are
//! dropped before any quadrature. When a ray's angular extent is tiny (it stays far from the light, or its line
//! passes through the light beyond its end) the angular variable would lose precision, and the integral is taken
//! in t instead, where the integrand is then smooth.

use crate::closed_form::angular_limits;
use crate::map::IlluminationMap;
use crate::ray::{LightGeometry, Ray};
use crate::visibility::{Visibility, push_cone_roots, push_quadratic_roots};
use crate::{Light, Medium, ModelError, Phase};
use glam::DVec3;
use std::f64::consts::FRAC_PI_2;

/// Below this distance (metres) between a ray's line and an ideal point light on the ray, I_s is infinite.
pub const MIN_RAY_DISTANCE: f64 = 1e-12;

/// Angular extents (radians of ξ) below which the integral is taken in t.
const MIN_ANGULAR_EXTENT: f64 = 1e-2;

/// Tolerances and budgets of the reference integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSettings {
    /// Relative tolerance on each channel's value. Default 1e-6.
    pub rel_tol: f64,
    /// Absolute tolerance, in the integrand's units. Default 1e-300, which lets all-zero rays converge at once.
    pub abs_tol: f64,
    /// The most integrand evaluations per channel. Default 20 000.
    pub max_evals: usize,
    /// How many points of each ray are tested for visibility changes when the [`Visibility`] cannot report them
    /// exactly. Default 64. Shadows thinner than the spacing can be missed.
    pub visibility_samples: usize,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        Self { rel_tol: 1e-6, abs_tol: 1e-300, max_evals: 20_000, visibility_samples: 64 }
    }
}

/// A light shining in a medium: everything the in-scattering integral depends on except the ray and visibility.
#[derive(Clone, Copy, Debug)]
pub struct LitMedium<'a> {
    /// The light.
    pub light: &'a Light,
    /// Its illumination map, if any.
    pub map: Option<&'a IlluminationMap>,
    /// The medium.
    pub medium: Medium,
    /// The phase function.
    pub phase: Phase,
}

/// The result of an integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// I_s per linear-RGB channel, in the light's intensity units per steradian (cd/m² for candela).
    pub value: DVec3,
    /// Estimated absolute error, the largest over the channels.
    pub error: f64,
    /// Integrand evaluations used.
    pub evaluations: usize,
    /// Whether every channel met the tolerance.
    pub converged: bool,
}

impl Estimate {
    const ZERO: Self = Self { value: DVec3::ZERO, error: 0.0, evaluations: 0, converged: true };
}

#[derive(Clone, Copy, PartialEq)]
enum Variable {
    /// ξ, with t − b = h' tan(2ξ − π/2).
    Angular,
    /// t itself.
    Distance,
}

struct Setup<'a> {
    ray: Ray,
    lit: LitMedium<'a>,
    light_pos: DVec3,
    geometry: LightGeometry,
    /// h' = √(h² + ε²).
    h_reg: f64,
    radius2: f64,
    variable: Variable,
}

impl Setup<'_> {
    fn t_of(&self, u: f64) -> f64 {
        match self.variable {
            Variable::Angular => self.geometry.along + self.h_reg * (2.0 * u - FRAC_PI_2).tan(),
            Variable::Distance => u,
        }
    }

    fn u_of(&self, t: f64) -> f64 {
        match self.variable {
            Variable::Angular => std::f64::consts::FRAC_PI_4 + 0.5 * ((t - self.geometry.along) / self.h_reg).atan(),
            Variable::Distance => t,
        }
    }

    /// Direction from the light to the point at parameter `u` (unit), its distance r, t, and cos α.
    fn point(&self, u: f64) -> (DVec3, f64, f64, f64) {
        let (t, tb) = match self.variable {
            Variable::Angular => {
                let tb = self.h_reg * (2.0 * u - FRAC_PI_2).tan();
                (self.geometry.along + tb, tb)
            }
            Variable::Distance => (u, u - self.geometry.along),
        };
        let h = self.geometry.distance;
        let offset = tb * self.ray.direction - h * self.geometry.towards_light;
        let r = tb.hypot(h);
        if r > 0.0 {
            (offset / r, r, t, -tb / r)
        } else {
            (self.lit.light.orientation_f64() * DVec3::NEG_Z, 0.0, t, 1.0)
        }
    }

    /// Whether the light reaches the point at parameter `u` at all, ignoring visibility.
    fn geometrically_lit(&self, u: f64) -> bool {
        let (dir, r, _, _) = self.point(u);
        let local = self.lit.light.orientation_f64().inverse() * dir;
        self.lit.light.angular_factor_f64(local) > 0.0 && self.lit.light.range_window(r) > 0.0
    }

    fn is_lit(&self, visibility: &(impl Visibility + ?Sized), u: f64) -> bool {
        visibility.is_lit(self.ray.at(self.t_of(u)))
    }

    /// The integrand at parameter `u` for one channel (or the grey channel when `channel` is 0 of a mono map).
    fn integrand(&self, u: f64, channel: usize) -> f64 {
        let (dir, r, t, cos_alpha) = self.point(u);
        let light = self.lit.light;
        let local = light.orientation_f64().inverse() * dir;
        let falloff = light.angular_factor_f64(local);
        if falloff <= 0.0 {
            return 0.0;
        }
        let modulation = match self.lit.map {
            Some(map) => light.map_uv_f64(local).map_or(0.0, |uv| map.sample_f64(uv)[channel]),
            None => 1.0,
        };
        let medium = &self.lit.medium;
        let sigma = f64::from(medium.extinction);
        let attenuation = if medium.volumes.is_bounded() {
            // σ_s scales with the density here (the integral's σ_s factor is the medium's own).
            let point = self.ray.at(t);
            let tau = medium.volumes.optical_length(self.ray.origin, self.ray.direction, 0.0, t)
                + medium.volumes.optical_length_between(self.light_pos, point);
            (-sigma * tau).exp() * medium.volumes.density_at(point)
        } else {
            (-sigma * (t + r)).exp()
        };
        let value = self.lit.phase.eval(cos_alpha) * falloff * modulation * light.range_window(r) * attenuation;
        match self.variable {
            Variable::Angular => value,
            Variable::Distance => value / (r * r + self.radius2),
        }
    }
}

/// I_s along `ray`, for `lit`, with visibility `visibility`: the value per channel and an error estimate.
///
/// # Errors
///
/// [`ModelError::InvalidRay`] for a non-finite ray, a zero direction or a negative length;
/// [`ModelError::RayThroughLight`] when the segment passes within [`MIN_RAY_DISTANCE`] of an ideal point light
/// (radius 0), where I_s is infinite; [`ModelError::Quadrature`] for unusable settings.
pub fn in_scattering<V: Visibility + ?Sized>(
    ray: &Ray,
    lit: &LitMedium<'_>,
    visibility: &V,
    settings: &ReferenceSettings,
) -> Result<Estimate, ModelError> {
    let direction = ray.direction.try_normalize();
    let (Some(direction), true, true) =
        (direction, ray.origin.is_finite(), ray.length.is_finite() && ray.length >= 0.0)
    else {
        return Err(ModelError::InvalidRay);
    };
    let ray = Ray { direction, ..*ray };
    let emission = lit.light.emission().as_dvec3();
    let sigma_s = f64::from(lit.medium.scattering);
    if ray.length == 0.0 || sigma_s == 0.0 || emission == DVec3::ZERO {
        return Ok(Estimate::ZERO);
    }
    let Some(light_pos) = lit.light.position() else {
        return directional(&ray, lit, visibility, settings);
    };
    let light_pos = light_pos.as_dvec3();
    let geometry = LightGeometry::new(&ray, light_pos);
    let radius = f64::from(lit.light.radius());
    let h_reg = geometry.distance.hypot(radius);
    let (b, length) = (geometry.along, ray.length);
    if h_reg < MIN_RAY_DISTANCE && (0.0..=length).contains(&b) {
        return Err(ModelError::RayThroughLight { distance: geometry.distance });
    }
    let angular_extent = if h_reg > 0.0 {
        let (xi0, xi1) = angular_limits(b, h_reg, length);
        xi1 - xi0
    } else {
        0.0
    };
    let variable = if angular_extent >= MIN_ANGULAR_EXTENT { Variable::Angular } else { Variable::Distance };
    let setup = Setup { ray, lit: *lit, light_pos, geometry, h_reg, radius2: radius * radius, variable };

    // Geometric breaks, in t.
    let mut breaks = vec![0.0, length];
    if let Light::Spot(spot) = lit.light {
        let axis = lit.light.orientation_f64() * DVec3::NEG_Z;
        for angle in [spot.inner_angle, spot.outer_angle] {
            let c = f64::from(angle).cos();
            push_cone_roots(&ray, light_pos, axis, c * c, 0.0, length, &mut breaks);
        }
    }
    if let Some(range) = lit.light.range() {
        let w = ray.origin - setup.light_pos;
        let range = f64::from(range);
        push_quadratic_roots(1.0, 2.0 * w.dot(direction), w.length_squared() - range * range, 0.0, length, &mut breaks);
    }
    if variable == Variable::Distance && b > 0.0 && b < length {
        breaks.push(b);
    }
    let volumes = &lit.medium.volumes;
    if volumes.is_bounded() {
        if volumes.span(ray.origin, direction, 0.0, length).is_none() {
            return Ok(Estimate::ZERO);
        }
        volumes.push_boundaries(ray.origin, direction, 0.0, length, &mut breaks);
    }
    let mut pieces = pieces_in_u(&setup, &mut breaks);
    pieces.retain(|&(ua, ub)| {
        let mid = 0.5 * (ua + ub);
        setup.geometrically_lit(mid) && (!volumes.is_bounded() || volumes.density_at(ray.at(setup.t_of(mid))) > 0.0)
    });
    if pieces.is_empty() {
        return Ok(Estimate::ZERO);
    }

    // Visibility breaks, exact where the visibility knows them, else found by sampling and bisection.
    let mut shadow_breaks = Vec::new();
    let total: f64 = pieces.iter().map(|(a, b)| b - a).sum();
    for &(ua, ub) in &pieces {
        let (ta, tb) = (setup.t_of(ua), setup.t_of(ub));
        let mut exact = Vec::new();
        if visibility.transitions(&ray, ta.min(tb), ta.max(tb), &mut exact) {
            shadow_breaks.extend(exact);
            continue;
        }
        let n = ((settings.visibility_samples as f64 * (ub - ua) / total).ceil() as usize).max(2);
        let mut found = Vec::new();
        sampled_transitions(ua, ub, n, |u| setup.is_lit(visibility, u), &mut found);
        shadow_breaks.extend(found.into_iter().map(|u| setup.t_of(u)));
    }
    if !shadow_breaks.is_empty() {
        for &(ua, ub) in &pieces {
            breaks.push(setup.t_of(ua));
            breaks.push(setup.t_of(ub));
        }
        breaks.extend(shadow_breaks.into_iter().filter(|t| *t > 0.0 && *t < length));
        let active = pieces;
        pieces = pieces_in_u(&setup, &mut breaks);
        pieces.retain(|&(ua, ub)| {
            let mid = 0.5 * (ua + ub);
            active.iter().any(|&(a, b)| mid > a && mid < b)
        });
    }
    pieces.retain(|&(ua, ub)| setup.is_lit(visibility, 0.5 * (ua + ub)));
    if pieces.is_empty() {
        return Ok(Estimate::ZERO);
    }

    // Integrate the lit pieces as one concatenated interval s ∈ [0, L], so the tolerance is global.
    let mut offsets = Vec::with_capacity(pieces.len() + 1);
    let mut acc = 0.0;
    offsets.push(0.0);
    for &(ua, ub) in &pieces {
        acc += ub - ua;
        offsets.push(acc);
    }
    let integrate_channel = |channel: usize| {
        let f = |s: f64| {
            let i = offsets.partition_point(|&o| o <= s).clamp(1, pieces.len()) - 1;
            let u = (pieces[i].0 + (s - offsets[i])).min(pieces[i].1);
            setup.integrand(u, channel)
        };
        let interior: Vec<f64> = offsets[1..offsets.len() - 1].to_vec();
        bilby::AdaptiveIntegrator::default()
            .with_pair(bilby::GKPair::G10K21)
            .with_rel_tol(settings.rel_tol)
            .with_abs_tol(settings.abs_tol)
            .with_max_evals(settings.max_evals.max(21 * (pieces.len() + 1)))
            .integrate_with_breaks(0.0, acc, &interior, f)
            .map_err(|e| ModelError::Quadrature(e.to_string()))
    };
    let scale = sigma_s
        * match variable {
            Variable::Angular => 2.0 / h_reg,
            Variable::Distance => 1.0,
        };
    let mono = lit.map.is_none_or(IlluminationMap::is_monochrome);
    let mut estimate = Estimate::ZERO;
    if mono {
        let r = integrate_channel(0)?;
        estimate.value = emission * (scale * r.value);
        estimate.error = emission.max_element() * scale * r.error_estimate;
        estimate.evaluations = r.num_evals;
        estimate.converged = r.converged || r.roundoff_limited;
    } else {
        for c in 0..3 {
            let r = integrate_channel(c)?;
            estimate.value[c] = emission[c] * scale * r.value;
            estimate.error = estimate.error.max(emission[c] * scale * r.error_estimate);
            estimate.evaluations += r.num_evals;
            estimate.converged &= r.converged || r.roundoff_limited;
        }
    }
    Ok(estimate)
}

/// I_s of a directional light: ∫ σ_s(t) F(α) H E e^{−τ_view(t) − τ_sun(t)} dt with α fixed by the ray and the
/// light's direction, split where the ray enters or leaves a volume and where H changes, integrated in t.
fn directional<V: Visibility + ?Sized>(
    ray: &Ray,
    lit: &LitMedium<'_>,
    visibility: &V,
    settings: &ReferenceSettings,
) -> Result<Estimate, ModelError> {
    let medium = &lit.medium;
    let volumes = &medium.volumes;
    let light_direction = lit.light.orientation_f64() * DVec3::NEG_Z;
    let Some([t0, t1]) = volumes.span(ray.origin, ray.direction, 0.0, ray.length) else {
        return Ok(Estimate::ZERO);
    };
    if !volumes.is_bounded() && medium.extinction > 0.0 {
        // The light crossed an infinite medium: nothing arrives.
        return Ok(Estimate::ZERO);
    }
    let mut breaks = vec![t0, t1];
    volumes.push_boundaries(ray.origin, ray.direction, t0, t1, &mut breaks);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let mut pieces: Vec<(f64, f64)> = breaks
        .windows(2)
        .filter(|w| w[1] > w[0] && volumes.density_at(ray.at(0.5 * (w[0] + w[1]))) > 0.0)
        .map(|w| (w[0], w[1]))
        .collect();
    // Visibility changes: exact where the visibility knows them, else sampled and bisected.
    let total: f64 = pieces.iter().map(|(a, b)| b - a).sum();
    let mut lit_pieces = Vec::new();
    for &(a, b) in &pieces {
        let mut cuts = vec![a, b];
        let mut exact = Vec::new();
        if visibility.transitions(ray, a, b, &mut exact) {
            cuts.extend(exact.into_iter().filter(|t| *t > a && *t < b));
        } else {
            let n = ((settings.visibility_samples as f64 * (b - a) / total.max(1e-300)).ceil() as usize).max(2);
            sampled_transitions(a, b, n, |t| visibility.is_lit(ray.at(t)), &mut cuts);
        }
        cuts.sort_by(f64::total_cmp);
        lit_pieces.extend(
            cuts.windows(2)
                .filter(|w| w[1] > w[0] && visibility.is_lit(ray.at(0.5 * (w[0] + w[1]))))
                .map(|w| (w[0], w[1])),
        );
    }
    pieces = lit_pieces;
    if pieces.is_empty() {
        return Ok(Estimate::ZERO);
    }
    let sigma_t = f64::from(medium.extinction);
    let cos_alpha = light_direction.dot(-ray.direction);
    let phase = lit.phase.eval(cos_alpha);
    let integrand = |t: f64| {
        let point = ray.at(t);
        let tau_view = sigma_t * volumes.optical_length(ray.origin, ray.direction, 0.0, t);
        volumes.density_at(point) * (-tau_view).exp() * medium.transmittance_from_infinity(point, light_direction)
    };
    let mut value = 0.0;
    let mut error = 0.0;
    let mut evaluations = 0;
    let mut converged = true;
    for &(a, b) in &pieces {
        let r = bilby::AdaptiveIntegrator::default()
            .with_pair(bilby::GKPair::G10K21)
            .with_rel_tol(settings.rel_tol)
            .with_abs_tol(settings.abs_tol)
            .with_max_evals(settings.max_evals.max(21))
            .integrate(a, b, integrand)
            .map_err(|e| ModelError::Quadrature(e.to_string()))?;
        value += r.value;
        error += r.error_estimate;
        evaluations += r.num_evals;
        converged &= r.converged || r.roundoff_limited;
    }
    let scale = f64::from(medium.scattering) * phase;
    let emission = lit.light.emission().as_dvec3();
    Ok(Estimate {
        value: emission * scale * value,
        error: emission.max_element() * scale * error,
        evaluations,
        converged,
    })
}

/// Pushes onto `out` each place in [lo, hi] where `is_lit` changes between `n` + 1 evenly spaced samples, located
/// by bisection to the variable's precision. Changes that come and go between two samples are missed.
fn sampled_transitions(lo: f64, hi: f64, n: usize, is_lit: impl Fn(f64) -> bool, out: &mut Vec<f64>) {
    let (mut prev, mut prev_lit) = (lo, is_lit(lo));
    for i in 1..=n {
        let x = lo + (hi - lo) * i as f64 / n as f64;
        let lit_here = is_lit(x);
        if lit_here != prev_lit {
            let (mut a, mut b) = (prev, x);
            for _ in 0..64 {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                if is_lit(mid) == prev_lit { a = mid } else { b = mid }
            }
            out.push(0.5 * (a + b));
        }
        (prev, prev_lit) = (x, lit_here);
    }
}

/// Sorts `breaks` (in t), drops near-duplicates, and returns the pieces between them in the integration variable,
/// each with positive width.
fn pieces_in_u(setup: &Setup<'_>, breaks: &mut Vec<f64>) -> Vec<(f64, f64)> {
    breaks.retain(|t| t.is_finite());
    breaks.sort_by(f64::total_cmp);
    let us: Vec<f64> = breaks.iter().map(|&t| setup.u_of(t)).collect();
    breaks.clear();
    us.windows(2).filter(|w| w[1] > w[0]).map(|w| (w[0], w[1])).collect()
}

/// I_s with no shadows; see [`in_scattering`].
pub fn in_scattering_unshadowed(
    ray: &Ray,
    lit: &LitMedium<'_>,
    settings: &ReferenceSettings,
) -> Result<Estimate, ModelError> {
    in_scattering(ray, lit, &crate::visibility::Unoccluded, settings)
}
