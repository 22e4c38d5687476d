//! Golden images of the paper's three Figure 6 scenes, and finiteness of the validation scenes by every method.
//!
//! A golden comparison fails when the display image's RMSE over its sRGB channels exceeds 2.5% of full scale; it
//! then writes `NAME-actual.png` and `NAME-difference.png` beside the reference. `SHAFTS_UPDATE_GOLDEN=1`
//! regenerates the references.

mod common;

use common::*;
use shafts_render::{ScatterMethod, camera_for};
use std::path::PathBuf;

const SIZE: u32 = 128;
const MAX_RMSE: f64 = 0.025;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn check_golden(name: &str) {
    let gpu = gpu();
    let scene = load(name);
    let mut r = renderer(&gpu, &scene);
    let camera = camera_for(&scene.camera, SIZE, SIZE);
    r.render(&camera, SIZE, SIZE, &options(&scene)).unwrap();
    let pixels = r.read_display().unwrap();
    let actual = image::RgbaImage::from_raw(SIZE, SIZE, pixels.concat()).unwrap();
    let reference_path = golden_dir().join(format!("{name}.png"));
    if std::env::var_os("SHAFTS_UPDATE_GOLDEN").is_some() {
        actual.save(&reference_path).unwrap();
        return;
    }
    let reference = image::open(&reference_path)
        .unwrap_or_else(|e| panic!("{}: {e} (run with SHAFTS_UPDATE_GOLDEN=1 to create it)", reference_path.display()))
        .to_rgba8();
    assert_eq!(reference.dimensions(), actual.dimensions());
    let mut sum = 0.0;
    let mut difference = image::RgbaImage::new(SIZE, SIZE);
    for ((a, b), d) in actual.pixels().zip(reference.pixels()).zip(difference.pixels_mut()) {
        let mut px = [0u8, 0, 0, 255];
        for c in 0..3 {
            let diff = f64::from(a[c]) - f64::from(b[c]);
            sum += (diff / 255.0).powi(2);
            px[c] = (diff.abs() * 4.0).min(255.0) as u8;
        }
        *d = image::Rgba(px);
    }
    let rmse = (sum / f64::from(SIZE * SIZE * 3)).sqrt();
    if rmse > MAX_RMSE {
        actual.save(golden_dir().join(format!("{name}-actual.png"))).unwrap();
        difference.save(golden_dir().join(format!("{name}-difference.png"))).unwrap();
        panic!("{name}: RMSE {rmse:.4} against its golden image exceeds {MAX_RMSE}; wrote -actual and -difference");
    }
    // The image shows something: the beam is brighter than the darkest tenth of the frame.
    let mut luma: Vec<u8> = actual.pixels().map(|p| p[1]).collect();
    luma.sort_unstable();
    assert!(luma[luma.len() - 1] > luma[luma.len() / 10] + 40, "{name} looks flat");
}

#[test]
fn figure6a_matches_its_golden_image() {
    check_golden("figure6a");
}

#[test]
fn figure6b_matches_its_golden_image() {
    check_golden("figure6b");
}

#[test]
fn figure6c_matches_its_golden_image() {
    check_golden("figure6c");
}

#[test]
fn validation_scenes_are_finite_by_every_method() {
    let gpu = gpu();
    for name in ["no-occluder", "light-in-view", "camera-in-cone", "forward-scatter"] {
        let scene = load(name);
        let mut r = renderer(&gpu, &scene);
        let camera = camera_for(&scene.camera, 48, 48);
        for method in [ScatterMethod::Planes, ScatterMethod::PlanesFragment, ScatterMethod::Raymarch] {
            let options = shafts_render::FrameOptions { method, ..options(&scene) };
            r.render(&camera, 48, 48, &options).unwrap();
            let linear = r.read_linear().unwrap();
            let scatter = r.read_scatter().unwrap();
            let bad = linear.iter().chain(&scatter).flatten().filter(|v| !v.is_finite() || **v < 0.0).count();
            assert_eq!(bad, 0, "{name} by {method:?}: {bad} NaN, infinite or negative values");
            assert!(scatter.iter().any(|p| p[0] > 0.0), "{name} by {method:?}: no in-scattering at all");
        }
    }
}
