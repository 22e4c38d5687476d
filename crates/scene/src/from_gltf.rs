//! A scene made from a glTF file alone: what `shafts render model.glb`, `shafts new model.glb` and
//! `shafts-editor model.glb` open.

use crate::gltf::ImportedGltf;
use crate::schema::{Aim, FogVolumeSettings, GeometryRef, LightKind, LightSettings, MediumSettings, Scene};
use crate::{Location, SceneError, Warning, WarningKind};
use glam::Vec3;
use std::path::Path;

/// Whether `path` names a glTF file (`.gltf` or `.glb`, in any case): [`crate::load`] opens such a file as a scene
/// of its own, and any other file as RON.
pub fn is_gltf_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// How a scene file beside the glTF file at `path` refers to it: by its file name.
pub(crate) fn reference_beside(path: &Path) -> String {
    path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

impl Scene {
    /// The scene that the glTF file at `path` opens as, read from disk: [`Scene::from_gltf`] of the file, which it
    /// refers to by its file name, as a scene file beside it would. The warnings are the importer's, then those of
    /// `from_gltf` (a light added).
    ///
    /// # Errors
    ///
    /// A file that cannot be read or is not valid glTF.
    pub fn from_gltf_file(path: &Path) -> Result<(Scene, Vec<Warning>), SceneError> {
        let (imported, mut warnings) = crate::gltf::read(path)?;
        let (scene, added) = Scene::from_gltf(path, &reference_beside(path), &imported);
        warnings.extend(added);
        Ok((scene, warnings))
    }

    /// A scene around one glTF file: the file as its only geometry (`reference`: the path to it from where the
    /// scene file is, as scene files store it), its spot and point lights, its first camera, and the default render
    /// settings. `file` names the glTF file in warnings.
    ///
    /// What the file lacks is made up, so that the scene renders something:
    /// - without a camera, one frames the scene's bounding sphere from the front (+Z) and a little above, with a
    ///   45° vertical field of view;
    /// - without a spot or point light, a spot light is aimed at the scene's centre from one bounding radius above
    ///   its top, its cone just covering the scene (15° to 60° half-angle), its intensity 100 cd × (d / 5 m)² at
    ///   distance d, so that the centre receives the 4 lux that the default light gives 5 m below it. A
    ///   [`WarningKind::LightAdded`] says so.
    /// - The medium is the default one (σ = σ_s = 0.1 m⁻¹), thinned to σ = 1 / diameter for scenes wider than
    ///   10 m, so that light crosses the whole scene with an optical depth of at most 1.
    /// - A fog volume holds the box around the scene and its spot and point lights, grown by a tenth of the
    ///   scene's bounding radius on every side, so the haze ends where the scene does (a directional light needs
    ///   one to have a finite extent). A file without geometry and without a sun gets none, and its medium fills
    ///   space.
    pub fn from_gltf(file: &Path, reference: &str, imported: &ImportedGltf) -> (Scene, Vec<Warning>) {
        let mut scene = Scene {
            lights: imported.lights.iter().map(|l| l.settings.clone()).collect(),
            geometry: vec![GeometryRef { path: reference.to_string(), ..GeometryRef::default() }],
            ..Scene::default()
        };
        let mut warnings = Vec::new();
        let bounds = imported.bounds().filter(|(lo, hi)| lo.is_finite() && hi.is_finite());
        let (lo, hi) = bounds.unwrap_or((Vec3::ZERO, Vec3::ZERO));
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(0.1);
        match imported.cameras.first() {
            Some(c) => scene.camera = c.camera.clone(),
            None if bounds.is_some() => {
                let fov = scene.camera.fov_y_degrees.to_radians();
                let distance = radius / (fov * 0.5).sin();
                scene.camera.position = centre + Vec3::new(0.0, 0.3, 1.0).normalize() * distance;
                scene.camera.aim = Aim::LookAt(centre);
                scene.camera.near = (distance * 0.01).clamp(1e-3, 1.0);
                scene.camera.far = scene.camera.far.max(4.0 * (distance + radius));
            }
            None => {}
        }
        if scene.lights.is_empty() {
            let height = (hi.y - centre.y) + radius;
            let half_extent = 0.5 * (hi.x - lo.x).max(hi.z - lo.z);
            let outer = (half_extent / height).atan().clamp(15f32.to_radians(), 60f32.to_radians()).to_degrees();
            let light = LightSettings {
                name: "Spot (added)".into(),
                kind: LightKind::Spot { inner_angle_degrees: 0.8 * outer, outer_angle_degrees: outer },
                position: centre + Vec3::Y * height,
                aim: Aim::LookAt(centre),
                intensity_candela: 100.0 * (height / 5.0).powi(2),
                ..LightSettings::default()
            };
            warnings.push(Warning {
                location: Location::file(file),
                kind: WarningKind::LightAdded {
                    light: format!(
                        "a spot light of {:.0} cd, {outer:.0}° half-angle, {height:.2} m above the scene's centre",
                        light.intensity_candela
                    ),
                },
            });
            scene.lights.push(light);
        }
        let diameter = 2.0 * radius;
        if bounds.is_some() && diameter > 10.0 {
            let sigma = 1.0 / diameter;
            scene.medium = MediumSettings { extinction: sigma, scattering: sigma, ..MediumSettings::default() };
        }
        let sun = scene.lights.iter().any(|l| matches!(l.kind, LightKind::Directional { .. }));
        if bounds.is_some() || sun {
            // The scene and its spot and point lights, so that a beam is hazy from the light down.
            let (mut lo, mut hi) = (lo, hi);
            for light in scene.lights.iter().filter(|l| !matches!(l.kind, LightKind::Directional { .. })) {
                if light.position.is_finite() {
                    (lo, hi) = (lo.min(light.position), hi.max(light.position));
                }
            }
            let margin = Vec3::splat(0.1 * radius);
            scene.medium.volumes.push(FogVolumeSettings {
                name: "Scene (added)".into(),
                center: (lo + hi) * 0.5,
                size: (hi - lo) + 2.0 * margin,
                ..FogVolumeSettings::default()
            });
        }
        (scene, warnings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gltf_file_opens_as_the_scene_around_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("floor.glb");
        std::fs::write(&path, crate::generate::floor().to_glb()).unwrap();
        let (scene, warnings) = Scene::from_gltf_file(&path).unwrap();
        assert_eq!(scene.geometry.len(), 1);
        assert_eq!(scene.geometry[0].path, "floor.glb", "referred to from beside it");
        let [w] = warnings.as_slice() else { panic!("one warning: {warnings:?}") };
        assert!(matches!(w.kind, WarningKind::LightAdded { .. }), "{w}");
        assert_eq!(scene.lights.len(), 1, "the added spot");
        assert_eq!(scene.medium.volumes.len(), 1, "a fog volume around the floor");
        assert!(scene.problems().is_empty(), "{:?}", scene.problems());
        let (imported, _) = crate::gltf::read(&path).unwrap();
        assert_eq!(scene, Scene::from_gltf(&path, "floor.glb", &imported).0);
        assert!(Scene::from_gltf_file(&dir.path().join("missing.glb")).is_err());
    }
}
