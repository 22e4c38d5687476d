//! The renderer's view of the document: a [`LoadedScene`] whose geometry is loaded once per change of the scene's
//! geometry list, and whose lights, maps, medium and settings are refreshed from the document on every edit.

use crate::document::Document;
use shafts_scene::source::AssetSource;
use shafts_scene::{LightOrigin, LoadOptions, LoadedLight, LoadedScene, MapRef, Scene};
use std::path::PathBuf;

/// The geometry cache and the scene handed to the renderer.
#[derive(Debug, Default)]
pub struct SceneAssets {
    key: Option<(PathBuf, Vec<shafts_scene::GeometryRef>)>,
    loaded: Option<LoadedScene>,
    gltf_lights: Vec<LoadedLight>,
    /// Why the geometry failed to load.
    pub error: Option<String>,
    /// What the glTF importer warned about.
    pub warnings: Vec<String>,
    /// Why the current scene cannot be rendered (a value out of range), if it cannot.
    pub problems: Vec<String>,
}

impl SceneAssets {
    /// Forgets the geometry, so the next [`SceneAssets::update`] reads it again.
    pub fn reload(&mut self) {
        self.key = None;
    }

    /// Brings the scene up to date with `doc`, loading geometry through `source` when the geometry list changed.
    /// `None` when the scene's values are out of range (see `problems`).
    pub fn update(&mut self, doc: &Document, source: &dyn AssetSource) -> Option<&LoadedScene> {
        let base = doc.asset_path();
        let key = (base.clone(), doc.scene.geometry.clone());
        if self.key.as_ref() != Some(&key) {
            let geometry_only = Scene { geometry: doc.scene.geometry.clone(), ..Scene::default() };
            match shafts_scene::load_scene(geometry_only, &base, source, &LoadOptions::default()) {
                Ok((loaded, warnings)) => {
                    self.gltf_lights = loaded.lights.clone();
                    self.loaded = Some(loaded);
                    self.error = None;
                    self.warnings = warnings.iter().map(ToString::to_string).collect();
                }
                Err(e) => {
                    // Render without geometry rather than not at all.
                    let empty = Scene::default();
                    self.loaded =
                        shafts_scene::load_scene(empty, &base, source, &LoadOptions::default()).ok().map(|l| l.0);
                    self.gltf_lights.clear();
                    self.error = Some(e.to_string());
                    self.warnings.clear();
                }
            }
            self.key = Some(key);
        }
        self.problems = doc.scene.problems().iter().map(|p| format!("{}: {}", p.field, p.message)).collect();
        if !self.problems.is_empty() {
            return None;
        }
        let loaded = self.loaded.as_mut()?;
        let scene = &doc.scene;
        loaded.camera = scene.camera.view(loaded.camera.aspect);
        loaded.medium = scene.medium.medium();
        loaded.phase = scene.medium.phase.into();
        loaded.render = scene.render.clone();
        loaded.lights = scene
            .lights
            .iter()
            .zip(&doc.maps)
            .enumerate()
            .map(|(i, (settings, map))| {
                let mut light = settings.model_light();
                if let (MapRef::Ies { keep_candela: true, .. }, Some(peak)) = (&settings.map, map.ies_peak_candela) {
                    match &mut light {
                        shafts_model::Light::Spot(s) => s.intensity = peak,
                        shafts_model::Light::Point(p) => p.intensity = peak,
                        shafts_model::Light::Directional(_) => {}
                    }
                }
                LoadedLight {
                    name: settings.name.clone(),
                    light,
                    map: map.pixels.as_deref().cloned(),
                    high_frequency: map.high_frequency.unwrap_or(0.0),
                    casts_volumetric_shadows: settings.casts_volumetric_shadows,
                    volumetric_multiplier: settings.volumetric_multiplier,
                    origin: LightOrigin::Scene(i),
                }
            })
            .chain(self.gltf_lights.iter().cloned())
            .collect();
        // Geometry stays as loaded; the scene itself is the document's.
        let geometry = std::mem::take(&mut loaded.scene.geometry);
        loaded.scene = Scene { geometry, ..scene.clone() };
        Some(&*loaded)
    }

    /// The world bounds of the loaded geometry.
    pub fn bounds(&self) -> Option<(glam::Vec3, glam::Vec3)> {
        self.loaded.as_ref().and_then(LoadedScene::bounds)
    }
}
