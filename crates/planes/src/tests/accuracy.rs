//! The evaluator against the f64 reference: convergence, and the near-light error that slab mode removes.

use super::*;
use crate::{DepthRange, PlaneMesh, Spacing, WeightMode, generate};
use shafts_model::{SphereOccluder, Unoccluded};

fn relative_error(mesh: &PlaneMesh, lit: &LitMedium<'_>, ndc: Vec2, truth: DVec3, vis: &dyn Visibility) -> f64 {
    let value = mesh.radiance(lit, ndc, f32::INFINITY, vis).as_dvec3();
    ((value - truth).length() / truth.length()).abs()
}

/// Pixels inside the benchmark scene's beam, on a 6×6 grid over the middle of the image.
fn beam_pixels() -> Vec<Vec2> {
    (0..36).map(|k| Vec2::new(-0.5 + 0.2 * (k % 6) as f32, -0.8 + 0.2 * (k / 6) as f32)).collect()
}

#[test]
fn the_evaluator_converges_to_the_reference() {
    let camera = bench_camera();
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let occluder =
        SphereOccluder { light: light.position().unwrap().as_dvec3(), center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
    for (vis, shadowed) in [(&Unoccluded as &dyn Visibility, false), (&occluder as &dyn Visibility, true)] {
        let modes = [
            (WeightMode::Point, false),
            (WeightMode::Slab, false),
            (WeightMode::Slab, true),
            (WeightMode::Fragment, false),
        ];
        for (weights, isq) in modes {
            let mut previous = f64::INFINITY;
            let mut errors = Vec::new();
            let mut tabled = false;
            for (planes, grid) in [(10, 6), (20, 12), (40, 24), (80, 48)] {
                // Under the spot's falloff table (slab weights restored per fragment) the pieces, not the planes,
                // follow the shadow: they narrow with the count.
                let piece_angle = Some((0.4 / planes as f32).max(crate::MIN_PIECE_ANGLE));
                let s =
                    PlaneSettings { weights, inverse_square_per_fragment: isq, piece_angle, ..settings(planes, grid) };
                let mesh = generate(&camera, &lit, &s).unwrap();
                tabled = mesh.epipolar().is_some();
                let [z0, z1] = mesh.stats().depth_range.unwrap();
                let (mut sum, mut count) = (0.0, 0);
                for ndc in beam_pixels() {
                    let truth = reference(&camera, &lit, ndc, (f64::from(z0), f64::from(z1)), vis);
                    if truth.x > 2e-4 {
                        sum += relative_error(&mesh, &lit, ndc, truth, vis);
                        count += 1;
                    }
                }
                assert!(count >= 20, "most pixels are lit");
                let mean = sum / f64::from(count);
                errors.push(mean);
                // A shadow edge is a step along the ray, which a plane sum samples with an O(Δt) error of
                // erratic sign: only smooth beams converge monotonically.
                if !shadowed {
                    assert!(mean < previous, "{weights:?} isq={isq}: errors grow: {errors:?}");
                }
                previous = mean;
            }
            if shadowed && tabled {
                // The falloff's table starts 15× nearer (0.86% at 10 planes, against 14.7% for point weights) and
                // ends 4× nearer (0.22% against 0.97%), where H at one point a piece is what is left.
                assert!(previous < 0.003 && previous < 0.3 * errors[0], "{weights:?} isq={isq} shadowed: {errors:?}");
            } else if shadowed {
                assert!(previous < 0.02 && previous < 0.2 * errors[0], "{weights:?} isq={isq} shadowed: {errors:?}");
            } else {
                assert!(previous < 0.003, "{weights:?} isq={isq}: {errors:?}");
            }
        }
    }
}

/// A camera zoomed onto a point light 3 m away, 41 planes 0.07 apart with the middle one through the light.
fn near_light_setup(grid: u32, vertex_at_light: bool) -> (Camera, Light, PlaneSettings) {
    let camera = Camera { fov_y: 3f32.to_radians(), near: 0.5, ..Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y) };
    let light = point_light(Vec3::new(0.013, 0.007, -3.0));
    let half = 0.035 + 0.07 * 20.0;
    let s = PlaneSettings {
        depth_range: DepthRange::Explicit { near: 3.0 - half, far: 3.0 + half },
        vertex_at_light,
        ..settings(41, grid)
    };
    (camera, light, s)
}

/// NDC points whose rays pass the light at `h`, in several directions.
fn pixels_at(camera: &Camera, light: &Light, h: f32) -> Vec<Vec2> {
    let centre = camera.project(light.position().unwrap()).unwrap();
    let scale = camera.half_extents().y * 3.0;
    (0..8)
        .map(|k| {
            let a = 0.3 + k as f32 * std::f32::consts::TAU / 8.0;
            centre + Vec2::new(a.cos(), a.sin()) * (h / scale)
        })
        .collect()
}

/// The worst relative errors of `a` and `b` over pixels whose rays pass the light at each of `distances`.
fn worst_near(setup: (&Camera, &Light, &LitMedium<'_>), a: &PlaneMesh, b: &PlaneMesh, distances: &[f32]) -> (f64, f64) {
    let (camera, light, lit) = setup;
    let [z0, z1] = a.stats().depth_range.unwrap();
    assert_eq!(Some([z0, z1]), b.stats().depth_range);
    let (mut wa, mut wb) = (0.0f64, 0.0f64);
    for &h in distances {
        for ndc in pixels_at(camera, light, h) {
            let truth = reference(camera, lit, ndc, (f64::from(z0), f64::from(z1)), &Unoccluded);
            wa = wa.max(relative_error(a, lit, ndc, truth, &Unoccluded));
            wb = wb.max(relative_error(b, lit, ndc, truth, &Unoccluded));
        }
    }
    (wa, wb)
}

#[test]
fn slab_weights_remove_the_near_light_error() {
    // Rays 5 to 20 mm from the light, 41 planes 70 mm apart, one through the light, 64×64 quads: slab weights with
    // the inverse square restored per fragment and a vertex at the light.
    let (camera, light, s) = near_light_setup(64, true);
    for phase in [Phase::nishita_normalized(), Phase::Isotropic, Phase::HenyeyGreenstein { g: 0.6 }] {
        let lit = lit(&light, 0.5, phase);
        let point = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Point, vertex_at_light: false, ..s })
            .unwrap();
        let accurate = PlaneSettings { depth_range: s.depth_range, ..PlaneSettings::accurate(41, 64) };
        let slab = generate(&camera, &lit, &accurate).unwrap();
        assert_eq!(point.planes().len(), 41);
        assert!((point.planes()[20].depth - 3.0).abs() < 1e-5, "a plane through the light");
        let (p, q) = worst_near((&camera, &light, &lit), &point, &slab, &[0.005, 0.01, 0.02]);
        assert!(p >= 0.2, "{phase:?}: point sampling should err by 20% or more here: {p}");
        assert!(q <= 0.01, "{phase:?}: slab weights should err by at most 1%: {q} (point {p})");
    }
}

#[test]
fn plain_slab_weights_remove_the_near_light_error_on_a_fine_grid() {
    // Without the per-fragment inverse square, Gouraud interpolation of the 1/h peak needs quads well below h.
    let (camera, light, s) = near_light_setup(96, false);
    let lit = lit(&light, 0.5, Phase::Isotropic);
    let point = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Point, ..s }).unwrap();
    let slab = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Slab, ..s }).unwrap();
    let (p, q) = worst_near((&camera, &light, &lit), &point, &slab, &[0.015, 0.02]);
    assert!(p >= 0.2 && q <= 0.01, "point {p}, slab {q}");
}

#[test]
fn restoring_the_inverse_square_per_fragment_cuts_the_interpolation_error() {
    let (camera, light, s) = near_light_setup(32, false);
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    for weights in [WeightMode::Point, WeightMode::Slab] {
        let gouraud = generate(&camera, &lit, &PlaneSettings { weights, ..s }).unwrap();
        let restored =
            generate(&camera, &lit, &PlaneSettings { weights, inverse_square_per_fragment: true, ..s }).unwrap();
        // The vertices' values are the same.
        let stage = restored.fragment_stage().unwrap();
        for (a, b) in gouraud.vertices().iter().zip(restored.vertices()) {
            let g = crate::geometry_factor(&camera, &light, &stage, Vec3::from(b.position), b.slab);
            assert!((b.weight * g - a.weight).abs() <= 1e-5 * a.weight, "{} vs {}", b.weight * g, a.weight);
        }
        let (e_gouraud, e_restored) = worst_near((&camera, &light, &lit), &gouraud, &restored, &[0.005, 0.01, 0.02]);
        let (_, e_far) = worst_near((&camera, &light, &lit), &gouraud, &restored, &[0.05]);
        match weights {
            WeightMode::Slab => assert!(e_restored < 0.2 * e_gouraud, "{e_restored} vs {e_gouraud}"),
            // Point sampling keeps its plane-sum error; only the interpolation part goes.
            _ => assert!(e_restored < e_gouraud, "{e_restored} vs {e_gouraud}"),
        }
        assert!(e_far < 0.01, "{weights:?} far: {e_far}");
    }
}

#[test]
fn slab_weights_are_exact_along_vertex_rays_however_close_to_the_light() {
    // At the vertices no interpolation is involved: what is left is the slab quadrature.
    let (camera, light, s) = near_light_setup(16, true);
    let lit = lit(&light, 0.5, Phase::HenyeyGreenstein { g: 0.7 });
    let slab = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Slab, ..s }).unwrap();
    let point = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Point, ..s }).unwrap();
    let [z0, z1] = slab.stats().depth_range.unwrap();
    let at = camera.project(light.position().unwrap()).unwrap();
    let (xs, ys) = slab.grid_lines();
    let mut checked = 0;
    let mut worst_point = 0.0f64;
    for &x in xs {
        for &y in ys {
            let ndc = Vec2::new(x, y);
            if (ndc - at).length() < 1e-5 {
                continue; // the ray through the light itself: infinite, regularised
            }
            let truth = reference(&camera, &lit, ndc, (f64::from(z0), f64::from(z1)), &Unoccluded);
            let err = relative_error(&slab, &lit, ndc, truth, &Unoccluded);
            assert!(err < 1e-4, "vertex ray at {ndc}: slab error {err}");
            worst_point = worst_point.max(relative_error(&point, &lit, ndc, truth, &Unoccluded));
            checked += 1;
        }
    }
    assert!(checked > 200 && worst_point > 0.05, "{checked} rays, point error {worst_point}");
}

#[test]
fn near_light_spacing_reduces_the_point_sampling_error() {
    let (camera, light, s) = near_light_setup(64, false);
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let uniform = generate(&camera, &lit, &s).unwrap();
    let dense = PlaneSettings { spacing: Spacing::NearLight { count: 41, core: 0.05 }, ..s };
    let dense = generate(&camera, &lit, &dense).unwrap();
    let [z0, z1] = uniform.stats().depth_range.unwrap();
    let (mut u, mut d) = (0.0f64, 0.0f64);
    for h in [0.01, 0.02] {
        for ndc in pixels_at(&camera, &light, h) {
            let truth = reference(&camera, &lit, ndc, (f64::from(z0), f64::from(z1)), &Unoccluded);
            u = u.max(relative_error(&uniform, &lit, ndc, truth, &Unoccluded));
            d = d.max(relative_error(&dense, &lit, ndc, truth, &Unoccluded));
        }
    }
    assert!(d < 0.25 * u, "near-light spacing {d} vs uniform {u}");
}

#[test]
fn small_angle_series_are_cos_and_sin_over_the_pieces_widths() {
    for k in -500..=500 {
        let x = k as f32 * 1e-3;
        let cs = crate::eval::small_angle_cos_sin(x);
        let bound = if x.abs() <= 0.16 { 2e-7 } else { 3e-6 };
        assert!((cs.x - x.cos()).abs() <= bound && (cs.y - x.sin()).abs() <= bound, "{x}: {cs} vs {}", x.cos());
    }
}

#[test]
fn one_plane_under_a_spots_falloff_table_follows_the_light_within_its_radius() {
    // A spot 3 m ahead pointing away from the camera, radius ε = 1 cm: rays from 2 mm to 4 cm off it pass the apex
    // and run inside the beam. Its table (the falloff alone) is integrated in the true angle from the light, the
    // pieces in the angle for the regularised distance √(h² + ε²); near the light they differ.
    let camera = Camera { fov_y: 3f32.to_radians(), near: 0.5, ..Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y) };
    let mut spot = SpotLight::pointing(Vec3::new(0.013, 0.007, -3.0), Vec3::NEG_Z, 0.5);
    spot.radius = 0.01;
    let light = Light::Spot(spot);
    let s = PlaneSettings {
        depth_range: DepthRange::Explicit { near: 1.5, far: 4.5 },
        piece_angle: Some(0.04),
        ..PlaneSettings::accurate(1, 10)
    };
    for phase in [Phase::Isotropic, Phase::HenyeyGreenstein { g: 0.6 }] {
        let lit = lit(&light, 0.5, phase);
        let mesh = generate(&camera, &lit, &s).unwrap();
        assert!(mesh.epipolar().is_some(), "a spot without a map has its falloff's table");
        let [z0, z1] = mesh.stats().depth_range.unwrap();
        let mut worst = 0.0f64;
        for h in [0.002, 0.005, 0.01, 0.04] {
            for ndc in pixels_at(&camera, &light, h) {
                let truth = reference(&camera, &lit, ndc, (f64::from(z0), f64::from(z1)), &Unoccluded);
                worst = worst.max(relative_error(&mesh, &lit, ndc, truth, &Unoccluded));
            }
        }
        assert!(worst < 0.01, "{phase:?}: worst relative error {worst}");
    }
}

#[test]
fn only_slab_weights_restored_per_fragment_tabulate_a_spots_falloff_in_unbounded_fog_up_to_80_degrees() {
    let camera = bench_camera();
    let spot = bench_spot(None);
    let point = point_light(Vec3::new(0.0, 5.0, 0.0));
    let mut wide = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, crate::MAX_FALLOFF_TABLE_ANGLE + 0.01);
    wide.inner_angle = 0.8 * wide.outer_angle;
    let wide = Light::Spot(wide);
    let phase = Phase::nishita_normalized();
    let cases = [
        (lit(&spot, 0.1, phase), WeightMode::Slab, true, true),
        (lit(&spot, 0.1, phase), WeightMode::Slab, false, false),
        (lit(&spot, 0.1, phase), WeightMode::Point, true, false),
        (lit(&spot, 0.1, phase), WeightMode::Fragment, false, false),
        (lit_in_volume(&spot, 0.1, phase), WeightMode::Slab, true, false),
        (lit(&point, 0.1, phase), WeightMode::Slab, true, false),
        (lit(&wide, 0.1, phase), WeightMode::Slab, true, false),
    ];
    for (lit, weights, isq, tabled) in cases {
        let s = PlaneSettings { weights, inverse_square_per_fragment: isq, ..settings(4, 8) };
        let mesh = generate(&camera, &lit, &s).unwrap();
        let what = format!("{:?} {weights:?} isq={isq} bounded={}", lit.light, lit.medium.volumes.is_bounded());
        assert_eq!(mesh.epipolar().is_some(), tabled, "{what}");
        assert_eq!(mesh.clips_to_surface(), tabled, "{what}");
        let falloff = shafts_model::EpipolarTable::falloff_map();
        assert!(mesh.epipolar().is_none_or(|t| t.is_for(lit.light, falloff, camera.position)), "{what}");
    }
}
