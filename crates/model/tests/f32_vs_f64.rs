//! The f32 terms used in real time agree with their f64 twins.

use glam::{DVec3, Vec3};
use shafts_model::{
    IlluminationMap, Light, Medium, Phase, PointLight, SpotLight, incident_radiance, incident_radiance_f64,
    sample_weight, sample_weight_f64,
};

fn grid() -> impl Iterator<Item = Vec3> {
    (0..12).flat_map(|i| {
        (0..12).flat_map(move |j| {
            (0..6).map(move |k| Vec3::new(i as f32 * 0.5 - 3.0, k as f32 * 0.9 + 0.05, j as f32 * 0.5 - 3.0))
        })
    })
}

fn lights() -> Vec<Light> {
    vec![
        Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians())),
        Light::Spot(SpotLight {
            range: Some(6.0),
            ..SpotLight::pointing(Vec3::new(1.0, 4.0, -1.0), Vec3::new(-0.3, -1.0, 0.2), 0.6)
        }),
        Light::Point(PointLight { position: Vec3::new(0.5, 2.0, 0.0), ..PointLight::default() }),
    ]
}

#[test]
fn sample_weights_agree() {
    let camera = Vec3::new(0.0, 1.5, 6.0);
    for light in lights() {
        for phase in [Phase::Nishita { k: 30.0 }, Phase::HenyeyGreenstein { g: 0.7 }, Phase::Isotropic] {
            for sigma in [0.0, 0.1, 0.5, 5.0] {
                let m = Medium::uniform(sigma);
                for p in grid() {
                    let a = f64::from(sample_weight(camera, p, &light, &m, &phase, 0.07));
                    let b = sample_weight_f64(camera.as_dvec3(), p.as_dvec3(), &light, &m, &phase, 0.07);
                    let tol = 2e-5 * b.abs() + 1e-30;
                    assert!((a - b).abs() <= tol, "{light:?} {phase:?} σ={sigma} at {p}: {a} vs {b}");
                }
            }
        }
    }
}

#[test]
fn incident_radiance_agrees() {
    let map = IlluminationMap::from_fn(16, 16, |uv| [uv.x, uv.y, 1.0 - uv.x]);
    let m = Medium::uniform(0.3);
    for light in lights() {
        for p in grid() {
            let a = incident_radiance(&light, Some(&map), &m, p).as_dvec3();
            let b = incident_radiance_f64(&light, Some(&map), &m, p.as_dvec3());
            let tol = 1e-4 * b.max_element() + 1e-6 * light.emission().max_element() as f64;
            assert!((a - b).abs().max_element() <= tol, "{light:?} at {p}: {a} vs {b}");
        }
    }
    let _ = DVec3::ZERO;
}

#[test]
fn phase_functions_agree() {
    for phase in [Phase::nishita_normalized(), Phase::HenyeyGreenstein { g: -0.4 }, Phase::Isotropic] {
        for i in 0..=200 {
            let c = f64::from(i) / 100.0 - 1.0;
            let a = f64::from(phase.eval(c as f32));
            let b = phase.eval(c);
            assert!((a - b).abs() <= 1e-5 * b, "{phase:?} at {c}: {a} vs {b}");
        }
    }
}
