//! Golden images of the paper's three Figure 6 scenes and of the sun-through-windows room, and finiteness of the validation scenes by every method.
//!
//! A golden comparison is per pixel ([`shafts_tests::compare_golden`]): it fails when more than 0.2% of the pixels
//! differ from the golden image by more than one level in some sRGB channel, so that a 5% change of the beam fails
//! (`a_five_percent_brighter_beam_fails`). It then writes `NAME-actual.png` and `NAME-difference.png` beside the
//! golden image in `tests/golden/`. `SHAFTS_UPDATE_GOLDEN=1` regenerates them.

use shafts_render::{FrameOptions, Method};
use shafts_scene::LoadedScene;
use shafts_tests::{GoldenTolerance, compare_golden, gpu, load, renderer};
use std::path::PathBuf;

const SIZE: u32 = 128;
/// One level of rounding per channel, on at most 0.2% of the pixels more (silhouettes).
const TOLERANCE: GoldenTolerance = GoldenTolerance { levels: 1, differing: 0.002 };

fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden").join(format!("{name}.png"))
}

/// The frame options of these tests: the scene's, a small shadow map, I_s kept apart.
fn options(scene: &LoadedScene) -> FrameOptions {
    FrameOptions { shadow_resolution: 256, separate_scatter: true, ..FrameOptions::from_settings(&scene.render) }
}

/// The display image of `scene` at the golden size.
fn display(scene: &LoadedScene) -> image::RgbaImage {
    let gpu = gpu();
    let mut r = renderer(&gpu, scene);
    let camera = scene.camera.for_image(SIZE, SIZE);
    r.render(&camera, SIZE, SIZE, &options(scene)).unwrap();
    image::RgbaImage::from_raw(SIZE, SIZE, r.read_display().unwrap().concat()).unwrap()
}

fn check_golden(name: &str) {
    let actual = display(&load(name));
    if std::env::var_os("SHAFTS_UPDATE_GOLDEN").is_some() {
        actual.save(golden(name)).unwrap();
        return;
    }
    if let Err(e) = compare_golden(&golden(name), name, &actual, TOLERANCE) {
        panic!("{e}");
    }
    // The image shows something: the beam is brighter than the darkest tenth of the frame.
    let mut luma: Vec<u8> = actual.pixels().map(|p| p[1]).collect();
    luma.sort_unstable();
    assert!(luma[luma.len() - 1] > luma[luma.len() / 10] + 40, "{name} looks flat");
}

#[test]
fn a_five_percent_brighter_beam_fails() {
    let mut scene = load("figure6a");
    scene.lights[0].volumetric_multiplier *= 1.05;
    let tag = "figure6a-brighter-beam";
    let e = compare_golden(&golden("figure6a"), tag, &display(&scene), TOLERANCE).err();
    for suffix in ["actual", "difference"] {
        let _ = std::fs::remove_file(golden(&format!("{tag}-{suffix}")));
    }
    let e = e.expect("a beam 5% brighter than the golden image's is caught");
    assert!(e.contains("differ from the golden image"), "{e}");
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
fn sun_through_windows_matches_its_golden_image() {
    check_golden("sun-through-windows");
}

#[test]
fn validation_scenes_are_finite_by_every_method() {
    let gpu = gpu();
    for name in ["no-occluder", "light-in-view", "camera-in-cone", "forward-scatter", "sun-through-windows"] {
        let scene = load(name);
        let mut r = renderer(&gpu, &scene);
        let camera = scene.camera.for_image(48, 48);
        for method in [Method::Planes, Method::PlanesFragment, Method::Raymarch] {
            let options = FrameOptions { method, ..options(&scene) };
            r.render(&camera, 48, 48, &options).unwrap();
            let linear = r.read_linear().unwrap();
            let scatter = r.read_scatter().unwrap();
            let bad = linear.iter().chain(&scatter).flatten().filter(|v| !v.is_finite() || **v < 0.0).count();
            assert_eq!(bad, 0, "{name} by {method:?}: {bad} NaN, infinite or negative values");
            assert!(scatter.iter().any(|p| p[0] > 0.0), "{name} by {method:?}: no in-scattering at all");
        }
    }
}
