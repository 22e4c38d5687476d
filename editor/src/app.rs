//! The editor application: panels, menus, shortcuts, files, modals. [`EditorApp::ui`] draws one frame into any
//! [`egui::Ui`], so the same state runs in the eframe window and in `egui_kittest`'s harness.

use crate::assets::SceneAssets;
use crate::camera::ViewCamera;
use crate::dialogs::{self, Dialogs, FileKind, FileRequest};
use crate::document::{Document, Source};
use crate::maps::Brush;
use crate::viewport::{GpuViewport, Viewport};
use egui::{Key, KeyboardShortcut, Modifiers};
use glam::Vec3;
use shafts_scene::{Aim, GeometryRef, LightKind, LightSettings, MapRef, Scene};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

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

/// An action that waits for the unsaved-changes question.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    /// Close the window.
    Quit,
    /// Start a new scene (the embedded default).
    New,
    /// Open one of the embedded sample scenes, by name.
    Sample(String),
    /// Open a scene: this one, or ask for one.
    OpenScene(Option<PathBuf>),
    /// Build a new scene around a glTF file: this one, or ask for one.
    OpenGltf(Option<PathBuf>),
}

#[derive(Clone, Debug, PartialEq)]
enum Modal {
    Unsaved(Pending),
    Error { title: String, message: String },
}

/// Runs a fixed number of frames, takes a screenshot of the window and closes it (the `--frames` and `--screenshot`
/// flags).
#[derive(Clone, Debug)]
pub struct Automation {
    /// Frames to run before the screenshot.
    pub frames: u64,
    /// Where to write the screenshot (PNG); without one the window closes after the frames.
    pub screenshot: Option<PathBuf>,
    /// The outcome, for the binary's exit status.
    pub result: Arc<Mutex<Option<Result<String, String>>>>,
    /// A scripted drag of the first light, when asked for ([`Automation::with_drag`]).
    pub drag: Option<ScriptedDrag>,
    /// Every error reported during the run (a failed load, a failed save, no renderer): any makes the run fail.
    pub errors: Vec<String>,
    frame: u64,
    requested: bool,
    image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
}

impl Automation {
    /// Frames after the request within which the screenshot must arrive.
    pub const SCREENSHOT_GRACE_FRAMES: u64 = 60;

    /// Runs `frames` frames, then writes `screenshot`.
    pub fn new(frames: u64, screenshot: Option<PathBuf>) -> Self {
        Self {
            frames: frames.max(1),
            screenshot,
            result: Arc::default(),
            drag: None,
            errors: Vec::new(),
            frame: 0,
            requested: false,
            image: Arc::default(),
        }
    }

    /// Also drags the first light for `frames` frames, as a handle drag would (the preview quality, one undo
    /// step), then releases it; the run lasts long enough for the release to be rendered at full quality, and
    /// prints every drag frame's time and the refinement's ([`ScriptedDrag::summary`]).
    pub fn with_drag(mut self, frames: u64) -> Self {
        let drag = ScriptedDrag::new(frames);
        self.frames = self.frames.max(drag.end() + 3);
        self.drag = Some(drag);
        self
    }

    /// The run's failure, when any error was reported.
    fn failure(&self) -> Option<String> {
        match self.errors.as_slice() {
            [] => None,
            [one] => Some(one.clone()),
            [first, ..] => Some(format!("{first} (and {} more errors)", self.errors.len() - 1)),
        }
    }
}

/// A drag of the first light along +X, scripted for `--frames` runs, and the times it measured.
#[derive(Clone, Debug, Default)]
pub struct ScriptedDrag {
    /// Frames the drag lasts.
    pub frames: u64,
    /// Wall time from one drag frame to the next (the whole editor frame: UI, render, present), ms.
    pub frame_ms: Vec<f64>,
    /// The render calls' own wall times during the drag, ms.
    pub render_ms: Vec<f64>,
    /// Wall time from the release to the end of the first full-quality render, ms.
    pub refine_ms: Option<f64>,
    /// The viewport's size in pixels during the drag.
    pub viewport: [u32; 2],
    last_frame: Option<std::time::Instant>,
    released: Option<std::time::Instant>,
}

impl ScriptedDrag {
    /// Frames of warm-up before the drag starts (the first renders build pipelines and shadow maps).
    pub const WARMUP: u64 = 5;
    /// Metres the light moves per frame.
    pub const STEP: f32 = 0.01;

    fn new(frames: u64) -> Self {
        Self { frames: frames.max(1), ..Self::default() }
    }

    fn end(&self) -> u64 {
        Self::WARMUP + self.frames
    }

    /// Whether frame `frame` (counted from 1) is part of the drag.
    fn dragging(&self, frame: u64) -> bool {
        frame > Self::WARMUP && frame <= self.end()
    }

    /// The lines a `--frames` run prints: each drag frame, the median and its rate, and the refinement.
    pub fn summary(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        for (i, (frame, render)) in self.frame_ms.iter().zip(&self.render_ms).enumerate() {
            let _ = writeln!(out, "drag frame {}: {frame:.1} ms (render {render:.1} ms, preview)", i + 1);
        }
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        if let (Some(frame), Some(render)) = (median(&self.frame_ms), median(&self.render_ms)) {
            let [w, h] = self.viewport;
            let _ = writeln!(
                out,
                "drag: {} frames of a {w}×{h} viewport, median {frame:.1} ms per frame ({:.1} fps), render {render:.1} \
                 ms",
                self.frame_ms.len(),
                1e3 / frame
            );
        }
        match self.refine_ms {
            Some(ms) => {
                let _ = writeln!(out, "refined to full quality {ms:.1} ms after the release");
            }
            None => out.push_str("the release was not rendered at full quality\n"),
        }
        out
    }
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
    dialogs: Box<dyn Dialogs>,
    modal: Option<Modal>,
    automation: Option<Automation>,
    allow_close: bool,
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

    fn error(&mut self, title: &str, message: impl Into<String>) {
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

    // ---- Files ----------------------------------------------------------------------------------------------

    /// Replaces the document with the scene at `path`, with everything it refers to (a `.gltf` or `.glb` path opens
    /// as [`Self::open_gltf`] does); on failure the current document stays as it was and the error is shown.
    /// Returns whether it opened.
    pub fn open_scene(&mut self, path: &Path) -> bool {
        if shafts_scene::is_gltf_path(path) {
            return self.open_gltf(path);
        }
        match shafts_scene::load(path) {
            Ok((loaded, warnings)) => {
                let doc = Document::new(loaded.scene.clone(), Vec::new(), Some(path.to_path_buf()));
                self.replace_document(doc);
                self.assets = SceneAssets::default();
                for w in warnings {
                    self.message(Level::Warning, w.to_string());
                }
                self.prefs.add_recent(path);
                self.message(Level::Info, format!("opened {}", path.display()));
                true
            }
            Err(e) => {
                self.error("Could not open the scene", e.to_string());
                false
            }
        }
    }

    /// Replaces the document with a new scene around the glTF file at `path` ([`Scene::from_gltf`]: its meshes,
    /// its lights or one spot light over it, its camera or one that frames it). The scene has no file until it is
    /// saved; on failure the current document stays as it was and the error is shown.
    pub fn open_gltf(&mut self, path: &Path) -> bool {
        match shafts_scene::gltf::read(path) {
            Ok((imported, mut warnings)) => {
                let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                let (scene, added) = Scene::from_gltf(path, &name, &imported);
                warnings.extend(added);
                let mut doc = Document::new(scene, Vec::new(), None);
                let stem = path.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
                doc.unsaved_base = path.with_file_name(format!("{stem}.ron"));
                doc.sync_maps();
                self.replace_document(doc);
                self.assets = SceneAssets::default();
                for w in warnings {
                    self.message(Level::Warning, w.to_string());
                }
                self.message(Level::Info, format!("opened {}: save to create its scene file", path.display()));
                true
            }
            Err(e) => {
                self.error("Could not open the glTF file", e.to_string());
                false
            }
        }
    }

    /// Adds the glTF file at `path` to the current scene's geometry (one undo step), after checking that it loads.
    pub fn import_gltf(&mut self, path: &Path) -> bool {
        match shafts_scene::gltf::read(path) {
            Ok((_, warnings)) => {
                let relative = self.doc.reference_to(path);
                self.doc.edit(|doc| {
                    doc.scene.geometry.push(GeometryRef { path: relative, ..GeometryRef::default() });
                });
                for w in warnings {
                    self.message(Level::Warning, w.to_string());
                }
                self.message(Level::Info, format!("added {}", path.display()));
                true
            }
            Err(e) => {
                self.error("Could not import the glTF file", e.to_string());
                false
            }
        }
    }

    fn replace_document(&mut self, doc: Document) {
        self.viewport.camera = ViewCamera::from_scene_camera(&doc.scene.camera);
        self.doc = doc;
        self.canvas = Canvas::default();
        self.viewport.invalidate();
    }

    /// Starts a new document on the embedded default scene.
    pub fn new_document(&mut self) {
        self.replace_document(crate::default_scene::document());
        self.assets = SceneAssets::default();
    }

    /// Saves to the document's file, or asks for one. Returns whether it saved.
    pub fn save(&mut self) -> bool {
        match self.doc.path.clone() {
            Some(path) => self.save_to(&path),
            None => self.save_as(),
        }
    }

    /// Asks for a file and saves to it.
    pub fn save_as(&mut self) -> bool {
        let request = FileRequest {
            kind: FileKind::SaveScene,
            directory: Some(self.doc.base_dir()),
            file_name: self.doc.asset_path().file_name().map(|n| n.to_string_lossy().into_owned()),
        };
        match self.dialogs.pick(&request) {
            Some(path) => self.save_to(&dialogs::with_extension(path, &["ron"], "ron")),
            None => false,
        }
    }

    /// Saves the scene to `path`, writing its painted maps next to it first. The scene file is written atomically:
    /// a failed save leaves the previous file as it was. Returns whether it saved.
    pub fn save_to(&mut self, path: &Path) -> bool {
        match crate::save::save_document(&mut self.doc, path) {
            Ok(written) => {
                self.assets.reload();
                self.prefs.add_recent(path);
                let extra = if written.is_empty() { String::new() } else { format!(" and {} map(s)", written.len()) };
                self.message(Level::Info, format!("saved {}{extra}", path.display()));
                true
            }
            Err(e) => {
                self.error("Could not save", e);
                false
            }
        }
    }

    /// Asks for a file of `kind`, starting in the scene's folder.
    pub fn pick_file(&mut self, kind: FileKind) -> Option<PathBuf> {
        let request = FileRequest { kind, directory: Some(self.doc.base_dir()), file_name: None };
        self.dialogs.pick(&request)
    }

    /// Runs `action`, first asking about unsaved changes when it would lose them.
    pub fn request(&mut self, action: Pending) {
        if self.doc.is_dirty() && action_loses_changes(&action) {
            self.modal = Some(Modal::Unsaved(action));
        } else {
            self.perform(action);
        }
    }

    fn perform(&mut self, action: Pending) {
        match action {
            Pending::Quit => self.allow_close = true,
            Pending::New => self.new_document(),
            Pending::Sample(name) => match crate::default_scene::sample(&name) {
                Some(doc) => {
                    self.replace_document(doc);
                    self.assets = SceneAssets::default();
                }
                None => self.error("Could not open the sample", format!("no embedded scene `{name}`")),
            },
            Pending::OpenScene(path) => {
                if let Some(path) = path.or_else(|| self.pick_file(FileKind::OpenScene)) {
                    self.open_scene(&path);
                }
            }
            Pending::OpenGltf(path) => {
                if let Some(path) = path.or_else(|| self.pick_file(FileKind::OpenGltf)) {
                    self.open_gltf(&path);
                }
            }
        }
    }

    /// Opens files dropped on the window: a scene replaces the document, a glTF file joins the scene, an image or
    /// IES profile becomes the selected light's map.
    pub fn open_dropped(&mut self, path: PathBuf) {
        match dialogs::extension(&path).as_deref() {
            Some("ron") => self.request(Pending::OpenScene(Some(path))),
            Some("gltf" | "glb") => {
                self.import_gltf(&path);
            }
            Some("png" | "jpg" | "jpeg" | "exr" | "hdr" | "ies") => self.import_map(&path),
            _ => self.error(
                "Cannot open the dropped file",
                format!("{}: not a scene, glTF, image or IES file", path.display()),
            ),
        }
    }

    /// Makes the file at `path` (an image or an IES profile) the selected light's map, after checking it reads.
    pub fn import_map(&mut self, path: &Path) {
        let Some(index) = self.doc.selected else {
            self.error("No light selected", "select a light to give it a map");
            return;
        };
        let relative = self.doc.reference_to(path);
        let map = if dialogs::extension(path).as_deref() == Some("ies") {
            MapRef::Ies { path: relative, keep_candela: true, resolution: 256 }
        } else {
            MapRef::Image { path: relative }
        };
        let mut light = self.doc.scene.lights[index].clone();
        light.map = map.clone();
        // Check with the document's own resolver before changing anything.
        let state = crate::maps::resolve(&light, &self.doc.asset_path(), Source::FileSystem.get());
        if let Some(e) = state.error {
            self.error("Could not import the map", e);
            return;
        }
        self.doc.edit(|doc| {
            doc.scene.lights[index].map = map;
            doc.maps[index] = state;
        });
        self.message(Level::Info, format!("{} is now the map of light {}", path.display(), index + 1));
    }

    /// Saves the selected light's map as PNG or EXR (asking where, in the scene's folder) and makes the light use
    /// the file.
    pub fn save_map(&mut self, extension: &str) {
        let Some(index) = self.doc.selected else { return };
        let Some(pixels) = self.doc.maps.get(index).and_then(|m| m.pixels.clone()) else {
            self.error("Nothing to save", "the light has no map");
            return;
        };
        let name = self.doc.scene.lights[index].name.clone();
        let stem = if name.trim().is_empty() { format!("light-{}", index + 1) } else { name.replace(['/', '\\'], "-") };
        let request = FileRequest {
            kind: FileKind::SaveMap,
            directory: Some(self.doc.base_dir()),
            file_name: Some(format!("{stem}.{extension}")),
        };
        let Some(path) = self.dialogs.pick(&request) else { return };
        let path = dialogs::with_extension(path, &["png", "exr"], extension);
        if let Err(e) = shafts_scene::maps::write_map(&pixels, &path) {
            self.error("Could not save the map", e.to_string());
            return;
        }
        let relative = self.doc.reference_to(&path);
        let source = self.doc.source.get();
        let asset_path = self.doc.asset_path();
        self.doc.edit(|doc| {
            let map = MapRef::Image { path: relative };
            doc.scene.lights[index].map = map.clone();
            let mut light = doc.scene.lights[index].clone();
            light.map = map;
            // A PNG is 8-bit: read the file back so the editor shows what a reload will give.
            doc.maps[index] = crate::maps::resolve(&light, &asset_path, source);
        });
        self.message(Level::Info, format!("saved the map to {}", path.display()));
    }

    /// Renders the scene to a PNG (tone-mapped) or EXR (linear, scene-referred) file at the scene's image size.
    pub fn render_to_file(&mut self) {
        let Some(path) = self.pick_file(FileKind::SaveRender) else { return };
        let path = dialogs::with_extension(path, &["png", "exr"], "png");
        let linear = dialogs::extension(&path).as_deref() == Some("exr");
        let camera = if self.prefs.render_scene_camera {
            self.doc.scene.camera.clone()
        } else {
            self.viewport.camera.to_scene_camera()
        };
        let size = [self.doc.scene.render.image_size.0, self.doc.scene.render.image_size.1];
        let Some(gpu) = self.viewport.gpu.as_mut() else {
            self.error("Cannot render", "there is no GPU renderer");
            return;
        };
        let Some(loaded) = self.assets.update(&self.doc, self.doc.source.get()) else {
            let problems = self.assets.problems.join("; ");
            self.error("Cannot render", problems);
            return;
        };
        let result =
            gpu.renderer_mut().set_scene(loaded).and_then(|()| gpu.renderer_mut().render_image(&camera, size, linear));
        self.viewport.invalidate();
        match result.and_then(|image| crate::save::write_image(&image, &path)) {
            Ok(()) => self.message(Level::Info, format!("rendered {}", path.display())),
            Err(e) => self.error("Could not render to file", e),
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

    /// Moves the first light as a handle drag would, on the scripted drag's frames.
    fn scripted_drag_step(&mut self) {
        if self.scripted_drag_frame()
            && let Some(light) = self.doc.scene.lights.first_mut()
        {
            light.position.x += ScriptedDrag::STEP;
        }
    }

    /// Whether this frame is one of the scripted drag's (`--frames` with a drag).
    fn scripted_drag_frame(&self) -> bool {
        self.automation.as_ref().and_then(|a| a.drag.as_ref().map(|d| d.dragging(a.frame + 1))).unwrap_or(false)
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

    /// Records the scripted drag's frame times, and the time from its release to the full-quality render.
    fn time_scripted_drag(&mut self, dragging: bool, rendered: bool) {
        let Some(drag) = self.automation.as_mut().and_then(|a| a.drag.as_mut()) else { return };
        let now = std::time::Instant::now();
        if dragging {
            drag.viewport = self.viewport.size_px();
            if let Some(last) = drag.last_frame {
                drag.frame_ms.push((now - last).as_secs_f64() * 1e3);
                drag.render_ms.push(self.viewport.last_render_ms.unwrap_or(0.0));
            }
            drag.last_frame = Some(now);
        } else if drag.last_frame.is_some() && drag.refine_ms.is_none() {
            let released = *drag.released.get_or_insert(drag.last_frame.unwrap_or(now));
            if rendered && !self.viewport.last_was_preview {
                drag.refine_ms = Some((now - released).as_secs_f64() * 1e3);
            }
        }
    }

    fn handle_input(&mut self, ctx: &egui::Context) {
        // Closing the window with unsaved changes asks first.
        if ctx.input(|i| i.viewport().close_requested())
            && !self.allow_close
            && self.automation.is_none()
            && self.doc.is_dirty()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.modal = Some(Modal::Unsaved(Pending::Quit));
        }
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
            Modal::Unsaved(action) => {
                let mut choice = None;
                egui::Modal::new(egui::Id::unique("unsaved-changes")).show(ctx, |ui| {
                    ui.heading("Unsaved changes");
                    ui.label(format!("Save the changes to {} first?", self.doc.title().trim_end_matches(" •")));
                    ui.horizontal(|ui| {
                        if ui.button("Save").clicked() {
                            choice = Some(0);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(1);
                        }
                        if ui.button("Cancel").clicked() {
                            choice = Some(2);
                        }
                    });
                });
                match choice {
                    Some(0) => {
                        self.modal = None;
                        if self.save() {
                            self.finish(action, ctx);
                        }
                    }
                    Some(1) => {
                        self.modal = None;
                        self.finish(action, ctx);
                    }
                    Some(_) => self.modal = None,
                    None => {}
                }
            }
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

    fn finish(&mut self, action: Pending, ctx: &egui::Context) {
        let quit = action == Pending::Quit;
        self.perform(action);
        if quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn automate(&mut self, ctx: &egui::Context) {
        let Some(auto) = self.automation.as_mut() else { return };
        auto.frame += 1;
        ctx.request_repaint();
        let screenshot = auto.image.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(image) = screenshot {
            let ppp = ctx.pixels_per_point();
            let r = self.viewport.rect().shrink(4.0);
            let region = [r.left(), r.top(), r.right(), r.bottom()].map(|v| (v * ppp).max(0.0) as usize);
            let outcome = match &auto.screenshot {
                Some(path) => crate::save::write_screenshot(&image, path, Some(region)),
                None => Ok(String::new()),
            };
            let drag = auto.drag.as_ref().map_or_else(String::new, |d| format!("\n{}", d.summary()));
            let outcome = auto.failure().map_or_else(|| outcome.map(|s| s + &drag), Err);
            *auto.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
            self.allow_close = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        // The screenshot comes back a frame or two after it is asked for; a run whose screenshot never arrives
        // still ends.
        if auto.requested && auto.frame >= auto.frames + Automation::SCREENSHOT_GRACE_FRAMES {
            *auto.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(Err(format!(
                "the screenshot did not arrive within {} frames of being asked for",
                Automation::SCREENSHOT_GRACE_FRAMES
            )));
            self.allow_close = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if auto.frame >= auto.frames && !auto.requested {
            auto.requested = true;
            if auto.screenshot.is_some() {
                let (slot, ctx2) = (auto.image.clone(), ctx.clone());
                ctx.request_screenshot(move |image| {
                    *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(image);
                    ctx2.request_repaint();
                });
            } else {
                let drag = auto.drag.as_ref().map_or_else(String::new, |d| format!("\n{}", d.summary()));
                let outcome = match auto.failure() {
                    Some(e) => Err(e),
                    None => Ok(format!("{} frames{drag}", self.viewport.frames_rendered)),
                };
                *auto.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
                self.allow_close = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }

    /// Whether the window may close now (no unsaved changes, or the user chose to discard them).
    pub fn may_close(&self) -> bool {
        self.allow_close || !self.doc.is_dirty()
    }
}

fn action_loses_changes(action: &Pending) -> bool {
    matches!(action, Pending::Quit | Pending::New | Pending::Sample(_) | Pending::OpenScene(_) | Pending::OpenGltf(_))
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        EditorApp::ui(self, ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, PREFS_KEY, &self.prefs);
    }
}
