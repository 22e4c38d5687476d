//! Criterion benchmarks of the model's hot functions and of the reference integrator.

#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use shafts_model::reference::{LitMedium, ReferenceSettings, in_scattering, in_scattering_unshadowed};
use shafts_model::{Light, Medium, Phase, Ray, SphereOccluder, SpotLight, sample_weight};
use std::hint::black_box;

fn paper_light() -> Light {
    Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()))
}

fn bench_terms(c: &mut Criterion) {
    let light = paper_light();
    let medium = Medium::uniform(0.5);
    let phase = Phase::Nishita { k: 30.0 };
    let points: Vec<Vec3> =
        (0..1024).map(|i| Vec3::new((i % 32) as f32 * 0.1 - 1.6, 2.0, (i / 32) as f32 * 0.1 - 1.6)).collect();
    let camera = Vec3::new(0.0, 1.5, 6.0);
    let mut group = c.benchmark_group("terms_f32");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.bench_function("sample_weight_xi", |b| {
        b.iter(|| {
            points.iter().map(|&p| sample_weight(camera, black_box(p), &light, &medium, &phase, 0.07)).sum::<f32>()
        })
    });
    group.bench_function("phase_nishita", |b| {
        b.iter(|| (0..1024).map(|i| phase.eval(black_box(i as f32 / 512.0 - 1.0))).sum::<f32>())
    });
    group.finish();
}

fn bench_reference(c: &mut Criterion) {
    // Rays of the notes' benchmark scene: camera (0, 1.5, 6) looking at (0, 1.2, 0), over a 16×16 grid of pixels.
    let light = paper_light();
    let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.5), phase: Phase::nishita_normalized() };
    let camera = DVec3::new(0.0, 1.5, 6.0);
    let rays: Vec<Ray> = (0..256)
        .map(|i| {
            let (x, y) = ((i % 16) as f64 / 15.0 - 0.5, (i / 16) as f64 / 15.0 - 0.5);
            let target = DVec3::new(4.0 * x, 1.2 + 4.0 * y, 0.0);
            let mut ray = Ray::between(camera, target);
            ray.length = 12.0;
            ray
        })
        .collect();
    let settings = ReferenceSettings { rel_tol: 1e-6, ..ReferenceSettings::default() };
    let occluder = SphereOccluder { light: DVec3::new(0.0, 5.0, 0.0), center: DVec3::new(0.0, 2.5, 0.0), radius: 0.5 };
    let sampled = |p: DVec3| occluder_is_lit(&occluder, p);
    let mut group = c.benchmark_group("reference_rtol_1e-6");
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.sample_size(20);
    group.bench_function("unshadowed_pixels", |b| {
        b.iter(|| rays.iter().map(|r| in_scattering_unshadowed(r, &lit, &settings).unwrap().value.x).sum::<f64>())
    });
    group.bench_function("sphere_shadow_exact_pixels", |b| {
        b.iter(|| rays.iter().map(|r| in_scattering(r, &lit, &occluder, &settings).unwrap().value.x).sum::<f64>())
    });
    group.bench_function("sphere_shadow_sampled_pixels", |b| {
        b.iter(|| rays.iter().map(|r| in_scattering(r, &lit, &sampled, &settings).unwrap().value.x).sum::<f64>())
    });
    group.finish();
}

fn occluder_is_lit(occluder: &SphereOccluder, p: DVec3) -> bool {
    shafts_model::Visibility::is_lit(occluder, p)
}

criterion_group!(benches, bench_terms, bench_reference);
criterion_main!(benches);
