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
    let want = reference_image(&camera, &lit, &settings, (width, height));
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

/// A spot and a point light inside the one fog volume of their medium: the march that takes τ towards the light as
/// the density times the distance (`LIGHT_IN_ONLY_VOLUME`) converges to the reference, and draws what the march
/// with the slab method at every step draws.
#[test]
fn raymarch_of_a_light_inside_the_only_fog_volume_matches_the_slab_method_and_the_reference() {
    use shafts_composite::uniforms::LightParams;
    use shafts_model::{FogVolume, FogVolumes, PointLight};
    let gpu = gpu();
    let (width, height) = (24u32, 24u32);
    let camera = camera(Vec3::new(0.5, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), 1.0);
    let volume = FogVolume {
        center: Vec3::new(0.0, 1.5, 0.0),
        orientation: glam::Quat::from_rotation_y(0.4),
        half_extents: Vec3::new(2.0, 1.5, 2.5),
        density: 1.5,
    };
    let medium = Medium::uniform(0.3).within(FogVolumes::new(&[volume]).unwrap());
    let phase = Phase::HenyeyGreenstein { g: 0.3 };
    let lights = [
        ("spot", Light::Spot(SpotLight::pointing(Vec3::new(0.3, 2.9, 0.2), Vec3::NEG_Y, 40f32.to_radians()))),
        ("point", Light::Point(PointLight { position: Vec3::new(0.8, 1.0, -1.5), ..PointLight::default() })),
    ];
    let settings = ReferenceSettings { rel_tol: 1e-7, ..ReferenceSettings::default() };
    for (name, light) in &lights {
        assert!(medium.volumes.only_one_holds(light.position().unwrap().as_dvec3()), "{name}");
        let lit = LitMedium { light, map: None, medium, phase };
        let want = reference_image(&camera, &lit, &settings, (width, height));
        assert!(want.iter().filter(|v| **v > 0.0).count() > 100, "{name}: the volume should cover the image");
        let params = FrameParams { medium, phase, exposure: 4.0, ..FrameParams::default() };
        let image = raymarch_image(&gpu, light, None, &params, 512, &camera, (width, height));
        let got: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
        let error = relative_rmse(&got, &want);
        let slabs = LightParams { raymarch_steps: 512, held_by_only_fog_volume: false, ..LightParams::default() };
        let sliced = raymarch_image_with(&gpu, light, None, &params, &slabs, &camera, (width, height));
        let sliced: Vec<f64> = sliced.iter().map(|p| f64::from(p[0])).collect();
        let difference = relative_rmse(&got, &sliced);
        eprintln!(
            "{name}: 512 steps in the fog volume that holds it, I_s relative RMSE {error:.2e}, {difference:.2e} from the \
             slab method's"
        );
        assert!(error < 0.005, "{name}: {error}");
        assert!(difference < 1e-5, "{name}: {difference}");
    }
}

/// A spot, a point light and the sun in a medium bounded by two overlapping fog volumes (one rotated, densities 1
/// and 2): the march, whose first volume and the others take separate paths, converges to the reference.
#[test]
fn raymarch_in_fog_volumes_converges_to_the_reference() {
    use shafts_model::{DirectionalLight, FogVolume, FogVolumes, PointLight};
    let gpu = gpu();
    let (width, height) = (24u32, 24u32);
    let camera = camera(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), 1.0);
    let volumes = FogVolumes::new(&[
        FogVolume::from_corners(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(1.5, 3.0, 2.0)),
        FogVolume {
            center: Vec3::new(1.0, 2.0, -1.0),
            orientation: glam::Quat::from_rotation_y(0.5),
            half_extents: Vec3::new(1.0, 1.5, 1.2),
            density: 2.0,
        },
    ])
    .unwrap();
    let medium = Medium::uniform(0.3).within(volumes);
    let phase = Phase::HenyeyGreenstein { g: 0.3 };
    let lights = [
        ("spot", Light::Spot(SpotLight::pointing(Vec3::new(0.0, 2.5, 0.0), Vec3::NEG_Y, 40f32.to_radians()))),
        ("point", Light::Point(PointLight { position: Vec3::new(0.5, 1.5, 0.5), ..PointLight::default() })),
        (
            "sun",
            Light::Directional(DirectionalLight {
                orientation: shafts_model::light::orientation_towards(Vec3::new(0.4, -1.0, -0.3)),
                illuminance: 4.0,
                color: Vec3::ONE,
            }),
        ),
    ];
    let settings = ReferenceSettings { rel_tol: 1e-7, ..ReferenceSettings::default() };
    for (name, light) in &lights {
        let lit = LitMedium { light, map: None, medium, phase };
        let want = reference_image(&camera, &lit, &settings, (width, height));
        assert!(want.iter().filter(|v| **v > 0.0).count() > 100, "{name}: the volumes should cover the image");
        let params = FrameParams { medium, phase, exposure: 4.0, ..FrameParams::default() };
        let image = raymarch_image(&gpu, light, None, &params, 512, &camera, (width, height));
        let got: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
        let error = relative_rmse(&got, &want);
        eprintln!("{name}: 512 steps in two fog volumes, I_s relative RMSE {:.3}%", 100.0 * error);
        assert!(error < 0.005, "{name}: {error}");
    }
}

/// The unshadowed reference's I_s (red) through each pixel's centre.
fn reference_image(
    camera: &shafts_composite::uniforms::FrameCamera,
    lit: &LitMedium<'_>,
    settings: &ReferenceSettings,
    (width, height): (u32, u32),
) -> Vec<f64> {
    let mut want = Vec::new();
    for y in 0..height {
        for x in 0..width {
            let ray = pixel_ray(camera, x, y, width, height);
            want.push(in_scattering_unshadowed(&ray, lit, settings).unwrap().value.x);
        }
    }
    want
}
