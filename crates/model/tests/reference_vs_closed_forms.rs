//! The reference integrator against closed forms, on random and adversarial geometries.

use glam::{DVec3, Vec3};
use shafts_model::closed_form::{sun_point_light, unattenuated_inverse_square, unattenuated_nishita};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering, in_scattering_unshadowed};
use shafts_model::{Light, LightGeometry, Medium, Phase, PointLight, Ray, SphereOccluder, SpotLight};
use std::f64::consts::PI;

const TIGHT: ReferenceSettings =
    ReferenceSettings { rel_tol: 1e-12, abs_tol: 1e-300, max_evals: 400_000, visibility_samples: 64 };

/// A small deterministic generator, so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

/// A test geometry: a point light at (f32-exact) `light` and a ray.
struct Case {
    light: Vec3,
    ray: Ray,
    label: String,
}

/// Random rays plus the adversarial ones the issue lists.
fn cases() -> Vec<Case> {
    let mut rng = Rng(0x5eed_cafe_f00d);
    let mut out = Vec::new();
    for i in 0..24 {
        let light = Vec3::new(rng.range(-3.0, 3.0) as f32, rng.range(0.0, 6.0) as f32, rng.range(-3.0, 3.0) as f32);
        let ray = Ray {
            origin: DVec3::new(rng.range(-5.0, 5.0), rng.range(0.0, 3.0), rng.range(2.0, 8.0)),
            direction: rng.unit(),
            length: rng.range(0.1, 20.0),
        };
        out.push(Case { light, ray, label: format!("random {i}") });
    }
    let light = Vec3::new(0.0, 2.0, 0.0);
    let l = light.as_dvec3();
    // The light behind the camera.
    out.push(Case {
        light,
        ray: Ray { origin: DVec3::new(0.3, 2.1, -1.0), direction: DVec3::new(0.1, 0.0, -1.0).normalize(), length: 8.0 },
        label: "light behind the camera".into(),
    });
    // Rays passing within 1e-3 and 1e-5 of the light.
    for miss in [1e-3, 1e-5] {
        let origin = DVec3::new(-3.0, 2.0, 1.0);
        let through = (l - origin).normalize();
        let side = through.cross(DVec3::Y).normalize();
        let target = l + side * miss;
        out.push(Case {
            light,
            ray: Ray { origin, direction: (target - origin).normalize(), length: 10.0 },
            label: format!("passing {miss:e} from the light"),
        });
    }
    // A ray that ends before its point nearest the light.
    out.push(Case {
        light,
        ray: Ray { origin: DVec3::new(-6.0, 1.0, 0.0), direction: DVec3::X, length: 3.0 },
        label: "ends before the nearest point".into(),
    });
    // A ray whose line runs through the light, which lies beyond its end.
    out.push(Case {
        light,
        ray: Ray { origin: DVec3::new(-6.0, 2.0, 0.0), direction: DVec3::X, length: 4.0 },
        label: "aimed at the light, stopping short".into(),
    });
    out
}

fn point_light(position: Vec3, intensity: f32) -> Light {
    Light::Point(PointLight { position, intensity, ..PointLight::default() })
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn unattenuated_isotropic_matches_the_atan2_form() {
    for case in cases() {
        let light = point_light(case.light, 1.0);
        let lit = LitMedium {
            light: &light,
            map: None,
            medium: Medium { extinction: 0.0, scattering: 1.0, ..Medium::default() },
            phase: Phase::Isotropic,
        };
        let got = in_scattering_unshadowed(&case.ray, &lit, &TIGHT).unwrap();
        let g = LightGeometry::new(&case.ray, case.light.as_dvec3());
        let want = unattenuated_inverse_square(g.along, g.distance, case.ray.length) / (4.0 * PI);
        let e = rel_err(got.value.x, want);
        assert!(e < 1e-9, "{}: {} vs {want} ({e:e})", case.label, got.value.x);
        assert!(got.converged, "{}", case.label);
    }
}

#[test]
fn unattenuated_nishita_matches_the_reduction_formula() {
    for case in cases() {
        let light = point_light(case.light, 3.0);
        let k = 25.0f32;
        let lit = LitMedium {
            light: &light,
            map: None,
            medium: Medium { extinction: 0.0, scattering: 0.2, ..Medium::default() },
            phase: Phase::Nishita { k },
        };
        let got = in_scattering_unshadowed(&case.ray, &lit, &TIGHT).unwrap();
        let g = LightGeometry::new(&case.ray, case.light.as_dvec3());
        if g.distance == 0.0 {
            continue; // the closed form needs h > 0
        }
        let want = f64::from(0.2f32) * 3.0 * unattenuated_nishita(g.along, g.distance, case.ray.length, f64::from(k));
        let e = rel_err(got.value.x, want);
        assert!(e < 1e-9, "{}: {} vs {want} ({e:e})", case.label, got.value.x);
    }
}

#[test]
fn attenuated_point_light_matches_sun_et_al() {
    let sigmas = [1e-3, 0.1, 0.5, 2.0, 10.0, 50.0];
    for (i, case) in cases().into_iter().enumerate() {
        let sigma = sigmas[i % sigmas.len()] as f32;
        let light = point_light(case.light, 7.0);
        let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(sigma), phase: Phase::Isotropic };
        let got = in_scattering_unshadowed(&case.ray, &lit, &TIGHT).unwrap();
        let v = case.light.as_dvec3() - case.ray.origin;
        let d_sv = v.length();
        let gamma = v.cross(case.ray.direction).length().atan2(v.dot(case.ray.direction));
        if !(gamma > 1e-6 && gamma < PI - 1e-6) {
            continue; // Sun's form divides by sin γ
        }
        let want = sun_point_light(f64::from(sigma), 7.0, d_sv, gamma, case.ray.length);
        let e = rel_err(got.value.x, want);
        assert!(e < 1e-9, "{} at σ = {sigma}: {} vs {want} ({e:e})", case.label, got.value.x);
    }
}

#[test]
fn zero_scattering_and_zero_length_give_zero() {
    let light = point_light(Vec3::ZERO, 1.0);
    let mut lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.0), phase: Phase::Isotropic };
    let ray = Ray::between(DVec3::new(-1.0, 0.5, 0.0), DVec3::new(1.0, 0.5, 0.0));
    assert_eq!(in_scattering_unshadowed(&ray, &lit, &TIGHT).unwrap().value, DVec3::ZERO);
    lit.medium = Medium::uniform(1.0);
    let empty = Ray { length: 0.0, ..ray };
    assert_eq!(in_scattering_unshadowed(&empty, &lit, &TIGHT).unwrap().value, DVec3::ZERO);
}

/// A hard-edged spot (inner = outer) in a vacuum-like medium: the integral is the closed form over the part of the
/// ray inside the cone, whose ends are found here independently, by bisection on the angle.
#[test]
fn hard_spot_cone_is_split_exactly() {
    let outer = 0.35f32;
    let spot = SpotLight {
        inner_angle: outer,
        outer_angle: outer,
        intensity: 1.0,
        ..SpotLight::pointing(Vec3::new(0.0, 4.0, 0.0), Vec3::NEG_Y, outer)
    };
    let light = Light::Spot(spot);
    let lit = LitMedium {
        light: &light,
        map: None,
        medium: Medium { extinction: 0.0, scattering: 1.0, ..Medium::default() },
        phase: Phase::Isotropic,
    };
    let l = DVec3::new(0.0, 4.0, 0.0);
    // The axis as the light stores it (its f32 quaternion is a hair off −Y).
    let axis = light.orientation_f64() * DVec3::NEG_Z;
    for (origin, target) in [
        (DVec3::new(-4.0, 1.0, 0.5), DVec3::new(4.0, 1.5, -0.3)),
        (DVec3::new(-2.0, 0.2, 3.0), DVec3::new(1.0, 0.0, -3.0)),
    ] {
        let ray = Ray::between(origin, target);
        let inside = |t: f64| {
            let p = ray.at(t) - l;
            (p.dot(axis) / p.length()) > f64::from(outer).cos()
        };
        // Scan for the entry and exit, then bisect each.
        let n = 10_000;
        let ts: Vec<f64> = (0..=n).map(|i| ray.length * f64::from(i) / f64::from(n)).collect();
        let mut edges = Vec::new();
        for w in ts.windows(2) {
            if inside(w[0]) != inside(w[1]) {
                let (mut lo, mut hi) = (w[0], w[1]);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if inside(mid) == inside(w[0]) { lo = mid } else { hi = mid }
                }
                edges.push(0.5 * (lo + hi));
            }
        }
        assert_eq!(edges.len(), 2, "the ray should cross the cone twice");
        let g = LightGeometry::new(&ray, l);
        let span = |t0: f64, t1: f64| unattenuated_inverse_square(g.along - t0, g.distance, t1 - t0) / (4.0 * PI);
        let want = span(edges[0], edges[1]);
        let got = in_scattering_unshadowed(&ray, &lit, &TIGHT).unwrap();
        let e = rel_err(got.value.x, want);
        assert!(e < 1e-9, "{} vs {want} ({e:e})", got.value.x);
    }
}

/// Shadowed rays: exact transitions and sampled transitions agree, and both remove exactly the shadowed span.
#[test]
fn sphere_shadow_is_split_at_its_edges() {
    let l = DVec3::new(0.0, 5.0, 0.0);
    let light = point_light(l.as_vec3(), 10.0);
    let lit = LitMedium {
        light: &light,
        map: None,
        medium: Medium { extinction: 0.0, scattering: 1.0, ..Medium::default() },
        phase: Phase::Isotropic,
    };
    let occ = SphereOccluder { light: l, center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
    // Horizontal ray at y = 0 along x: shadowed for |x| < 5 tan(asin(0.2)).
    let ray = Ray { origin: DVec3::new(-3.0, 0.0, 0.0), direction: DVec3::X, length: 6.0 };
    let half = 5.0 * 0.2f64.asin().tan();
    let g = LightGeometry::new(&ray, l);
    let whole = unattenuated_inverse_square(g.along, g.distance, ray.length);
    let shadow = unattenuated_inverse_square(g.along - (3.0 - half), g.distance, 2.0 * half);
    let want = 10.0 * (whole - shadow) / (4.0 * PI);
    let exact = in_scattering(&ray, &lit, &occ, &TIGHT).unwrap();
    assert!(rel_err(exact.value.x, want) < 1e-9, "{} vs {want}", exact.value.x);
    let sampled_vis = |p: DVec3| shafts_model::Visibility::is_lit(&occ, p);
    let sampled = in_scattering(&ray, &lit, &sampled_vis, &TIGHT).unwrap();
    assert!(rel_err(sampled.value.x, want) < 1e-9, "{} vs {want}", sampled.value.x);
}

#[test]
fn a_ray_through_an_ideal_light_is_an_error_and_a_radius_regularises_it() {
    let light = point_light(Vec3::new(0.0, 1.0, 0.0), 1.0);
    let mut lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.1), phase: Phase::Isotropic };
    let ray = Ray::between(DVec3::new(-2.0, 1.0, 0.0), DVec3::new(2.0, 1.0, 0.0));
    assert!(in_scattering_unshadowed(&ray, &lit, &TIGHT).is_err());
    let soft = point_light(Vec3::new(0.0, 1.0, 0.0), 1.0);
    let soft = match soft {
        Light::Point(p) => Light::Point(PointLight { radius: 0.01, ..p }),
        other => other,
    };
    lit.light = &soft;
    let v = in_scattering_unshadowed(&ray, &lit, &TIGHT).unwrap();
    assert!(v.value.x.is_finite() && v.value.x > 0.0);
    // With radius ε and σ → 0 the value tends to σ_s/(4π) · π/ε for a long ray through the light.
    assert!(v.value.x < 0.1 / (4.0 * PI) * PI / 0.01 * 1.01);
}

/// A horizontal view ray through a box of medium under the sun straight above: τ to the sun is constant along
/// it, so I_s = σ_s F(90°) E e^{−σ(top − y)} (1 − e^{−σ L}) / σ over the length L inside the box.
#[test]
fn the_sun_through_a_box_matches_the_closed_form() {
    use shafts_model::{DirectionalLight, FogVolume, FogVolumes};
    let (sigma, sigma_s, lux, y, top) = (0.3f32, 0.2f32, 7.0f32, 0.8, 2.0);
    let sun = Light::Directional(DirectionalLight {
        orientation: shafts_model::light::orientation_towards(Vec3::NEG_Y),
        illuminance: lux,
        color: Vec3::ONE,
    });
    let volumes =
        FogVolumes::new(&[FogVolume::from_corners(Vec3::new(-3.0, 0.0, -1.0), Vec3::new(2.0, 2.0, 1.0))]).unwrap();
    let medium = Medium { extinction: sigma, scattering: sigma_s, volumes };
    let phase = Phase::HenyeyGreenstein { g: 0.4 };
    let lit = LitMedium { light: &sun, map: None, medium, phase };
    // From outside the box (x = −6), inside it (x = 0), and ending inside it (length 7 from x = −6).
    for (origin_x, length) in [(-6.0, 20.0), (0.0, 20.0), (-6.0, 7.0)] {
        let ray = Ray { origin: DVec3::new(origin_x, y, 0.2), direction: DVec3::X, length };
        let got = in_scattering_unshadowed(&ray, &lit, &TIGHT).unwrap();
        let inside = (origin_x + length).min(2.0) - origin_x.max(-3.0);
        let s = f64::from(sigma);
        let want = f64::from(sigma_s)
            * phase.eval(0.0f64)
            * f64::from(lux)
            * (-s * (top - y)).exp()
            * (1.0 - (-s * inside).exp())
            / s;
        // The f32 orientation tilts the sun by ~1e-8 rad off vertical.
        let e = rel_err(got.value.x, want);
        assert!(e < 1e-6, "from x = {origin_x}, length {length}: {} vs {want} ({e:e})", got.value.x);
    }
    // In a medium that fills space the sun's light never arrives.
    let everywhere = LitMedium { medium: Medium { volumes: FogVolumes::EVERYWHERE, ..medium }, ..lit };
    let ray = Ray { origin: DVec3::new(0.0, y, 0.0), direction: DVec3::X, length: 5.0 };
    assert_eq!(in_scattering_unshadowed(&ray, &everywhere, &TIGHT).unwrap().value, DVec3::ZERO);
}

/// A point light seen through two overlapping boxes with no extinction: the atan2 form over each box's part of the
/// ray, times its density.
#[test]
fn a_point_light_in_fog_volumes_integrates_only_inside_them() {
    use shafts_model::{FogVolume, FogVolumes};
    let light = point_light(Vec3::new(0.5, 1.0, 0.0), 1.0);
    let a =
        FogVolume { density: 2.0, ..FogVolume::from_corners(Vec3::new(-2.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0)) };
    let b = FogVolume { density: 0.5, ..FogVolume::from_corners(Vec3::new(0.0, -1.0, -1.0), Vec3::new(4.0, 1.0, 1.0)) };
    let volumes = FogVolumes::new(&[a, b]).unwrap();
    let medium = Medium { extinction: 0.0, scattering: 1.0, volumes };
    let lit = LitMedium { light: &light, map: None, medium, phase: Phase::Isotropic };
    let ray = Ray { origin: DVec3::new(-5.0, 0.0, 0.0), direction: DVec3::X, length: 12.0 };
    let got = in_scattering_unshadowed(&ray, &lit, &TIGHT).unwrap();
    let g = LightGeometry::new(&ray, light.position().unwrap().as_dvec3());
    let part = |t0: f64, t1: f64| {
        let shifted = Ray { origin: ray.at(t0), length: t1 - t0, ..ray };
        let gs = LightGeometry::new(&shifted, light.position().unwrap().as_dvec3());
        unattenuated_inverse_square(gs.along, gs.distance, shifted.length) / (4.0 * PI)
    };
    // Box a: x ∈ [−2, 1] (t ∈ [3, 6]); box b: x ∈ [0, 4] (t ∈ [5, 9]).
    let want = 2.0 * part(3.0, 6.0) + 0.5 * part(5.0, 9.0);
    let e = rel_err(got.value.x, want);
    assert!(e < 1e-9, "{} vs {want} ({e:e}); h = {}", got.value.x, g.distance);
}
