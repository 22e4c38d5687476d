//! The viewport and the rest of the editor's plumbing, through the real UI: handles, navigation, view from the light,
//! dropped files, render to file, GPU errors, and the preferences eframe stores.

mod common;

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use shafts_editor::EditorApp;
use shafts_editor::camera::Projector;
use shafts_editor::dialogs::ScriptedDialogs;

fn viewport_harness(app: EditorApp, rs: egui_wgpu::RenderState) -> Harness<'static, EditorApp> {
    Harness::builder()
        .with_size([480.0, 360.0])
        .with_max_steps(12)
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, app: &mut EditorApp| app.viewport_ui(ui), app)
}

fn drag(harness: &mut Harness<'_, EditorApp>, from: egui::Pos2, to: egui::Pos2) {
    harness.hover_at(from);
    harness.run();
    harness.drag_at(from);
    harness.run();
    for t in [0.1, 0.5, 1.0] {
        harness.hover_at(from.lerp(to, t));
        harness.run();
    }
    harness.drop_at(to);
    harness.run();
}

#[test]
fn dragging_the_move_handle_moves_the_light_in_one_undo_step() {
    let rs = common::render_state();
    let mut harness = viewport_harness(common::app(None, &ScriptedDialogs::new(), Some(rs.clone())), rs);
    harness.run();
    // F over the viewport frames the selected light.
    let centre = harness.state().viewport.rect().center();
    harness.hover_at(centre);
    harness.key_press(egui::Key::F);
    harness.run();
    let app = harness.state();
    let start = app.doc.scene.lights[0].position;
    let projector = Projector::new(&app.viewport.camera, app.viewport.rect());
    let handle = projector.project(start).expect("the light is in view after framing");
    assert!(app.viewport.rect().contains(handle), "{handle:?} in {:?}", app.viewport.rect());
    let frames = app.viewport.frames_rendered;

    let target = handle + egui::vec2(60.0, 0.0);
    drag(&mut harness, handle, target);
    let app = harness.state();
    let moved = app.doc.scene.lights[0].position;
    // The handle follows the pointer in the plane facing the camera.
    let on_screen = Projector::new(&app.viewport.camera, app.viewport.rect()).project(moved).unwrap();
    assert!((on_screen - target).length() < 2.0, "{on_screen:?} vs {target:?}");
    assert!(moved.x > start.x + 0.05, "{start:?} -> {moved:?}");
    assert_eq!(app.doc.history_len(), (1, 0), "one undo step for the whole drag");
    assert!(app.viewport.frames_rendered > frames, "the viewport rendered the moved light");

    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().doc.scene.lights[0].position, start);
}

#[test]
fn dragging_a_fog_volume_handle_resizes_it_in_one_undo_step() {
    let rs = common::render_state();
    let mut app = common::app(None, &ScriptedDialogs::new(), Some(rs.clone()));
    app.doc.scene.medium.volumes.push(shafts_scene::FogVolumeSettings {
        center: glam::Vec3::new(0.0, 1.0, 0.0),
        size: glam::Vec3::new(2.0, 2.0, 2.0),
        ..Default::default()
    });
    let mut harness = viewport_harness(app, rs);
    harness.run();
    let app = harness.state();
    let projector = Projector::new(&app.viewport.camera, app.viewport.rect());
    // The +X face handle, dragged outwards along the box's X axis.
    let face = glam::Vec3::new(1.0, 1.0, 0.0);
    let handle = projector.project(face).expect("the volume is in view");
    let further = projector.project(glam::Vec3::new(1.6, 1.0, 0.0)).unwrap();
    let before = harness.state().doc.history_len();
    drag(&mut harness, handle, further);
    let app = harness.state();
    let size = app.doc.scene.medium.volumes[0].size;
    assert!((size.x - 3.2).abs() < 0.1, "the box grew to 2 × 1.6 m along X: {size}");
    assert_eq!((size.y, size.z), (2.0, 2.0), "only X changed");
    assert_eq!(app.doc.history_len(), (before.0 + 1, 0), "one undo step for the whole drag");
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().doc.scene.medium.volumes[0].size, glam::Vec3::splat(2.0));
}

#[test]
fn orbit_pan_and_zoom_move_the_view_not_the_scene() {
    let rs = common::render_state();
    let mut harness = viewport_harness(common::app(None, &ScriptedDialogs::new(), Some(rs.clone())), rs);
    harness.run();
    let scene = harness.state().doc.scene.clone();
    let rect = harness.state().viewport.rect();
    let view = harness.state().viewport.camera.clone();
    let frames = harness.state().viewport.frames_rendered;

    // Orbit: drag on empty space (a corner, away from the handles).
    let corner = rect.left_bottom() + egui::vec2(20.0, -20.0);
    drag(&mut harness, corner, corner + egui::vec2(80.0, -10.0));
    let orbited = harness.state().viewport.camera.clone();
    assert!((orbited.yaw - view.yaw).abs() > 0.1, "yaw {} -> {}", view.yaw, orbited.yaw);
    assert_eq!(orbited.target, view.target, "orbit keeps the pivot");

    // Pan: Shift+drag moves the pivot, not the direction.
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::SHIFT));
    drag(&mut harness, corner, corner + egui::vec2(40.0, 0.0));
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    harness.run();
    let panned = harness.state().viewport.camera.clone();
    assert_eq!(panned.yaw, orbited.yaw);
    assert!((panned.target - orbited.target).length() > 0.05, "{:?} -> {:?}", orbited.target, panned.target);
    let orbited = panned;

    // Zoom: the wheel moves the eye towards the pivot.
    harness.hover_at(rect.center());
    harness.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 120.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::NONE,
    });
    harness.run();
    harness.run();
    assert!(harness.state().viewport.camera.distance < orbited.distance);

    let app = harness.state();
    assert_eq!(app.doc.scene, scene, "navigation is not an edit");
    assert!(!app.doc.is_dirty());
    assert!(app.viewport.frames_rendered > frames, "each new view is rendered");
}

#[test]
fn view_from_the_light_and_set_the_scene_camera() {
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &ScriptedDialogs::new(), Some(rs.clone())), rs, [960.0, 720.0]);
    harness.run();
    harness.get_by_label("View from light").click();
    harness.run();
    let app = harness.state();
    let light = &app.doc.scene.lights[0];
    assert!((app.viewport.camera.eye() - light.position).length() < 1e-3);
    let axis = shafts_editor::plots::light_direction(light);
    assert!(app.viewport.camera.forward().dot(axis) > 0.999, "{:?} vs {axis:?}", app.viewport.camera.forward());

    // Copy the view into the scene's camera: an edit, undoable.
    harness.get_by_role_and_label(Role::Button, "View").click();
    harness.run();
    harness.get_by_label("Set scene camera from view").click();
    harness.run();
    let app = harness.state();
    assert!((app.doc.scene.camera.position - app.doc.scene.lights[0].position).length() < 1e-3);
    assert!(app.doc.is_dirty());
}

#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn dropped_gltf_joins_the_scene_and_renders_to_png_and_exr() {
    let dir = tempfile::tempdir().unwrap();
    let gltf = dir.path().join("floor.gltf");
    let floor = shafts_scene::embedded::FILES.iter().find(|(p, _)| *p == "gltf/floor.gltf").unwrap().1;
    std::fs::write(&gltf, floor).unwrap();

    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &dialogs, Some(rs.clone())), rs, [960.0, 720.0]);
    harness.run();
    let geometry = harness.state().doc.scene.geometry.len();
    harness.input_mut().dropped_files.push(std::sync::Arc::new(Dropped(gltf.clone())));
    harness.run();
    let app = harness.state();
    assert_eq!(app.doc.scene.geometry.len(), geometry + 1, "{:?}", app.messages.last());
    assert!(app.doc.scene.geometry[geometry].path.ends_with("floor.gltf"));
    assert!(app.assets.error.is_none(), "{:?}", app.assets.error);

    // A small render size, then Render to file: PNG (display) and EXR (linear).
    harness.get_by_role_and_label(Role::SpinButton, "Render size").set_value_accesskit(64.0);
    harness.get_by_role_and_label(Role::SpinButton, "Render height").set_value_accesskit(48.0);
    harness.run();
    for name in ["shot.png", "shot.exr"] {
        let path = dir.path().join(name);
        dialogs.answer(Some(&path));
        harness.get_by_role_and_label(Role::Button, "Render to file…").click();
        harness.run();
        assert!(path.exists(), "{name}: {:?}", harness.state().messages.last());
        let image = image::open(&path).unwrap();
        assert_eq!((image.width(), image.height()), (64, 48), "{name}");
        if name.ends_with(".exr") {
            let rgb = image.to_rgb32f();
            assert!(rgb.pixels().all(|p| p.0.iter().all(|v| v.is_finite() && *v >= 0.0)));
            assert!(rgb.pixels().any(|p| p.0[0] > 0.0), "the linear image is not black");
        } else {
            let rgba = image.to_rgba8();
            let spread = shafts_editor::save::luminance_spread(rgba.as_raw(), 64, None);
            assert!(spread > 1.0, "the PNG is not blank: {spread}");
        }
    }
}

#[test]
fn a_gpu_error_is_reported_and_the_scene_stays_editable_and_saveable() {
    let dir = tempfile::tempdir().unwrap();
    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &dialogs, Some(rs.clone())), rs.clone(), [960.0, 720.0]);
    harness.run();
    // A command the device rejects, outside any error scope: a buffer that is both mappable for reading and writing.
    let _bad = rs.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
        mapped_at_creation: false,
    });
    // An edit renders a frame, which collects the error.
    harness.get_by_role_and_label(Role::SpinButton, "σ extinction").set_value_accesskit(0.3);
    harness.run();
    let error = harness.state().viewport.error.clone().expect("the error is shown over the viewport");
    assert!(error.contains("invalid on purpose") || error.to_lowercase().contains("usage"), "{error}");
    harness.get_by_label_contains("GPU error");

    // Still editable and saveable.
    harness.get_by_role_and_label(Role::SpinButton, "σ extinction").set_value_accesskit(0.4);
    harness.run();
    let path = dir.path().join("after-error.ron");
    dialogs.answer(Some(&path));
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    harness.run();
    assert_eq!(shafts_scene::read(&path).unwrap().medium.extinction, 0.4);
}

#[derive(Default)]
struct Memory(std::collections::HashMap<String, String>);

impl eframe::Storage for Memory {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn recent_files_live_in_eframe_storage_not_in_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("recent.ron");
    shafts_scene::save(&shafts_scene::Scene::default(), &scene).unwrap();
    let mut app = common::app(Some(scene.clone()), &ScriptedDialogs::new(), None);
    assert_eq!(app.prefs.recent_files, vec![std::fs::canonicalize(&scene).unwrap()]);
    let mut storage = Memory::default();
    eframe::App::save(&mut app, &mut storage);
    let prefs: shafts_editor::Prefs =
        eframe::get_value(&storage, shafts_editor::app::PREFS_KEY).expect("the preferences are stored");
    assert_eq!(prefs, app.prefs);
    // The scene file holds no preferences.
    assert!(!std::fs::read_to_string(&scene).unwrap().contains("recent"));
}

#[test]
fn fly_mode_moves_the_eye_with_wasd() {
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &ScriptedDialogs::new(), Some(rs.clone())), rs, [960.0, 720.0]);
    harness.run();
    harness.get_by_role_and_label(Role::Button, "View").click();
    harness.run();
    harness.get_by_label("Fly mode (WASD)").click();
    harness.run();
    harness.key_press(egui::Key::Escape);
    harness.run();
    assert!(harness.state().viewport.fly_mode);
    let view = harness.state().viewport.camera.clone();
    harness.hover_at(harness.state().viewport.rect().center());
    harness.key_down(egui::Key::W);
    // Moving asks for frames while the key is held: step rather than run to completion.
    for _ in 0..4 {
        harness.step();
    }
    harness.key_up(egui::Key::W);
    harness.run();
    let moved = harness.state().viewport.camera.eye() - view.eye();
    assert!(moved.dot(view.forward()) > 0.1, "W flies forward: {moved:?}");
    assert!(moved.cross(view.forward()).length() < 1e-3, "and only forward: {moved:?}");
}

#[test]
fn a_lost_device_is_reported_and_the_scene_stays_editable_and_saveable() {
    let dir = tempfile::tempdir().unwrap();
    let dialogs = ScriptedDialogs::new();
    let rs = common::render_state();
    let mut harness = common::harness(common::app(None, &dialogs, Some(rs.clone())), rs.clone(), [960.0, 720.0]);
    harness.run();
    let frames = harness.state().viewport.frames_rendered;
    rs.device.destroy();
    harness.get_by_role_and_label(Role::SpinButton, "σ extinction").set_value_accesskit(0.3);
    harness.run();
    let app = harness.state();
    let error = app.viewport.error.clone().expect("the loss is shown over the viewport");
    assert!(error.contains("lost"), "{error}");
    assert_eq!(app.viewport.frames_rendered, frames, "nothing renders on a lost device");

    click_through_save(&mut harness, &dialogs, &dir.path().join("after-loss.ron"));
    assert_eq!(shafts_scene::read(&dir.path().join("after-loss.ron")).unwrap().medium.extinction, 0.3);
}

fn click_through_save(harness: &mut Harness<'_, EditorApp>, dialogs: &ScriptedDialogs, path: &std::path::Path) {
    dialogs.answer(Some(path));
    harness.get_by_role_and_label(Role::Button, "File").click();
    harness.run();
    harness.get_by_label_contains("Save as…").click();
    harness.run();
}
