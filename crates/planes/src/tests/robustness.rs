//! No NaN or infinity at the light itself, and errors or empty meshes (never panics) for degenerate inputs.

use super::*;
use crate::{DepthRange, PlaneMesh, PlanesError, Spacing, WeightMode, generate};
use glam::Quat;
use proptest::prelude::*;
use shafts_model::ModelError;

const MODES: [(WeightMode, bool); 5] = [
    (WeightMode::Point, false),
    (WeightMode::Point, true),
    (WeightMode::Slab, false),
    (WeightMode::Slab, true),
    (WeightMode::Fragment, false),
];

fn assert_finite(mesh: &PlaneMesh, lit: &LitMedium<'_>, probes: &[Vec2]) {
    for v in mesh.vertices() {
        assert!(Vec3::from(v.position).is_finite() && v.weight.is_finite() && v.weight >= 0.0, "{v:?}");
        assert!(v.slab[0].is_finite() && v.slab[1].is_finite() && v.slab[0] <= v.slab[1]);
    }
    for &ndc in probes {
        let value = mesh.radiance_unshadowed(lit, ndc);
        assert!(value.is_finite() && value.min_element() >= 0.0, "{value} at {ndc}");
    }
}

#[test]
fn no_nan_or_inf_with_the_light_on_a_plane_and_on_a_vertex() {
    // The light on the view axis at depth 3; a single plane at depth exactly 3 and an even grid put a vertex on
    // it, so that vertex's r is exactly 0 and its ray passes through the light.
    let camera = Camera { near: 0.5, far: 10.0, ..Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y) };
    let spot = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, -1.0, -1.0), 0.6));
    for light in [point_light(Vec3::new(0.0, 0.0, -3.0)), spot] {
        for phase in [Phase::nishita_normalized(), Phase::Nishita { k: 30.0 }, Phase::HenyeyGreenstein { g: 0.9 }] {
            let lit = lit(&light, 0.5, phase);
            for (weights, isq) in MODES {
                for (planes, depth_range) in [
                    (1, DepthRange::Explicit { near: 2.5, far: 3.5 }),
                    (11, DepthRange::Explicit { near: 2.5, far: 3.5 }),
                    (40, DepthRange::Light),
                ] {
                    let s = PlaneSettings {
                        weights,
                        inverse_square_per_fragment: isq,
                        depth_range,
                        vertex_at_light: true,
                        ..settings(planes, 8)
                    };
                    let mesh = generate(&camera, &lit, &s).unwrap();
                    assert!(!mesh.is_empty());
                    // Under the spot's falloff table the planes sit at their slabs' near ends, off the light.
                    if planes < 40 && !mesh.clips_to_surface() {
                        let on_light =
                            mesh.vertices().iter().any(|v| Vec3::from(v.position) == light.position().unwrap());
                        assert!(on_light, "a vertex exactly at the light");
                    }
                    let probes = [Vec2::ZERO, Vec2::new(1e-7, 0.0), Vec2::new(0.01, -0.02), Vec2::new(0.5, 0.5)];
                    assert_finite(&mesh, &lit, &probes);
                    // Along the ray through a point light every plane is lit (behind the spot's apex, only its own,
                    // where the fragment samples the plane's point: this ray is 45° off the spot's axis, outside its
                    // 34° cone but for the apex, and slab weights restored per fragment clip it to nothing).
                    let clipped = matches!(light, Light::Spot(_)) && weights == WeightMode::Slab && isq;
                    if matches!(light, Light::Point(_)) || (planes < 40 && !clipped) {
                        assert!(mesh.radiance_unshadowed(&lit, Vec2::ZERO).x > 0.0, "{weights:?} {planes}");
                    }
                }
            }
        }
    }
}

#[test]
fn degenerate_cameras_are_errors() {
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let ok = bench_camera();
    let cases = [
        Camera { near: 2.0, far: 2.0, ..ok },
        Camera { near: 3.0, far: 2.0, ..ok },
        Camera { near: -1.0, ..ok },
        Camera { fov_y: 0.0, ..ok },
        Camera { aspect: 0.0, ..ok },
        Camera { aspect: -1.0, ..ok },
        Camera { fov_y: f32::NAN, ..ok },
        Camera { far: f32::INFINITY, ..ok },
        Camera { position: Vec3::splat(f32::INFINITY), ..ok },
        Camera { orientation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), ..ok },
        Camera { orientation: Quat::from_xyzw(1.0, 1.0, 0.0, 0.0), ..ok },
    ];
    for camera in cases {
        let mut mesh = generate(&ok, &lit, &PlaneSettings::default()).unwrap();
        assert!(!mesh.is_empty());
        let err = mesh.regenerate(&camera, &lit, &PlaneSettings::default());
        assert!(
            matches!(err, Err(PlanesError::Model(shafts_model::ModelError::InvalidCamera { .. }))),
            "{camera:?}: {err:?}"
        );
        assert!(mesh.is_empty() && mesh.vertices().is_empty(), "a failed regeneration leaves the mesh empty");
        assert_eq!(mesh.radiance_unshadowed(&lit, Vec2::ZERO), Vec3::ZERO);
    }
}

#[test]
fn degenerate_cones_and_lights_give_errors_or_empty_meshes() {
    let camera = bench_camera();
    let base = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 0.5);
    let errors = [
        SpotLight { outer_angle: 0.0, inner_angle: 0.0, ..base },
        SpotLight { outer_angle: std::f32::consts::FRAC_PI_2, ..base },
        SpotLight { inner_angle: 0.6, ..base },
        SpotLight { range: Some(0.0), ..base },
        SpotLight { range: Some(f32::NAN), ..base },
        SpotLight { position: Vec3::splat(f32::NAN), ..base },
        SpotLight { orientation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), ..base },
        SpotLight { intensity: -1.0, ..base },
        SpotLight { radius: f32::INFINITY, ..base },
    ];
    for spot in errors {
        let light = Light::Spot(spot);
        let lit = lit(&light, 0.5, Phase::nishita_normalized());
        let r = generate(&camera, &lit, &PlaneSettings::default());
        assert!(matches!(r, Err(PlanesError::Model(ModelError::OutOfRange { .. }))), "{spot:?}: {r:?}");
    }
    // Valid but degenerate: a hair-thin cone, a range of a nanometre, no light at all.
    let empty_or_tiny = [
        SpotLight { outer_angle: 1e-6, inner_angle: 0.0, ..base },
        SpotLight { range: Some(1e-9), ..base },
        SpotLight { intensity: 0.0, ..base },
    ];
    for spot in empty_or_tiny {
        let light = Light::Spot(spot);
        let lit = lit(&light, 0.5, Phase::nishita_normalized());
        for (weights, isq) in MODES {
            let s = PlaneSettings { weights, inverse_square_per_fragment: isq, ..PlaneSettings::default() };
            let mesh = generate(&camera, &lit, &s).unwrap();
            assert_finite(&mesh, &lit, &[Vec2::ZERO, Vec2::new(0.0, 0.9)]);
        }
    }
    // Bad medium or phase parameters are errors too.
    let light = Light::Spot(base);
    let bad_medium = LitMedium { medium: Medium::uniform(f32::NAN), ..lit(&light, 0.5, Phase::Isotropic) };
    assert!(matches!(generate(&camera, &bad_medium, &PlaneSettings::default()), Err(PlanesError::Model(_))));
    let bad_phase = lit(&light, 0.5, Phase::HenyeyGreenstein { g: 1.0 });
    assert!(matches!(generate(&camera, &bad_phase, &PlaneSettings::default()), Err(PlanesError::Model(_))));
}

#[test]
fn empty_and_oversized_requests() {
    let camera = bench_camera();
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let none = generate(&camera, &lit, &settings(0, 30)).unwrap();
    assert!(none.is_empty() && none.stats().lattice_planes == 0);
    let behind = PlaneSettings { depth_range: DepthRange::Explicit { near: 30.0, far: 40.0 }, ..settings(10, 4) };
    let mesh = generate(&camera, &lit, &behind).unwrap();
    assert!(mesh.is_empty() && mesh.stats().depth_range.is_none());
    let too_many = PlaneSettings { spacing: Spacing::Fixed { spacing: 1e-6 }, ..settings(0, 4) };
    assert!(matches!(generate(&camera, &lit, &too_many), Err(PlanesError::TooManyPlanes { .. })));
    let huge = PlaneSettings { cull: false, ..settings(crate::MAX_PLANES, crate::MAX_GRID) };
    assert!(matches!(generate(&camera, &lit, &huge), Err(PlanesError::TooLarge { .. })));
    let one = generate(&camera, &lit, &settings(1, 1)).unwrap();
    assert_eq!((one.vertices().len(), one.indices().len()), (4, 6));
}

#[test]
fn regenerating_reuses_the_mesh_and_matches_a_fresh_one() {
    let camera = bench_camera();
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let mut mesh = generate(&camera, &lit, &settings(40, 30)).unwrap();
    let other = Camera::looking_at(Vec3::new(1.0, 2.0, 5.0), Vec3::ZERO, Vec3::Y);
    let s = PlaneSettings { weights: WeightMode::Slab, vertex_at_light: true, ..settings(12, 9) };
    mesh.regenerate(&other, &lit, &s).unwrap();
    let fresh = generate(&other, &lit, &s).unwrap();
    assert_eq!(mesh.vertices(), fresh.vertices());
    assert_eq!(mesh.indices(), fresh.indices());
    assert_eq!(mesh.planes(), fresh.planes());
    assert_eq!(mesh.stats(), fresh.stats());
    assert_eq!(mesh.grid_lines(), fresh.grid_lines());
}

fn wild() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        1 => Just(0.0f32),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(-f32::INFINITY),
        1 => Just(1e-30f32),
        1 => Just(1e30f32),
        1 => any::<f32>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_inputs_never_panic_and_never_give_nan(
        pos in (wild(), wild(), wild()),
        quat in (wild(), wild(), wild(), wild()),
        fov in wild(), aspect in wild(), near in wild(), far in wild(),
        light_pos in (wild(), wild(), wild()),
        dir in (wild(), wild(), wild()),
        outer in wild(), range in prop::option::of(wild()), radius in wild(),
        sigma in wild(), k in wild(),
        planes in 0u32..6, grid in 1u32..5, mode in 0usize..5, point in any::<bool>(),
        spacing in wild(), cutoff in prop::option::of(wild()), snap in any::<bool>(),
    ) {
        let camera = Camera {
            position: Vec3::new(pos.0, pos.1, pos.2),
            orientation: Quat::from_xyzw(quat.0, quat.1, quat.2, quat.3).normalize(),
            fov_y: fov, aspect, near, far,
        };
        let position = Vec3::new(light_pos.0, light_pos.1, light_pos.2);
        let light = if point {
            Light::Point(PointLight { position, range, radius, ..PointLight::default() })
        } else {
            let mut s = SpotLight::pointing(position, Vec3::new(dir.0, dir.1, dir.2), outer);
            s.inner_angle = 0.5 * outer;
            s.range = range;
            s.radius = radius;
            Light::Spot(s)
        };
        let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(sigma), phase: Phase::Nishita { k } };
        let (weights, isq) = MODES[mode];
        let spacing = if planes % 2 == 0 { Spacing::Uniform { count: planes } } else { Spacing::Fixed { spacing } };
        let s = PlaneSettings {
            spacing, weights, inverse_square_per_fragment: isq, intensity_cutoff: cutoff, vertex_at_light: snap,
            ..settings(planes, grid)
        };
        if let Ok(mesh) = generate(&camera, &lit, &s) {
            assert_finite(&mesh, &lit, &[Vec2::ZERO, Vec2::new(-0.7, 0.3), Vec2::new(1.0, 1.0)]);
        }
    }
}
