//! Property tests: nothing returns NaN or infinity for finite inputs in the documented ranges.

use glam::{DVec3, Quat, Vec2, Vec3};
use proptest::prelude::*;
use shafts_model::poisson::{plane_sum_ratio_bounds, plane_sum_relative_error, spacing_for_error};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering, in_scattering_unshadowed};
use shafts_model::{
    DirectionalLight, FogVolume, FogVolumes, IlluminationMap, Light, Medium, ModelError, Phase, PointLight, Ray,
    SphereOccluder, SpotLight, incident_radiance, sample_weight,
};

fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![-100.0f32..100.0, -1e4f32..1e4, Just(0.0f32)]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn phase() -> impl Strategy<Value = Phase> {
    prop_oneof![
        (0.0f32..1e4).prop_map(|k| Phase::Nishita { k }),
        Just(Phase::Isotropic),
        (-0.99f32..0.99).prop_map(|g| Phase::HenyeyGreenstein { g }),
    ]
}

/// Up to three boxes anywhere, thin to huge, some rotated, densities from 0.
fn volumes() -> impl Strategy<Value = FogVolumes> {
    let extent = prop_oneof![1e-3f32..1.0, 1.0f32..1e3];
    let volume = (vec3(), (extent.clone(), extent.clone(), extent), 0.0f32..6.3, 0.0f32..4.0).prop_map(
        |(center, (x, y, z), angle, density)| FogVolume {
            center,
            orientation: Quat::from_rotation_y(angle),
            half_extents: Vec3::new(x, y, z),
            density,
        },
    );
    prop::collection::vec(volume, 0..=3).prop_map(|v| FogVolumes::new(&v).expect("valid volumes"))
}

fn medium() -> impl Strategy<Value = Medium> {
    (prop_oneof![Just(0.0f32), 0.0f32..1.0, 0.0f32..50.0], volumes())
        .prop_map(|(sigma, volumes)| Medium::uniform(sigma).within(volumes))
}

/// Cone half-angles from a hair over 0 to a hair under 90°.
fn cone() -> impl Strategy<Value = (f32, f32)> {
    prop_oneof![Just(1e-4f32), Just(89.9f32.to_radians()), 1e-4f32..1.5706,]
        .prop_flat_map(|outer| (0.0f32..=1.0).prop_map(move |f| (f * outer, outer)))
}

fn light() -> impl Strategy<Value = Light> {
    prop_oneof![
        (vec3(), vec3(), cone(), 0.0f32..1e6, prop::option::of(0.1f32..100.0), prop_oneof![Just(0.0f32), 0.0f32..0.1])
            .prop_map(|(position, dir, (inner, outer), intensity, range, radius)| {
                Light::Spot(SpotLight {
                    position,
                    orientation: shafts_model::light::orientation_towards(dir),
                    inner_angle: inner,
                    outer_angle: outer,
                    intensity,
                    color: Vec3::ONE,
                    range,
                    radius,
                })
            }),
        (vec3(), 0.0f32..1e6).prop_map(|(position, intensity)| Light::Point(PointLight {
            position,
            orientation: Quat::IDENTITY,
            intensity,
            ..PointLight::default()
        })),
        (vec3(), 0.0f32..1e5).prop_map(|(dir, illuminance)| Light::Directional(DirectionalLight {
            orientation: shafts_model::light::orientation_towards(dir),
            illuminance,
            color: Vec3::ONE,
        })),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn terms_are_finite(light in light(), medium in medium(), phase in phase(), camera in vec3(),
                        point in vec3(), dt in 0.0f32..10.0, on_light in any::<bool>()) {
        prop_assert!(light.validate().is_ok());
        let point = if on_light { light.position().unwrap_or(point) } else { point };
        let xi = sample_weight(camera, point, &light, &medium, &phase, dt);
        prop_assert!(xi.is_finite() && xi >= 0.0, "ξ = {xi}");
        let e = incident_radiance(&light, None, &medium, point);
        prop_assert!(e.is_finite() && e.min_element() >= 0.0, "I_p = {e}");
        let local = point - light.position().unwrap_or(Vec3::ZERO);
        let f = light.angular_factor(local);
        prop_assert!((0.0..=1.0).contains(&f));
        prop_assert!(light.map_uv(local).is_none_or(|uv| uv.is_finite()));
    }

    #[test]
    fn phase_is_finite(phase in phase(), c in -2.0f64..2.0) {
        let v = phase.eval(c);
        prop_assert!(v.is_finite() && v >= 0.0);
        prop_assert!(v <= phase.max_value() * (1.0 + 1e-9));
        prop_assert!(phase.eval(c as f32).is_finite());
    }

    #[test]
    fn map_samples_are_finite(u in -1.0f32..2.0, v in -1.0f32..2.0, w in 1u32..8, h in 1u32..8) {
        let map = IlluminationMap::from_fn(w, h, |uv| [uv.x * 3.0, uv.y, 0.5]);
        prop_assert!(map.sample(Vec2::new(u, v)).is_finite());
    }

    #[test]
    fn poisson_bounds_are_finite(h in 1e-6f64..10.0, dt in 1e-4f64..10.0, eps in 1e-9f64..1.0) {
        let (lo, hi) = plane_sum_ratio_bounds(h, dt);
        prop_assert!(lo.is_finite() && hi.is_finite() && lo <= 1.0 && hi >= 1.0);
        prop_assert!(plane_sum_relative_error(h, dt).is_finite());
        prop_assert!(spacing_for_error(h, eps).is_finite());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]

    #[test]
    fn reference_is_finite_or_an_error(light in light(), medium in medium(), phase in phase(), origin in vec3(),
                                       target in vec3(), length in prop_oneof![Just(0.0f64), 0.0f64..1e3],
                                       aim_at_light in any::<bool>(), shadowed in any::<bool>()) {
        let origin = origin.as_dvec3();
        let light_at = light.position().unwrap_or(Vec3::ZERO).as_dvec3();
        let target = if aim_at_light { light_at } else { target.as_dvec3() };
        let direction = (target - origin).try_normalize().unwrap_or(DVec3::X);
        let ray = Ray { origin, direction, length };
        let lit = LitMedium { light: &light, map: None, medium, phase };
        let settings = ReferenceSettings { max_evals: 4_000, ..ReferenceSettings::default() };
        let result = if shadowed {
            let occ = SphereOccluder {
                light: light_at,
                center: light_at + DVec3::new(0.3, -1.0, 0.2),
                radius: 0.4,
            };
            in_scattering(&ray, &lit, &occ, &settings)
        } else {
            in_scattering_unshadowed(&ray, &lit, &settings)
        };
        match result {
            Ok(e) => prop_assert!(e.value.is_finite() && e.value.min_element() >= 0.0 && e.error.is_finite(),
                                  "{e:?}"),
            Err(ModelError::RayThroughLight { .. }) => prop_assert!(aim_at_light && light.radius() == 0.0),
            Err(other) => prop_assert!(false, "unexpected error {other}"),
        }
    }
}
