//! Per-light methods and `quality: Auto` on the GPU.

mod common;

use common::{gpu, load, options, renderer};
use shafts_render::{LightQuality, Method};

const SIZE: u32 = 48;

#[test]
fn per_light_methods_add_into_one_image() {
    // Two lights, each drawn by the planes or the ray march: whichever pass runs second adds to what the first
    // drew, so I_s(planes, march) + I_s(march, planes) = I_s(planes, planes) + I_s(march, march) per pixel.
    let mut scene = load("default");
    let mut second = scene.lights[0].clone();
    second.name = "second".into();
    if let shafts_model::Light::Spot(s) = &mut second.light {
        s.position.x += 1.5;
    } else {
        panic!("the default scene's light is a spot light");
    }
    scene.lights.push(second);
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    let planes = LightQuality {
        method: Method::Planes,
        plane_count: 24,
        raymarch_steps: 0,
        piece_angle: None,
        full_resolution: false,
    };
    let march = LightQuality {
        method: Method::Raymarch,
        plane_count: 0,
        raymarch_steps: 24,
        piece_angle: None,
        full_resolution: false,
    };
    let mut image = |lights: [LightQuality; 2]| {
        let o = shafts_render::FrameOptions { lights: lights.to_vec(), ..options(&scene) };
        let report = r.render(&camera, SIZE, SIZE, &o).unwrap();
        let drawn_planes = lights.iter().filter(|l| l.method == Method::Planes).count();
        assert_eq!(report.stats.planes_drawn > 0, drawn_planes > 0, "{lights:?}: {:?}", report.stats);
        r.read_scatter().unwrap()
    };
    let (pm, mp, pp, mm) =
        (image([planes, march]), image([march, planes]), image([planes, planes]), image([march, march]));
    let (mut diff, mut norm, mut mixed_norm) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..pm.len() {
        for c in 0..3 {
            let lhs = f64::from(pm[i][c]) + f64::from(mp[i][c]);
            let rhs = f64::from(pp[i][c]) + f64::from(mm[i][c]);
            diff += (lhs - rhs).powi(2);
            norm += rhs.powi(2);
            mixed_norm += f64::from(pm[i][c]).powi(2);
        }
    }
    let relative = (diff / norm).sqrt();
    assert!(norm > 0.0 && mixed_norm > 0.0, "the lights should light the medium");
    assert!(relative < 1e-5, "the passes should add: relative difference {relative}");
    // And the mixed frame is not one method's alone.
    let only = |a: &[[f32; 4]], b: &[[f32; 4]]| a.iter().zip(b).map(|(x, y)| f64::from(x[0] - y[0]).abs()).sum::<f64>();
    assert!(only(&pm, &pp) > 0.0 && only(&pm, &mm) > 0.0);
}

#[test]
fn an_auto_plan_renders_what_it_chose() {
    let scene = load("benchmark");
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    let plan = shafts_render::auto::plan(&scene, &camera, SIZE, SIZE, &options(&scene), 0.02);
    assert_eq!(plan.options.lights.len(), scene.lights.len());
    assert!(plan.predicted_error > 0.0 && plan.predicted_error.is_finite(), "{}", plan.summary());
    let report = r.render(&camera, SIZE, SIZE, &plan.options).unwrap();
    let marched = plan.lights.iter().all(|l| l.quality.method == Method::Raymarch);
    assert_eq!(report.stats.planes_drawn == 0, marched, "{}: {:?}", plan.summary(), report.stats);
    assert!(r.read_scatter().unwrap().iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn the_ray_march_matches_its_cpu_twin_with_a_map() {
    // Figure 6c's high-frequency map; no geometry, so every ray ends at the far plane and nothing casts shadows. The
    // GPU and the twin both take each step's mean of the map from its epipolar table: at 4 steps a point lookup on
    // either side alone would differ by far more than the bound.
    let mut scene = load("figure6c");
    scene.instances.clear();
    scene.meshes.clear();
    let loaded = &scene.lights[0];
    let map = loaded.map.as_ref().expect("figure6c's light has a map");
    assert!(map.width() >= 64 && !map.is_constant());
    marches_like_its_twin(&scene);
}

/// The scene's one light ray-marched at 4, 16 and 64 steps on the GPU against the twin, within 1e-3.
fn marches_like_its_twin(scene: &shafts_scene::LoadedScene) {
    let gpu = gpu();
    let mut r = renderer(&gpu, scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    let loaded = &scene.lights[0];
    for steps in [4u32, 16, 64] {
        let light = LightQuality {
            method: Method::Raymarch,
            plane_count: 0,
            raymarch_steps: steps,
            piece_angle: None,
            full_resolution: false,
        };
        let o = shafts_render::FrameOptions { lights: vec![light], ..options(scene) };
        r.render(&camera, SIZE, SIZE, &o).unwrap();
        let got = r.read_scatter().unwrap();
        let lit = shafts_model::reference::LitMedium {
            light: &loaded.light,
            map: loaded.map.as_ref(),
            medium: scene.medium,
            phase: scene.phase,
        };
        let bound = shafts_planes::influence_radius(&lit, o.planes.intensity_cutoff);
        let relative = against_the_march_twin(&got, &lit, &camera, bound, steps, loaded.volumetric_multiplier);
        eprintln!("{steps} steps: GPU vs CPU mean relative difference {relative:.2e}");
        assert!(relative <= 1e-3, "{steps} steps: {relative}");
    }
}

/// Figure 6c's scene without its stage, lit by a point light at the spot's place whose latitude–longitude map
/// (512×256) is stripes one texel wide across longitude, and the same light without a map.
fn point_light_with_stripes() -> (shafts_scene::LoadedScene, shafts_model::Light, shafts_model::IlluminationMap) {
    let mut scene = load("figure6c");
    scene.instances.clear();
    scene.meshes.clear();
    let shafts_model::Light::Spot(spot) = scene.lights[0].light else {
        panic!("figure6c's light is a spot light");
    };
    let light = shafts_model::Light::Point(shafts_model::PointLight {
        position: spot.position,
        intensity: spot.intensity,
        ..Default::default()
    });
    let stripes = shafts_model::IlluminationMap::from_fn(512, 256, |uv| {
        [if ((uv.x * 512.0) as u32).is_multiple_of(2) { 1.0 } else { 0.0 }; 3]
    });
    scene.lights[0].light = light;
    scene.lights[0].map = Some(stripes.clone());
    (scene, light, stripes)
}

#[test]
fn a_point_lights_latitude_longitude_map_is_marched_at_each_steps_footprint_as_its_twin_does() {
    // Each step takes the mean of the map over its stretch's footprint, on the GPU and in the twin: at 4 steps a
    // lookup at the step's point on either side alone differs by about 0.5, far more than the bound.
    let (scene, ..) = point_light_with_stripes();
    marches_like_its_twin(&scene);
}

#[test]
fn the_footprint_mean_keeps_a_coarse_march_from_aliasing_a_point_lights_map() {
    // 8 steps through stripes one texel wide: each step's mean over its footprint is the stripes' mean, so the
    // march comes out at half of the same light's march without a map. Looked up at each step's point alone (the
    // same sum, written out here), each step takes 0 or 1.
    let (scene, light, stripes) = point_light_with_stripes();
    let camera = scene.camera.for_image(SIZE, SIZE);
    let with_map = shafts_model::reference::LitMedium {
        light: &light,
        map: Some(&stripes),
        medium: scene.medium,
        phase: scene.phase,
    };
    let without = shafts_model::reference::LitMedium { map: None, ..with_map };
    let steps = 8;
    let (mut filtered, mut pointwise, mut half) = (0.0f64, 0.0f64, 0.0f64);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let ndc = shafts_planes::Camera::pixel_ndc(glam::Vec2::new(x as f32, y as f32), glam::UVec2::splat(SIZE));
            let ray = camera.ndc_direction(ndc);
            let (dir, length) = (ray.normalize(), camera.far * ray.length());
            let march = |lit: &shafts_model::reference::LitMedium<'_>| {
                shafts_render::auto::ray_march(
                    lit,
                    None,
                    camera.position,
                    dir,
                    length,
                    f64::INFINITY,
                    steps,
                    &shafts_model::Unoccluded,
                )
            };
            let (m, u) = (march(&with_map), 0.5 * march(&without));
            let dt = length / steps as f32;
            let mut p = glam::Vec3::ZERO;
            for i in 0..steps {
                let point = camera.position + dir * ((i as f32 + 0.5) * dt);
                let weight =
                    shafts_model::sample_weight(camera.position, point, &light, &scene.medium, &scene.phase, dt);
                let towards = light.towards_f64(point.as_dvec3()).0.as_vec3();
                p += light.intensity_towards(towards, Some(&stripes)) * weight;
            }
            for c in 0..3 {
                filtered += f64::from((m[c] - u[c]).abs());
                pointwise += f64::from((p[c] - u[c]).abs());
                half += f64::from(u[c]);
            }
        }
    }
    assert!(half > 0.0, "the light scatters nothing");
    let (filtered, pointwise) = (filtered / half, pointwise / half);
    eprintln!(
        "8 steps against half the march without a map: footprint mean {filtered:.4}, point lookups {pointwise:.4}"
    );
    assert!(filtered <= 0.05, "each step should take the stripes' mean: {filtered}");
    assert!(pointwise >= 4.0 * filtered, "point lookups should alias: {pointwise} against {filtered}");
}

#[test]
fn sun_spot_and_point_in_a_fog_volume_match_the_ray_march_cpu_twin() {
    // The sun-through-windows scene without its room, so that nothing casts shadows: each light alone, ray-marched
    // inside the fog volume, against shafts_render::auto::ray_march.
    let mut scene = load("sun-through-windows");
    scene.instances.clear();
    scene.meshes.clear();
    assert!(scene.medium.volumes.is_bounded() && scene.lights[0].light.is_directional());
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    let steps = 24;
    for (i, loaded) in scene.lights.iter().enumerate() {
        let lights = (0..scene.lights.len())
            .map(|k| LightQuality {
                method: Method::Raymarch,
                plane_count: 16,
                raymarch_steps: if k == i { steps } else { 1 },
                piece_angle: None,
                full_resolution: false,
            })
            .collect();
        let o = shafts_render::FrameOptions {
            lights,
            scatter_resolution: shafts_render::ScatterResolution::Full,
            ..options(&scene)
        };
        let mut only = scene.clone();
        only.lights = vec![loaded.clone()];
        let mut r_one = renderer(&gpu, &only);
        let one = shafts_render::FrameOptions { lights: vec![o.lights[i]], ..o.clone() };
        r_one.render(&camera, SIZE, SIZE, &one).unwrap();
        let got = r_one.read_scatter().unwrap();
        let lit = shafts_model::reference::LitMedium {
            light: &loaded.light,
            map: loaded.map.as_ref(),
            medium: scene.medium,
            phase: scene.phase,
        };
        let bound = shafts_planes::influence_radius(&lit, o.planes.intensity_cutoff);
        let relative = against_the_march_twin(&got, &lit, &camera, bound, steps, loaded.volumetric_multiplier);
        eprintln!("{}: GPU vs CPU mean relative difference {relative:.2e}", loaded.name);
        assert!(relative <= 1e-3, "{}: {relative}", loaded.name);
        // The full scene's frame with all three lights renders too.
        r.render(&camera, SIZE, SIZE, &o).unwrap();
    }
}

/// Mean relative difference, over all pixels and channels, between the GPU's I_s `got` and
/// `shafts_render::auto::ray_march` of `lit` with `steps` unjittered steps (no shadows).
fn against_the_march_twin(
    got: &[[f32; 4]],
    lit: &shafts_model::reference::LitMedium<'_>,
    camera: &shafts_planes::Camera,
    bound: f64,
    steps: u32,
    multiplier: f32,
) -> f64 {
    let (mut diff, mut total) = (0.0f64, 0.0f64);
    // A spot's map is marched over its epipolar table, as the renderer does.
    let table = shafts_render::auto::march_table(lit, camera.position)
        .filter(|_| shafts_render::auto::marches_over_table(lit.map, steps));
    for y in 0..SIZE {
        for x in 0..SIZE {
            let ndc = shafts_planes::Camera::pixel_ndc(glam::Vec2::new(x as f32, y as f32), glam::UVec2::splat(SIZE));
            let ray = camera.ndc_direction(ndc);
            let want = shafts_render::auto::ray_march(
                lit,
                table.as_ref(),
                camera.position,
                ray.normalize(),
                camera.far * ray.length(),
                bound,
                steps,
                &shafts_model::Unoccluded,
            ) * multiplier;
            let g = got[(y * SIZE + x) as usize];
            for c in 0..3 {
                diff += (f64::from(g[c]) - f64::from(want[c])).abs();
                total += f64::from(want[c]).abs();
            }
        }
    }
    assert!(total > 0.0, "the ray march's twin gave nothing to compare");
    diff / total
}

#[test]
fn a_reduced_plan_draws_the_lights_in_view_at_full_resolution() {
    // The sun-through-windows room at 512², target 3%: the plan reduces the frame, and its spot, which hangs in
    // view, stays at full resolution. predict() of the plan's options gives the plan's own prediction.
    let scene = load("sun-through-windows");
    let size = 512;
    let camera = scene.camera.for_image(size, size);
    let plan = shafts_render::auto::plan(&scene, &camera, size, size, &options(&scene), 0.03);
    assert_ne!(plan.options.scatter_resolution, shafts_render::ScatterResolution::Full, "{}", plan.summary());
    let divisor = plan.options.scatter_resolution.divisor();
    let refines = plan.options.refine_edges;
    let in_view: Vec<bool> = scene
        .lights
        .iter()
        .map(|l| shafts_render::light_peak_in_image(&l.light, &camera, [size, size], divisor, refines))
        .collect();
    assert!(in_view.iter().any(|v| *v), "the spot should be in view");
    for (l, (light, seen)) in plan.lights.iter().zip(&in_view).enumerate() {
        assert!(!seen || light.quality.full_resolution, "light {l} is in view: {}", plan.summary());
    }
    assert!(plan.lights.iter().any(|l| !l.quality.full_resolution), "{}: nothing reduced", plan.summary());
    assert!(plan.summary().contains(" at full"), "{}", plan.summary());
    let predicted = shafts_render::auto::predict(&scene, &camera, size, size, &plan.options);
    assert!((predicted - plan.predicted_error).abs() <= 1e-9, "predict {predicted} against {}", plan.summary());
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    r.render(&camera, size, size, &plan.options).unwrap();
    let scatter = r.read_scatter().unwrap();
    assert!(scatter.iter().flatten().all(|v| v.is_finite()) && scatter.iter().any(|p| p[0] > 0.0));
}

#[test]
fn the_prediction_counts_the_shadow_maps_resolution() {
    // The sun alone in the sun-through-windows room, 256 ray-march steps, so that the steps add next to nothing:
    // what is left of the predicted error is the shadow map's. A coarser map predicts more of it.
    let mut scene = load("sun-through-windows");
    scene.lights.retain(|l| l.light.is_directional());
    assert_eq!(scene.lights.len(), 1, "the room has one sun");
    let size = 128;
    let camera = scene.camera.for_image(size, size);
    let march = LightQuality {
        method: Method::Raymarch,
        plane_count: 0,
        raymarch_steps: 256,
        piece_angle: None,
        full_resolution: false,
    };
    let predict = |resolution: u32| {
        let o = shafts_render::FrameOptions {
            lights: vec![march],
            scatter_resolution: shafts_render::ScatterResolution::Full,
            shadow_resolution: resolution,
            ..options(&scene)
        };
        shafts_render::auto::predict(&scene, &camera, size, size, &o)
    };
    let (coarse, fine) = (predict(128), predict(2048));
    assert!(coarse.is_finite() && fine.is_finite() && fine > 0.0, "{coarse} {fine}");
    assert!(coarse > 2.0 * fine, "a 128² map should predict far more error than a 2048² one: {coarse} {fine}");
}

#[test]
fn a_tight_target_plans_edge_refinement_and_predict_agrees() {
    // The benchmark scene at 256², target 0.3%: the plan draws the in-scattering reduced and refines its edges,
    // predict() of the plan's options gives the plan's own prediction, and the frame renders.
    let scene = load("benchmark");
    let size = 256;
    let camera = scene.camera.for_image(size, size);
    let plan = shafts_render::auto::plan(&scene, &camera, size, size, &options(&scene), 0.003);
    assert!(plan.met, "{}", plan.summary());
    assert_ne!(plan.options.scatter_resolution, shafts_render::ScatterResolution::Full, "{}", plan.summary());
    assert!(plan.options.refine_edges && plan.summary().contains(" refined"), "{}", plan.summary());
    assert!(plan.lights.iter().all(|l| l.quality.method == Method::Raymarch), "{}", plan.summary());
    let predicted = shafts_render::auto::predict(&scene, &camera, size, size, &plan.options);
    assert!((predicted - plan.predicted_error).abs() <= 1e-9, "predict {predicted} against {}", plan.summary());
    // Unrefined, the same options predict more error.
    let unrefined = shafts_render::FrameOptions { refine_edges: false, ..plan.options.clone() };
    let without = shafts_render::auto::predict(&scene, &camera, size, size, &unrefined);
    assert!(without > predicted, "unrefined {without} against refined {predicted}");
    let gpu = gpu();
    let mut r = renderer(&gpu, &scene);
    r.render(&camera, size, size, &plan.options).unwrap();
    let scatter = r.read_scatter().unwrap();
    assert!(scatter.iter().flatten().all(|v| v.is_finite()) && scatter.iter().any(|p| p[0] > 0.0));
}

#[test]
fn the_pilot_predicts_what_narrower_pieces_gain_and_offers_them_only_under_a_table() {
    // The default scene's spot, its map (so its epipolar table) and the statue's shadow volume: one plane's
    // fragments take one H a piece, and the pilot evaluates them as the GPU does, so narrower pieces predict less
    // error.
    let scene = load("default");
    let size = 64;
    let camera = scene.camera.for_image(size, size);
    let predict = |piece_angle: f32| {
        let one = LightQuality {
            method: Method::Planes,
            plane_count: 1,
            raymarch_steps: 0,
            piece_angle: Some(piece_angle),
            full_resolution: false,
        };
        let o = shafts_render::FrameOptions { lights: vec![one], ..options(&scene) };
        shafts_render::auto::predict(&scene, &camera, size, size, &o)
    };
    let (coarse, fine) = (predict(0.16), predict(0.03));
    eprintln!(
        "one plane's predicted I_s error: {:.3}% at 0.16 rad pieces, {:.3}% at 0.03",
        100.0 * coarse,
        100.0 * fine
    );
    assert!(coarse.is_finite() && fine.is_finite() && fine > 0.0, "{coarse} {fine}");
    assert!(fine < 0.6 * coarse, "0.03 rad pieces should predict less error than 0.16: {fine} {coarse}");
    // In a fog volume a spot without a map has no table (of its falloff), and a piece angle nothing to do: no plan
    // takes one.
    let mut benchmark = load("benchmark");
    let volume = shafts_model::FogVolume::from_corners(glam::Vec3::splat(-50.0), glam::Vec3::splat(50.0));
    benchmark.medium.volumes = shafts_model::FogVolumes::new(&[volume]).expect("a valid fog volume");
    let camera = benchmark.camera.for_image(size, size);
    for target in [0.003, 0.03] {
        let plan = shafts_render::auto::plan(&benchmark, &camera, size, size, &options(&benchmark), target);
        assert!(plan.lights.iter().all(|l| l.quality.piece_angle.is_none()), "{}", plan.summary());
    }
}
