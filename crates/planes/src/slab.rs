//! Exact slab weights: the integral of the unshadowed factors over one plane's slab, along one view ray.
//!
//! For a vertex on plane k, whose slab spans view depths [z⁻, z⁺], its view ray (unit direction d from the camera)
//! crosses the slab over t ∈ [t₀, t₁] = [z⁻, z⁺] / cos ψ, ψ the ray's angle to the view axis: the planes are
//! parallel to the image plane, so a slab is longer along oblique rays. The slab weight is
//!
//! W = σ_s ∫_{t₀}^{t₁} F(α) e^{−σ(t + r)} w(r) / (r² + ε²) dt,
//!
//! the part of the in-scattering integral of eq. (1) that the fragment shader does not supply (it multiplies by
//! I(θ,Φ) and H at the plane). With b and h the ray's [`shafts_model::LightGeometry`] and h' = √(h² + ε²), the
//! substitution t − b = h' tan(2ξ − π/2) of `docs/model.md` ("The angular variable") turns dt / (r² + ε²) into (2/h') dξ, so
//!
//! W = σ_s (2/h') ∫_{ξ₀}^{ξ₁} F(α) A(ξ) dξ,  A = e^{−σ(t + r)} w(r),  ξ = π/4 + ½ atan((t − b)/h').
//!
//! - **The unattenuated factor in closed form.** For Nishita and isotropic phases and an ideal point light,
//!   α = 2ξ exactly and Φ = ∫F(2ξ) dξ is elementary ([`shafts_model::phase::angular_integral`], the reduction
//!   formula for ∫cos¹⁶).
//! - **The attenuation inside, by a few-point rule.** A varies slowly along the ray (by at most e^{−2σΔt} over a
//!   slab), but in ξ it is steep at the ends of a slab that passes close to the light, where t runs far from b.
//!   Its phase-weighted mean is therefore estimated in a third variable, v = asinh((t − b)/h), in which both A
//!   and the weight are smooth however small h is: dt / (r² + ε²) = J dv with J = h cosh v / (h² sinh² v + h'²)
//!   (= sech v / h for ε = 0), and the phase angle, which turns over |t − b| ~ h, turns over |v| ~ 1.
//!   Gauss–Legendre on pieces of at most [`SlabSettings::max_piece`] in v gives
//!   W = σ_s (2/h') Φ · Σ wᵢ F(αᵢ) Aᵢ Jᵢ / Σ wᵢ F(2ξᵢ) Jᵢ. This is exact when A is constant whatever the phase
//!   lobe does within the slab, and the ratio also absorbs the difference between α and 2ξ for a light of radius
//!   ε > 0. For angular widths below 10⁻³ rad the closed form's difference of antiderivatives would cancel, and
//!   the rule's own Σ wᵢ F(2ξᵢ) Jᵢ stands in for (2/h') Φ.
//! - **Henyey–Greenstein** has no closed form: the same rule integrates F A J directly; in v its forward lobe is
//!   as smooth as the rest.
//! - **Far from the light**, where a slab spans less than 0.1 in v (it is short against its distance from the
//!   light), the integrand is smooth in t itself and the same rule is applied in t directly, which is as accurate
//!   (the error falls as (Δt/r)^{2n}) at a fraction of the cost.
//! - Rays closer to the light than [`SlabSettings::min_ray_distance`] are treated as passing at that distance.
//!
//! Measured against the f64 reference integrator (`examples/accuracy.rs`: a point light, slabs 0.07 m long
//! through, beside and away from the ray's nearest point, rays 0.0005 to 0.3 m from the light): the default 3
//! points on pieces of 0.5 err by at most 3·10⁻⁸ (Nishita, σ = 0.5), 4·10⁻⁹ (isotropic, σ = 2) and 4·10⁻⁷
//! (Henyey–Greenstein g = 0.9) relative; 2 points by 4·10⁻⁶, 4·10⁻⁶ and 1.2·10⁻⁴. With one point, which factors
//! the attenuation out at each piece's middle, the closed-form phases err by 0.5% (σ = 0.5) and 1% (σ = 2),
//! whether the slab is one piece or many: so the attenuation is kept inside the integral, not factored out.

use crate::SlabSettings;
use glam::DVec3;
use shafts_model::phase::angular_integral;
use shafts_model::reference::LitMedium;
use shafts_model::{FogVolumes, Light, Phase};
use std::f64::consts::{FRAC_PI_4, PI};

/// Below this width in v = asinh((t − b)/h) a slab is integrated directly in t.
const NARROW: f64 = 0.1;

/// Below this angular width (radians) the closed form is replaced by the rule's own phase integral.
const MIN_CLOSED_FORM_WIDTH: f64 = 1e-3;

/// An n-point Gauss–Legendre rule on [−1, 1], n ≤ 8.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GaussLegendre {
    n: usize,
    nodes: [f64; 8],
    weights: [f64; 8],
}

impl GaussLegendre {
    /// The n-point rule, by Newton's method on the Legendre polynomial (n clamped to 1..=8).
    pub fn new(n: usize) -> Self {
        let n = n.clamp(1, 8);
        let mut nodes = [0.0; 8];
        let mut weights = [0.0; 8];
        for i in 0..n {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                // p1 = P_n(x), p0 = P_{n−1}(x).
                derivative = if n == 1 { 1.0 } else { n as f64 * (x * p1 - p0) / (x * x - 1.0) };
                let step = p1 / derivative;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            nodes[i] = x;
            weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
        }
        Self { n, nodes, weights }
    }
}

/// A slab integrator prepared for one light, medium and phase function.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SlabRule {
    light: Light,
    volumes: FogVolumes,
    light_position: DVec3,
    extinction: f64,
    scattering: f64,
    radius2: f64,
    min_distance: f64,
    phase: Phase,
    closed_form: bool,
    piece: f64,
    rule: GaussLegendre,
}

impl SlabRule {
    pub fn new(lit: &LitMedium<'_>, settings: &SlabSettings) -> Self {
        let closed_form = !matches!(lit.phase, Phase::HenyeyGreenstein { .. });
        let piece = f64::from(settings.max_piece);
        Self {
            light: *lit.light,
            volumes: lit.medium.volumes,
            light_position: crate::apex(lit.light).as_dvec3(),
            extinction: f64::from(lit.medium.extinction),
            scattering: f64::from(lit.medium.scattering),
            radius2: f64::from(lit.light.radius()).powi(2),
            min_distance: f64::from(settings.min_ray_distance),
            phase: lit.phase,
            closed_form,
            piece,
            rule: GaussLegendre::new(settings.points as usize),
        }
    }

    /// The medium the rule integrates.
    pub fn medium(&self) -> shafts_model::Medium {
        shafts_model::Medium {
            extinction: self.extinction as f32,
            scattering: self.scattering as f32,
            volumes: self.volumes,
        }
    }

    /// A(t) = e^{−σ(t + r)} w(r) at distance `t` along the ray (`r` from the light); inside fog volumes the exponent
    /// is σ times the optical lengths of the camera's and the light's paths.
    fn attenuation(&self, origin: DVec3, direction: DVec3, t: f64, r: f64) -> f64 {
        let window = self.light.range_window(r);
        if !self.volumes.is_bounded() {
            return (-self.extinction * (t + r)).exp() * window;
        }
        let point = origin + direction * t;
        let tau = self.volumes.optical_length(origin, direction, 0.0, t)
            + self.volumes.optical_length_between(self.light_position, point);
        (-self.extinction * tau).exp() * window
    }

    /// W over [t0, t1] with the medium's fog volumes: Σᵢ dᵢ W(stretch ∩ boxᵢ); [`SlabRule::weight`] without them.
    /// For a directional light, σ_s F(α) Σᵢ dᵢ ∫ A over each part, A = e^{−σ(τ_view + τ_sun)}, by the rule on up to
    /// four pieces a part.
    pub fn weight_in_volumes(&self, origin: DVec3, direction: DVec3, t0: f64, t1: f64) -> f64 {
        if !self.volumes.is_bounded() {
            return if self.light.is_directional() { 0.0 } else { self.weight(origin, direction, t0, t1) };
        }
        let mut sum = 0.0;
        for volume in self.volumes.as_slice() {
            let Some([a, b]) = volume.line_interval(origin, direction) else { continue };
            let (a, b) = (a.max(t0), b.min(t1));
            if !(b > a) || volume.density == 0.0 {
                continue;
            }
            let part = if self.light.is_directional() {
                self.directional(origin, direction, a, b)
            } else {
                self.weight(origin, direction, a, b)
            };
            sum += f64::from(volume.density) * part;
        }
        sum
    }

    /// σ_s F(α) ∫ e^{−σ(τ_view + τ_sun)} dt over [t0, t1] for a directional light.
    fn directional(&self, origin: DVec3, direction: DVec3, t0: f64, t1: f64) -> f64 {
        let travel = self.light.axis().as_dvec3();
        let phase = self.phase.eval(travel.dot(-direction));
        let pieces = 4;
        let half = 0.5 * (t1 - t0) / f64::from(pieces);
        let mut sum = 0.0;
        for p in 0..pieces {
            let mid = t0 + f64::from(2 * p + 1) * half;
            for k in 0..self.rule.n {
                let t = mid + half * self.rule.nodes[k];
                let point = origin + direction * t;
                let tau = self.volumes.optical_length(origin, direction, 0.0, t)
                    + self.volumes.optical_length(point, -travel, 0.0, f64::INFINITY);
                sum += half * self.rule.weights[k] * (-self.extinction * tau).exp();
            }
        }
        self.scattering * phase * sum
    }

    /// W over t ∈ [t0, t1] along the ray from `origin` in the unit direction `direction`.
    pub fn weight(&self, origin: DVec3, direction: DVec3, t0: f64, t1: f64) -> f64 {
        if !(t1 > t0) || self.scattering == 0.0 {
            return 0.0;
        }
        let v = self.light_position - origin;
        let b = direction.dot(v);
        let mut h = v.cross(direction).length();
        let mut hp = (h * h + self.radius2).sqrt();
        if !(hp >= self.min_distance) {
            // Treat the ray as passing at the minimum distance: r² + ε² = (t − b)² + h'² still holds.
            hp = self.min_distance;
            h = (hp * hp - self.radius2).max(0.0).sqrt();
        }
        // The quadrature variable v = asinh((t − b)/h_v), h_v = h (floored far below h'): in it the phase angle,
        // the weight 1/((t − b)² + h'²) and the attenuation are all smooth.
        let hv = h.max(1e-6 * hp);
        let (va, vb) = (((t0 - b) / hv).asinh(), ((t1 - b) / hv).asinh());
        if vb - va < NARROW {
            // A slab short against its distance from the light: the integrand is smooth in t itself, and one rule
            // in t is as accurate as the closed form, for a fraction of the cost.
            let (mid, half) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
            let mut sum = 0.0;
            for k in 0..self.rule.n {
                let t = mid + half * self.rule.nodes[k];
                let along = t - b;
                let r = along.hypot(h);
                let cos_alpha = if r > 0.0 { -along / r } else { 1.0 };
                let attenuation = self.attenuation(origin, direction, t, r);
                sum +=
                    half * self.rule.weights[k] * self.phase.eval(cos_alpha) * attenuation / (along * along + hp * hp);
            }
            return self.scattering * sum;
        }
        let pieces = ((vb - va) / self.piece).ceil().clamp(1.0, 4096.0);
        let half = 0.5 * (vb - va) / pieces;
        if !(half > 0.0) {
            return 0.0;
        }
        // dt / ((t − b)² + h'²) = J dv, J = h_v cosh v / (h_v² sinh² v + h'²) (= sech v / h' when h_v = h').
        let (mut numerator, mut denominator) = (0.0, 0.0);
        for p in 0..pieces as usize {
            let mid = va + (2 * p + 1) as f64 * half;
            for k in 0..self.rule.n {
                let u = mid + half * self.rule.nodes[k];
                let along = hv * u.sinh();
                let reg = along.hypot(hp);
                let w = half * self.rule.weights[k] * hv * u.cosh() / (reg * reg);
                let r = along.hypot(h);
                let cos_alpha = if r > 0.0 { -along / r } else { 1.0 };
                let attenuation = self.attenuation(origin, direction, b + along, r);
                numerator += w * self.phase.eval(cos_alpha) * attenuation;
                if self.closed_form {
                    // The closed form's phase angle: cos 2ξ = −(t − b) / √((t − b)² + h'²).
                    denominator += w * self.phase.eval(-along / reg);
                }
            }
        }
        let integral = if self.closed_form {
            if denominator > 0.0 {
                let (ua, ub) = ((t0 - b) / hp, (t1 - b) / hp);
                // atan(ub) − atan(ua) without cancellation.
                let width = 0.5 * (ub - ua).atan2(1.0 + ua * ub);
                let xi0 = FRAC_PI_4 + 0.5 * ua.atan();
                let exact = if width > MIN_CLOSED_FORM_WIDTH {
                    angular_integral(&self.phase, xi0, xi0 + width).map(|phi| 2.0 / hp * phi)
                } else {
                    None
                };
                exact.unwrap_or(denominator) * numerator / denominator
            } else {
                0.0
            }
        } else {
            numerator
        };
        self.scattering * integral
    }
}

/// The slab weight W for `lit` over t ∈ [t0, t1] along the ray from `origin` in `direction` (normalised here):
/// see the [module docs](self). Multiplied by the light's I(θ,Φ) and visibility H it approximates that stretch's
/// share of the in-scattering integral; with them constant (a point light without a map, unshadowed) it is that
/// share, to the quadrature's accuracy. Returns 0 for an empty interval or a zero direction.
pub fn slab_weight(
    lit: &LitMedium<'_>,
    settings: &SlabSettings,
    origin: DVec3,
    direction: DVec3,
    t0: f64,
    t1: f64,
) -> f64 {
    let Some(direction) = direction.try_normalize() else {
        return 0.0;
    };
    SlabRule::new(lit, settings).weight_in_volumes(origin, direction, t0, t1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shafts_model::reference::{ReferenceSettings, in_scattering_unshadowed};
    use shafts_model::{Medium, PointLight, Ray};

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in 1..=8 {
            let rule = GaussLegendre::new(n);
            let total: f64 = rule.weights[..n].iter().sum();
            assert!((total - 2.0).abs() < 1e-14, "n = {n}: weights sum to {total}");
            for degree in 0..2 * n {
                let q: f64 = (0..n).map(|k| rule.weights[k] * rule.nodes[k].powi(degree as i32)).sum();
                let exact = if degree % 2 == 1 { 0.0 } else { 2.0 / (degree as f64 + 1.0) };
                assert!((q - exact).abs() < 1e-13, "n = {n}, x^{degree}: {q} vs {exact}");
            }
        }
    }

    /// The reference over [t0, t1] of a ray: the ray restarted at t0, times the transmittance of [0, t0].
    fn reference(lit: &LitMedium<'_>, origin: DVec3, d: DVec3, t0: f64, t1: f64) -> f64 {
        let ray = Ray { origin: origin + d * t0, direction: d, length: t1 - t0 };
        let settings = ReferenceSettings { rel_tol: 1e-10, max_evals: 200_000, ..ReferenceSettings::default() };
        let e = in_scattering_unshadowed(&ray, lit, &settings).unwrap();
        e.value.x * (-f64::from(lit.medium.extinction) * t0).exp() / f64::from(lit.light.emission().x)
    }

    #[test]
    fn slab_weight_matches_the_reference() {
        let origin = DVec3::new(0.0, 1.5, 6.0);
        let light_pos = DVec3::new(0.3, 1.2, 0.0);
        let to_light = (light_pos - origin).normalize();
        let side = to_light.cross(DVec3::Y).normalize();
        let cases: [(Phase, f32, f32); 6] = [
            (Phase::nishita_normalized(), 0.5, 0.0),
            (Phase::Nishita { k: 30.0 }, 0.1, 0.0),
            (Phase::Isotropic, 2.0, 0.0),
            (Phase::HenyeyGreenstein { g: 0.5 }, 0.5, 0.0),
            (Phase::HenyeyGreenstein { g: -0.8 }, 0.3, 0.0),
            (Phase::nishita_normalized(), 0.5, 0.01),
        ];
        for (phase, sigma, radius) in cases {
            let light = Light::Point(PointLight {
                position: light_pos.as_vec3(),
                radius,
                range: Some(9.0),
                ..PointLight::default()
            });
            let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(sigma), phase };
            let settings = SlabSettings::default();
            for h in [0.0005, 0.003, 0.01, 0.05, 0.3] {
                let d = (light_pos + side * h - origin).normalize();
                let b = (light_pos - origin).dot(d);
                // Slabs centred on the nearest point, off centre, and away from the light (the last two narrow in v).
                let slabs = [
                    (b - 0.035, b + 0.035),
                    (b - 0.01, b + 0.06),
                    (b + 0.2, b + 0.27),
                    (b + 0.6, b + 0.67),
                    (b - 2.0, b - 1.9),
                ];
                for (t0, t1) in slabs {
                    let w = slab_weight(&lit, &settings, origin, d, t0, t1);
                    let truth = reference(&lit, origin, d, t0, t1);
                    let err = (w / truth - 1.0).abs();
                    let tol = 1e-5;
                    assert!(err < tol, "{phase:?} σ={sigma} ε={radius} h={h} [{t0}, {t1}]: {w} vs {truth} ({err:e})");
                }
            }
        }
    }

    #[test]
    fn slab_weights_are_additive() {
        let light = Light::Point(PointLight { position: glam::Vec3::new(0.0, 0.0, -3.0), ..PointLight::default() });
        let lit =
            LitMedium { light: &light, map: None, medium: Medium::uniform(0.4), phase: Phase::Nishita { k: 1.0 } };
        let s = SlabSettings::default();
        let d = DVec3::new(0.002, 0.0, -1.0).normalize();
        let whole = slab_weight(&lit, &s, DVec3::ZERO, d, 2.9, 3.1);
        let parts = slab_weight(&lit, &s, DVec3::ZERO, d, 2.9, 3.0) + slab_weight(&lit, &s, DVec3::ZERO, d, 3.0, 3.1);
        assert!((whole / parts - 1.0).abs() < 1e-9, "{whole} vs {parts}");
        assert_eq!(slab_weight(&lit, &s, DVec3::ZERO, d, 3.0, 3.0), 0.0);
        assert_eq!(slab_weight(&lit, &s, DVec3::ZERO, DVec3::ZERO, 2.0, 3.0), 0.0);
    }

    #[test]
    fn through_the_light_is_finite() {
        let light = Light::Point(PointLight { position: glam::Vec3::new(0.0, 0.0, -3.0), ..PointLight::default() });
        let lit =
            LitMedium { light: &light, map: None, medium: Medium::uniform(0.4), phase: Phase::nishita_normalized() };
        let s = SlabSettings::default();
        let w = slab_weight(&lit, &s, DVec3::ZERO, DVec3::NEG_Z, 2.9, 3.1);
        assert!(w.is_finite() && w > 0.0);
        // It is the value for a ray passing at min_ray_distance.
        let at = slab_weight(&lit, &s, DVec3::ZERO, DVec3::new(1e-4 / 3.0, 0.0, -1.0), 2.9, 3.1);
        assert!((w / at - 1.0).abs() < 1e-3, "{w} vs {at}");
    }
}
