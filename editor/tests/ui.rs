//! The editor driven through its real widgets, found by their AccessKit labels: editing, painting, saving,
//! reloading, the unsaved-changes guard and bad input. They render on the test adapter (lavapipe in CI).

mod common;

use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use shafts_editor::dialogs::{FileKind, ScriptedDialogs};
use shafts_scene::MapRef;
use std::path::Path;

const SIZE: [f32; 2] = [960.0, 720.0];

fn click(harness: &mut egui_kittest::Harness<'_, shafts_editor::EditorApp>, label: &str) {
    harness.get_by_label(label).click();
    harness.run();
}

fn menu(harness: &mut egui_kittest::Harness<'_, shafts_editor::EditorApp>, menu: &str, item: &str) {
    harness.get_by_role_and_label(Role::Button, menu).click();
    harness.run();
    // Items with a shortcut are named by their text and the shortcut.
    harness.get_by_label_contains(item).click();
    harness.run();
}

/// Paints a horizontal stroke across the middle of the map canvas.
fn paint_stroke(harness: &mut egui_kittest::Harness<'_, shafts_editor::EditorApp>) {
    harness.get_by_label("Map canvas").scroll_to_me();
    harness.run();
    let rect = harness.get_by_label("Map canvas").rect();
    let (a, b, c) = (
        rect.lerp_inside(egui::vec2(0.2, 0.5)),
        rect.lerp_inside(egui::vec2(0.5, 0.5)),
        rect.lerp_inside(egui::vec2(0.8, 0.5)),
    );
    harness.hover_at(a);
    harness.run();
    harness.drag_at(a);
    harness.run();
    for p in [b, c] {
        harness.hover_at(p);
        harness.run();
    }
    harness.drop_at(c);
    harness.run();
}

#[test]
fn add_a_light_change_sigma_paint_save_and_reload_the_same_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("edited.ron");
    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let app = common::app(None, &dialogs, Some(rs.clone()));
    let mut harness = common::harness(app, rs.clone(), SIZE);
    harness.run();
    let lights_before = harness.state().doc.scene.lights.len();
    assert!(
        harness.state().viewport.frames_rendered > 0,
        "the viewport rendered: {:?}",
        harness.state().viewport.error
    );

    // Add a light: it joins the outliner, selected.
    click(&mut harness, "+ Spot");
    assert_eq!(harness.state().doc.scene.lights.len(), lights_before + 1);
    assert_eq!(harness.state().doc.selected, Some(lights_before));
    let name = harness.state().doc.scene.lights[lights_before].name.clone();
    harness.get_by_label(&format!("{name}  (spot)"));

    // Change σ through its field.
    harness.get_by_role_and_label(Role::SpinButton, "σ extinction").set_value_accesskit(0.35);
    harness.run();
    assert_eq!(harness.state().doc.scene.medium.extinction, 0.35);

    // Paint a stroke on the new light's map: it gets a map, and the viewport renders again.
    let frames = harness.state().viewport.frames_rendered;
    harness.get_by_label("Erase").scroll_to_me();
    harness.run();
    harness.get_by_label("Erase").click();
    harness.run();
    assert!(harness.state().prefs.brush.erase);
    paint_stroke(&mut harness);
    {
        let app = harness.state();
        let map = app.doc.maps[lights_before].pixels.as_ref().expect("painting created a map");
        let (w, h) = (map.width() as i64, map.height() as i64);
        assert!(map.texel(w / 2, h / 2)[0] < 0.9, "the stroke darkened the centre: {:?}", map.texel(w / 2, h / 2));
        assert_eq!(map.texel(w / 2, 2), [1.0; 3], "away from the stroke the map is untouched");
        assert!(app.doc.maps[lights_before].unsaved);
        assert!(app.viewport.frames_rendered > frames, "the viewport updated live");
        assert!(app.doc.is_dirty());
    }

    // One undo step per edit: the stroke, σ and the new light.
    assert_eq!(harness.state().doc.history_len().0, 3);

    // Save as: the scene, its painted map, and copies of the embedded assets it uses.
    dialogs.answer(Some(&scene_path));
    menu(&mut harness, "File", "Save as…");
    assert!(dialogs.asked().iter().any(|r| r.kind == FileKind::SaveScene));
    assert!(scene_path.exists(), "saved: {:?}", harness.state().messages.last());
    assert!(!harness.state().doc.is_dirty());
    let saved = harness.state().doc.scene.clone();
    let MapRef::Image { path: map_path } = &saved.lights[lights_before].map else {
        panic!("the painted map is an image: {:?}", saved.lights[lights_before].map)
    };
    assert!(dir.path().join(map_path).exists(), "{map_path} written beside the scene");
    let painted = harness.state().doc.maps[lights_before].pixels.clone().unwrap();

    // Reload from disk with the scene crate: the same scene, the same map.
    let (loaded, _) = shafts_scene::load(&scene_path).expect("the saved scene loads");
    assert_eq!(loaded.scene, saved);
    assert_eq!(loaded.lights[lights_before].map.as_ref(), Some(&*painted));

    // And through the editor's own Open: the same document.
    let dialogs2 = ScriptedDialogs::new();
    dialogs2.answer(Some(&scene_path));
    let rs2 = common::render_state();
    let fresh = common::app(None, &dialogs2, Some(rs2.clone()));
    let mut other = common::harness(fresh, rs2, SIZE);
    other.run();
    menu(&mut other, "File", "Open scene…");
    let reopened = other.state();
    assert_eq!(reopened.doc.path.as_deref(), Some(scene_path.as_path()));
    assert_eq!(reopened.doc.scene, saved);
    assert_eq!(reopened.doc.maps[lights_before].pixels.as_deref(), Some(&*painted));
    assert!(!reopened.doc.is_dirty());
    assert_eq!(reopened.prefs.recent_files.first().map(|p| p.file_name()), Some(scene_path.file_name()));
}

#[test]
fn undo_and_redo_through_the_keyboard() {
    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &dialogs, Some(rs.clone())), rs, [900.0, 700.0]);
    harness.run();
    let before = harness.state().doc.scene.clone();
    harness.get_by_role_and_label(Role::SpinButton, "σ extinction").set_value_accesskit(0.5);
    harness.run();
    click(&mut harness, "+ Point");
    assert_ne!(harness.state().doc.scene, before);
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().doc.scene.lights.len(), before.lights.len());
    assert_eq!(harness.state().doc.scene.medium.extinction, 0.5);
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().doc.scene, before);
    assert!(!harness.state().doc.is_dirty());
    harness.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().doc.scene.medium.extinction, 0.5);
}

fn write_scene(path: &Path, sigma: f32) {
    let scene = shafts_scene::Scene {
        medium: shafts_scene::MediumSettings { extinction: sigma, scattering: sigma, ..Default::default() },
        lights: vec![shafts_scene::LightSettings { name: "only".into(), ..Default::default() }],
        // The knobs as they are, so that the quality panel's manual figures show.
        render: shafts_scene::RenderSettings { quality: shafts_scene::Quality::Manual, ..Default::default() },
        ..Default::default()
    };
    shafts_scene::save(&scene, path).unwrap();
}

#[test]
fn unsaved_changes_are_guarded_and_bad_files_leave_the_scene_alone() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.ron");
    write_scene(&good, 0.2);
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "(version: 1, medium: (extinction: -1.0))").unwrap();

    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(Some(good.clone()), &dialogs, Some(rs.clone())), rs, [900.0, 700.0]);
    harness.run();
    assert_eq!(harness.state().doc.scene.medium.extinction, 0.2);

    // An edit, then Open: the guard asks; Cancel keeps everything.
    harness.get_by_role_and_label(Role::SpinButton, "σ extinction").set_value_accesskit(0.9);
    harness.run();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::O);
    harness.run();
    harness.get_by_label("Unsaved changes");
    click(&mut harness, "Cancel");
    assert!(dialogs.asked().is_empty(), "no file dialog after Cancel");
    assert_eq!(harness.state().doc.scene.medium.extinction, 0.9);

    // Discard, then pick a bad file: its error is shown, naming the file, line and field; the scene is untouched.
    dialogs.answer(Some(&bad));
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::O);
    harness.run();
    click(&mut harness, "Discard");
    let (title, message) = harness.state().error_dialog().expect("an error dialog");
    assert_eq!(title, "Could not open the scene");
    assert!(message.contains("bad.ron:1:") && message.contains("medium.extinction"), "{message}");
    assert_eq!(harness.state().doc.scene.medium.extinction, 0.9, "the current scene is untouched");
    assert_eq!(harness.state().doc.path.as_deref(), Some(good.as_path()));
    click(&mut harness, "OK");
    assert!(harness.state().error_dialog().is_none());

    // A save that fails (an invalid value) never touches the file on disk.
    let on_disk = std::fs::read(&good).unwrap();
    harness.state_mut().doc.scene.lights[0].kind =
        shafts_scene::LightKind::Spot { inner_angle_degrees: 50.0, outer_angle_degrees: 10.0 };
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    harness.run();
    let (title, message) = harness.state().error_dialog().expect("the failed save is reported");
    assert_eq!(title, "Could not save");
    assert!(message.contains("inner"), "{message}");
    assert_eq!(std::fs::read(&good).unwrap(), on_disk, "the old file is intact");
    // The scene cannot render either; it stays editable.
    assert!(!harness.state().assets.problems.is_empty());
}

#[test]
fn maps_import_presets_and_warn_of_aliasing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.ron");
    write_scene(&scene, 0.1);
    // A map file to import.
    let map = shafts_scene::maps::preset(&shafts_scene::MapPreset::SmoothRadial, 32);
    let png = dir.path().join("radial.png");
    shafts_scene::maps::write_map(&map, &png).unwrap();

    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(Some(scene.clone()), &dialogs, Some(rs.clone())), rs, SIZE);
    harness.run();

    // A checkerboard preset gets a figure: the I_s error predicted for the current settings, which prefilter it.
    harness.get_by_role_and_label(Role::ComboBox, "Map").click();
    harness.run();
    click(&mut harness, "Preset: Checkerboard (high frequency)");
    assert!(harness.state().doc.maps[0].will_alias());
    for _ in 0..3 {
        harness.run();
    }
    let predicted = harness.state().viewport.stats.as_ref().and_then(|s| s.predicted_error);
    let predicted = predicted.expect("a full-quality frame predicts the error with a high-frequency map");
    assert!(predicted.is_finite() && predicted >= 0.0, "{predicted}");
    harness.get_by_label_contains("predicted I_s error at these settings");
    harness.get_by_label_contains("aliasing: none, the map is looked up prefiltered");
    // The ray march prefilters it too (the spot's steps are fewer than the map's side); ξ per fragment does not.
    harness.state_mut().doc.scene.render.method = shafts_scene::Method::Raymarch;
    harness.run();
    harness.get_by_label_contains("looked up prefiltered");
    harness.state_mut().doc.scene.render.method = shafts_scene::Method::PlanesFragment;
    harness.run();
    harness.get_by_label_contains("sample the map at points and can alias");
    harness.state_mut().doc.scene.render.method = shafts_scene::Method::Planes;
    harness.run();

    // Importing a PNG replaces it and the warning goes.
    dialogs.answer(Some(&png));
    harness.get_by_label("Import…").scroll_to_me();
    harness.run();
    click(&mut harness, "Import…");
    assert_eq!(harness.state().doc.scene.lights[0].map, MapRef::Image { path: "radial.png".into() });
    assert!(!harness.state().doc.maps[0].will_alias());
    assert!(harness.query_by_label_contains("predicted I_s error at these settings").is_none());

    // Save the map as EXR beside the scene: the light now uses that file.
    dialogs.answer(Some(&dir.path().join("copy.exr")));
    click(&mut harness, "Save as EXR…");
    assert_eq!(harness.state().doc.scene.lights[0].map, MapRef::Image { path: "copy.exr".into() });
    let (saved, _) = shafts_scene::maps::read_map(&dir.path().join("copy.exr"), 4096).unwrap();
    assert_eq!(saved.width(), 32);
}

#[test]
fn closing_the_window_with_unsaved_changes_asks_first() {
    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &dialogs, Some(rs.clone())), rs, [900.0, 700.0]);
    harness.run();
    let close = |harness: &mut egui_kittest::Harness<'_, shafts_editor::EditorApp>| {
        harness
            .input_mut()
            .viewports
            .entry(egui::ViewportId::ROOT)
            .or_default()
            .events
            .push(egui::ViewportEvent::Close);
        harness.step();
        let commands = harness.output().viewport_output.get(&egui::ViewportId::ROOT).map(|o| o.commands.clone());
        harness.input_mut().viewports.entry(egui::ViewportId::ROOT).or_default().events.clear();
        harness.run();
        commands.unwrap_or_default()
    };

    // Clean: closing just closes.
    let commands = close(&mut harness);
    assert!(!commands.contains(&egui::ViewportCommand::CancelClose));
    assert!(harness.state().may_close());

    // Dirty: the close is cancelled and the question shown.
    click(&mut harness, "+ Point");
    let commands = close(&mut harness);
    assert!(commands.contains(&egui::ViewportCommand::CancelClose), "{commands:?}");
    harness.get_by_label("Unsaved changes");
    click(&mut harness, "Cancel");
    assert!(!harness.state().may_close());

    // Discard closes the window.
    close(&mut harness);
    harness.get_by_label("Discard").click();
    harness.step();
    let commands = harness.output().viewport_output.get(&egui::ViewportId::ROOT).map(|o| o.commands.clone());
    assert!(commands.unwrap_or_default().contains(&egui::ViewportCommand::Close));
    assert!(harness.state().may_close());
}

#[test]
fn opening_a_gltf_builds_a_new_scene_around_it() {
    let dir = tempfile::tempdir().unwrap();
    let gltf = dir.path().join("floor.gltf");
    let floor = shafts_scene::embedded::FILES.iter().find(|(p, _)| *p == "gltf/floor.gltf").unwrap().1;
    std::fs::write(&gltf, floor).unwrap();
    let bad = dir.path().join("broken.glb");
    std::fs::write(&bad, b"glTF not really").unwrap();

    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &dialogs, Some(rs.clone())), rs, [900.0, 700.0]);
    harness.run();
    let before = harness.state().doc.scene.clone();

    // A corrupt file: an error, and the scene is as it was.
    dialogs.answer(Some(&bad));
    menu(&mut harness, "File", "Open glTF…");
    let (_, message) = harness.state().error_dialog().expect("an error");
    assert!(message.contains("broken.glb"), "{message}");
    assert_eq!(harness.state().doc.scene, before);
    click(&mut harness, "OK");

    dialogs.answer(Some(&gltf));
    menu(&mut harness, "File", "Open glTF…");
    let app = harness.state();
    assert_eq!(app.doc.scene.geometry.len(), 1);
    assert_eq!(app.doc.scene.geometry[0].path, "floor.gltf");
    assert_eq!(app.doc.scene.lights.len(), 1, "a light over a file that has none");
    assert!(app.doc.path.is_none(), "not saved yet");
    assert!(app.assets.error.is_none(), "{:?}", app.assets.error);

    // Ctrl+S on a new scene asks where, suggesting the glTF's folder and name.
    let scene = dir.path().join("floor.ron");
    dialogs.answer(Some(&scene));
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    harness.run();
    let asked = dialogs.asked().last().cloned().unwrap();
    assert_eq!(asked.file_name.as_deref(), Some("floor.ron"));
    assert_eq!(asked.directory.as_deref(), Some(dir.path()));
    let (loaded, _) = shafts_scene::load(&scene).expect("it loads");
    assert!(loaded.triangle_count() > 0);
}

#[test]
fn auto_quality_shows_its_target_and_predicted_error() {
    let rs = common::render_state();
    let app = common::app(None, &ScriptedDialogs::new(), Some(rs.clone()));
    let mut harness = common::harness(app, rs, SIZE);
    harness.run();
    assert!(harness.query_by_role_and_label(Role::SpinButton, "Error target").is_none(), "Manual has no target");
    harness.get_by_role_and_label(Role::ComboBox, "Scattering resolution").scroll_to_me();
    harness.run();
    harness.get_by_role_and_label(Role::ComboBox, "Quality mode").click();
    harness.run();
    click(&mut harness, "Auto: error target");
    assert_eq!(harness.state().doc.scene.render.quality, shafts_scene::Quality::Auto { error: 0.01 });
    // The knobs Auto chooses are hidden; its target and, after a full-quality frame, the prediction are shown.
    for _ in 0..4 {
        harness.run();
    }
    assert!(harness.query_by_role_and_label(Role::SpinButton, "Error target").is_some());
    assert!(harness.query_by_role_and_label(Role::ComboBox, "Scattering resolution").is_none());
    let plan = harness.state().viewport.stats.as_ref().and_then(|s| s.quality_plan.clone());
    let plan = plan.expect("a frame rendered with Auto reports its plan");
    assert!(plan.starts_with("predicted ") && plan.contains("target 1.00%"), "{plan}");
    assert!(harness.query_by_label_contains("Auto quality: predicted").is_some());
}

#[test]
fn a_reduced_scattering_resolution_offers_edge_refinement() {
    let rs = common::render_state();
    let app = common::app(None, &ScriptedDialogs::new(), Some(rs.clone()));
    let mut harness = common::harness(app, rs, SIZE);
    harness.run();
    let refine = "Refine edges at full resolution";
    harness.get_by_role_and_label(Role::ComboBox, "Scattering resolution").scroll_to_me();
    harness.run();
    assert_eq!(harness.state().doc.scene.render.scatter_resolution, shafts_scene::ScatterResolution::Full);
    assert!(harness.query_by_label(refine).is_none(), "full resolution has nothing to refine");
    harness.get_by_role_and_label(Role::ComboBox, "Scattering resolution").click();
    harness.run();
    click(&mut harness, "Half (¼ of the pixels)");
    assert_eq!(harness.state().doc.scene.render.scatter_resolution, shafts_scene::ScatterResolution::Half);
    assert!(!harness.state().doc.scene.render.refine_edges);
    click(&mut harness, refine);
    assert!(harness.state().doc.scene.render.refine_edges, "the checkbox sets refine_edges");
    // The refined frame renders.
    for _ in 0..3 {
        harness.run();
    }
    assert!(harness.state().viewport.stats.is_some(), "a frame rendered");
}

#[test]
fn integrated_slab_planes_offer_a_piece_angle() {
    let rs = common::render_state();
    let app = common::app(None, &ScriptedDialogs::new(), Some(rs.clone()));
    let mut harness = common::harness(app, rs, SIZE);
    harness.run();
    let toggle = "Set the piece angle";
    assert!(harness.query_by_label(toggle).is_none(), "the default scene's ray march has no planes");
    harness.get_by_role_and_label(Role::ComboBox, "Method").click();
    harness.run();
    click(&mut harness, "Planes");
    assert_eq!(harness.state().doc.scene.render.method, shafts_scene::Method::Planes);
    assert_eq!(harness.state().doc.scene.render.slab_weights, shafts_scene::SlabWeights::Integrated);
    assert_eq!(harness.state().doc.scene.render.piece_angle_degrees, None);
    harness.get_by_label(toggle).scroll_to_me();
    harness.run();
    click(&mut harness, toggle);
    assert_eq!(harness.state().doc.scene.render.piece_angle_degrees, Some(4.5), "the checkbox sets a piece angle");
    assert!(harness.query_by_role_and_label(Role::SpinButton, "Piece angle").is_some());
    // The frame renders with it.
    for _ in 0..3 {
        harness.run();
    }
    assert!(harness.state().viewport.stats.is_some(), "a frame rendered");
    click(&mut harness, toggle);
    assert_eq!(harness.state().doc.scene.render.piece_angle_degrees, None);
}

/// The editor under `--frames` automation, on `scene`.
fn automated(
    scene: Option<std::path::PathBuf>,
    frames: u64,
) -> (egui_kittest::Harness<'static, shafts_editor::EditorApp>, Outcome) {
    let automation = shafts_editor::Automation::new(frames, None);
    let watch = automation.result.clone();
    let rs = common::render_state();
    let app = shafts_editor::EditorApp::new(shafts_editor::EditorOptions {
        scene,
        dialogs: Box::new(ScriptedDialogs::new()),
        render_state: Some(rs.clone()),
        prefs: shafts_editor::Prefs::default(),
        automation: Some(automation),
    });
    (common::harness(app, rs, SIZE), watch)
}

type Outcome = std::sync::Arc<std::sync::Mutex<Option<Result<String, String>>>>;

fn outcome(watch: &Outcome) -> Option<Result<String, String>> {
    watch.lock().unwrap().clone()
}

#[test]
fn automation_ends_within_its_frames_and_fails_on_any_error() {
    let dir = tempfile::tempdir().unwrap();
    // A failed load: the error dialog stays open, and the run still ends on its last frame, failing with the error.
    let misnamed = dir.path().join("room.ron");
    std::fs::write(&misnamed, shafts_scene::generate::floor().to_glb()).unwrap();
    let (mut harness, watch) = automated(Some(misnamed), 6);
    harness.run_steps(6);
    assert!(harness.state().error_dialog().is_some());
    let Some(Err(e)) = outcome(&watch) else { panic!("the run fails: {:?}", outcome(&watch)) };
    assert!(e.contains("room.ron:1:1: not a RON scene file: it looks like a binary glTF"), "{e}");

    // An unsaved-changes prompt left open: the run ends on time, and succeeds (nothing went wrong).
    let (mut harness, watch) = automated(None, 6);
    harness.run_steps(2);
    harness.state_mut().doc.edit(|d| d.scene.medium.extinction = 0.3);
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::N);
    harness.run_steps(1);
    harness.get_by_label("Unsaved changes");
    harness.run_steps(3);
    assert!(matches!(outcome(&watch), Some(Ok(_))), "{:?}", outcome(&watch));

    // A glTF file named on the command line opens as a new scene around it.
    let glb = dir.path().join("floor.glb");
    std::fs::write(&glb, shafts_scene::generate::floor().to_glb()).unwrap();
    let (mut harness, watch) = automated(Some(glb), 3);
    harness.run_steps(3);
    assert!(matches!(outcome(&watch), Some(Ok(_))), "{:?}", outcome(&watch));
    let doc = &harness.state().doc;
    assert_eq!(doc.scene.geometry[0].path, "floor.glb");
    assert_eq!(doc.scene.lights.len(), 1, "a spot over a file without lights");
    assert!(doc.path.is_none(), "not saved yet");
}
