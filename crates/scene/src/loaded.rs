//! A scene with its assets resolved: what the renderer and the editor work from.

use crate::error::{Location, Position, SceneError, Warning, WarningKind};
use crate::gltf::{GltfCamera, ImportedGltf, Material, Mesh, MeshInstance, Texture};
use crate::ies::IesProfile;
use crate::ronpath::{FieldPath, Tree};
use crate::schema::{Camera, LightKind, LightSettings, MapRef, RenderSettings, Scene};
use crate::source::{AssetSource, FileSystem, resolve};
use glam::{Quat, Vec3};
use shafts_model::{DirectionalLight, IlluminationMap, Light, Medium, Phase, PointLight, SpotLight};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Limits and thresholds for loading.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// The largest width and height of an illumination map, texels: image files above it, and presets or IES maps
    /// asking for more, fail with [`SceneError::ImageSize`]. Default 4096.
    pub max_map_size: u32,
    /// The largest width and height of a glTF texture, texels. Default 8192.
    pub max_texture_size: u32,
    /// The largest file the loader reads, bytes. Default 1 GiB.
    pub max_file_bytes: u64,
    /// The high-frequency fraction above which a map gets a [`WarningKind::MapMayAlias`] warning. Default
    /// [`crate::maps::DEFAULT_ALIAS_THRESHOLD`].
    pub alias_threshold: f32,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            max_map_size: 4096,
            max_texture_size: 8192,
            max_file_bytes: 1 << 30,
            alias_threshold: crate::maps::DEFAULT_ALIAS_THRESHOLD,
        }
    }
}

impl Camera {
    /// The model's camera, in radians with its rotation resolved, for an image of `aspect` (width / height); a
    /// degenerate aim falls back to looking down −Z.
    pub fn view(&self, aspect: f32) -> shafts_model::Camera {
        shafts_model::Camera {
            position: self.position,
            orientation: self.aim.orientation(self.position).unwrap_or(Quat::IDENTITY),
            fov_y: self.fov_y_degrees.to_radians(),
            aspect,
            near: self.near,
            far: self.far,
        }
    }
}

impl LightSettings {
    /// The model's light (radians, candela), without its map. A degenerate aim falls back to straight down.
    pub fn model_light(&self) -> Light {
        let orientation = self
            .aim
            .orientation(self.position)
            .unwrap_or_else(|| shafts_model::light::orientation_towards(Vec3::NEG_Y));
        match self.kind {
            LightKind::Spot { inner_angle_degrees, outer_angle_degrees } => Light::Spot(SpotLight {
                position: self.position,
                orientation,
                inner_angle: inner_angle_degrees.to_radians(),
                outer_angle: outer_angle_degrees.to_radians(),
                intensity: self.intensity_candela,
                color: self.color,
                range: self.range,
                radius: self.radius,
            }),
            LightKind::Point => Light::Point(PointLight {
                position: self.position,
                orientation,
                intensity: self.intensity_candela,
                color: self.color,
                range: self.range,
                radius: self.radius,
            }),
            LightKind::Directional { illuminance_lux } => {
                Light::Directional(DirectionalLight { orientation, illuminance: illuminance_lux, color: self.color })
            }
        }
    }
}

/// Where a loaded light came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightOrigin {
    /// `lights[index]` of the scene file.
    Scene(usize),
    /// Light `light` of the glTF file `geometry[geometry]` (with `import_lights: true`).
    Gltf {
        /// Index into the scene's geometry.
        geometry: usize,
        /// Index into the file's `KHR_lights_punctual` lights.
        light: usize,
    },
}

/// A light ready to render.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedLight {
    /// Its name.
    pub name: String,
    /// The model's light: position, orientation, cone in radians, intensity in candela (an IES profile's peak when
    /// its map keeps the candela), colour.
    pub light: Light,
    /// The illumination map, or `None` for a uniform light.
    pub map: Option<IlluminationMap>,
    /// The map's high-frequency fraction ([`crate::maps::high_frequency_fraction`]), 0 without a map.
    pub high_frequency: f32,
    /// Whether the light casts volumetric shadows.
    pub casts_volumetric_shadows: bool,
    /// Factor on the light's in-scattering.
    pub volumetric_multiplier: f32,
    /// Where it came from.
    pub origin: LightOrigin,
}

/// A scene with everything it refers to loaded: meshes, textures, maps, and model types for the renderer.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedScene {
    /// The scene as parsed.
    pub scene: Scene,
    /// The scene file, or its name among the embedded assets.
    pub path: PathBuf,
    /// The camera, with the aspect of the scene's `render.image_size`; [`shafts_model::Camera::for_image`] gives
    /// it another image's.
    pub camera: shafts_model::Camera,
    /// The medium, σ and σ_s.
    pub medium: Medium,
    /// The phase function.
    pub phase: Phase,
    /// The scene's lights, then the lights imported from glTF files.
    pub lights: Vec<LoadedLight>,
    /// Every mesh of every glTF file, in local space.
    pub meshes: Vec<Mesh>,
    /// Every placement, with world matrices that include the geometry entries' transforms.
    pub instances: Vec<MeshInstance>,
    /// Every material; meshes index into this list.
    pub materials: Vec<Material>,
    /// Every texture; materials index into this list.
    pub textures: Vec<Texture>,
    /// The glTF files' cameras, in world space, for tools that offer them.
    pub gltf_cameras: Vec<GltfCamera>,
    /// Render settings.
    pub render: RenderSettings,
}

impl LoadedScene {
    /// World-space bounds of all geometry, `None` without triangles.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut out: Option<(Vec3, Vec3)> = None;
        for inst in &self.instances {
            for p in &self.meshes[inst.mesh].positions {
                let w = inst.world_from_local.transform_point3(*p);
                out = Some(match out {
                    None => (w, w),
                    Some((lo, hi)) => (lo.min(w), hi.max(w)),
                });
            }
        }
        out
    }

    /// The number of triangles drawn, all instances together.
    pub fn triangle_count(&self) -> usize {
        self.instances.iter().map(|i| self.meshes[i.mesh].triangle_count()).sum()
    }
}

/// The result of [`validate_file`]: every error and warning found.
#[derive(Debug, Default)]
pub struct Report {
    /// Problems that stop the scene from loading.
    pub errors: Vec<SceneError>,
    /// Things that load but deserve attention.
    pub warnings: Vec<Warning>,
}

impl Report {
    /// Whether the scene loads.
    pub fn is_ok(&self) -> bool {
        self.errors.is_empty()
    }
}

/// Loads a scene file and everything it refers to, from disk, with default [`LoadOptions`]: the single entry point
/// for the renderer and the editor. A `.gltf` or `.glb` path opens as the scene [`Scene::from_gltf`] makes of it;
/// anything else is read as RON. Fails with the first problem; [`validate_file`] reports them all.
pub fn load(path: impl AsRef<Path>) -> Result<(LoadedScene, Vec<Warning>), SceneError> {
    load_with(path.as_ref(), &FileSystem, &LoadOptions::default())
}

/// [`load`] through any [`AssetSource`] and with explicit options.
pub fn load_with(
    path: &Path,
    source: &dyn AssetSource,
    options: &LoadOptions,
) -> Result<(LoadedScene, Vec<Warning>), SceneError> {
    let mut loader = Loader::new(path, source, options);
    let scene = loader.run();
    match (scene, loader.errors.into_iter().next()) {
        (Some(scene), None) => Ok((scene, loader.warnings)),
        (_, Some(e)) => Err(e),
        (None, None) => {
            Err(SceneError::Invalid { location: Location::file(path), message: "the scene did not load".into() })
        }
    }
}

/// Checks a scene file and every asset it refers to, collecting every problem rather than stopping at the first:
/// for a `shafts validate` command.
pub fn validate_file(path: &Path, options: &LoadOptions) -> Report {
    validate_with(path, &FileSystem, options)
}

/// [`validate_file`] through any [`AssetSource`].
pub fn validate_with(path: &Path, source: &dyn AssetSource, options: &LoadOptions) -> Report {
    let mut loader = Loader::new(path, source, options);
    let _ = loader.run();
    Report { errors: loader.errors, warnings: loader.warnings }
}

/// Loads a scene that exists only in memory (say, an editor's unsaved document), resolving its relative paths
/// against `path`'s directory. Its values are checked first.
pub fn load_scene(
    scene: Scene,
    path: &Path,
    source: &dyn AssetSource,
    options: &LoadOptions,
) -> Result<(LoadedScene, Vec<Warning>), SceneError> {
    if let Some(e) = crate::file::unlocated_problems(&scene.problems(), path).into_iter().next() {
        return Err(e);
    }
    let mut loader = Loader::new(path, source, options);
    let loaded = loader.assemble(scene, None);
    match loader.errors.into_iter().next() {
        Some(e) => Err(e),
        None => Ok((loaded, loader.warnings)),
    }
}

struct Loader<'a> {
    path: &'a Path,
    source: &'a dyn AssetSource,
    options: &'a LoadOptions,
    errors: Vec<SceneError>,
    warnings: Vec<Warning>,
    /// A glTF file already imported (the one opened as the scene), by its resolved path.
    preloaded: Option<(PathBuf, ImportedGltf)>,
}

impl<'a> Loader<'a> {
    fn new(path: &'a Path, source: &'a dyn AssetSource, options: &'a LoadOptions) -> Self {
        Self { path, source, options, errors: Vec::new(), warnings: Vec::new(), preloaded: None }
    }

    fn run(&mut self) -> Option<LoadedScene> {
        if crate::from_gltf::is_gltf_path(self.path) {
            return self.run_gltf();
        }
        let bytes = match self.source.read(self.path, self.options.max_file_bytes) {
            Ok(b) => b,
            Err(e) => {
                self.errors.push(SceneError::read(self.path, e));
                return None;
            }
        };
        let text = match crate::file::scene_text(&bytes, self.path) {
            Ok(t) => t,
            Err(e) => {
                self.errors.push(e);
                return None;
            }
        };
        let scene = match crate::file::parse_unchecked(text, self.path) {
            Ok(s) => s,
            Err(e) => {
                self.errors.push(e);
                return None;
            }
        };
        let problems = crate::file::locate_problems(&scene.problems(), text, self.path);
        let valid = problems.is_empty();
        self.errors.extend(problems);
        let tree = Tree::parse(text);
        let file = self.path;
        let locate = |p: FieldPath| {
            let mut l = Location::file(file).field(p.to_string());
            if let Some(o) = tree.locate(&p) {
                l = l.at(Position::from_offset(text, o));
            }
            l
        };
        let loaded = if valid {
            Some(self.assemble(scene, Some(&locate)))
        } else {
            // Still check the assets, to report their problems too.
            self.check_assets(&scene, &locate);
            None
        };
        loaded.filter(|_| self.errors.is_empty())
    }

    /// A glTF file opened as a scene ([`Scene::from_gltf`]), imported once.
    fn run_gltf(&mut self) -> Option<LoadedScene> {
        let imported = match crate::gltf::read_with(self.path, self.source, self.options) {
            Ok((imported, warnings)) => {
                self.warnings.extend(warnings);
                imported
            }
            Err(e) => {
                self.errors.push(e);
                return None;
            }
        };
        let reference = crate::from_gltf::reference_beside(self.path);
        let (scene, warnings) = Scene::from_gltf(self.path, &reference, &imported);
        self.warnings.extend(warnings);
        self.preloaded = Some((resolve(self.path, &reference), imported));
        let loaded = self.assemble(scene, None);
        Some(loaded).filter(|_| self.errors.is_empty())
    }

    /// Where a field of the scene is, for asset errors: located in the source when there is one.
    fn field_location(&self, locate: Option<&dyn Fn(FieldPath) -> Location>, path: FieldPath) -> Location {
        match locate {
            Some(f) => f(path),
            None => Location::file(self.path).field(path.to_string()),
        }
    }

    fn check_assets(&mut self, scene: &Scene, locate: &dyn Fn(FieldPath) -> Location) {
        let root = FieldPath::root();
        for (i, g) in scene.geometry.iter().enumerate() {
            if !g.path.trim().is_empty() {
                let at = locate(root.f("geometry").i(i).f("path"));
                let _ = self.gltf(&g.path, &at);
            }
        }
        // Only maps read from files: a preset's values were checked with the scene's.
        for (i, light) in scene.lights.iter().enumerate() {
            if matches!(light.map, MapRef::Image { .. } | MapRef::Ies { .. }) {
                let at = locate(root.f("lights").i(i).f("map"));
                let _ = self.map(light, &at);
            }
        }
    }

    fn assemble(&mut self, scene: Scene, locate: Option<&dyn Fn(FieldPath) -> Location>) -> LoadedScene {
        let root = FieldPath::root();
        let mut out = LoadedScene {
            camera: scene
                .camera
                .view(scene.render.image_size.0.max(1) as f32 / scene.render.image_size.1.max(1) as f32),
            medium: scene.medium.medium(),
            phase: scene.medium.phase.into(),
            lights: Vec::new(),
            meshes: Vec::new(),
            instances: Vec::new(),
            materials: Vec::new(),
            textures: Vec::new(),
            gltf_cameras: Vec::new(),
            render: scene.render.clone(),
            path: self.path.to_path_buf(),
            scene: Scene::default(),
        };
        for (i, light) in scene.lights.iter().enumerate() {
            let at = self.field_location(locate, root.f("lights").i(i).f("map"));
            if let Some(l) = self.map(light, &at) {
                out.lights.push(LoadedLight { origin: LightOrigin::Scene(i), ..l });
            }
        }
        // Each file is imported once; a file placed twice shares its meshes, materials and textures.
        let mut cache: HashMap<PathBuf, (ImportedGltf, usize)> = HashMap::new();
        for (i, g) in scene.geometry.iter().enumerate() {
            let at = self.field_location(locate, root.f("geometry").i(i).f("path"));
            let key = resolve(self.path, &g.path);
            if !cache.contains_key(&key) {
                let Some(imported) = self.gltf(&g.path, &at) else { continue };
                let (mesh_base, material_base, texture_base) =
                    (out.meshes.len(), out.materials.len(), out.textures.len());
                out.textures.extend(imported.textures.iter().cloned());
                out.materials.extend(imported.materials.iter().cloned().map(|mut m| {
                    m.base_color_texture = m.base_color_texture.map(|t| t + texture_base);
                    m.emissive_texture = m.emissive_texture.map(|t| t + texture_base);
                    m
                }));
                out.meshes.extend(imported.meshes.iter().cloned().map(|mut m| {
                    m.material = m.material.map(|x| x + material_base);
                    m
                }));
                cache.insert(key.clone(), (imported, mesh_base));
            }
            let Some((imported, mesh_base)) = cache.get(&key) else { continue };
            let mut placed = ImportedGltf {
                instances: imported.instances.clone(),
                cameras: imported.cameras.clone(),
                lights: imported.lights.clone(),
                ..ImportedGltf::default()
            };
            placed.transform(g.transform.matrix());
            out.instances.extend(placed.instances.into_iter().map(|mut inst| {
                inst.mesh += mesh_base;
                inst
            }));
            out.gltf_cameras.extend(placed.cameras);
            if g.import_lights {
                for l in placed.lights {
                    let settings = l.settings;
                    if matches!(settings.kind, LightKind::Directional { .. }) && scene.medium.volumes.is_empty() {
                        self.warnings.push(Warning {
                            location: at.clone(),
                            kind: WarningKind::DirectionalLightWithoutVolume { name: settings.name.clone() },
                        });
                    }
                    out.lights.push(LoadedLight {
                        name: settings.name.clone(),
                        light: settings.model_light(),
                        map: None,
                        high_frequency: 0.0,
                        casts_volumetric_shadows: settings.casts_volumetric_shadows,
                        volumetric_multiplier: settings.volumetric_multiplier,
                        origin: LightOrigin::Gltf { geometry: i, light: l.index },
                    });
                }
            }
        }
        out.scene = scene;
        out
    }

    fn gltf(&mut self, relative: &str, at: &Location) -> Option<ImportedGltf> {
        let path = resolve(self.path, relative);
        if self.preloaded.as_ref().is_some_and(|(p, _)| *p == path) {
            return self.preloaded.take().map(|(_, imported)| imported);
        }
        match crate::gltf::read_with(&path, self.source, self.options) {
            Ok((imported, warnings)) => {
                self.warnings.extend(warnings);
                Some(imported)
            }
            Err(e) => {
                self.errors.push(e.referenced_from(Some(at)));
                None
            }
        }
    }

    /// The light with its map loaded; `None` (with an error recorded) when the map fails.
    fn map(&mut self, settings: &LightSettings, at: &Location) -> Option<LoadedLight> {
        let mut light = settings.model_light();
        let limit = self.options.max_map_size;
        let size_error = |path: PathBuf, width: u32, height: u32| SceneError::ImageSize {
            path,
            referenced_from: Some(Box::new(at.clone())),
            what: "illumination map",
            width,
            height,
            limit,
        };
        let map = match &settings.map {
            MapRef::None => None,
            MapRef::Image { path } => {
                let full = resolve(self.path, path);
                let result = self
                    .source
                    .read(&full, self.options.max_file_bytes)
                    .map_err(|e| SceneError::read(&full, e))
                    .and_then(|bytes| crate::maps::decode_map(&bytes, &full, limit));
                match result {
                    Ok((map, warnings)) => {
                        self.warnings.extend(warnings);
                        Some(map)
                    }
                    Err(e) => {
                        self.errors.push(e.referenced_from(Some(at)));
                        return None;
                    }
                }
            }
            MapRef::Preset { preset, resolution } => {
                if *resolution > limit {
                    self.errors.push(size_error(self.path.to_path_buf(), *resolution, *resolution));
                    return None;
                }
                Some(crate::maps::preset(preset, *resolution))
            }
            MapRef::Ies { path, keep_candela, resolution } => {
                let full = resolve(self.path, path);
                let (w, h) = match light {
                    Light::Spot(_) | Light::Directional(_) => (*resolution, *resolution),
                    Light::Point(_) => (resolution.saturating_mul(2), *resolution),
                };
                if w > limit || h > limit {
                    self.errors.push(size_error(full, w, h));
                    return None;
                }
                let profile = self
                    .source
                    .read(&full, self.options.max_file_bytes)
                    .map_err(|e| SceneError::read(&full, e))
                    .and_then(|bytes| IesProfile::from_bytes(&bytes, &full));
                let profile = match profile {
                    Ok(p) => p,
                    Err(e) => {
                        self.errors.push(e.referenced_from(Some(at)));
                        return None;
                    }
                };
                let ies = match &light {
                    Light::Spot(s) => profile.to_spot_map(s.outer_angle, *resolution),
                    Light::Point(_) => profile.to_latlong_map(*resolution),
                    // Validation refuses a map on a directional light.
                    Light::Directional(_) => return None,
                };
                if *keep_candela {
                    match &mut light {
                        Light::Spot(s) => s.intensity = ies.peak_candela,
                        Light::Point(p) => p.intensity = ies.peak_candela,
                        Light::Directional(_) => {}
                    }
                }
                Some(ies.map)
            }
        };
        let high_frequency = map.as_ref().map_or(0.0, crate::maps::high_frequency_fraction);
        if high_frequency > self.options.alias_threshold {
            self.warnings.push(Warning {
                location: at.clone(),
                kind: WarningKind::MapMayAlias { high_frequency, threshold: self.options.alias_threshold },
            });
        }
        Some(LoadedLight {
            name: settings.name.clone(),
            light,
            map,
            high_frequency,
            casts_volumetric_shadows: settings.casts_volumetric_shadows,
            volumetric_multiplier: settings.volumetric_multiplier,
            origin: LightOrigin::Scene(0),
        })
    }
}
