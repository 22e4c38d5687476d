//! Errors and warnings: every problem names the file, the position in it and the field.

use std::fmt;
use std::path::{Path, PathBuf};

/// A position in a text file: 1-based line and column (columns count characters, not bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1, in characters.
    pub column: usize,
}

impl Position {
    /// The position of byte `offset` in `source` (clamped to its length and to a character boundary).
    pub fn from_offset(source: &str, offset: usize) -> Self {
        let mut offset = offset.min(source.len());
        while !source.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &source[..offset];
        let line = 1 + before.bytes().filter(|&b| b == b'\n').count();
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = 1 + before[line_start..].chars().count();
        Self { line, column }
    }
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

impl From<ron::error::Position> for Position {
    fn from(p: ron::error::Position) -> Self {
        Self { line: p.line, column: p.col }
    }
}

/// Where a problem lies: a file, and where known a position in it and the field (a path such as
/// `lights[0].kind.outer_angle_degrees`, or a glTF JSON path such as `meshes[0].primitives[0]`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file, as the loader was given it (scene files) or resolved from the scene file (assets).
    pub file: PathBuf,
    /// Line and column in the file, for text formats.
    pub position: Option<Position>,
    /// The field, as a path from the file's root.
    pub field: Option<String>,
}

impl Location {
    /// A location naming only a file.
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Self { file: file.into(), position: None, field: None }
    }

    /// This location with a position.
    pub fn at(mut self, position: Position) -> Self {
        self.position = Some(position);
        self
    }

    /// This location with a field path.
    pub fn field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }
}

impl fmt::Display for Location {
    /// `file:line:column, field `path``: the form editors and terminals turn into links.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(p) = self.position {
            write!(f, ":{p}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ", field `{field}`")?;
        }
        Ok(())
    }
}

/// The kind of asset an [`SceneError::Asset`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum AssetKind {
    /// A `.gltf` or `.glb` file, or a buffer or image it references.
    Gltf,
    /// An illumination map image (PNG, JPEG, EXR, HDR) or a glTF texture image.
    Image,
    /// An IES LM-63 photometric file.
    Ies,
}

impl fmt::Display for AssetKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AssetKind::Gltf => "glTF",
            AssetKind::Image => "image",
            AssetKind::Ies => "IES",
        })
    }
}

fn referenced(from: &Option<Box<Location>>) -> String {
    match from {
        Some(l) => format!(" (referenced at {l})"),
        None => String::new(),
    }
}

/// Everything that can go wrong reading, checking or writing a scene. None of it panics.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A file could not be read.
    #[error("{path}: cannot read: {source}{}", referenced(referenced_from), path = path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Where the scene refers to it, for assets.
        referenced_from: Option<Box<Location>>,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The scene file is not valid RON for the schema: a syntax error, an unknown or missing field, a value of the
    /// wrong type.
    #[error("{location}: {message}")]
    Syntax {
        /// File, line:column and field.
        location: Location,
        /// What the parser expected.
        message: String,
    },
    /// A file given as a RON scene is something else: a glTF file, an image, an IES profile, binary data.
    #[error("{location}: not a RON scene file: it looks like {looks_like}. {hint}")]
    NotScene {
        /// The file, at line 1, column 1 (or at the first byte that is not UTF-8 text).
        location: Location,
        /// What the file looks like, e.g. "a binary glTF (.glb) file".
        looks_like: &'static str,
        /// What to do instead.
        hint: &'static str,
    },
    /// The scene file's `version` is not one this build reads.
    #[error("{location}: unsupported scene version {found}; this build reads versions 1 to {supported}")]
    UnsupportedVersion {
        /// File, line:column and field (`version`).
        location: Location,
        /// The version in the file.
        found: u64,
        /// The newest version this build reads ([`crate::CURRENT_VERSION`]).
        supported: u32,
    },
    /// A value parses but lies outside its range (a negative σ, an inner angle above the outer, …).
    #[error("{location}: {message}")]
    Invalid {
        /// File, line:column and field.
        location: Location,
        /// What is wrong and what is expected.
        message: String,
    },
    /// An asset the scene refers to is corrupt or unsupported.
    #[error("{location}: bad {kind} file: {message}{}", referenced(referenced_from))]
    Asset {
        /// What kind of asset.
        kind: AssetKind,
        /// The asset, with a position and field inside it where the format has them (glTF JSON).
        location: Location,
        /// Where the scene refers to it.
        referenced_from: Option<Box<Location>>,
        /// What is wrong.
        message: String,
    },
    /// A map or texture has no texels, or more than the configured limit ([`crate::LoadOptions`]).
    #[error(
        "{path}: {width}x{height} {what} is {}{}",
        if *width == 0 || *height == 0 { "empty".to_string() } else { format!("over the {limit}x{limit} limit") },
        referenced(referenced_from),
        path = path.display()
    )]
    ImageSize {
        /// The image file.
        path: PathBuf,
        /// Where the scene refers to it.
        referenced_from: Option<Box<Location>>,
        /// "illumination map" or "texture".
        what: &'static str,
        /// Its width in texels.
        width: u32,
        /// Its height in texels.
        height: u32,
        /// The largest width and height allowed.
        limit: u32,
    },
    /// A file could not be written; the previous file, if any, is intact.
    #[error("{path}: cannot write: {source}", path = path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A value cannot be written in the format (a map in an unsupported image format, a RON serializer error).
    #[error("{path}: cannot encode: {message}", path = path.display())]
    Encode {
        /// The file that was to be written.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl SceneError {
    /// The file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            SceneError::Read { path, .. }
            | SceneError::ImageSize { path, .. }
            | SceneError::Write { path, .. }
            | SceneError::Encode { path, .. } => path,
            SceneError::Syntax { location, .. }
            | SceneError::NotScene { location, .. }
            | SceneError::UnsupportedVersion { location, .. }
            | SceneError::Invalid { location, .. }
            | SceneError::Asset { location, .. } => &location.file,
        }
    }

    /// The position in the scene file the error points at: the offending field itself, or for an asset the field
    /// that refers to it.
    pub fn scene_location(&self) -> Option<&Location> {
        match self {
            SceneError::Syntax { location, .. }
            | SceneError::NotScene { location, .. }
            | SceneError::UnsupportedVersion { location, .. }
            | SceneError::Invalid { location, .. } => Some(location),
            SceneError::Read { referenced_from, .. }
            | SceneError::Asset { referenced_from, .. }
            | SceneError::ImageSize { referenced_from, .. } => referenced_from.as_deref(),
            SceneError::Write { .. } | SceneError::Encode { .. } => None,
        }
    }

    /// Attaches the scene location that refers to this asset, where the error does not have one yet.
    pub(crate) fn referenced_from(mut self, from: Option<&Location>) -> Self {
        if let Some(from) = from {
            match &mut self {
                SceneError::Read { referenced_from, .. }
                | SceneError::Asset { referenced_from, .. }
                | SceneError::ImageSize { referenced_from, .. }
                    if referenced_from.is_none() =>
                {
                    *referenced_from = Some(Box::new(from.clone()));
                }
                _ => {}
            }
        }
        self
    }

    pub(crate) fn read(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SceneError::Read { path: path.into(), referenced_from: None, source }
    }

    pub(crate) fn asset(kind: AssetKind, location: Location, message: impl Into<String>) -> Self {
        SceneError::Asset { kind, location, referenced_from: None, message: message.into() }
    }
}

/// Something the loader could read but not fully honour: an unsupported glTF feature, a map that will alias.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// Where: the asset or scene file, with a position and field where known.
    pub location: Location,
    /// What.
    pub kind: WarningKind,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: warning: {}", self.location, self.kind)
    }
}

/// The kinds of [`Warning`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum WarningKind {
    /// A glTF feature shafts does not support; it is ignored (see [`crate::gltf`] for the list).
    UnsupportedGltfFeature {
        /// The feature, e.g. `skins`, `primitive mode Lines`, `extension KHR_materials_clearcoat`.
        feature: String,
        /// What the importer did instead.
        consequence: String,
    },
    /// A directional light in a medium without fog volumes: it lights nothing, since its light would cross an
    /// infinite medium (add a volume to `medium.volumes`).
    DirectionalLightWithoutVolume {
        /// The light's name, or its index.
        name: String,
    },
    /// An illumination map with much high-frequency content: planes with the paper's point weights alias it (its
    /// Figure 4); slab weights and the ray march prefilter it. See [`crate::maps::high_frequency_fraction`].
    MapMayAlias {
        /// The map's high-frequency fraction.
        high_frequency: f32,
        /// The threshold it exceeds ([`crate::LoadOptions::alias_threshold`]).
        threshold: f32,
    },
    /// A map image has a non-opaque alpha channel, which is ignored.
    AlphaIgnored,
    /// A glTF file opened as a scene has no spot or point light, so one was added.
    LightAdded {
        /// The added light, in words.
        light: String,
    },
}

impl fmt::Display for WarningKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WarningKind::UnsupportedGltfFeature { feature, consequence } => {
                write!(f, "unsupported glTF feature {feature}: {consequence}")
            }
            WarningKind::DirectionalLightWithoutVolume { name } => write!(
                f,
                "directional light {name} lights nothing: the medium has no fog volume, and in a medium that fills \
                 space the light would cross an infinite path (add one to medium.volumes)"
            ),
            WarningKind::MapMayAlias { high_frequency, threshold } => write!(
                f,
                "illumination map has a high-frequency fraction of {high_frequency:.2} (above {threshold:.2}): \
                 the paper's point-weight planes alias it between planes; slab weights and the ray march \
                 prefilter it"
            ),
            WarningKind::AlphaIgnored => f.write_str("the image's alpha channel is ignored"),
            WarningKind::LightAdded { light } => {
                write!(f, "the file has no spot or point light: added {light}")
            }
        }
    }
}
