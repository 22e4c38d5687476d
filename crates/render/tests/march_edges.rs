//! The ray march's shadow edges (CPU): for a directional light `shafts_render::auto::ray_march` places each change
//! of visibility between two steps by bisection and measures the stretches (and the half-steps at the ends) where
//! visibility may change, so a shadow volume's edge costs it far less than the midpoint rule's error of the order
//! of one step; spot and point lights keep the midpoint rule. The oracle is the f64 reference with the same
//! visibility and its transitions.

use glam::{DVec3, Vec3};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering};
use shafts_model::{DirectionalLight, Light, Medium, Phase, PointLight, Ray, Visibility, sample_weight};

/// A shadow between the planes x = 0.3 and x = 1.1: points there are in shadow, the rest lit.
struct Band;

impl Visibility for Band {
    fn is_lit(&self, point: DVec3) -> bool {
        !(0.3..1.1).contains(&point.x)
    }

    fn transitions(&self, ray: &Ray, t0: f64, t1: f64, out: &mut Vec<f64>) -> bool {
        if ray.direction.x != 0.0 {
            for x in [0.3, 1.1] {
                let t = (x - ray.origin.x) / ray.direction.x;
                if t > t0 && t < t1 {
                    out.push(t);
                }
            }
        }
        true
    }
}

/// The midpoint sum without any edge placement, as the march was before: each step's visibility over its whole
/// stretch.
fn plain_midpoints(lit: &LitMedium<'_>, camera: Vec3, dir: Vec3, length: f32, steps: u32) -> Vec3 {
    // The march's interval: the fog volumes' span of the ray, or all of it.
    let Some([t0, t1]) = lit.medium.volumes.span(camera.as_dvec3(), dir.as_dvec3(), 0.0, f64::from(length)) else {
        return Vec3::ZERO;
    };
    let (t0, t1) = (t0 as f32, t1 as f32);
    let dt = (t1 - t0) / steps as f32;
    (0..steps)
        .map(|i| camera + dir * (t0 + (i as f32 + 0.5) * dt))
        .filter(|p| Band.is_lit(p.as_dvec3()))
        .map(|p| {
            let (towards, _) = lit.light.towards_f64(p.as_dvec3());
            lit.light.intensity_towards(towards.as_vec3(), lit.map)
                * sample_weight(camera, p, lit.light, &lit.medium, &lit.phase, dt)
        })
        .sum()
}

#[test]
fn a_suns_shadow_edges_between_steps_are_placed_by_bisection() {
    let medium = Medium { extinction: 0.15, scattering: 0.1, ..Medium::default() };
    let lights = [
        Light::Point(PointLight { position: Vec3::new(0.4, 1.5, -2.0), ..PointLight::default() }),
        Light::Directional(DirectionalLight {
            orientation: shafts_model::light::orientation_towards(Vec3::new(0.3, -1.0, 0.1).normalize()),
            ..DirectionalLight::default()
        }),
    ];
    let room = shafts_model::volume::FogVolume { half_extents: Vec3::new(4.0, 3.0, 4.0), ..Default::default() };
    let volumes = shafts_model::volume::FogVolumes::new(&[room]).unwrap();
    let settings = ReferenceSettings { rel_tol: 1e-9, ..ReferenceSettings::default() };
    let camera = Vec3::new(-2.0, 0.2, 1.5);
    for light in &lights {
        // The sun needs a bounded medium; the point light keeps the unbounded one.
        let medium = if light.is_directional() { Medium { volumes, ..medium } } else { medium };
        let lit = LitMedium { light, map: None, medium, phase: Phase::HenyeyGreenstein { g: 0.3 } };
        let (mut refined, mut plain, mut total) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..24 {
            let angle = -0.5 + k as f32 * 0.04;
            let dir = Vec3::new(angle.cos(), 0.05 * k as f32 - 0.4, -angle.sin()).normalize();
            let length = 3.5;
            let ray = Ray { origin: camera.as_dvec3(), direction: dir.as_dvec3(), length: f64::from(length) };
            let truth = in_scattering(&ray, &lit, &Band, &settings).unwrap().value.x;
            let bound = f64::INFINITY;
            let march = shafts_render::auto::ray_march(&lit, None, camera, dir, length, bound, 8, &Band).x;
            plain += (f64::from(plain_midpoints(&lit, camera, dir, length, 8).x) - truth).abs();
            refined += (f64::from(march) - truth).abs();
            total += truth.abs();
        }
        let (refined, plain) = (refined / total, plain / total);
        eprintln!(
            "{}: 8 steps, mean relative error {refined:.2e} (plain midpoints {plain:.2e})",
            if light.is_directional() { "sun" } else { "point light" }
        );
        assert!(total > 0.0);
        if light.is_directional() {
            // Edges, stretches and the half-steps at the ends all refined.
            assert!(refined < 4e-3 && plain > 5.0 * refined, "8 refined steps: {refined}, plain midpoints {plain}");
        } else {
            // A point light's march is the plain midpoint rule, whose edges cost it an error of the order of a step.
            assert!(
                (plain - refined).abs() < 1e-6 * plain && plain > 1e-2,
                "plain {plain} against the march {refined}"
            );
        }
    }
}
