//! The editor application: its state, the frame's panels, menus, shortcuts, message log and modals. [`EditorApp::ui`]
//! draws one frame into any [`egui::Ui`], so the same state runs in the eframe window and in `egui_kittest`'s
//! harness. The file commands are in [`crate::file_commands`], the automated run in [`crate::automation`].

use crate::assets::SceneAssets;
use crate::automation::Automation;
use crate::camera::ViewCamera;
use crate::dialogs::{self, Dialogs, FileKind};
use crate::document::Document;
use crate::file_commands::Pending;
use crate::maps::Brush;
use crate::viewport::{GpuViewport, Viewport};
use egui::{Key, KeyboardShortcut, Modifiers};
use glam::Vec3;
use shafts_scene::{Aim, LightKind, LightSettings};
use std::path::{Path, PathBuf};

/// The most recent files remembered.
pub const MAX_RECENT: usize = 10;

/// The key under which [`Prefs`] are stored in eframe's storage.
pub const PREFS_KEY: &str = "shafts-editor-prefs";

/// What the editor remembers between runs (eframe's storage, not the scene file).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Prefs {
    /// Recently opened or saved scenes, newest first.
    pub recent_files: Vec<PathBuf>,
    /// The map brush.
    pub brush: Brush,
    /// Whether the phase plot uses a log scale.
    pub phase_log_scale: bool,
    /// Whether "Render to file" renders the scene's camera rather than the view.
    pub render_scene_camera: bool,
}

impl Prefs {
    /// Puts `path` at the front of the recent files.
    pub fn add_recent(&mut self, path: &Path) {
        let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.recent_files.retain(|p| p != &path);
        self.recent_files.insert(0, path);
        self.recent_files.truncate(MAX_RECENT);
    }
}

/// How bad a message is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Something done.
    Info,
    /// Something that works, but not as well as it might.
    Warning,
    /// Something that failed.
    Error,
}

/// A line in the message log.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    /// How bad.
    pub level: Level,
    /// What.
    pub text: String,
}

/// The modal dialog open over the editor.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Modal {
    /// The unsaved-changes question before an action.
    Unsaved(Pending),
    /// A failure, with what failed and why.
    Error { title: String, message: String },
}

/// Everything the editor needs to start.
pub struct EditorOptions {
    /// A scene file to open; the embedded default scene when `None`.
    pub scene: Option<PathBuf>,
    /// File dialogs.
    pub dialogs: Box<dyn Dialogs>,
    /// The wgpu state of the window (eframe's) or of a test harness; no renderer without it.
    pub render_state: Option<egui_wgpu::RenderState>,
    /// Remembered preferences.
    pub prefs: Prefs,
    /// Scripted frames and screenshot.
    pub automation: Option<Automation>,
}

impl Default for EditorOptions {
    fn default() -> Self {
        Self {
            scene: None,
            dialogs: Box::new(dialogs::NativeDialogs),
            render_state: None,
            prefs: Prefs::default(),
            automation: None,
        }
    }
}

/// The paint canvas's state across frames.
#[derive(Default)]
pub(crate) struct Canvas {
    pub(crate) last_uv: Option<glam::Vec2>,
    pub(crate) texture: Option<egui::TextureHandle>,
    pub(crate) texture_key: Option<(usize, usize, u64)>,
    pub(crate) painting: bool,
}

/// The editor.
pub struct EditorApp {
    /// The document.
    pub doc: Document,
    /// The viewport.
    pub viewport: Viewport,
    /// The renderer's scene, kept up to date with the document.
    pub assets: SceneAssets,
    /// Preferences.
    pub prefs: Prefs,
    /// The message log, oldest first.
    pub messages: Vec<Message>,
    pub(crate) canvas: Canvas,
    pub(crate) dialogs: Box<dyn Dialogs>,
    pub(crate) modal: Option<Modal>,
    pub(crate) automation: Option<Automation>,
    pub(crate) allow_close: bool,
    show_messages: bool,
    adapter: Option<String>,
    title: Option<String>,
}

impl EditorApp {
    /// Starts the editor: opens `options.scene` (or the embedded default; a scene that fails to load leaves the
    /// default open and says why) and creates the renderer on the device.
    pub fn new(options: EditorOptions) -> Self {
        let EditorOptions { scene, dialogs, render_state, prefs, automation } = options;
        let mut errors = Vec::new();
        let adapter = render_state.as_ref().map(|rs| {
            let info = rs.adapter.get_info();
            format!("{} ({:?})", info.name, info.backend)
        });
        let gpu = render_state.and_then(|rs| match crate::renderer::create(&rs) {
            Ok(renderer) => Some(GpuViewport::new(rs, renderer)),
            Err(e) => {
                errors.push(format!("no renderer: {e}"));
                None
            }
        });
        let doc = crate::default_scene::document();
        let camera = ViewCamera::from_scene_camera(&doc.scene.camera);
        let mut app = Self {
            doc,
            viewport: Viewport::new(camera, gpu),
            assets: SceneAssets::default(),
            prefs,
            messages: Vec::new(),
            canvas: Canvas::default(),
            dialogs,
            modal: None,
            automation,
            allow_close: false,
            show_messages: false,
            adapter,
            title: None,
        };
        for e in errors {
            app.message(Level::Error, e);
        }
        if let Some(path) = scene {
            app.open_scene(&path);
        }
        app
    }

    /// Adds a line to the message log.
    pub fn message(&mut self, level: Level, text: impl Into<String>) {
        let text = text.into();
        if level == Level::Error {
            eprintln!("shafts-editor: {text}");
            if let Some(auto) = self.automation.as_mut() {
                auto.errors.push(text.clone());
            }
        }
        self.messages.push(Message { level, text });
        if self.messages.len() > 500 {
            self.messages.remove(0);
        }
    }

    /// Logs an error and shows it in the error dialog.
    pub(crate) fn error(&mut self, title: &str, message: impl Into<String>) {
        let message = message.into();
        self.message(Level::Error, format!("{title}: {message}"));
        self.modal = Some(Modal::Error { title: title.to_owned(), message });
    }

    /// The error dialog's text, if one is open: for tests.
    pub fn error_dialog(&self) -> Option<(&str, &str)> {
        match &self.modal {
            Some(Modal::Error { title, message }) => Some((title, message)),
            _ => None,
        }
    }

    // ---- Frame --------------------------------------------------------------------------------------------

    /// Draws one frame of the editor into `ui` (the whole window).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.doc.begin_frame();
        self.handle_input(&ctx);
        self.scripted_drag_step();

        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("scene").resizable(true).default_size(270.0).min_size(200.0).show(ui, |ui| {
            egui::ScrollArea::vertical().id_salt("scene-scroll").show(ui, |ui| crate::panels::scene_panel(self, ui));
        });
        egui::Panel::right("settings").resizable(true).default_size(300.0).min_size(220.0).show(ui, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("settings-scroll")
                .show(ui, |ui| crate::panels::settings_panel(self, ui));
        });
        let mut frame_selection = false;
        egui::CentralPanel::no_frame().show(ui, |ui| {
            frame_selection = self.viewport.ui(ui, &mut self.doc).frame_selection;
        });
        if frame_selection {
            self.frame_selection();
        }
        self.modals(&ctx);
        if self.show_messages {
            self.messages_window(&ctx);
        }

        self.end_frame(&ctx);
        // Sending a command asks for a repaint: only send the title when it changes.
        let title = format!("{} — shafts editor", self.doc.title());
        if self.title.as_deref() != Some(&title) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = Some(title);
        }
    }

    /// Draws only the viewport into `ui` (no panels, but the editor's shortcuts): for snapshots of what the
    /// viewport shows.
    pub fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.doc.begin_frame();
        self.handle_input(&ctx);
        self.scripted_drag_step();
        let mut frame_selection = false;
        egui::CentralPanel::no_frame().show(ui, |ui| {
            frame_selection = self.viewport.ui(ui, &mut self.doc).frame_selection;
        });
        if frame_selection {
            self.frame_selection();
        }
        self.end_frame(&ctx);
    }

    /// Closes the frame: records the undo step, renders if something changed, runs the automation.
    fn end_frame(&mut self, ctx: &egui::Context) {
        // A drag, or typing into a field: the changes gather into one undo step until it ends, and the viewport
        // renders its preview meanwhile.
        let scripted = self.scripted_drag_frame();
        let interacting = ctx.input(|i| i.pointer.any_down()) || ctx.egui_wants_keyboard_input() || scripted;
        self.doc.end_frame(interacting);
        if !ctx.input(|i| i.pointer.any_down()) && self.canvas.painting {
            self.canvas.painting = false;
            if let Some(i) = self.doc.selected
                && let Some(m) = self.doc.maps.get_mut(i)
            {
                m.measure();
            }
        }
        // Under --frames every counted frame is rendered, to exercise the renderer (a scripted drag renders only
        // what a real one would); otherwise only changes render.
        if self.automation.as_ref().is_some_and(|a| a.drag.is_none()) {
            self.viewport.invalidate();
        }
        let (generation, source) = (self.doc.generation, self.doc.source.get());
        let (doc, assets) = (&self.doc, &mut self.assets);
        let rendered = self.viewport.frames_rendered;
        self.viewport.render_if_needed(generation, interacting, || assets.update(doc, source));
        self.time_scripted_drag(scripted, self.viewport.frames_rendered > rendered);
        self.automate(ctx);
    }

    fn handle_input(&mut self, ctx: &egui::Context) {
        self.ask_before_closing(ctx);
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        for path in dropped {
            self.open_dropped(path);
        }
        if self.modal.is_some() {
            return;
        }
        let shortcut = |m, k| ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(m, k)));
        let shift_command = Modifiers::COMMAND | Modifiers::SHIFT;
        if shortcut(shift_command, Key::S) {
            self.save_as();
        } else if shortcut(Modifiers::COMMAND, Key::S) {
            self.save();
        }
        if shortcut(Modifiers::COMMAND, Key::O) {
            self.request(Pending::OpenScene(None));
        }
        if shortcut(Modifiers::COMMAND, Key::N) {
            self.request(Pending::New);
        }
        if !ctx.egui_wants_keyboard_input() {
            if shortcut(shift_command, Key::Z) || shortcut(Modifiers::COMMAND, Key::Y) {
                self.doc.redo();
            } else if shortcut(Modifiers::COMMAND, Key::Z) {
                self.doc.undo();
            }
            if shortcut(Modifiers::COMMAND, Key::D)
                && let Some(i) = self.doc.selected
            {
                self.doc.duplicate_light(i);
            }
            if (shortcut(Modifiers::NONE, Key::Delete) || shortcut(Modifiers::NONE, Key::Backspace))
                && let Some(i) = self.doc.selected
            {
                self.doc.remove_light(i);
            }
        }
    }

    /// Frames the selected light's volume, or everything when nothing is selected (the F key).
    pub fn frame_selection(&mut self) {
        let (centre, radius) = match self.doc.selected.and_then(|i| self.doc.scene.lights.get(i)) {
            Some(light) => crate::plots::light_bounds(light),
            None => {
                let mut points: Vec<Vec3> = self.doc.scene.lights.iter().map(|l| l.position).collect();
                if let Some((lo, hi)) = self.assets.bounds() {
                    points.extend([lo, hi]);
                }
                if points.is_empty() {
                    return;
                }
                let lo = points.iter().copied().fold(Vec3::splat(f32::INFINITY), Vec3::min);
                let hi = points.iter().copied().fold(Vec3::splat(f32::NEG_INFINITY), Vec3::max);
                ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(0.5))
            }
        };
        self.viewport.camera.frame(centre, radius);
    }

    /// Puts the view at the selected light, looking along its axis with its cone filling the view.
    pub fn view_from_light(&mut self) {
        let Some(light) = self.doc.selected.and_then(|i| self.doc.scene.lights.get(i)) else { return };
        let forward = crate::plots::light_direction(light);
        let fov = match light.kind {
            LightKind::Spot { outer_angle_degrees, .. } => (outer_angle_degrees * 2.0 * 1.1).clamp(5.0, 150.0),
            LightKind::Point | LightKind::Directional { .. } => 90.0,
        };
        let distance = crate::plots::cone_length(light);
        let eye = light.position;
        self.viewport.camera.fov_y_degrees = fov;
        self.viewport.camera.look_from(eye, forward, distance);
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.add(egui::Button::new("New").shortcut_text("Ctrl+N")).clicked() {
                    self.request(Pending::New);
                }
                if ui.add(egui::Button::new("Open scene…").shortcut_text("Ctrl+O")).clicked() {
                    self.request(Pending::OpenScene(None));
                }
                if ui.button("Open glTF…").on_hover_text("A new scene around a .gltf or .glb file").clicked() {
                    self.request(Pending::OpenGltf(None));
                }
                if ui
                    .button("Add glTF to scene…")
                    .on_hover_text("Add a .gltf or .glb file's meshes to this scene")
                    .clicked()
                    && let Some(path) = self.pick_file(FileKind::OpenGltf)
                {
                    self.import_gltf(&path);
                }
                ui.menu_button("Open sample", |ui| {
                    for name in shafts_scene::embedded::scene_names() {
                        if ui.button(name).clicked() {
                            self.request(Pending::Sample(name.to_owned()));
                        }
                    }
                });
                ui.menu_button("Open recent", |ui| {
                    if self.prefs.recent_files.is_empty() {
                        ui.label("No recent files");
                    }
                    for path in self.prefs.recent_files.clone() {
                        if ui.button(path.display().to_string()).clicked() {
                            self.request(Pending::OpenScene(Some(path)));
                        }
                    }
                    if !self.prefs.recent_files.is_empty() && ui.button("Clear recent files").clicked() {
                        self.prefs.recent_files.clear();
                    }
                });
                ui.separator();
                if ui.add(egui::Button::new("Save").shortcut_text("Ctrl+S")).clicked() {
                    self.save();
                }
                if ui.add(egui::Button::new("Save as…").shortcut_text("Ctrl+Shift+S")).clicked() {
                    self.save_as();
                }
                ui.separator();
                if ui.button("Render to file…").on_hover_text("PNG (tone-mapped) or EXR (linear)").clicked() {
                    self.render_to_file();
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui.add_enabled(self.doc.can_undo(), egui::Button::new("Undo").shortcut_text("Ctrl+Z")).clicked() {
                    self.doc.undo();
                }
                if ui
                    .add_enabled(self.doc.can_redo(), egui::Button::new("Redo").shortcut_text("Ctrl+Shift+Z"))
                    .clicked()
                {
                    self.doc.redo();
                }
                ui.separator();
                if ui.button("Add spot light").clicked() {
                    self.add_light(false);
                }
                if ui.button("Add point light").clicked() {
                    self.add_light(true);
                }
                let selected = self.doc.selected;
                if ui
                    .add_enabled(selected.is_some(), egui::Button::new("Duplicate light").shortcut_text("Ctrl+D"))
                    .clicked()
                    && let Some(i) = selected
                {
                    self.doc.duplicate_light(i);
                }
                if ui.add_enabled(selected.is_some(), egui::Button::new("Delete light").shortcut_text("Del")).clicked()
                    && let Some(i) = selected
                {
                    self.doc.remove_light(i);
                }
            });
            ui.menu_button("View", |ui| {
                if ui.add(egui::Button::new("Frame selection").shortcut_text("F")).clicked() {
                    self.frame_selection();
                }
                if ui.add_enabled(self.doc.selected.is_some(), egui::Button::new("View from light")).clicked() {
                    self.view_from_light();
                }
                ui.checkbox(&mut self.viewport.fly_mode, "Fly mode (WASD)");
                ui.separator();
                if ui.button("Reset view to scene camera").clicked() {
                    self.viewport.camera = ViewCamera::from_scene_camera(&self.doc.scene.camera);
                }
                if ui.button("Set scene camera from view").clicked() {
                    let camera = self.viewport.camera.to_scene_camera();
                    self.doc.edit(|doc| doc.scene.camera = camera);
                }
                ui.separator();
                ui.checkbox(&mut self.show_messages, "Messages");
            });
        });
    }

    /// Adds a light in front of the view, aimed at the view's pivot, and selects it.
    pub fn add_light(&mut self, point: bool) {
        let target = self.viewport.camera.target;
        let position = target + Vec3::new(0.0, 2.5, 0.0) + self.viewport.camera.right() * 0.8;
        let n = self.doc.scene.lights.len() + 1;
        let light = LightSettings {
            name: crate::document::unique_name(
                &self.doc.scene.lights,
                &format!("{} {n}", if point { "Point" } else { "Spot" }),
            ),
            kind: if point { LightKind::Point } else { LightKind::default() },
            position,
            aim: Aim::LookAt(target),
            ..LightSettings::default()
        };
        self.doc.add_light(light);
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            crate::panels::stats_line(self, ui);
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui.small_button("Messages").on_hover_text("Show the message log").clicked() {
                    self.show_messages = !self.show_messages;
                }
                if let Some(last) = self.messages.last() {
                    let color = match last.level {
                        Level::Info => ui.visuals().weak_text_color(),
                        Level::Warning => ui.visuals().warn_fg_color,
                        Level::Error => ui.visuals().error_fg_color,
                    };
                    ui.add(egui::Label::new(egui::RichText::new(&last.text).color(color)).truncate());
                }
            });
        });
    }

    fn messages_window(&mut self, ctx: &egui::Context) {
        let mut open = true;
        egui::Window::new("Messages").open(&mut open).default_size([520.0, 240.0]).show(ctx, |ui| {
            if let Some(adapter) = &self.adapter {
                ui.label(format!("GPU: {adapter}"));
            }
            egui::ScrollArea::vertical().stick_to_bottom(true).show(ui, |ui| {
                for m in &self.messages {
                    let color = match m.level {
                        Level::Info => ui.visuals().text_color(),
                        Level::Warning => ui.visuals().warn_fg_color,
                        Level::Error => ui.visuals().error_fg_color,
                    };
                    ui.label(egui::RichText::new(&m.text).color(color));
                }
            });
        });
        self.show_messages &= open;
    }

    fn modals(&mut self, ctx: &egui::Context) {
        let Some(modal) = self.modal.clone() else { return };
        match modal {
            Modal::Unsaved(action) => self.unsaved_changes_modal(ctx, action),
            Modal::Error { title, message } => {
                let mut close = false;
                egui::Modal::new(egui::Id::unique("error")).show(ctx, |ui| {
                    ui.set_max_width(520.0);
                    ui.heading(&title);
                    ui.label(egui::RichText::new(&message).color(ui.visuals().error_fg_color));
                    ui.label("Nothing was changed.");
                    if ui.button("OK").clicked() {
                        close = true;
                    }
                });
                if close {
                    self.modal = None;
                }
            }
        }
    }
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        EditorApp::ui(self, ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, PREFS_KEY, &self.prefs);
    }
}
