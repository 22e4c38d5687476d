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

    // Nothing changes: running again renders nothing new.
    harness.run();
    assert_eq!(harness.state().viewport.frames_rendered, 1);

    // Software rasterisers differ in the last bits between versions: allow small colour differences on a few
    // pixels (0.5 % of them), not a changed image.
    let options = SnapshotOptions::new().threshold(3.0).max_failed_pixels(384);
    harness.snapshot_options("viewport_default_scene", &options);
}
