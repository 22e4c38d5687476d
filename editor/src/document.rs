//! The document being edited: the scene, the illumination maps its lights use (as pixels, so that they can be
//! painted), where it lives on disk, and its undo history.
//!
//! Every edit, from any widget, is found by comparing the scene with its state at the start of the frame; edits made
//! while a pointer button is held (a drag of a field, a handle or a brush) gather into one undo step, which closes
//! when the button is released. Map strokes, which change pixels rather than the scene, announce themselves with
//! [`Document::begin_map_edit`].

use crate::maps::{self, MapState};
use shafts_scene::source::{AssetSource, FileSystem};
use shafts_scene::{LightSettings, MapRef, Scene};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a document's assets are read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The file system.
    FileSystem,
    /// The assets compiled into the editor (the default scene).
    Embedded,
}

impl Source {
    /// The scene crate's source.
    pub fn get(self) -> &'static dyn AssetSource {
        match self {
            Source::FileSystem => &FileSystem,
            Source::Embedded => &EmbeddedOrFiles,
        }
    }
}

/// The embedded assets, and the file system for absolute paths (files the user adds to an embedded scene).
#[derive(Clone, Copy, Debug, Default)]
pub struct EmbeddedOrFiles;

impl AssetSource for EmbeddedOrFiles {
    fn read(&self, path: &Path, max_bytes: u64) -> std::io::Result<std::borrow::Cow<'static, [u8]>> {
        if path.is_absolute() {
            FileSystem.read(path, max_bytes)
        } else {
            shafts_scene::embedded::Embedded.read(path, max_bytes)
        }
    }
}

/// The most undo steps kept.
pub const MAX_UNDO: usize = 200;

/// Everything an undo step restores.
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// The scene.
    pub scene: Scene,
    /// One entry per light, in the order of `scene.lights`.
    pub maps: Vec<MapState>,
}

impl Snapshot {
    /// Whether two snapshots hold the same scene and the same map pixels (by identity: pixels are copied on
    /// write, so a painted map is a new allocation).
    pub fn same_as(&self, other: &Snapshot) -> bool {
        self.scene == other.scene
            && self.maps.len() == other.maps.len()
            && self.maps.iter().zip(&other.maps).all(|(a, b)| a.same_pixels(b) && a.unsaved == b.unsaved)
    }
}

/// The document: a scene, its maps, its file, its history.
#[derive(Debug)]
pub struct Document {
    /// The scene, as it will be saved.
    pub scene: Scene,
    /// One map per light, aligned with `scene.lights`.
    pub maps: Vec<MapState>,
    /// The scene file; `None` for a scene never saved (the embedded default, or one built from a glTF file).
    pub path: Option<PathBuf>,
    /// For a scene never saved: the path its relative references resolve against (the embedded default's name, or
    /// a name in the folder of the glTF file it was built from).
    pub unsaved_base: PathBuf,
    /// Where assets are read from.
    pub source: Source,
    /// The selected light.
    pub selected: Option<usize>,
    /// Bumped on every change of the scene or its maps, for the viewport to know when to render again.
    pub generation: u64,
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    /// The state before the interaction in progress, when it has changed something (or may: a stroke).
    pending: Option<Snapshot>,
    /// What is on disk, to tell whether there are unsaved changes.
    saved: Option<Snapshot>,
    /// The scene at the start of the current frame.
    frame_start: Option<Scene>,
}

impl Document {
    /// A document around `scene` with maps already resolved; `path` is where it was read from, if anywhere.
    /// A document that was read from a file starts clean; one that was not starts clean too, but has no path.
    pub fn new(scene: Scene, maps: Vec<MapState>, path: Option<PathBuf>) -> Self {
        let mut doc = Self {
            scene,
            maps,
            path,
            unsaved_base: std::env::current_dir().unwrap_or_default().join("untitled.ron"),
            source: Source::FileSystem,
            selected: None,
            generation: 0,
            undo: Vec::new(),
            redo: Vec::new(),
            pending: None,
            saved: None,
            frame_start: None,
        };
        doc.sync_maps();
        doc.selected = (!doc.scene.lights.is_empty()).then_some(0);
        doc.saved = Some(doc.snapshot());
        doc
    }

    /// The path the scene's relative references resolve against: the scene file, or for a scene never saved
    /// [`Document::unsaved_base`].
    pub fn asset_path(&self) -> PathBuf {
        self.path.clone().unwrap_or_else(|| self.unsaved_base.clone())
    }

    /// How the scene refers to the file at `path`: relative to the scene's folder, or absolute for a scene whose
    /// folder is virtual (the embedded samples).
    pub fn reference_to(&self, path: &Path) -> String {
        match self.source {
            Source::FileSystem => shafts_scene::source::relative_to(path, &self.base_dir()),
            Source::Embedded => {
                std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()).to_string_lossy().into_owned()
            }
        }
    }

    /// The directory of [`Document::asset_path`].
    pub fn base_dir(&self) -> PathBuf {
        match self.asset_path().parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
            _ => PathBuf::from("."),
        }
    }

    /// The file name to show in the title bar.
    pub fn title(&self) -> String {
        let name = self
            .path
            .as_deref()
            .and_then(Path::file_name)
            .map_or_else(|| "untitled".to_owned(), |n| n.to_string_lossy().into_owned());
        if self.is_dirty() { format!("{name} •") } else { name }
    }

    /// The current state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot { scene: self.scene.clone(), maps: self.maps.clone() }
    }

    /// Whether the document differs from the file it was read from or last saved to (a document never saved
    /// counts as clean until it is edited).
    pub fn is_dirty(&self) -> bool {
        match &self.saved {
            Some(saved) => !saved.same_as(&self.snapshot()) || self.maps.iter().any(|m| m.unsaved),
            None => true,
        }
    }

    /// Takes the current state as the clean one (nothing to save), keeping the path.
    pub fn mark_clean(&mut self) {
        self.saved = Some(self.snapshot());
    }

    /// Records that the document now matches what is on disk at `path`.
    pub fn mark_saved(&mut self, path: PathBuf) {
        self.path = Some(path);
        self.source = Source::FileSystem;
        self.saved = Some(self.snapshot());
        self.frame_start = Some(self.scene.clone());
    }

    /// Keeps `maps` aligned with `scene.lights`, resolving any light whose map reference changed.
    pub fn sync_maps(&mut self) {
        self.maps.resize_with(self.scene.lights.len(), MapState::default);
        let base = self.asset_path();
        let source = self.source.get();
        for (light, state) in self.scene.lights.iter().zip(self.maps.iter_mut()) {
            if !state.matches(light) {
                *state = maps::resolve(light, &base, source);
                self.generation += 1;
            }
        }
        if let Some(s) = self.selected {
            self.selected = (!self.scene.lights.is_empty()).then(|| s.min(self.scene.lights.len() - 1));
        }
    }

    /// Call at the start of each frame, before any widget can edit the scene. (The reference state is the scene
    /// as the previous frame left it, so changes made between frames count too.)
    pub fn begin_frame(&mut self) {
        if self.frame_start.is_none() {
            self.frame_start = Some(self.scene.clone());
        }
    }

    /// Call at the end of each frame. `interacting` is whether a pointer button is held (a drag may still be
    /// going on): changes gather into the pending undo step until it is released.
    pub fn end_frame(&mut self, interacting: bool) {
        if let Some(before) = self.frame_start.take()
            && before != self.scene
        {
            self.generation += 1;
            if self.pending.is_none() {
                self.pending = Some(Snapshot { scene: before, maps: self.maps.clone() });
            }
            self.sync_maps();
        }
        self.frame_start = Some(self.scene.clone());
        if !interacting {
            self.close_step();
        }
    }

    /// Closes the pending undo step, if it changed anything.
    fn close_step(&mut self) {
        if let Some(before) = self.pending.take()
            && !before.same_as(&self.snapshot())
        {
            self.undo.push(before);
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
            self.redo.clear();
        }
    }

    /// Opens an undo step before changing map pixels (a brush stroke, a fill); it closes with the interaction.
    pub fn begin_map_edit(&mut self) {
        if self.pending.is_none() {
            self.pending = Some(self.snapshot());
        }
    }

    /// Notes that map pixels changed, so that the viewport renders again.
    pub fn touch(&mut self) {
        self.generation += 1;
    }

    /// Applies an edit made in code (a menu command, a button) as one undo step.
    pub fn edit(&mut self, f: impl FnOnce(&mut Document)) {
        // A widget may have changed the scene earlier in this frame: that change is a step of its own.
        if self.pending.is_none()
            && let Some(start) = &self.frame_start
            && *start != self.scene
        {
            self.pending = Some(Snapshot { scene: start.clone(), maps: self.maps.clone() });
        }
        self.close_step();
        let before = self.snapshot();
        f(self);
        self.sync_maps();
        self.pending = Some(before);
        self.close_step();
        self.generation += 1;
        // The frame's own change detection must not see this edit again.
        self.frame_start = Some(self.scene.clone());
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty() || self.pending.as_ref().is_some_and(|p| !p.same_as(&self.snapshot()))
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Steps back one edit.
    pub fn undo(&mut self) {
        self.close_step();
        if let Some(previous) = self.undo.pop() {
            let current = self.replace(previous);
            self.redo.push(current);
        }
    }

    /// Steps forward one edit.
    pub fn redo(&mut self) {
        self.close_step();
        if let Some(next) = self.redo.pop() {
            let current = self.replace(next);
            self.undo.push(current);
        }
    }

    /// Rewrites the asset paths of every undo and redo step (after a save moved the scene to another folder, so
    /// that undoing keeps pointing at the same files).
    pub fn rewrite_history_paths(&mut self, rewrite: &dyn Fn(&str) -> Option<String>) {
        for snapshot in self.undo.iter_mut().chain(self.redo.iter_mut()) {
            rewrite_paths(&mut snapshot.scene, rewrite);
        }
    }

    /// The number of undo and redo steps.
    pub fn history_len(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }

    fn replace(&mut self, snapshot: Snapshot) -> Snapshot {
        let current = self.snapshot();
        self.scene = snapshot.scene;
        self.maps = snapshot.maps;
        self.sync_maps();
        self.generation += 1;
        self.frame_start = Some(self.scene.clone());
        current
    }

    /// Adds a light after the others and selects it (one undo step).
    pub fn add_light(&mut self, light: LightSettings) {
        self.edit(|doc| {
            doc.scene.lights.push(light);
            doc.maps.push(MapState::default());
            doc.selected = Some(doc.scene.lights.len() - 1);
        });
    }

    /// Removes light `index` (one undo step).
    pub fn remove_light(&mut self, index: usize) {
        if index >= self.scene.lights.len() {
            return;
        }
        self.edit(|doc| {
            doc.scene.lights.remove(index);
            doc.maps.remove(index);
            doc.selected = match doc.selected {
                Some(s) if s > index => Some(s - 1),
                Some(s) if s == index => index.checked_sub(1).or((!doc.scene.lights.is_empty()).then_some(0)),
                other => other,
            };
        });
    }

    /// Duplicates light `index` just after it, with its map, and selects the copy (one undo step).
    pub fn duplicate_light(&mut self, index: usize) {
        let Some(light) = self.scene.lights.get(index).cloned() else { return };
        let map = self.maps[index].clone();
        self.edit(|doc| {
            let mut copy = light;
            copy.name = unique_name(&doc.scene.lights, &copy.name);
            doc.scene.lights.insert(index + 1, copy);
            doc.maps.insert(index + 1, map);
            doc.selected = Some(index + 1);
        });
    }

    /// A mutable handle on the pixels of light `index`'s map for painting, creating a map of ones (the uniform map),
    /// `size` texels high, when the light has none; the light's map reference becomes the image file it will be saved to.
    /// Call [`Document::begin_map_edit`] first.
    pub fn map_for_painting(&mut self, index: usize, size: u32) -> Option<&mut shafts_model::IlluminationMap> {
        if index >= self.scene.lights.len() {
            return None;
        }
        let state = &mut self.maps[index];
        if state.pixels.is_none() {
            // A spot's map is square (its projective square); a point light's is latitude-longitude, 2:1.
            let width =
                if matches!(self.scene.lights[index].kind, shafts_scene::LightKind::Point) { 2 * size } else { size };
            state.pixels = Some(Arc::new(shafts_model::IlluminationMap::from_fn(width, size, |_| [1.0; 3])));
        }
        if !state.unsaved || !matches!(self.scene.lights[index].map, MapRef::Image { .. }) {
            let path = maps::painted_map_path(self.path.as_deref(), &self.scene.lights, index);
            let map = MapRef::Image { path };
            self.scene.lights[index].map = map.clone();
            state.source = map;
            state.unsaved = true;
        }
        self.generation += 1;
        state.pixels.as_mut().map(Arc::make_mut)
    }
}

/// Applies `rewrite` to the scene's geometry and map paths (those it returns `Some` for).
pub fn rewrite_paths(scene: &mut Scene, rewrite: &dyn Fn(&str) -> Option<String>) {
    for g in &mut scene.geometry {
        if let Some(p) = rewrite(&g.path) {
            g.path = p;
        }
    }
    for light in &mut scene.lights {
        if let MapRef::Image { path } | MapRef::Ies { path, .. } = &mut light.map
            && let Some(p) = rewrite(path)
        {
            *path = p;
        }
    }
}

/// `name` or, when another light has it, `name 2`, `name 3`…
pub fn unique_name(lights: &[LightSettings], name: &str) -> String {
    let base = name.trim_end_matches(|c: char| c.is_ascii_digit()).trim_end();
    let base = if base.is_empty() { "Light" } else { base };
    (1..)
        .map(|i| if i == 1 && !name.is_empty() { name.to_owned() } else { format!("{base} {i}") })
        .find(|candidate| lights.iter().all(|l| &l.name != candidate))
        .unwrap_or_else(|| base.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc_with_lights(n: usize) -> Document {
        let mut scene = Scene::default();
        for i in 0..n {
            scene.lights.push(LightSettings { name: format!("L{i}"), ..LightSettings::default() });
        }
        Document::new(scene, Vec::new(), None)
    }

    #[test]
    fn a_drag_is_one_undo_step() {
        let mut doc = doc_with_lights(1);
        for x in 1..=5 {
            doc.begin_frame();
            doc.scene.lights[0].position.x = x as f32;
            doc.end_frame(true);
        }
        doc.begin_frame();
        doc.end_frame(false);
        assert_eq!(doc.history_len(), (1, 0));
        assert!(doc.is_dirty());
        doc.undo();
        assert_eq!(doc.scene.lights[0].position.x, 0.0);
        assert!(!doc.is_dirty(), "back to the state on disk");
        doc.redo();
        assert_eq!(doc.scene.lights[0].position.x, 5.0);
    }

    #[test]
    fn add_remove_duplicate_keep_maps_aligned_and_undo() {
        let mut doc = doc_with_lights(2);
        doc.duplicate_light(0);
        assert_eq!(doc.scene.lights.len(), 3);
        assert_eq!(doc.maps.len(), 3);
        assert_eq!(doc.scene.lights[1].name, "L 2");
        assert_eq!(doc.selected, Some(1));
        doc.remove_light(0);
        assert_eq!(doc.scene.lights.iter().map(|l| l.name.as_str()).collect::<Vec<_>>(), ["L 2", "L1"]);
        doc.add_light(LightSettings::default());
        assert_eq!(doc.selected, Some(2));
        assert_eq!(doc.history_len(), (3, 0));
        doc.undo();
        doc.undo();
        doc.undo();
        assert_eq!(doc.scene.lights.len(), 2);
        assert_eq!(doc.maps.len(), 2);
        assert!(!doc.is_dirty());
    }

    #[test]
    fn a_stroke_is_one_step_and_restores_pixels() {
        let mut doc = doc_with_lights(1);
        doc.begin_map_edit();
        for i in 0..4 {
            doc.begin_frame();
            let map = doc.map_for_painting(0, 8).unwrap();
            let texels: Vec<[f32; 3]> = map.texels().to_vec();
            let mut texels = texels;
            texels[i] = [0.0; 3];
            *map = shafts_model::IlluminationMap::new(8, 8, texels).unwrap();
            doc.end_frame(true);
        }
        doc.begin_frame();
        doc.end_frame(false);
        assert_eq!(doc.history_len(), (1, 0));
        assert!(matches!(doc.scene.lights[0].map, MapRef::Image { .. }));
        doc.undo();
        assert!(doc.maps[0].pixels.is_none());
        assert_eq!(doc.scene.lights[0].map, MapRef::None);
        doc.redo();
        let pixels = doc.maps[0].pixels.as_ref().unwrap();
        assert_eq!(pixels.texels()[..4], [[0.0; 3]; 4]);
    }

    #[test]
    fn unique_names() {
        let lights = vec![
            LightSettings { name: "Key".into(), ..Default::default() },
            LightSettings { name: "Key 2".into(), ..Default::default() },
        ];
        assert_eq!(unique_name(&lights, "Key"), "Key 3");
        assert_eq!(unique_name(&lights, "Fill"), "Fill");
        assert_eq!(unique_name(&lights, ""), "Light 1");
    }
}
