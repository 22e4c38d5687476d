//! The surface term of eq. (1), I_o: the radiance a surface sends towards the camera, before β(T) attenuates it.
//!
//! Surfaces follow glTF 2.0's metallic-roughness material (the glTF specification, Appendix B):
//!
//! - base colour c, metallic m, perceptual roughness ρ, α = ρ²; F₀ = lerp(0.04, c, m);
//! - Fresnel (Schlick) F = F₀ + (1 − F₀)(1 − v·h)⁵;
//! - f_diffuse = (1 − F) (1 − m) c / π;
//! - f_specular = F D V, with the GGX distribution D = α² / (π ((n·h)²(α² − 1) + 1)²) and the height-correlated
//!   Smith visibility V = ½ / (n·l √((n·v)²(1 − α²) + α²) + n·v √((n·l)²(1 − α²) + α²)).
//!
//! Under one punctual light of irradiance E (measured perpendicular to the light, so lux for candela at 1 m),
//! I_o = (f_diffuse + f_specular) (n·l) E ([`reflectance`] is everything but E); plus, once per frame, the
//! emission and an ambient [`AMBIENT`] × c. Emissive surfaces light nothing but themselves: they are not lights
//! of the medium.
//!
//! Roughness is clamped to [`MIN_ROUGHNESS`], so that D stays finite for a mirror (ρ = 0); n·v is clamped to
//! [`MIN_COS_VIEW`], as interpolated normals can face a little away from a viewer who sees the triangle's front.
//! Within those clamps, for unit vectors and factors in [0, 1], every result is finite and ≥ 0.

use num_traits::Float;

/// The ambient light on surfaces, as a fraction of their base colour (radiance per unit base colour): a stand-in
/// for light that bounces around a scene, which shafts does not trace.
pub const AMBIENT: f32 = 0.02;

/// The smallest perceptual roughness used (α ≥ 0.002): smaller values, a mirror's 0 among them, are clamped.
pub const MIN_ROUGHNESS: f32 = 0.045;

/// The smallest n·v used.
pub const MIN_COS_VIEW: f32 = 1e-4;

/// A surface's material: glTF's metallic-roughness model with emission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMaterial {
    /// Linear RGB base colour c, each in [0, 1].
    pub base_color: [f32; 3],
    /// Metallic m, in [0, 1].
    pub metallic: f32,
    /// Perceptual roughness ρ, in [0, 1].
    pub roughness: f32,
    /// Emitted radiance, linear RGB, ≥ 0, in the lights' units per steradian per m² (cd/m² for candela lights).
    pub emissive: [f32; 3],
}

impl Default for SurfaceMaterial {
    /// glTF's default material is metallic; this default is a white, fully rough dielectric, which is what most
    /// scenes mean by "no material".
    fn default() -> Self {
        Self { base_color: [1.0; 3], metallic: 0.0, roughness: 1.0, emissive: [0.0; 3] }
    }
}

fn dot<F: Float>(a: [F; 3], b: [F; 3]) -> F {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn lit<F: Float>(v: f32) -> F {
    F::from(v).unwrap_or_else(F::zero)
}

/// (f_diffuse + f_specular) (n·l): multiplied by a light's perpendicular irradiance, the radiance the surface
/// reflects towards the viewer. `n` is the unit shading normal (facing the viewer's side), `l` the unit direction to
/// the light, `v` the unit direction to the viewer. Zero when the light is behind the surface (n·l ≤ 0). The same
/// sum as `surface_reflectance` in the renderer's `model.wgsl`.
pub fn reflectance<F: Float>(base_color: [F; 3], metallic: F, roughness: F, n: [F; 3], l: [F; 3], v: [F; 3]) -> [F; 3] {
    let zero = F::zero();
    let one = F::one();
    let n_dot_l = dot(n, l);
    // NaN counts as behind.
    if n_dot_l.partial_cmp(&zero) != Some(std::cmp::Ordering::Greater) {
        return [zero; 3];
    }
    let n_dot_v = dot(n, v).max(lit(MIN_COS_VIEW));
    let h = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
    let h_len = dot(h, h).sqrt();
    // l = −v: no half vector; the light grazes behind the viewer's back and n·l > 0 leaves only n·v tiny. Take n.
    let h = if h_len > lit(1e-6) { [h[0] / h_len, h[1] / h_len, h[2] / h_len] } else { n };
    let n_dot_h = dot(n, h).max(zero).min(one);
    let v_dot_h = dot(v, h).max(zero).min(one);
    let rho = roughness.max(lit(MIN_ROUGHNESS)).min(one);
    let alpha = rho * rho;
    let a2 = alpha * alpha;
    let pi = lit::<F>(std::f32::consts::PI);
    let d_denominator = n_dot_h * n_dot_h * (a2 - one) + one;
    let distribution = a2 / (pi * d_denominator * d_denominator);
    let smith =
        n_dot_l * (n_dot_v * n_dot_v * (one - a2) + a2).sqrt() + n_dot_v * (n_dot_l * n_dot_l * (one - a2) + a2).sqrt();
    let visibility = lit::<F>(0.5) / smith;
    let schlick = (one - v_dot_h).powi(5);
    let dielectric = lit::<F>(0.04);
    let mut out = [zero; 3];
    for (c, o) in base_color.iter().zip(&mut out) {
        let f0 = dielectric + (*c - dielectric) * metallic;
        let fresnel = f0 + (one - f0) * schlick;
        let diffuse = (one - fresnel) * (one - metallic) * *c / pi;
        *o = (diffuse + fresnel * distribution * visibility) * n_dot_l;
    }
    out
}

impl SurfaceMaterial {
    /// [`reflectance`] for this material, in f32.
    pub fn reflectance(&self, n: glam::Vec3, l: glam::Vec3, v: glam::Vec3) -> glam::Vec3 {
        glam::Vec3::from(reflectance(self.base_color, self.metallic, self.roughness, n.into(), l.into(), v.into()))
    }

    /// [`reflectance`] for this material, in f64.
    pub fn reflectance_f64(&self, n: glam::DVec3, l: glam::DVec3, v: glam::DVec3) -> glam::DVec3 {
        let c = self.base_color.map(f64::from);
        let (m, r) = (f64::from(self.metallic), f64::from(self.roughness));
        glam::DVec3::from(reflectance(c, m, r, n.into(), l.into(), v.into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use proptest::prelude::*;

    fn unit(theta: f64, phi: f64) -> DVec3 {
        DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())
    }

    /// ∫ f_r cos θ_l dω_l over the hemisphere, for a view at polar angle `view_theta` (midpoint rule).
    fn albedo(material: &SurfaceMaterial, view_theta: f64) -> DVec3 {
        let (n_theta, n_phi) = (400, 200);
        let v = unit(view_theta, 0.0);
        let mut sum = DVec3::ZERO;
        for i in 0..n_theta {
            let theta = (f64::from(i) + 0.5) / f64::from(n_theta) * std::f64::consts::FRAC_PI_2;
            for j in 0..n_phi {
                let phi = (f64::from(j) + 0.5) / f64::from(n_phi) * std::f64::consts::TAU;
                let d_omega = theta.sin()
                    * (std::f64::consts::FRAC_PI_2 / f64::from(n_theta))
                    * (std::f64::consts::TAU / f64::from(n_phi));
                sum += material.reflectance_f64(DVec3::Y, unit(theta, phi), v) * d_omega;
            }
        }
        sum
    }

    #[test]
    fn a_rough_dielectric_is_nearly_lambertian_and_conserves_energy() {
        let white = SurfaceMaterial::default();
        for view in [0.0f64, 0.5, 1.0, 1.4] {
            let a = albedo(&white, view);
            // At most what arrives, and most of it: the diffuse part loses only the Fresnel reflection.
            assert!(a.max_element() <= 1.0 && a.min_element() > 0.85, "view {view}: {a}");
        }
        // Straight on, with the light straight above: diffuse (1 − F₀)/π plus a broad, weak GGX lobe.
        let r = white.reflectance_f64(DVec3::Y, DVec3::Y, DVec3::Y).x;
        let lambert = 1.0 / std::f64::consts::PI;
        assert!((r - lambert).abs() < 0.05 * lambert, "{r} against {lambert}");
    }

    #[test]
    fn metals_reflect_their_colour_in_a_lobe_that_narrows_with_roughness() {
        let gold = |roughness| SurfaceMaterial {
            base_color: [1.0, 0.78, 0.34],
            metallic: 1.0,
            roughness,
            ..Default::default()
        };
        let v = unit(0.6, 0.0);
        let mirror = unit(0.6, std::f64::consts::PI);
        let off = unit(0.3, std::f64::consts::PI);
        for roughness in [0.2, 0.5] {
            let m = gold(roughness);
            let peak = m.reflectance_f64(DVec3::Y, mirror, v);
            assert!(peak.x > peak.y && peak.y > peak.z, "coloured: {peak}");
            assert!(m.reflectance_f64(DVec3::Y, off, v).x < peak.x);
        }
        let sharp = gold(0.2).reflectance_f64(DVec3::Y, mirror, v).x;
        let broad = gold(0.5).reflectance_f64(DVec3::Y, mirror, v).x;
        assert!(sharp > 3.0 * broad, "{sharp} vs {broad}");
        // No diffuse part: from the side, a polished metal is dark.
        assert!(gold(0.2).reflectance_f64(DVec3::Y, DVec3::Y, unit(1.2, 0.0)).x < 0.01);
        // A mirror's roughness is clamped: finite.
        assert!(gold(0.0).reflectance_f64(DVec3::Y, mirror, v).is_finite());
    }

    proptest! {
        #[test]
        fn finite_non_negative_reciprocal_and_the_same_in_f32(
            c in prop::array::uniform3(0.0f32..=1.0),
            metallic in 0.0f32..=1.0,
            roughness in 0.0f32..=1.0,
            (lt, lp, vt, vp) in (0.0f64..1.6, 0.0f64..6.3, 0.0f64..1.6, 0.0f64..6.3),
        ) {
            let m = SurfaceMaterial { base_color: c, metallic, roughness, emissive: [0.0; 3] };
            let (l, v) = (unit(lt, lp), unit(vt, vp));
            let r = m.reflectance_f64(DVec3::Y, l, v);
            prop_assert!(r.is_finite() && r.min_element() >= 0.0, "{r}");
            // Helmholtz reciprocity: f_r(l, v) = f_r(v, l), so f_r cos θ_l / cos θ_l is symmetric.
            if l.y > 0.01 && v.y > 0.01 {
                let back = m.reflectance_f64(DVec3::Y, v, l);
                prop_assert!((r.x / l.y - back.x / v.y).abs() <= 1e-9 * (r.x / l.y).max(1.0), "{r} vs {back}");
            }
            // f32 agrees where the lobe is not so sharp that n·h's rounding near 1 decides D.
            if roughness >= 0.2 {
                let single = m.reflectance(glam::Vec3::Y, l.as_vec3(), v.as_vec3()).as_dvec3();
                prop_assert!((single - r).abs().max_element() <= 1e-3 * r.max_element().max(1e-3), "{single} vs {r}");
            }
        }
    }
}
