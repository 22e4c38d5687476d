#![doc = include_str!("../README.md")]

pub mod embedded;
pub mod error;
pub mod file;
pub mod from_gltf;
pub mod generate;
pub mod gltf;
pub mod ies;
pub mod image_file;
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
    LightOrigin, LoadOptions, LoadedLight, LoadedScene, Report, load, load_scene, load_with, validate_file,
    validate_with,
};
pub use schema::{
    Aim, CURRENT_VERSION, Camera, FogVolumeSettings, GeometryRef, LightKind, LightSettings, MapPreset, MapRef,
    MediumSettings, Method, PhaseSettings, PlaneSpacing, Quality, RenderSettings, ScatterResolution, Scene,
    SlabWeights, Transform,
};
pub use validate::Problem;
