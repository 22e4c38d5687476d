//! Per-light methods and `quality: Auto` on the GPU.

mod common;

use common::{gpu, load, options, renderer};
use shafts_render::{LightQuality, ScatterMethod, camera_for};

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
    let camera = camera_for(&scene.camera, SIZE, SIZE);
    let planes = LightQuality { method: ScatterMethod::Planes, plane_count: 24, raymarch_steps: 0 };
    let march = LightQuality { method: ScatterMethod::Raymarch, plane_count: 0, raymarch_steps: 24 };
    let mut image = |lights: [LightQuality; 2]| {
        let o = shafts_render::FrameOptions { lights: lights.to_vec(), ..options(&scene) };
        let report = r.render(&camera, SIZE, SIZE, &o).unwrap();
        let drawn_planes = lights.iter().filter(|l| l.method == ScatterMethod::Planes).count();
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
    let camera = camera_for(&scene.camera, SIZE, SIZE);
    let plan = shafts_render::auto::plan(&scene, &camera, SIZE, SIZE, &options(&scene), 0.02);
    assert_eq!(plan.options.lights.len(), scene.lights.len());
    assert!(plan.predicted_error > 0.0 && plan.predicted_error.is_finite(), "{}", plan.summary());
    let report = r.render(&camera, SIZE, SIZE, &plan.options).unwrap();
    let marched = plan.lights.iter().all(|l| l.quality.method == ScatterMethod::Raymarch);
    assert_eq!(report.stats.planes_drawn == 0, marched, "{}: {:?}", plan.summary(), report.stats);
    assert!(r.read_scatter().unwrap().iter().flatten().all(|v| v.is_finite()));
}
