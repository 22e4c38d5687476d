//! The ray march on a real adapter against the f64 reference: it converges as the steps grow.

mod common;

use common::*;
use glam::Vec3;
use shafts_composite::uniforms::FrameParams;
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering_unshadowed};
use shafts_model::{Light, Medium, Phase, SpotLight};

#[test]
fn raymarch_converges_to_the_reference() {
    let gpu = gpu();
    let (width, height) = (24u32, 24u32);
    let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 3.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()));
    let camera = camera(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), 1.0);
    let medium = Medium::uniform(0.3);
    let phase = Phase::Nishita { k: 0.5 };
    let lit = LitMedium { light: &light, map: None, medium, phase };
    let settings = ReferenceSettings::default();
    let mut want = Vec::new();
    for y in 0..height {
        for x in 0..width {
            let ray = pixel_ray(&camera, x, y, width, height);
            want.push(in_scattering_unshadowed(&ray, &lit, &settings).unwrap().value.x);
        }
    }
    assert!(want.iter().filter(|v| **v > 0.0).count() > 100, "the beam should cover the image");
    let mut errors = Vec::new();
    for steps in [8u32, 32, 128, 512] {
        let params = FrameParams { medium, phase, exposure: 4.0, ..FrameParams::default() };
        let image = raymarch_image(&gpu, &light, None, &params, steps, &camera, (width, height));
        assert!(image.iter().flatten().all(|v| v.is_finite()));
        let got: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
        errors.push((steps, relative_rmse(&got, &want)));
    }
    eprintln!("raymarch relative RMSE by steps: {errors:?}");
    for pair in errors.windows(2) {
        assert!(pair[1].1 < pair[0].1, "error should fall as steps grow: {errors:?}");
    }
    assert!(errors.last().unwrap().1 < 0.01, "{errors:?}");
}
