//! File commands: opening scenes, glTF files and samples, saving, importing and saving maps, rendering to a file,
//! and the unsaved-changes question that guards the commands that would lose changes.

use crate::app::{Canvas, EditorApp, Level, Modal};
use crate::assets::SceneAssets;
use crate::camera::ViewCamera;
use crate::dialogs::{self, FileKind, FileRequest};
use crate::document::{Document, Source};
use shafts_scene::{GeometryRef, MapRef, Scene};
use std::path::{Path, PathBuf};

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

impl EditorApp {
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

    /// Replaces the document with a new scene around the glTF file at `path` ([`Scene::from_gltf_file`]: its
    /// meshes, its lights or one spot light over it, its camera or one that frames it, a fog volume around them).
    /// The scene has no file until it is saved; on failure the current document stays as it was and the error is
    /// shown.
    pub fn open_gltf(&mut self, path: &Path) -> bool {
        match Scene::from_gltf_file(path) {
            Ok((scene, warnings)) => {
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

    /// Closing the window with unsaved changes (outside automation) cancels the close and asks first.
    pub(crate) fn ask_before_closing(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && !self.allow_close
            && self.automation.is_none()
            && self.doc.is_dirty()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.modal = Some(Modal::Unsaved(Pending::Quit));
        }
    }

    /// The unsaved-changes question before `action`: save first, discard, or cancel.
    pub(crate) fn unsaved_changes_modal(&mut self, ctx: &egui::Context, action: Pending) {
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

    fn finish(&mut self, action: Pending, ctx: &egui::Context) {
        let quit = action == Pending::Quit;
        self.perform(action);
        if quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    /// Whether the window may close now (no unsaved changes, or the user chose to discard them).
    pub fn may_close(&self) -> bool {
        self.allow_close || !self.doc.is_dirty()
    }
}

/// Whether `action` replaces or closes the document, and so would lose its unsaved changes.
fn action_loses_changes(action: &Pending) -> bool {
    matches!(action, Pending::Quit | Pending::New | Pending::Sample(_) | Pending::OpenScene(_) | Pending::OpenGltf(_))
}
