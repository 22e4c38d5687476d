//! Plane positions, orientation, the buffers' layout and the weights' definition.

use super::*;
use crate::{COVERAGE_GRID, DepthRange, PlaneMesh, PlaneVertex, Spacing, WeightMode, generate};
use shafts_model::sample_weight;

fn uncull(mut s: PlaneSettings) -> PlaneSettings {
    s.cull = false;
    s
}

#[test]
fn planes_are_parallel_to_the_image_plane_at_their_depths() {
    let camera = Camera { aspect: 1.6, ..bench_camera() };
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::Nishita { k: 30.0 });
    let s = PlaneSettings { depth_range: DepthRange::Explicit { near: 2.0, far: 10.0 }, ..uncull(settings(8, 6)) };
    let mesh = generate(&camera, &lit, &s).unwrap();
    assert_eq!(mesh.planes().len(), 8);
    let vp = camera.view_projection();
    let (xs, ys) = mesh.grid_lines();
    for (k, plane) in mesh.planes().iter().enumerate() {
        // Evenly spaced slabs tiling [2, 10], the plane in the middle of its slab.
        let (lo, hi) = (2.0 + k as f32, 3.0 + k as f32);
        assert!((plane.slab[0] - lo).abs() < 1e-5 && (plane.slab[1] - hi).abs() < 1e-5, "{plane:?}");
        assert!((plane.depth - (lo + 0.5)).abs() < 1e-5);
        assert_eq!(plane.vertex_count, 7 * 7);
        let verts = &mesh.vertices()[plane.first_vertex as usize..][..plane.vertex_count as usize];
        let ndc_depth = {
            let clip = vp * camera.ndc_point(Vec2::ZERO, plane.depth).extend(1.0);
            clip.z / clip.w
        };
        for (n, v) in verts.iter().enumerate() {
            let p = Vec3::from(v.position);
            // Every vertex at the plane's view depth: the plane is perpendicular to the view axis.
            assert!((camera.view_depth(p) - plane.depth).abs() < 1e-5 * plane.depth);
            // On the grid lines in NDC, row by row from the bottom, covering the frustum's cross-section.
            let clip = vp * p.extend(1.0);
            let ndc = clip.truncate() / clip.w;
            let (i, j) = (n % 7, n / 7);
            assert!((ndc.x - xs[i]).abs() < 1e-5 && (ndc.y - ys[j]).abs() < 1e-5, "{ndc} vs ({}, {})", xs[i], ys[j]);
            assert!((ndc.z - ndc_depth).abs() < 1e-6);
            assert_eq!(v.slab, plane.slab);
            assert_eq!(v.plane, k as u32);
            assert_eq!(v.pad, 0);
        }
        // The plane's normal (from two grid edges) is the view axis.
        let normal = (Vec3::from(verts[1].position) - Vec3::from(verts[0].position))
            .cross(Vec3::from(verts[7].position) - Vec3::from(verts[0].position))
            .normalize();
        assert!((normal + camera.forward()).length() < 1e-4, "normal {normal} faces the camera");
    }
    assert_eq!((xs[0], xs[6], ys[0], ys[6]), (-1.0, 1.0, -1.0, 1.0));
    assert!(xs.windows(2).all(|w| (w[1] - w[0] - 2.0 / 6.0).abs() < 1e-6));
}

#[test]
fn index_buffer_splits_quads_along_the_documented_diagonal_counter_clockwise() {
    let camera = bench_camera();
    let light = bench_spot(None);
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let mesh = generate(&camera, &lit, &uncull(settings(3, 4))).unwrap();
    let v = |k: u32| camera.project(Vec3::from(mesh.vertices()[k as usize].position)).unwrap();
    assert_eq!(mesh.indices().len(), 3 * 16 * 6);
    for quad in mesh.indices().chunks_exact(6) {
        let [a, b, c, d, e, f] = [quad[0], quad[1], quad[2], quad[3], quad[4], quad[5]];
        assert_eq!((a, c), (d, e), "both triangles share the v00–v11 diagonal");
        let (p00, p10, p11, p01) = (v(a), v(b), v(c), v(f));
        // v10 is right of v00, v01 above it, v11 diagonally opposite.
        assert!(p10.x > p00.x && (p10.y - p00.y).abs() < 1e-6);
        assert!(p01.y > p00.y && (p01.x - p00.x).abs() < 1e-6);
        assert!((p11 - Vec2::new(p10.x, p01.y)).length() < 1e-6);
        for tri in [[p00, p10, p11], [p00, p11, p01]] {
            let area = (tri[1] - tri[0]).perp_dot(tri[2] - tri[0]);
            assert!(area > 0.0, "counter-clockwise in NDC (y up)");
        }
    }
}

#[test]
fn vertex_layout_is_32_pod_bytes() {
    assert_eq!(PlaneVertex::SIZE, 32);
    let offsets: Vec<u64> = PlaneVertex::ATTRIBUTES.iter().map(|a| a.offset).collect();
    assert_eq!(offsets, [0, 12, 16, 24]);
    let v = PlaneVertex { position: [1.0, 2.0, 3.0], weight: 4.0, slab: [5.0, 6.0], plane: 7, pad: 0 };
    let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&v));
    assert_eq!(f32::from_bits(words[3]), 4.0);
    assert_eq!(f32::from_bits(words[5]), 6.0);
    assert_eq!(words[6], 7);
}

#[test]
fn point_weights_are_eq7_with_the_ray_length_of_the_slab() {
    let camera = bench_camera();
    for light in [bench_spot(Some(7.0)), point_light(Vec3::new(0.5, 1.0, 1.0))] {
        for phase in [Phase::Nishita { k: 30.0 }, Phase::HenyeyGreenstein { g: 0.6 }] {
            let lit = lit(&light, 0.5, phase);
            let s = PlaneSettings { spacing: Spacing::NearLight { count: 12, core: 0.5 }, ..settings(12, 9) };
            let mesh = generate(&camera, &lit, &s).unwrap();
            assert!(!mesh.is_empty());
            for v in mesh.vertices() {
                let p = Vec3::from(v.position);
                // Δt = Δz / cos ψ = Δz t / z.
                let dt = (v.slab[1] - v.slab[0]) * (p - camera.position).length() / camera.view_depth(p);
                let expected = sample_weight(camera.position, p, &light, &lit.medium, &phase, dt);
                assert!((v.weight - expected).abs() <= 2e-5 * expected.abs() + 1e-30, "{} vs {expected}", v.weight);
            }
        }
    }
}

#[test]
fn fixed_spacing_is_anchored_at_the_near_plane() {
    let camera = bench_camera();
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let s = PlaneSettings { spacing: Spacing::Fixed { spacing: 0.25 }, ..uncull(settings(0, 4)) };
    let mesh = generate(&camera, &lit, &s).unwrap();
    let [z0, z1] = mesh.stats().depth_range.unwrap();
    assert!(mesh.planes().len() >= ((z1 - z0) / 0.25) as usize);
    for p in mesh.planes() {
        let m = (p.slab[0] - camera.near) / 0.25;
        assert!((m - m.round()).abs() < 1e-3, "slab starts on the lattice: {p:?}");
        assert!((p.slab[1] - p.slab[0] - 0.25).abs() < 1e-5);
    }
    assert!(mesh.planes()[0].slab[0] <= z0 && mesh.planes().last().unwrap().slab[1] >= z1);
    // Moving the light moves the range, not the lattice.
    let mut moved = light;
    if let Light::Spot(s) = &mut moved {
        s.position.x += 0.37;
    }
    let lit2 = LitMedium { light: &moved, ..lit };
    let mesh2 = generate(&camera, &lit2, &s).unwrap();
    for p in mesh2.planes() {
        let m = (p.slab[0] - camera.near) / 0.25;
        assert!((m - m.round()).abs() < 1e-3);
    }
}

#[test]
fn near_light_spacing_is_densest_at_the_light_and_tiles_the_range() {
    let camera = bench_camera();
    let light = point_light(Vec3::new(0.0, 1.3, 1.0));
    let mut light_ranged = light;
    if let Light::Point(p) = &mut light_ranged {
        p.range = Some(3.0);
    }
    let lit = lit(&light_ranged, 0.5, Phase::nishita_normalized());
    let s = PlaneSettings { spacing: Spacing::NearLight { count: 30, core: 0.1 }, ..uncull(settings(0, 2)) };
    let mesh = generate(&camera, &lit, &s).unwrap();
    let planes = mesh.planes();
    assert_eq!(planes.len(), 30);
    let [z0, z1] = mesh.stats().depth_range.unwrap();
    assert_eq!(planes[0].slab[0], z0);
    assert_eq!(planes[29].slab[1], z1);
    for w in planes.windows(2) {
        assert_eq!(w[0].slab[1], w[1].slab[0], "slabs tile without gaps");
        assert!(w[0].depth < w[1].depth);
    }
    let light_depth = camera.view_depth(light.position().unwrap());
    let widths: Vec<(f32, f32)> =
        planes.iter().map(|p| ((p.depth - light_depth).abs(), p.slab[1] - p.slab[0])).collect();
    let nearest = widths.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let farthest = widths.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let uniform = (z1 - z0) / 30.0;
    assert!(nearest.1 < 0.5 * uniform, "dense near the light: {nearest:?} vs uniform {uniform}");
    assert!(farthest.1 > 2.0 * nearest.1);
}

#[test]
fn vertex_at_light_inserts_grid_lines_through_its_projection() {
    let camera = bench_camera();
    let light = point_light(Vec3::new(0.123, 1.31, 0.7));
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let s = PlaneSettings { vertex_at_light: true, ..uncull(settings(4, 10)) };
    let mesh = generate(&camera, &lit, &s).unwrap();
    let (xs, ys) = mesh.grid_lines();
    assert_eq!((xs.len(), ys.len()), (12, 12));
    let at = camera.project(light.position().unwrap()).unwrap();
    let on = |lines: &[f32], x: f32| lines.iter().any(|l| (l - x).abs() < 1e-6);
    assert!(on(xs, at.x) && on(ys, at.y), "{at} in {xs:?} / {ys:?}");
    assert!(xs.windows(2).all(|w| w[0] < w[1]) && ys.windows(2).all(|w| w[0] < w[1]));
    // On each plane, one vertex lies on the camera's ray through the light.
    let to_light = (light.position().unwrap() - camera.position).normalize();
    for plane in mesh.planes() {
        let verts = &mesh.vertices()[plane.first_vertex as usize..][..plane.vertex_count as usize];
        let best = verts
            .iter()
            .map(|v| (Vec3::from(v.position) - camera.position).normalize().dot(to_light))
            .fold(f32::MIN, f32::max);
        assert!(best > 1.0 - 1e-6);
    }
    // Off: a light out of view adds nothing either way.
    let behind = point_light(Vec3::new(0.0, 1.5, 9.0));
    let lit_b = lit_of(&behind);
    let mesh = generate(&camera, &lit_b, &s).unwrap();
    assert_eq!(mesh.grid_lines().0.len(), 11);
}

fn lit_of(light: &Light) -> LitMedium<'_> {
    lit(light, 0.5, Phase::nishita_normalized())
}

#[test]
fn the_evaluator_reproduces_vertices_and_interpolates_linearly() {
    let camera = bench_camera();
    let light = point_light(Vec3::new(0.2, 1.1, 0.5));
    let lit = lit_of(&light);
    let mesh = generate(&camera, &lit, &uncull(settings(5, 8))).unwrap();
    let (xs, ys) = (mesh.grid_lines().0.to_vec(), mesh.grid_lines().1.to_vec());
    for (k, plane) in mesh.planes().iter().enumerate() {
        let verts = &mesh.vertices()[plane.first_vertex as usize..][..plane.vertex_count as usize];
        for j in 0..ys.len() {
            for i in 0..xs.len() {
                let f = mesh.fragment(k, Vec2::new(xs[i], ys[j])).unwrap();
                let v = verts[j * xs.len() + i];
                assert!((f.weight - v.weight).abs() <= 1e-6 * v.weight, "vertex weight at ({i}, {j})");
                assert!((f.position - Vec3::from(v.position)).length() < 1e-5);
            }
        }
        // Inside a quad, the lower-right triangle (u ≥ v) interpolates v00, v10, v11; the other v00, v11, v01.
        let w = |i: usize, j: usize| verts[j * xs.len() + i].weight;
        let (u, v) = (0.7f32, 0.2f32);
        let ndc = Vec2::new(xs[3] + u * (xs[4] - xs[3]), ys[5] + v * (ys[6] - ys[5]));
        let expected = (1.0 - u) * w(3, 5) + (u - v) * w(4, 5) + v * w(4, 6);
        assert!((mesh.fragment(k, ndc).unwrap().weight - expected).abs() <= 1e-5 * expected);
        let ndc = Vec2::new(xs[3] + v * (xs[4] - xs[3]), ys[5] + u * (ys[6] - ys[5]));
        let expected = (1.0 - u) * w(3, 5) + v * w(4, 6) + (u - v) * w(3, 6);
        assert!((mesh.fragment(k, ndc).unwrap().weight - expected).abs() <= 1e-5 * expected);
        // The fragment's position is the pixel ray's intersection with the plane.
        let p = mesh.fragment(k, ndc).unwrap().position;
        assert!((p - camera.ndc_point(ndc, plane.depth)).length() < 1e-5 * plane.depth);
    }
    assert!(mesh.fragment(0, Vec2::new(1.01, 0.0)).is_none());
    assert!(mesh.fragment(99, Vec2::ZERO).is_none());
}

#[test]
fn radiance_is_i_times_h_times_xi_summed_in_front_of_the_surface() {
    let camera = bench_camera();
    let light = bench_spot(Some(6.0));
    let lit = lit(&light, 0.3, Phase::Nishita { k: 1.0 });
    let mesh = generate(&camera, &lit, &settings(20, 12)).unwrap();
    let ndc = Vec2::new(0.05, 0.1);
    let mut sum = Vec3::ZERO;
    for k in 0..mesh.planes().len() {
        if let Some(f) = mesh.fragment(k, ndc) {
            let towards = (f.position - light.position().unwrap()).normalize();
            sum += light.intensity_towards(towards, None) * f.weight;
        }
    }
    let all = mesh.radiance_unshadowed(&lit, ndc);
    assert!(sum.x > 0.0 && (all - sum).length() <= 1e-6 * sum.length());
    // A surface halfway cuts the planes behind it; a shadow everywhere removes everything.
    let mid = mesh.planes()[mesh.planes().len() / 2].depth;
    let front = mesh.radiance(&lit, ndc, mid, &shafts_model::Unoccluded);
    assert!(front.x > 0.0 && front.x < all.x);
    let dark = |_: DVec3| false;
    assert_eq!(mesh.radiance(&lit, ndc, f32::INFINITY, &dark), Vec3::ZERO);
    assert_eq!(PlaneMesh::default().radiance_unshadowed(&lit, ndc), Vec3::ZERO);
}

#[test]
fn fragment_mode_matches_point_mode_at_the_vertices() {
    let camera = bench_camera();
    let light = bench_spot(None);
    let lit = lit(&light, 0.5, Phase::nishita_normalized());
    let base = uncull(settings(10, 6));
    let point = generate(&camera, &lit, &base).unwrap();
    let frag = generate(&camera, &lit, &PlaneSettings { weights: WeightMode::Fragment, ..base }).unwrap();
    assert!(frag.vertices().iter().all(|v| v.weight == 0.0));
    assert_eq!(point.vertices().len(), frag.vertices().len());
    let (xs, ys) = (point.grid_lines().0.to_vec(), point.grid_lines().1.to_vec());
    let mut compared = 0;
    for &x in &xs {
        for &y in &ys {
            let ndc = Vec2::new(x, y);
            let (a, b) = (point.radiance_unshadowed(&lit, ndc), frag.radiance_unshadowed(&lit, ndc));
            assert!((a - b).length() <= 1e-4 * a.length() + 1e-12, "{a} vs {b} at {ndc}");
            compared += usize::from(a.x > 0.0);
        }
    }
    assert!(compared > 5);
}

#[test]
fn regenerating_keeps_the_epipolar_table_until_the_camera_or_the_map_changes() {
    let light = bench_spot(None);
    let map = shafts_model::IlluminationMap::from_fn(16, 16, |uv| [uv.x, 1.0, uv.y]);
    let lit = LitMedium { map: Some(&map), ..lit(&light, 0.1, Phase::nishita_normalized()) };
    let settings = PlaneSettings { inverse_square_per_fragment: true, ..PlaneSettings::paper(crate::WeightMode::Slab) };
    let camera = bench_camera();
    let mut mesh = crate::generate(&camera, &lit, &settings).unwrap();
    assert!(mesh.epipolar().is_some() && mesh.epipolar_rebuilt());
    mesh.regenerate(&camera, &lit, &settings).unwrap();
    assert!(mesh.epipolar().is_some() && !mesh.epipolar_rebuilt(), "the same inputs keep the table");
    let moved = Camera { position: camera.position + Vec3::X * 0.1, ..camera };
    mesh.regenerate(&moved, &lit, &settings).unwrap();
    assert!(mesh.epipolar_rebuilt(), "a moved camera rebuilds it");
    assert!(mesh.epipolar().unwrap().is_for(&light, &map, moved.position));
    let painted = shafts_model::IlluminationMap::from_fn(16, 16, |_| [0.5; 3]);
    let repainted = LitMedium { map: Some(&painted), ..lit };
    mesh.regenerate(&moved, &repainted, &settings).unwrap();
    assert!(mesh.epipolar_rebuilt(), "a changed map rebuilds it");
    let plain = PlaneSettings::paper(crate::WeightMode::Slab);
    mesh.regenerate(&moved, &repainted, &PlaneSettings { inverse_square_per_fragment: false, ..plain }).unwrap();
    assert!(mesh.epipolar().is_none(), "weights used as they are need no table");
}

#[test]
fn fragments_under_an_epipolar_table_are_drawn_on_a_coverage_grid_with_the_same_light() {
    // Under the table each fragment integrates its whole stretch, so a 20×20 grid becomes COVERAGE_GRID a side.
    // Point weights keep their grid.
    let camera = bench_camera();
    let light = bench_spot(None);
    let map = shafts_model::IlluminationMap::from_fn(64, 64, |uv| [0.2 + uv.x, 0.6, uv.y]);
    let lit = LitMedium { map: Some(&map), ..lit(&light, 0.3, Phase::nishita_normalized()) };
    let settings = |weights, grid| PlaneSettings {
        inverse_square_per_fragment: true,
        spacing: Spacing::Uniform { count: 6 },
        grid: [grid, grid],
        vertex_at_light: false,
        ..PlaneSettings::paper(weights)
    };
    let coarse = generate(&camera, &lit, &settings(WeightMode::Slab, 20)).unwrap();
    assert!(coarse.clips_to_surface());
    let lines = coarse.grid_lines();
    assert_eq!((lines.0.len(), lines.1.len()), (COVERAGE_GRID as usize + 1, COVERAGE_GRID as usize + 1));
    let point = generate(&camera, &lit, &settings(WeightMode::Point, 20)).unwrap();
    assert_eq!(point.grid_lines().0.len(), 21);
    // Each fragment's sum depends on its ray alone: another grid's quads give each pixel the same light.
    let other = generate(&camera, &lit, &settings(WeightMode::Slab, 3)).unwrap();
    assert_eq!(other.grid_lines().0.len(), 4);
    let mut lit_pixels = 0;
    for ndc in [Vec2::new(0.05, 0.1), Vec2::new(-0.2, 0.0), Vec2::new(0.1, -0.3), Vec2::new(0.33, 0.21)] {
        let got = coarse.radiance_unshadowed(&lit, ndc);
        let want = other.radiance_unshadowed(&lit, ndc);
        assert!((got - want).abs().max_element() <= 1e-6 * want.max_element().max(1e-20), "{got} vs {want}");
        lit_pixels += usize::from(got.x > 0.0);
    }
    assert!(lit_pixels >= 2, "the beam should cross these pixels");
}

#[test]
fn fragments_under_an_epipolar_table_end_their_stretch_at_the_surface() {
    let camera = bench_camera();
    let light = bench_spot(None);
    let map = shafts_model::IlluminationMap::from_fn(64, 64, |uv| {
        let on = ((uv.x * 16.0) as u32 + (uv.y * 16.0) as u32).is_multiple_of(2);
        [if on { 1.0 } else { 0.2 }, 0.6, uv.y]
    });
    let lit = LitMedium { map: Some(&map), ..lit(&light, 0.3, Phase::nishita_normalized()) };
    let with_planes = |n: u32| PlaneSettings {
        inverse_square_per_fragment: true,
        spacing: Spacing::Uniform { count: n },
        ..PlaneSettings::paper(WeightMode::Slab)
    };
    let (one, many) =
        (generate(&camera, &lit, &with_planes(1)).unwrap(), generate(&camera, &lit, &with_planes(32)).unwrap());
    assert!(one.clips_to_surface() && many.clips_to_surface());
    // The plane sits at its slab's near end (past the near plane).
    let info = one.planes()[0];
    assert!(info.depth <= info.slab[0].max(camera.near * 1.001) + 1e-6, "{info:?}");
    assert_eq!(one.fragment_stage().unwrap().piece_angle, crate::eval::stretch_piece_angle(1));
    let (mut compared, mut cut) = (0, 0);
    for ndc in [Vec2::new(0.05, 0.1), Vec2::new(-0.2, 0.0), Vec2::new(0.1, -0.3)] {
        let all = one.radiance_unshadowed(&lit, ndc);
        if !(all.x > 0.0) {
            continue;
        }
        compared += 1;
        let [z0, z1] = info.slab;
        // A surface inside the one slab keeps the light in front of it, as 32 planes' slabs do.
        let scale = many.radiance_unshadowed(&lit, ndc).x;
        let mut previous = 0.0f32;
        for k in 1..20 {
            let surface = z0 + (k as f32 / 20.0) * (z1 - z0);
            let front = one.radiance(&lit, ndc, surface, &shafts_model::Unoccluded);
            let fine = many.radiance(&lit, ndc, surface, &shafts_model::Unoccluded);
            assert!((front.x - fine.x).abs() <= 0.03 * scale, "{front} vs {fine} at {ndc}, surface {surface}");
            // The 32 planes' light in front of the surface grows with its depth.
            assert!(fine.x >= previous - 1e-3 * scale, "{fine} after {previous} at {ndc}, surface {surface}");
            cut += usize::from(front.x > 0.05 * all.x && front.x < 0.95 * all.x);
            previous = fine.x;
        }
        // Nothing in front of the camera's near plane.
        assert_eq!(one.radiance(&lit, ndc, 0.5 * camera.near, &shafts_model::Unoccluded), Vec3::ZERO);
    }
    assert!(compared >= 2, "the beam should cross these pixels");
    assert!(cut >= 2 * compared, "surfaces inside the beam should cut it: {cut}");
}

#[test]
fn the_mean_of_a_uniform_map_over_a_stretch_inside_the_cone_is_the_map() {
    let camera = bench_camera();
    let light = bench_spot(None);
    let map = shafts_model::IlluminationMap::from_fn(64, 64, |_| [0.7, 0.7, 0.7]);
    let lit = LitMedium { map: Some(&map), ..lit(&light, 0.3, Phase::nishita_normalized()) };
    let origin = camera.position;
    // A view ray through the spot's axis 2 m below the light, where the inner cone is 0.89 m wide.
    let axis_point = Vec3::new(0.0, 3.0, 0.0);
    let (d, t) = ((axis_point - origin).normalize(), (axis_point - origin).length());
    for planes in [1, 4, 32] {
        let settings = PlaneSettings {
            inverse_square_per_fragment: true,
            spacing: Spacing::Uniform { count: planes },
            ..PlaneSettings::paper(WeightMode::Point)
        };
        let mesh = generate(&camera, &lit, &settings).unwrap();
        let (stage, table) = (mesh.fragment_stage().unwrap(), mesh.epipolar().unwrap());
        for half in [0.05f32, 0.2, 0.4] {
            let stretch = [t - half, t + half];
            let mean = crate::eval::table_stretch_intensity(
                &lit,
                &camera,
                &stage,
                table,
                None::<&shafts_model::Unoccluded>,
                true,
                d,
                stretch,
                stretch,
            );
            let want = light.emission() * 0.7;
            let error = ((mean - want) / want).abs().max_element();
            assert!(error <= 1e-4, "{planes} planes, ±{half} m: mean {mean} against {want} ({error:.2e})");
        }
    }
}
