//! Culling never drops anything that contributes, and does drop what cannot.

use super::*;
use crate::{DepthRange, Fragment, PlaneMesh, Spacing, WeightMode, fragment_sample, generate, shade_fragment};
use proptest::prelude::*;
use shafts_model::Unoccluded;

/// A small deterministic generator for sample positions.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }

    fn ndc(&mut self) -> Vec2 {
        Vec2::new(2.0 * self.next() - 1.0, 2.0 * self.next() - 1.0)
    }
}

fn both(camera: &Camera, lit: &LitMedium<'_>, s: &PlaneSettings) -> (PlaneMesh, PlaneMesh) {
    let culled = generate(camera, lit, &PlaneSettings { cull: true, ..*s }).unwrap();
    let full = generate(camera, lit, &PlaneSettings { cull: false, ..*s }).unwrap();
    (culled, full)
}

/// Culled and unculled evaluations of `pixels` random pixels are bit-identical.
fn assert_identical_pixels(camera: &Camera, lit: &LitMedium<'_>, s: &PlaneSettings, pixels: usize, seed: u64) {
    let (culled, full) = both(camera, lit, s);
    let mut rng = Lcg(seed);
    for _ in 0..pixels {
        let ndc = rng.ndc();
        let (a, b) = (culled.radiance_unshadowed(lit, ndc), full.radiance_unshadowed(lit, ndc));
        assert_eq!(a.to_array().map(f32::to_bits), b.to_array().map(f32::to_bits), "{ndc}: {a} vs {b}");
    }
}

/// Every cell the culled mesh drops contributes exactly zero at every one of `n`×`n` points over it (reaching to
/// within 10⁻⁴ of its edges, so that no point rounds into a neighbour) in the unculled mesh, and kept cells give
/// bit-identical fragments. Returns the number of dropped cells.
fn assert_dropped_cells_are_dark(camera: &Camera, lit: &LitMedium<'_>, s: &PlaneSettings, n: usize) -> usize {
    let (culled, full) = both(camera, lit, s);
    let stage = full.fragment_stage().unwrap();
    let (xs, ys) = (full.grid_lines().0.to_vec(), full.grid_lines().1.to_vec());
    let mut dropped = 0;
    for (k, plane) in full.planes().iter().enumerate() {
        let kept = culled.planes().iter().position(|p| p.lattice_index == plane.lattice_index);
        for j in 0..ys.len() - 1 {
            for i in 0..xs.len() - 1 {
                let centre = Vec2::new(0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1]));
                let culled_cell = kept.is_none_or(|c| culled.fragment(c, centre).is_none());
                dropped += usize::from(culled_cell);
                for a in 0..n {
                    for b in 0..n {
                        let u = 1e-4 + (1.0 - 2e-4) * a as f32 / (n - 1) as f32;
                        let v = 1e-4 + (1.0 - 2e-4) * b as f32 / (n - 1) as f32;
                        let ndc = Vec2::new(xs[i] + u * (xs[i + 1] - xs[i]), ys[j] + v * (ys[j + 1] - ys[j]));
                        let f = full.fragment(k, ndc).unwrap();
                        let value = shade_fragment(lit, camera, &stage, full.epipolar(), &Unoccluded, &f);
                        if culled_cell {
                            assert_eq!(value, Vec3::ZERO, "plane {k} cell ({i}, {j}) at ({u}, {v}) was culled: {f:?}");
                        } else if let Some(c) = kept
                            && let Some(g) = culled.fragment(c, ndc)
                        {
                            assert_eq!(shade_fragment(lit, camera, &stage, culled.epipolar(), &Unoccluded, &g), value);
                        }
                    }
                }
            }
        }
    }
    dropped
}

fn stats_are_consistent(mesh: &PlaneMesh) {
    let s = mesh.stats();
    let (xs, ys) = mesh.grid_lines();
    let cells = (xs.len().max(1) - 1) * (ys.len().max(1) - 1);
    assert_eq!(s.planes as usize, mesh.planes().len());
    assert_eq!(s.planes + s.planes_skipped, s.lattice_planes);
    assert_eq!((s.quads + s.quads_culled) as usize, s.lattice_planes as usize * cells);
    assert_eq!(s.vertices as usize, mesh.vertices().len());
    assert_eq!(s.indices as usize, mesh.indices().len());
    assert_eq!(s.quads as usize * 6, mesh.indices().len());
    assert!(mesh.indices().iter().all(|&i| (i as usize) < mesh.vertices().len()));
    let per_plane: u32 = mesh.planes().iter().map(|p| p.index_count).sum();
    assert_eq!(per_plane as usize, mesh.indices().len());
}

#[test]
fn culling_is_lossless_in_the_benchmark_scene() {
    let camera = bench_camera();
    for range in [Some(6.0), None] {
        let light = bench_spot(range);
        let lit = lit(&light, 0.5, Phase::Nishita { k: 30.0 });
        for weights in [WeightMode::Point, WeightMode::Slab, WeightMode::Fragment] {
            for depth_range in [DepthRange::Light, DepthRange::Frustum] {
                let s = PlaneSettings { weights, depth_range, vertex_at_light: true, ..settings(12, 16) };
                assert_identical_pixels(&camera, &lit, &s, 400, 7);
                let (culled, full) = both(&camera, &lit, &s);
                stats_are_consistent(&culled);
                stats_are_consistent(&full);
                assert!(culled.stats().quads_culled > culled.stats().quads / 4, "{:?}", culled.stats());
                assert!(culled.vertices().len() < full.vertices().len());
                assert_eq!(full.stats().quads_culled, 0);
            }
        }
        let s = PlaneSettings { weights: WeightMode::Slab, ..settings(8, 10) };
        assert!(assert_dropped_cells_are_dark(&camera, &lit, &s, 6) > 100);
    }
}

#[test]
fn culling_point_lights_by_range_is_lossless() {
    let camera = bench_camera();
    let mut light = point_light(Vec3::new(0.4, 1.0, 1.0));
    if let Light::Point(p) = &mut light {
        p.range = Some(1.2);
    }
    let lit = lit(&light, 0.2, Phase::HenyeyGreenstein { g: 0.4 });
    for weights in [WeightMode::Point, WeightMode::Slab, WeightMode::Fragment] {
        let s = PlaneSettings { weights, depth_range: DepthRange::Frustum, ..settings(16, 12) };
        assert_identical_pixels(&camera, &lit, &s, 300, 11);
        let (culled, _) = both(&camera, &lit, &s);
        assert!(culled.stats().planes_skipped > 0 && culled.stats().quads_culled > 0);
        assert!(assert_dropped_cells_are_dark(&camera, &lit, &s, 5) > 0);
    }
}

#[test]
fn cones_and_ranges_smaller_than_a_cell_are_kept() {
    // Cross-sections far inside single cells (cells are about 0.4 m across here): the extreme points must keep
    // them. A needle of a cone across the view, a 4 cm range, and a 0.2° cone pointing away from the camera,
    // whose sections beyond the apex are ellipses a few millimetres across, away from the apex's margin.
    let camera = bench_camera();
    let mut needle = SpotLight::pointing(Vec3::new(-0.4, 1.2, 0.5), Vec3::new(1.0, 0.05, 0.1), 0.2f32.to_radians());
    needle.inner_angle = 0.0;
    let tiny = PointLight { position: Vec3::new(0.03, 1.25, 0.8), range: Some(0.04), ..PointLight::default() };
    let mut away = SpotLight::pointing(Vec3::new(0.11, 1.27, 0.9), Vec3::NEG_Z, 0.2f32.to_radians());
    away.inner_angle = 0.0;
    for light in [Light::Spot(needle), Light::Point(tiny), Light::Spot(away)] {
        let lit = lit(&light, 0.5, Phase::nishita_normalized());
        // 25 planes, the middle one through the light.
        let z = camera.view_depth(light.position().unwrap());
        let s =
            PlaneSettings { depth_range: DepthRange::Explicit { near: z - 0.75, far: z + 0.75 }, ..settings(25, 12) };
        let (culled, full) = both(&camera, &lit, &s);
        assert!(culled.stats().quads >= 3, "{light:?}: {:?}", culled.stats());
        assert!(culled.stats().quads < full.stats().quads / 4);
        assert_dropped_cells_are_dark(&camera, &lit, &s, 7);
        assert_identical_pixels(&camera, &lit, &s, 300, 5);
    }
}

#[test]
fn a_light_out_of_view_makes_no_planes() {
    let camera = bench_camera();
    // Behind the camera, shining away; beside the frustum, shining away; in front, with a range that ends short.
    let behind = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 1.5, 8.0), Vec3::Z, 0.5));
    let beside = Light::Spot(SpotLight::pointing(Vec3::new(-20.0, 1.5, 0.0), Vec3::NEG_X, 0.4));
    let mut short = SpotLight::pointing(Vec3::new(0.0, 9.0, 0.0), Vec3::Y, 0.3);
    short.range = Some(1.0);
    for light in [behind, beside, Light::Spot(short)] {
        let lit = lit(&light, 0.5, Phase::nishita_normalized());
        for depth_range in [DepthRange::Light, DepthRange::Frustum] {
            for weights in [WeightMode::Point, WeightMode::Slab] {
                let s = PlaneSettings { depth_range, weights, ..settings(40, 30) };
                let mesh = generate(&camera, &lit, &s).unwrap();
                assert!(mesh.is_empty() && mesh.vertices().is_empty() && mesh.indices().is_empty(), "{light:?}");
                assert_eq!(mesh.stats().planes, 0);
                stats_are_consistent(&mesh);
                assert_eq!(mesh.radiance_unshadowed(&lit, Vec2::ZERO), Vec3::ZERO);
                if depth_range == DepthRange::Frustum {
                    assert_eq!(mesh.stats().planes_skipped, 40);
                }
            }
        }
    }
}

#[test]
fn an_intensity_cutoff_culls_more_and_loses_at_most_the_cutoff() {
    let camera = bench_camera();
    let light = bench_spot(None);
    let lit = lit(&light, 0.5, Phase::Nishita { k: 30.0 });
    let cutoff = 2.0f32;
    let s = PlaneSettings { intensity_cutoff: Some(cutoff), depth_range: DepthRange::Frustum, ..settings(40, 16) };
    let without = generate(&camera, &lit, &PlaneSettings { intensity_cutoff: None, ..s }).unwrap();
    let (culled, full) = both(&camera, &lit, &s);
    assert!(culled.stats().quads < without.stats().quads, "{:?} vs {:?}", culled.stats(), without.stats());
    let radius = culled.stats().influence_radius;
    assert!(radius.is_finite() && radius > 1.0, "{radius}");
    let [z0, z1] = culled.stats().depth_range.unwrap();
    let mut rng = Lcg(3);
    let mut differs = 0;
    for _ in 0..400 {
        let ndc = rng.ndc();
        let (a, b) = (culled.radiance_unshadowed(&lit, ndc), full.radiance_unshadowed(&lit, ndc));
        let stretch = camera.ndc_direction(ndc).length();
        let bound = cutoff * (z1 - z0) * stretch * 1.001;
        assert!((b - a).max_element() <= bound && (a - b).max_element() <= 1e-6 * b.max_element(), "{a} {b}");
        differs += usize::from(a != b);
    }
    assert!(differs > 0, "the cutoff removed something that was lit");
}

fn arb_unit() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 0.01)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn culling_is_lossless_for_random_scenes(
        eye in (-3.0f32..3.0, 0.0f32..3.0, 2.0f32..8.0),
        look in arb_unit(),
        light_pos in (-3.0f32..3.0, -1.0f32..4.0, -3.0f32..3.0),
        light_dir in arb_unit(),
        outer in 0.02f32..1.4,
        range in prop::option::of(0.2f32..8.0),
        point in any::<bool>(),
        mode in 0usize..3,
        planes in 1u32..12,
        grid in 1u32..12,
        fov in 0.3f32..2.0,
        aspect in 0.5f32..2.0,
        snap in any::<bool>(),
        isq in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let eye = Vec3::new(eye.0, eye.1, eye.2);
        let camera = Camera { fov_y: fov, aspect, far: 15.0, ..Camera::looking_at(eye, eye + look, Vec3::Y) };
        let position = Vec3::new(light_pos.0, light_pos.1, light_pos.2);
        let light = if point {
            Light::Point(PointLight { position, range, ..PointLight::default() })
        } else {
            let mut s = SpotLight::pointing(position, light_dir, outer);
            s.range = range;
            Light::Spot(s)
        };
        let lit = lit(&light, 0.4, Phase::nishita_normalized());
        let weights = [WeightMode::Point, WeightMode::Slab, WeightMode::Fragment][mode];
        let s = PlaneSettings { weights, vertex_at_light: snap, inverse_square_per_fragment: isq, ..settings(planes, grid) };
        assert_identical_pixels(&camera, &lit, &s, 64, seed);
        let (culled, full) = both(&camera, &lit, &s);
        stats_are_consistent(&culled);
        stats_are_consistent(&full);
        if grid <= 6 && planes <= 6 {
            assert_dropped_cells_are_dark(&camera, &lit, &s, 4);
        }
    }
}

#[test]
fn spacing_does_not_change_with_culling() {
    let camera = bench_camera();
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    for spacing in
        [Spacing::Uniform { count: 20 }, Spacing::Fixed { spacing: 0.3 }, Spacing::NearLight { count: 20, core: 0.3 }]
    {
        let s = PlaneSettings { spacing, ..settings(0, 8) };
        let (culled, full) = both(&camera, &lit, &s);
        assert_eq!(culled.stats().depth_range, full.stats().depth_range);
        for p in culled.planes() {
            let q = full.planes()[p.lattice_index as usize];
            assert_eq!((p.depth, p.slab), (q.depth, q.slab));
        }
    }
}

#[test]
fn the_quads_inside_the_inner_cone_need_no_cone_edges() {
    let camera = bench_camera();
    let mut spot = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians());
    spot.inner_angle = 24f32.to_radians();
    let light = Light::Spot(spot);
    // In a fog volume, where a spot without a map has no table of its falloff and takes the cone-edge path.
    let lit = lit_in_volume(&light, 0.1, Phase::nishita_normalized());
    let s = PlaneSettings { weights: WeightMode::Slab, inverse_square_per_fragment: true, ..settings(20, 30) };
    let mesh = generate(&camera, &lit, &s).unwrap();
    let stage = mesh.fragment_stage().unwrap();
    let (inner, edge) = mesh.cone_split();
    assert!(inner.len() > 600 && edge.len() > 600, "{} inner and {} edge indices", inner.len(), edge.len());
    // The two parts are the mesh's quads, each once.
    let quads = |i: &[u32]| i.chunks_exact(6).map(<[u32]>::to_vec).collect::<Vec<_>>();
    let mut split = [quads(inner), quads(edge)].concat();
    let mut all = quads(mesh.indices());
    split.sort();
    all.sort();
    assert_eq!(split, all);
    // Every fragment of an inner quad takes fragment_sample's plain path; some of the others' do not.
    let vertices = mesh.vertices();
    let mut rng = Lcg(7);
    let mut edge_fragments = 0;
    for (part, is_inner) in [(inner, true), (edge, false)] {
        for quad in part.chunks_exact(6) {
            for triangle in [&quad[..3], &quad[3..]] {
                let (a, b) = (rng.next(), rng.next());
                let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
                let [p0, p1, p2] = [0, 1, 2].map(|k| Vec3::from(vertices[triangle[k] as usize].position));
                let v = &vertices[triangle[0] as usize];
                let fragment = Fragment {
                    position: p0 + a * (p1 - p0) + b * (p2 - p0),
                    weight: v.weight,
                    slab: v.slab,
                    plane: v.plane,
                    scene_depth: f32::INFINITY,
                };
                let sample = fragment_sample(&lit, &camera, &stage, mesh.epipolar(), &Unoccluded, &fragment);
                if is_inner {
                    assert!(!sample.replaces_weight, "a fragment of an inner quad needs the cone edge: {fragment:?}");
                } else {
                    edge_fragments += usize::from(sample.replaces_weight);
                }
            }
        }
    }
    assert!(edge_fragments > 100, "{edge_fragments} fragments of the other quads need the cone edge");

    // Without a cone, or with other weights, every quad takes the plain path.
    let point = point_light(Vec3::new(0.0, 3.0, 0.0));
    let mesh = generate(&camera, &super::lit(&point, 0.1, Phase::nishita_normalized()), &s).unwrap();
    assert_eq!(mesh.cone_split(), (mesh.indices(), &[][..]));
    let mesh = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Point, ..s }).unwrap();
    assert_eq!(mesh.cone_split(), (mesh.indices(), &[][..]));
}
