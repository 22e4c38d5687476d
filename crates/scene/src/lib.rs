//! What shafts renders: a versioned RON scene format, glTF import, illumination maps and IES profiles, and the
//! sample assets.
//!
//! ```
//! use shafts_scene::{embedded, parse, to_ron_string, LightKind, Scene};
//! use std::path::Path;
//!
//! // The default scene, with its glTF stage and illumination map, from the copies built into the binary.
//! let (loaded, warnings) = embedded::default_scene()?;
//! assert!(warnings.is_empty());
//! assert!(loaded.triangle_count() > 1000);
//! let key = &loaded.lights[0];
//! assert!((key.light.as_spot().unwrap().outer_angle - 30f32.to_radians()).abs() < 1e-6);
//! assert!(key.map.is_some());
//!
//! // Scene files are RON; errors name the file, the line:column and the field.
//! let text = "(version: 1, lights: [(kind: Spot(inner_angle_degrees: 40, outer_angle_degrees: 30))])";
//! let err = parse(text, Path::new("mine.ron")).unwrap_err();
//! assert_eq!(
//!     err.to_string(),
//!     "mine.ron:1:35, field `lights[0].kind.inner_angle_degrees`: \
//!      the inner half-angle 40° is greater than the outer half-angle 30°"
//! );
//!
//! // Saving and loading again loses nothing.
//! let scene: Scene = loaded.scene.clone();
//! assert_eq!(parse(&to_ron_string(&scene)?, Path::new("copy.ron"))?, scene);
//! # Ok::<(), shafts_scene::SceneError>(())
//! ```
//!
//! # The pieces
//!
//! - [`schema`]: the file's types, [`Scene`] down to [`RenderSettings`], every field with its unit and default.
//! - [`mod@file`]: [`parse`], [`read`], [`to_ron_string`], and [`save`], which is atomic.
//! - [`load`]: the single entry point that turns a scene file into a [`LoadedScene`] (meshes, textures, maps, and
//!   [`shafts_model`] lights, medium and phase function) plus [`Warning`]s; [`validate_file`] reports every problem
//!   instead of the first.
//! - [`gltf`]: glTF 2.0 import, and the list of what it does not support; [`mod@from_gltf`]: a glTF file opened as
//!   a scene of its own ([`Scene::from_gltf`]), which [`load`] does for any `.gltf` or `.glb` path.
//! - [`maps`]: illumination maps from PNG, JPEG, EXR and HDR and back to PNG and EXR; procedural presets; the
//!   high-frequency measure behind aliasing warnings.
//! - [`ies`]: IES LM-63 profiles as maps in the model's projective and lat-long mappings, keeping absolute candela.
//! - [`embedded`]: the sample scenes and their assets, built in; [`generate`]: the program that made the assets.
//!
//! # Conventions
//!
//! - World space is right-handed, +Y up, in metres, as in glTF. Cameras and lights look down their local −Z.
//! - **Scene files give every angle in degrees**, with `_degrees` in the field's name (`fov_y_degrees`,
//!   `inner_angle_degrees`, `outer_angle_degrees`); cone angles are half-angles, as in glTF. The loaded types are in
//!   radians, as [`shafts_model`] expects. glTF files keep their radians; the importer converts.
//! - Intensities are candela; σ (extinction) and σ_s (scattering) are per metre; colours are linear RGB.
//! - Paths in scene files are relative to the scene file and use `/`.
//! - Illumination maps are linear-RGB f32; 8- and 16-bit images are sRGB-decoded on import ([`maps`]).
//! - glTF base-colour textures stay sRGB-encoded RGBA8 ([`gltf::Texture`]).
//!
//! # Compatibility
//!
//! Every struct in the file has serde defaults, so fields added in later versions do not break older files, and
//! rejects unknown fields, so typing mistakes are errors. A file's `version` is checked before anything else: a
//! version this build does not know fails with [`SceneError::UnsupportedVersion`].
//!
//! # Errors
//!
//! No function here panics on bad input. [`SceneError`] names the file, the position (line:column for RON and glTF
//! JSON) and the field; semantic errors found after parsing (a negative σ) are located in the source too, by a small
//! RON reader that finds a field path's position. Errors in assets also say where the scene refers to them.

pub mod embedded;
pub mod error;
pub mod file;
pub mod from_gltf;
pub mod generate;
pub mod gltf;
pub mod ies;
mod loaded;
pub mod maps;
mod ronpath;
pub mod schema;
pub mod source;
pub mod validate;

pub use error::{AssetKind, Location, Position, SceneError, Warning, WarningKind};
pub use file::{check_source, parse, parse_unchecked, read, save, to_ron_string};
pub use from_gltf::is_gltf_path;
pub use loaded::{
    CameraView, LightOrigin, LoadOptions, LoadedLight, LoadedScene, Report, load, load_scene, load_with, validate_file,
    validate_with,
};
pub use schema::{
    Aim, CURRENT_VERSION, Camera, GeometryRef, LightKind, LightSettings, MapPreset, MapRef, MediumSettings, Method,
    PhaseSettings, PlaneSpacing, Quality, RenderSettings, ScatterResolution, Scene, SlabWeights, Transform,
};
pub use validate::Problem;
