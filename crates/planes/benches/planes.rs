//! Criterion benchmarks: generating the planes and their weights for the paper's setting (40 planes of 30×30
//! quads) and for 128 planes of 64×64, in the notes' benchmark scene, on one core.
//!
//! `cargo bench -p shafts-planes -- --warm-up-time 1 --measurement-time 3`

#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use shafts_model::reference::LitMedium;
use shafts_model::{Light, Medium, Phase, SpotLight};
use shafts_planes::{Camera, PlaneMesh, PlaneSettings, Spacing, WeightMode};
use std::hint::black_box;

/// The notes' scene: a 30° spot 5 m up shining down, with a 6 m range; the paper's Figure 6(a) medium (σ = 0.5,
/// K = 30); the camera at (0, 1.5, 6) looking at (0, 1.2, 0) with a 50° field of view.
fn scene() -> (Camera, Light, Medium, Phase) {
    let mut spot = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians());
    spot.range = Some(6.0);
    let camera = Camera::looking_at(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y);
    (camera, Light::Spot(spot), Medium::uniform(0.5), Phase::Nishita { k: 30.0 })
}

fn bench_generation(c: &mut Criterion) {
    let (camera, light, medium, phase) = scene();
    let lit = LitMedium { light: &light, map: None, medium, phase };
    let configs = [("paper_40x30x30", 40, 30), ("planes_128x64x64", 128, 64)];
    let variants = [
        ("point_culled", WeightMode::Point, true, false),
        ("point_unculled", WeightMode::Point, false, false),
        ("fragment_culled", WeightMode::Fragment, true, false),
        ("slab_culled", WeightMode::Slab, true, false),
        ("accurate_culled", WeightMode::Slab, true, true),
    ];
    for (name, planes, grid) in configs {
        let mut group = c.benchmark_group(name);
        for (variant, weights, cull, isq) in variants {
            // `accurate_culled` is `PlaneSettings::accurate`: slab weights, G per fragment, a vertex at the light.
            let settings = PlaneSettings {
                spacing: Spacing::Uniform { count: planes },
                grid: [grid, grid],
                weights,
                cull,
                inverse_square_per_fragment: isq,
                vertex_at_light: isq,
                ..PlaneSettings::default()
            };
            let mut mesh = PlaneMesh::default();
            mesh.regenerate(&camera, &lit, &settings).unwrap();
            let s = mesh.stats();
            eprintln!(
                "{name}/{variant}: {} planes made, {} skipped, {} quads, {} culled, {} vertices",
                s.planes, s.planes_skipped, s.quads, s.quads_culled, s.vertices
            );
            group.bench_function(variant, |b| {
                b.iter(|| {
                    mesh.regenerate(black_box(&camera), &lit, black_box(&settings)).unwrap();
                    black_box(mesh.vertices().len())
                })
            });
        }
        group.finish();
    }
}

fn bench_evaluator(c: &mut Criterion) {
    let (camera, light, medium, phase) = scene();
    let lit = LitMedium { light: &light, map: None, medium, phase };
    let mesh = shafts_planes::generate(&camera, &lit, &PlaneSettings::default()).unwrap();
    let pixels: Vec<Vec2> =
        (0..1024).map(|i| Vec2::new((i % 32) as f32 / 16.0 - 1.0, (i / 32) as f32 / 16.0 - 1.0)).collect();
    c.bench_function("evaluator_1024_pixels_paper", |b| {
        b.iter(|| pixels.iter().map(|&p| mesh.radiance_unshadowed(&lit, black_box(p)).x).sum::<f32>())
    });
}

criterion_group!(benches, bench_generation, bench_evaluator);
criterion_main!(benches);
