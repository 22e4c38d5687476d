//! Measures each weight mode against the `shafts_model` reference, near the light and far from it, and prints the
//! tables quoted in the crate docs.
//!
//! `cargo run --release -p shafts-planes --example accuracy`

use glam::{DVec3, Vec2, Vec3};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering_unshadowed};
use shafts_model::{Light, Medium, Phase, PointLight, Ray, SpotLight};
use shafts_planes::{Camera, DepthRange, PlaneMesh, PlaneSettings, Spacing, WeightMode, generate};

fn reference(camera: &Camera, lit: &LitMedium<'_>, ndc: Vec2, (z0, z1): (f64, f64)) -> f64 {
    let dir = camera.ndc_direction_f64(ndc.as_dvec2());
    let stretch = dir.length();
    let d = dir / stretch;
    let (t0, t1) = (z0 * stretch, z1 * stretch);
    let ray = Ray { origin: camera.position.as_dvec3() + d * t0, direction: d, length: t1 - t0 };
    let settings = ReferenceSettings { rel_tol: 1e-9, max_evals: 200_000, ..ReferenceSettings::default() };
    in_scattering_unshadowed(&ray, lit, &settings).expect("reference").value.x
        * (-f64::from(lit.medium.extinction) * t0).exp()
}

fn error(mesh: &PlaneMesh, lit: &LitMedium<'_>, ndc: Vec2, truth: f64) -> f64 {
    (f64::from(mesh.radiance_unshadowed(lit, ndc).x) / truth - 1.0).abs()
}

struct Mode {
    name: &'static str,
    settings: PlaneSettings,
}

fn modes(base: PlaneSettings) -> Vec<Mode> {
    let with =
        |weights, isq, snap| PlaneSettings { weights, inverse_square_per_fragment: isq, vertex_at_light: snap, ..base };
    vec![
        Mode { name: "point (paper)", settings: with(WeightMode::Point, false, false) },
        Mode { name: "point, 1/r² per fragment", settings: with(WeightMode::Point, true, false) },
        Mode { name: "fragment ξ", settings: with(WeightMode::Fragment, false, false) },
        Mode { name: "slab", settings: with(WeightMode::Slab, false, false) },
        Mode { name: "slab, G per fragment", settings: with(WeightMode::Slab, true, false) },
        Mode { name: "slab, G per fragment, vertex at light", settings: with(WeightMode::Slab, true, true) },
    ]
}

fn near_light() {
    // A camera zoomed onto a point light 3 m away (3° field of view), 41 planes 0.07 m apart over [1.565, 4.435],
    // σ = 0.5, Nishita's phase with K = 1/(8π). Pixels whose rays pass the light at h, in 8 directions.
    let camera = Camera { fov_y: 3f32.to_radians(), near: 0.5, ..Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y) };
    let light = Light::Point(PointLight { position: Vec3::new(0.013, 0.007, -3.0), ..PointLight::default() });
    let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.5), phase: Phase::nishita_normalized() };
    let distances = [0.001f32, 0.005, 0.01, 0.02, 0.05];
    let centre = camera.project(light.position().unwrap()).unwrap();
    let scale = camera.half_extents().y * 3.0;
    let pixels = |h: f32| -> Vec<Vec2> {
        (0..8)
            .map(|k| {
                let a = 0.3 + k as f32 * std::f32::consts::TAU / 8.0;
                centre + Vec2::new(a.cos(), a.sin()) * (h / scale)
            })
            .collect()
    };
    for (label, offset) in [("a plane through the light", 0.0f32), ("the light halfway between planes", 0.035)] {
        for grid in [32u32, 64, 128] {
            let half = 0.035 + 0.07 * 20.0;
            let base = PlaneSettings {
                spacing: Spacing::Uniform { count: 41 },
                depth_range: DepthRange::Explicit { near: 3.0 - half + offset, far: 3.0 + half + offset },
                grid: [grid, grid],
                ..PlaneSettings::default()
            };
            println!(
                "\nNear the light, {label}, {grid}×{grid} quads: worst relative error over 8 pixels at distance h"
            );
            print!("{:<40}", "mode");
            for h in distances {
                print!("{:>11}", format!("h={h}"));
            }
            println!();
            let mut all = modes(base);
            all.push(Mode {
                name: "point, near-light spacing (core 0.05)",
                settings: PlaneSettings { spacing: Spacing::NearLight { count: 41, core: 0.05 }, ..base },
            });
            for mode in all {
                let mesh = generate(&camera, &lit, &mode.settings).unwrap();
                let [z0, z1] = mesh.stats().depth_range.unwrap();
                print!("{:<40}", mode.name);
                for h in distances {
                    let worst = pixels(h)
                        .into_iter()
                        .map(|ndc| {
                            error(&mesh, &lit, ndc, reference(&camera, &lit, ndc, (f64::from(z0), f64::from(z1))))
                        })
                        .fold(0.0f64, f64::max);
                    print!("{:>11}", format!("{:.2}%", 100.0 * worst));
                }
                println!();
            }
        }
    }
}

fn far_from_light() {
    // The notes' benchmark scene, with the spot's apex out of view: the paper's medium (σ = 0.5) and a normalised
    // Nishita phase; 6×6 pixels across the beam, relative error against the reference over the lattice's depths.
    let mut spot = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians());
    spot.range = Some(6.0);
    let light = Light::Spot(spot);
    let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.5), phase: Phase::nishita_normalized() };
    let camera = Camera::looking_at(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y);
    let pixels: Vec<Vec2> =
        (0..36).map(|k| Vec2::new(-0.5 + 0.2 * (k % 6) as f32, -0.8 + 0.2 * (k / 6) as f32)).collect();
    for (planes, grid) in [(40u32, 30u32), (128, 64)] {
        let base = PlaneSettings {
            spacing: Spacing::Uniform { count: planes },
            grid: [grid, grid],
            ..PlaneSettings::default()
        };
        println!(
            "\nFar from the light (benchmark scene), {planes} planes of {grid}×{grid}: relative error over lit pixels"
        );
        println!("{:<40}{:>11}{:>11}", "mode", "mean", "worst");
        for mode in modes(base).into_iter().take(5) {
            let mesh = generate(&camera, &lit, &mode.settings).unwrap();
            let [z0, z1] = mesh.stats().depth_range.unwrap();
            let (mut sum, mut worst, mut count) = (0.0, 0.0f64, 0);
            for &ndc in &pixels {
                let truth = reference(&camera, &lit, ndc, (f64::from(z0), f64::from(z1)));
                if truth > 2e-4 {
                    let e = error(&mesh, &lit, ndc, truth);
                    sum += e;
                    worst = worst.max(e);
                    count += 1;
                }
            }
            println!(
                "{:<40}{:>11}{:>11}",
                mode.name,
                format!("{:.3}%", 100.0 * sum / f64::from(count)),
                format!("{:.3}%", 100.0 * worst)
            );
        }
    }
}

fn slab_quadrature() {
    // The slab weight alone, against the reference, for slabs 0.07 long around and away from a point light.
    let origin = DVec3::new(0.0, 1.5, 6.0);
    let light_pos = DVec3::new(0.3, 1.2, 0.0);
    let side = (light_pos - origin).normalize().cross(DVec3::Y).normalize();
    println!("\nSlab quadrature: worst relative error of one slab weight (rays 0.0005–0.3 m from a point light)");
    for (name, phase, sigma) in [
        ("Nishita, σ = 0.5", Phase::nishita_normalized(), 0.5f32),
        ("isotropic, σ = 2", Phase::Isotropic, 2.0),
        ("Henyey–Greenstein g = 0.9, σ = 0.5", Phase::HenyeyGreenstein { g: 0.9 }, 0.5),
    ] {
        let light = Light::Point(PointLight { position: light_pos.as_vec3(), ..PointLight::default() });
        let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(sigma), phase };
        for (points, piece) in [(1u32, 8.0f32), (1, 0.5), (2, 0.5), (3, 0.5), (4, 0.5)] {
            let settings = shafts_planes::SlabSettings { points, max_piece: piece, ..Default::default() };
            let mut worst = 0.0f64;
            for h in [0.0005, 0.003, 0.01, 0.05, 0.3] {
                let d = (light_pos + side * h - origin).normalize();
                let b = (light_pos - origin).dot(d);
                for (t0, t1) in [(b - 0.035, b + 0.035), (b - 0.01, b + 0.06), (b + 0.2, b + 0.27), (b - 2.0, b - 1.93)]
                {
                    let w = shafts_planes::slab_weight(&lit, &settings, origin, d, t0, t1);
                    let ray = Ray { origin: origin + d * t0, direction: d, length: t1 - t0 };
                    let rs = ReferenceSettings { rel_tol: 1e-11, max_evals: 200_000, ..ReferenceSettings::default() };
                    let truth = in_scattering_unshadowed(&ray, &lit, &rs).unwrap().value.x
                        * (-f64::from(sigma) * t0).exp()
                        / f64::from(light.emission().x);
                    worst = worst.max((w / truth - 1.0).abs());
                }
            }
            println!("  {name:<36} {points} point(s), pieces ≤ {piece}: {worst:.1e}");
        }
    }
}

fn main() {
    slab_quadrature();
    near_light();
    far_from_light();
}
