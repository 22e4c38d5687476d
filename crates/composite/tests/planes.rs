//! The sampling planes on a real adapter: against the CPU evaluator of the same sum (they must agree to 1e-3), and
//! against the f64 reference (within the discretisation error the settings give).

mod common;

use common::*;
use glam::{UVec2, Vec2, Vec3};
use shafts_composite::uniforms::{FrameParams, SharedLayouts};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering_unshadowed};
use shafts_model::{IlluminationMap, Light, Medium, Phase, SpotLight};
use shafts_planes::{Camera, PlaneSettings, Spacing, WeightMode};

const SIZE: u32 = 48;

fn scene() -> (Light, Camera, Medium, Phase) {
    let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()));
    (light, Camera::default(), Medium::uniform(0.5), Phase::Nishita { k: 0.5 })
}

/// `medium` in a fog volume 100 m across round the scene: the same medium in view, but bounded.
fn in_volume(medium: Medium) -> Medium {
    let volume = shafts_model::FogVolume::from_corners(Vec3::splat(-50.0), Vec3::splat(50.0));
    Medium { volumes: shafts_model::FogVolumes::new(&[volume]).expect("a valid fog volume"), ..medium }
}

fn cpu_image(mesh: &shafts_planes::PlaneMesh, lit: &LitMedium<'_>) -> Vec<f64> {
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let ndc = Camera::pixel_ndc(Vec2::new(x as f32, y as f32), UVec2::splat(SIZE));
            out.push(f64::from(mesh.radiance_unshadowed(lit, ndc).x));
        }
    }
    out
}

fn mean_relative_difference(got: &[f64], want: &[f64]) -> f64 {
    let num: f64 = got.iter().zip(want).map(|(g, w)| (g - w).abs()).sum();
    let den: f64 = want.iter().map(|w| w.abs()).sum();
    num / den.max(1e-300)
}

#[test]
fn gpu_planes_match_the_cpu_evaluator() {
    let gpu = gpu();
    let (light, camera, medium, phase) = scene();
    let smooth = IlluminationMap::from_fn(32, 32, |uv| {
        let d = (uv - Vec2::splat(0.5)).length();
        [1.0 - d, 0.8, 0.5 + 0.5 * d]
    });
    // Smooth enough for longer cone-edge sub-pieces (shafts_planes::eval::edge_piece_texels): both paths run.
    assert!(smooth.smooth_scale() > 1, "{}", smooth.smooth_scale());
    // Finer than the planes' spacing: looked up prefiltered over each fragment's stretch (stretch_intensity), at
    // several levels of its pyramid; 250 × 97 texels make some levels round down.
    let stripes = IlluminationMap::from_fn(250, 97, |uv| {
        let on = ((uv.x * 250.0) as u32 + (uv.y * 97.0) as u32).is_multiple_of(2);
        [if on { 1.0 } else { 0.1 }, 0.5, uv.x]
    });
    assert_eq!(stripes.smooth_scale(), 1);
    let mut totals = Vec::new();
    let forward = Phase::HenyeyGreenstein { g: 0.6 };
    for (weights, map, per_fragment, phase, piece_angle, bounded) in [
        (WeightMode::Point, None, false, phase, None, false),
        (WeightMode::Slab, None, false, phase, None, false),
        (WeightMode::Fragment, None, false, phase, None, false),
        (WeightMode::Point, Some(&smooth), false, phase, None, false),
        (WeightMode::Point, None, true, phase, None, false),
        (WeightMode::Slab, Some(&smooth), true, phase, None, false),
        // Henyey–Greenstein's lobe integrated per fragment, and evaluated per fragment.
        (WeightMode::Slab, None, true, forward, None, false),
        (WeightMode::Fragment, None, false, forward, None, false),
        (WeightMode::Slab, Some(&stripes), true, phase, None, false),
        (WeightMode::Point, Some(&stripes), true, phase, None, false),
        // The table's pieces narrower than the plane count's, and wider.
        (WeightMode::Slab, Some(&stripes), true, phase, Some(0.01), false),
        (WeightMode::Slab, Some(&smooth), true, phase, Some(0.5), false),
        // A spot without a map in a fog volume round the scene: no falloff table, the cone-edge integration.
        (WeightMode::Slab, None, true, phase, None, true),
    ] {
        let medium = if bounded { in_volume(medium) } else { medium };
        let lit = LitMedium { light: &light, map, medium, phase };
        let settings = PlaneSettings {
            weights,
            inverse_square_per_fragment: per_fragment,
            piece_angle,
            ..PlaneSettings::paper(weights)
        };
        let mesh = shafts_planes::generate(&camera, &lit, &settings).unwrap();
        assert!(!mesh.is_empty());
        // Set apart from the plane count, or the count's (40 planes: 0.04 rad).
        let angle = piece_angle.unwrap_or(shafts_planes::eval::stretch_piece_angle(40));
        assert_eq!(mesh.fragment_stage().map(|s| s.piece_angle), Some(angle));
        // A map under weights restored per fragment is looked up by its epipolar table, and so is the falloff of a
        // spot without one under slab weights outside fog volumes.
        let tabled = per_fragment && (map.is_some() || (weights == WeightMode::Slab && !bounded));
        assert_eq!(mesh.epipolar().is_some(), tabled, "{weights:?} map={} bounded={bounded}", map.is_some());
        let params = FrameParams { medium, phase, exposure: 8.0, ..FrameParams::default() };
        let image = planes_image(&gpu, &light, map, &params, &camera, &mesh, SIZE, SIZE);
        let got: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
        let want = cpu_image(&mesh, &lit);
        if mesh.epipolar().is_some() {
            // The table by four loads, where the device cannot filter Rgba32Float, computes the same.
            let loads = SharedLayouts::with_map_filtering(&gpu.device, false);
            let image = planes_image_with(&gpu, &loads, &light, map, &params, &camera, &mesh, SIZE, SIZE);
            let by_loads: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
            let d = mean_relative_difference(&by_loads, &want);
            assert!(d <= 1e-3, "{weights:?} by loads: mean relative difference {d}");
        }
        assert!(want.iter().filter(|v| **v > 0.0).count() > 200, "the beam should cover the image");
        let d = mean_relative_difference(&got, &want);
        eprintln!(
            "{weights:?} {phase:?} map={} inverse-square per fragment={per_fragment} pieces={piece_angle:?} \
             bounded={bounded}: GPU vs CPU mean relative difference {d:.2e}",
            map.is_some()
        );
        assert!(d <= 1e-3, "{weights:?} {phase:?}: mean relative difference {d}");
        totals.push(got.iter().sum::<f64>());
    }
    // The map really modulates the beam (its red channel falls off from the centre).
    assert!(totals[3] < 0.95 * totals[0], "map {} vs none {}", totals[3], totals[0]);
}

#[test]
fn gpu_planes_approach_the_reference() {
    let gpu = gpu();
    let (light, camera, medium, phase) = scene();
    let lit = LitMedium { light: &light, map: None, medium, phase };
    let settings = ReferenceSettings::default();
    let mut truth = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let ndc = Camera::pixel_ndc(Vec2::new(x as f32, y as f32), UVec2::splat(SIZE));
            let dir = camera.ndc_direction_f64(ndc.as_dvec2());
            // To the far plane: the planes span the light's volume, which ends well before it.
            let z = f64::from(camera.far);
            let forward = camera.forward().as_dvec3();
            let t = z / dir.dot(forward);
            let ray = shafts_model::Ray { origin: camera.position.as_dvec3(), direction: dir, length: t };
            truth.push(in_scattering_unshadowed(&ray, &lit, &settings).unwrap().value.x);
        }
    }
    let mut errors = Vec::new();
    for (count, grid, accurate) in [(40u32, 30u32, false), (160, 60, false), (40, 30, true)] {
        let base = if accurate { PlaneSettings::accurate(count, grid) } else { PlaneSettings::paper(WeightMode::Slab) };
        let plane_settings = PlaneSettings { spacing: Spacing::Uniform { count }, grid: [grid, grid], ..base };
        let mesh = shafts_planes::generate(&camera, &lit, &plane_settings).unwrap();
        let params = FrameParams { medium, phase, exposure: 8.0, ..FrameParams::default() };
        let image = planes_image(&gpu, &light, None, &params, &camera, &mesh, SIZE, SIZE);
        let got: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
        errors.push((count, grid, accurate, relative_rmse(&got, &truth)));
    }
    eprintln!("planes (slab weights) relative RMSE against the reference: {errors:?}");
    assert!(errors[1].3 < errors[0].3, "more planes and quads should reduce the error: {errors:?}");
    assert!(errors[0].3 < 0.05, "paper settings: {errors:?}");
    assert!(errors[2].3 < errors[0].3, "the accurate stage should beat plain slab weights: {errors:?}");
}

/// A sun and a spot light in a medium bounded by two fog volumes (one rotated, densities 1 and 2): the GPU planes
/// against the CPU evaluator of the same sum (≤ 1e-3) in every weight mode, and against the reference.
#[test]
fn gpu_planes_in_fog_volumes_match_the_cpu_evaluator_and_approach_the_reference() {
    use shafts_model::{DirectionalLight, FogVolume, FogVolumes};
    let gpu = gpu();
    let (spot, camera, medium, phase) = scene();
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
    let medium = medium.within(volumes);
    let sun = Light::Directional(DirectionalLight {
        orientation: shafts_model::light::orientation_towards(Vec3::new(0.4, -1.0, -0.3)),
        illuminance: 4.0,
        color: Vec3::ONE,
    });
    for (name, light) in [("sun", sun), ("spot", spot)] {
        for (weights, per_fragment) in [
            (WeightMode::Slab, true),
            (WeightMode::Slab, false),
            (WeightMode::Point, false),
            (WeightMode::Fragment, false),
        ] {
            let lit = LitMedium { light: &light, map: None, medium, phase };
            let settings = PlaneSettings {
                weights,
                inverse_square_per_fragment: per_fragment,
                spacing: Spacing::Uniform { count: 48 },
                ..PlaneSettings::paper(weights)
            };
            let mesh = shafts_planes::generate(&camera, &lit, &settings).unwrap();
            assert!(!mesh.is_empty(), "{name}");
            let stats = mesh.stats();
            assert!(stats.quads_culled > 0, "{name}: the volumes' projection culls quads: {stats:?}");
            let params = FrameParams { medium, phase, exposure: 8.0, ..FrameParams::default() };
            let image = planes_image(&gpu, &light, None, &params, &camera, &mesh, SIZE, SIZE);
            let got: Vec<f64> = image.iter().map(|p| f64::from(p[0])).collect();
            let want = cpu_image(&mesh, &lit);
            assert!(want.iter().filter(|v| **v > 0.0).count() > 200, "{name}: the medium should cover the image");
            let d = mean_relative_difference(&got, &want);
            eprintln!("{name} {weights:?} per fragment={per_fragment}: GPU vs CPU mean relative difference {d:.2e}");
            assert!(d <= 1e-3, "{name} {weights:?}: mean relative difference {d}");
            if weights == WeightMode::Slab && per_fragment {
                // Against the reference: the default weights' error, all pixels.
                let settings = ReferenceSettings { rel_tol: 1e-7, ..ReferenceSettings::default() };
                let truth: Vec<f64> = (0..SIZE * SIZE)
                    .map(|k| {
                        let ndc =
                            Camera::pixel_ndc(Vec2::new((k % SIZE) as f32, (k / SIZE) as f32), UVec2::splat(SIZE));
                        let dir = camera.ndc_direction_f64(ndc.as_dvec2());
                        let ray = shafts_model::Ray {
                            origin: camera.position.as_dvec3(),
                            direction: dir.normalize(),
                            length: f64::from(camera.far) * dir.length(),
                        };
                        in_scattering_unshadowed(&ray, &lit, &settings).unwrap().value.x
                    })
                    .collect();
                let num: f64 = want.iter().zip(&truth).map(|(g, w)| (g - w).powi(2)).sum();
                let den: f64 = truth.iter().map(|w| w * w).sum();
                let rel_rmse = (num / den).sqrt();
                eprintln!("{name}: 48 slab planes vs the reference, I_s relative RMSE {:.3}%", 100.0 * rel_rmse);
                assert!(rel_rmse < 0.02, "{name}: {rel_rmse}");
            }
        }
    }
}
