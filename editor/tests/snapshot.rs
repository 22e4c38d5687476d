//! A wgpu snapshot of the viewport on the embedded default scene, compared with the reference in
//! `tests/snapshots/` with a tolerance. `UPDATE_SNAPSHOTS=1 cargo test -p shafts-editor --test snapshot` rewrites
//! the reference; a failure leaves `viewport_default_scene.new.png` and `.diff.png` beside it.

mod common;

use egui_kittest::{Harness, SnapshotOptions};
use shafts_editor::EditorApp;
use shafts_editor::dialogs::ScriptedDialogs;

#[test]
fn viewport_snapshot_of_the_default_scene() {
    let rs = common::render_state();
    let app = common::app(None, &ScriptedDialogs::new(), Some(rs.clone()));
    let mut harness = Harness::builder()
        .with_size([320.0, 240.0])
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, app: &mut EditorApp| app.viewport_ui(ui), app);
    harness.run();
    let viewport = &harness.state().viewport;
    assert!(viewport.error.is_none(), "{:?}", viewport.error);
    assert_eq!(viewport.frames_rendered, 1, "one frame, and no more while nothing changes");
    let stats = viewport.stats.clone().expect("frame statistics");
    // The default scene ray-marches its light: the in-scattering is drawn, not skipped.
    assert!(!stats.passes_skipped.iter().any(|p| p.starts_with("scattering")), "{stats:?}");

    // The image is not blank: the beam and the stage vary across it.
    let image = harness.render().expect("rendered");
    let spread = shafts_editor::save::luminance_spread(image.as_raw(), image.width() as usize, None);
    assert!(spread > 5.0, "luminance spread {spread}");

    // The viewport shows the display image's encoded values as they are: it has the display
    // image's luminance, quartile by quartile (its thin handles leave them be). Sampled through an sRGB view, the
    // values were decoded once more and the image showed far darker.
    let (camera, size) = (harness.state().viewport.camera.to_scene_camera(), harness.state().viewport.size_px());
    let display = match harness
        .state_mut()
        .viewport
        .gpu
        .as_mut()
        .expect("a GPU viewport")
        .renderer_mut()
        .render_image(&camera, size, false)
    {
        Ok(shafts_editor::viewport::RenderedImage::Display { rgba, .. }) => rgba,
        other => panic!("expected the display image, got {:?}", other.map(|_| "a linear image")),
    };
    let (shown, rendered) = (luminance_quartiles(image.as_raw()), luminance_quartiles(&display));
    assert!(rendered[2] > 10.0, "the display image is not black: {rendered:?}");
    for (s, r) in shown.iter().zip(&rendered) {
        assert!(
            (s - r).abs() <= 1.0 + 0.1 * r,
            "the viewport shows luminance quartiles {shown:?}, the display image {rendered:?}"
        );
    }

    // Pixel by pixel: the viewport is the display image's bytes, copied (the paint callback of
    // shafts_editor::viewport_image), except under the handles and the hint drawn over it.
    let rect = harness.state().viewport.rect();
    let (x0, y0) = (rect.min.x.round() as usize, rect.min.y.round() as usize);
    let [w, h] = size.map(|v| v as usize);
    assert_eq!((rect.width().round() as usize, rect.height().round() as usize), (w, h), "one pixel a point");
    let shown = image.as_raw();
    let row = image.width() as usize * 4;
    // Black stays black through any encoding: the pixels that are not show it.
    let lit: Vec<usize> = (0..w * h).filter(|&i| display[4 * i..4 * i + 3].iter().any(|&v| v >= 8)).collect();
    let same = lit
        .iter()
        .filter(|&&i| {
            let (x, y) = (i % w, i / w);
            let at = (y0 + y) * row + (x0 + x) * 4;
            shown[at..at + 3] == display[4 * i..4 * i + 3]
        })
        .count();
    assert!(lit.len() * 4 >= w * h, "{} of {} pixels lit", lit.len(), w * h);
    eprintln!("{same} of {} lit viewport pixels are the display image's", lit.len());
    assert!(same * 5 >= 4 * lit.len(), "{same} of {} lit viewport pixels are the display image's", lit.len());

    // Nothing changes: running again renders nothing new (the renderer's own frames are not the viewport's).
    harness.run();
    assert_eq!(harness.state().viewport.frames_rendered, 1);

    // Software rasterisers differ in the last bits between versions: allow small colour differences on a few
    // pixels (0.5 % of them), not a changed image.
    let options = SnapshotOptions::new().threshold(3.0).max_failed_pixels(384);
    harness.snapshot_options("viewport_default_scene", &options);
}

/// The lower quartile, median and upper quartile of the Rec. 709 luminance of RGBA8 pixels, in 0–255 encoded units.
fn luminance_quartiles(rgba: &[u8]) -> [f64; 3] {
    let mut l: Vec<f64> = rgba
        .chunks_exact(4)
        .map(|p| 0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2]))
        .collect();
    l.sort_by(f64::total_cmp);
    [1, 2, 3].map(|q| l.get(q * l.len() / 4).copied().unwrap_or(0.0))
}
