//! Prints the ground-truth in-scattering along a row of view rays through the notes' benchmark scene, next to the
//! paper's point-sampled plane sum, to show where the plane sum errs (near the light).

use glam::{DVec3, Vec3};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering};
use shafts_model::{Light, Medium, Phase, Ray, SphereOccluder, SpotLight, Visibility, sample_weight_f64};

fn main() -> Result<(), shafts_model::ModelError> {
    let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()));
    let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.5), phase: Phase::nishita_normalized() };
    let occluder = SphereOccluder { light: DVec3::new(0.0, 5.0, 0.0), center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
    let camera = DVec3::new(0.0, 1.5, 6.0);
    let settings = ReferenceSettings::default();
    let dt = 0.07;
    println!("{:>8} {:>14} {:>14} {:>9}", "height", "reference", "plane sum", "error");
    for i in 0..=12 {
        let y = 0.4 * f64::from(i);
        let target = DVec3::new(0.0, y, 0.0);
        let ray = Ray { length: 12.0, ..Ray::between(camera, target) };
        let truth = in_scattering(&ray, &lit, &occluder, &settings)?;
        // The paper's sum, point-sampled every Δt along the ray (I(θ,Φ) and H applied per sample).
        let steps = (ray.length / dt) as usize;
        let sum: f64 = (0..steps)
            .map(|k| {
                let p = ray.at((k as f64 + 0.5) * dt);
                let (towards, _) = light.towards_f64(p);
                let intensity = light.intensity_towards_f64(towards, None).x;
                let lit_here = f64::from(u8::from(occluder.is_lit(p)));
                intensity * lit_here * sample_weight_f64(camera, p, &light, &lit.medium, &lit.phase, dt)
            })
            .sum();
        let err = if truth.value.x > 0.0 { (sum / truth.value.x - 1.0) * 100.0 } else { 0.0 };
        println!("{y:>8.2} {:>14.6e} {sum:>14.6e} {err:>8.3}%", truth.value.x);
    }
    Ok(())
}
