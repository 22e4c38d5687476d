//! Reading and writing scene files: RON text to [`Scene`] and back, with positioned errors and atomic saves.

use crate::error::{Location, Position, SceneError};
use crate::ronpath::{FieldPath, Tree, offset_of};
use crate::schema::{CURRENT_VERSION, Scene};
use crate::validate::Problem;
use serde::Deserialize;
use std::io::Write;
use std::path::Path;

/// The RON options scene files are read with: `implicit_some` is on, so `range: 5.0` and `range: Some(5.0)` both
/// work; authors may enable other extensions with a `#![enable(…)]` line.
fn options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// A first pass that reads only `version`, so that a newer file fails with a clear message rather than on the first
/// field this build does not know.
#[derive(Deserialize)]
#[serde(rename = "Scene")]
struct VersionProbe {
    version: Option<u64>,
}

/// Parses a scene file's text and checks its values. `file` names the file in errors.
///
/// Errors carry the file, the line:column and the field: [`SceneError::Syntax`] for malformed RON, unknown or
/// missing fields and wrong types; [`SceneError::UnsupportedVersion`]; [`SceneError::Invalid`] for the first value
/// out of range (use [`check_source`] for all of them). Never panics.
pub fn parse(source: &str, file: &Path) -> Result<Scene, SceneError> {
    let scene = parse_unchecked(source, file)?;
    match locate_problems(&scene.problems(), source, file).into_iter().next() {
        Some(e) => Err(e),
        None => Ok(scene),
    }
}

/// Every problem in a scene file's text, each with its file, line:column and field: a syntax error alone, or all
/// the values out of range. Empty when the file is valid. Assets are not opened: [`crate::validate_file`] does that.
pub fn check_source(source: &str, file: &Path) -> Vec<SceneError> {
    match parse_unchecked(source, file) {
        Ok(scene) => locate_problems(&scene.problems(), source, file),
        Err(e) => vec![e],
    }
}

/// Parses a scene file's text without checking its values: the syntax, the schema and the version only. For tools
/// that open a file with bad values in order to fix them; [`parse`] is this plus [`Scene::problems`].
pub fn parse_unchecked(source: &str, file: &Path) -> Result<Scene, SceneError> {
    let tree = Tree::parse(source);
    let probe: VersionProbe = options().from_str(source).map_err(|e| syntax_error(e, source, &tree, file))?;
    let version_location = || {
        let path = FieldPath::root().f("version");
        let offset = tree.locate(&path).unwrap_or(0);
        Location::file(file).at(Position::from_offset(source, offset)).field(path.to_string())
    };
    match probe.version {
        None => {
            return Err(SceneError::Syntax {
                location: version_location(),
                message: format!(
                    "missing field `version`: scene files must say which version they are (this build writes {CURRENT_VERSION})"
                ),
            });
        }
        Some(v) if v == 0 || v > u64::from(CURRENT_VERSION) => {
            return Err(SceneError::UnsupportedVersion {
                location: version_location(),
                found: v,
                supported: CURRENT_VERSION,
            });
        }
        Some(_) => {}
    }
    options().from_str::<Scene>(source).map_err(|e| syntax_error(e, source, &tree, file))
}

/// Turns ron's error into ours, naming the field the error sits in.
fn syntax_error(e: ron::error::SpannedError, source: &str, tree: &Tree, file: &Path) -> SceneError {
    let position = Position::from(e.span.start);
    let offset = offset_of(source, position.line, position.column);
    let mut field = tree.path_at(offset).to_string();
    if let ron::Error::MissingStructField { field: missing, .. } = &e.code {
        field = if field.is_empty() { missing.to_string() } else { format!("{field}.{missing}") };
    }
    let mut location = Location::file(file).at(position);
    if !field.is_empty() {
        location = location.field(field);
    }
    SceneError::Syntax { location, message: e.code.to_string() }
}

/// Gives each problem its position in the source.
pub(crate) fn locate_problems(problems: &[Problem], source: &str, file: &Path) -> Vec<SceneError> {
    let tree = Tree::parse(source);
    problems
        .iter()
        .map(|p| {
            let mut location = Location::file(file).field(p.field.clone());
            if let Some(offset) = tree.locate(&p.path) {
                location = location.at(Position::from_offset(source, offset));
            }
            SceneError::Invalid { location, message: p.message.clone() }
        })
        .collect()
}

/// Problems of a scene that has no source text (built in code): located by field only.
pub(crate) fn unlocated_problems(problems: &[Problem], file: &Path) -> Vec<SceneError> {
    problems
        .iter()
        .map(|p| SceneError::Invalid {
            location: Location::file(file).field(p.field.clone()),
            message: p.message.clone(),
        })
        .collect()
}

/// The scene as pretty RON text, as [`save`] writes it. `parse(&to_ron_string(s)?, …) == Ok(s)` for every scene
/// whose floats are not NaN.
pub fn to_ron_string(scene: &Scene) -> Result<String, SceneError> {
    let config = ron::ser::PrettyConfig::new().depth_limit(8).struct_names(false).indentor("    ".to_string());
    let body = ron::ser::to_string_pretty(scene, config)
        .map_err(|e| SceneError::Encode { path: "<scene>".into(), message: e.to_string() })?;
    Ok(format!("// A shafts scene, format version {}.\n{body}\n", scene.version))
}

/// Reads and parses a RON scene file, without opening its assets (see [`crate::load`] for that, which also opens
/// glTF files as scenes).
pub fn read(path: &Path) -> Result<Scene, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| SceneError::read(path, e))?;
    parse(scene_text(&bytes, path)?, path)
}

/// The text of a file given as a RON scene. A file that is recognisably something else (a glTF file, an image, an
/// IES profile) is a [`SceneError::NotScene`] that says what it looks like and what to do with it; other bytes
/// that are not UTF-8 are a syntax error at the first bad byte.
pub(crate) fn scene_text<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str, SceneError> {
    if let Some((looks_like, hint)) = looks_like(bytes) {
        return Err(SceneError::NotScene {
            location: Location::file(path).at(Position { line: 1, column: 1 }),
            looks_like,
            hint,
        });
    }
    std::str::from_utf8(bytes).map_err(|e| {
        // The valid prefix positions the first bad byte.
        let prefix = std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or("");
        SceneError::Syntax {
            location: Location::file(path).at(Position::from_offset(prefix, prefix.len())),
            message: format!("the file is not valid UTF-8 text, as RON scene files are: {e}"),
        }
    })
}

const GLTF_HINT: &str = "Scenes are RON text. Render or open the glTF file itself, named .glb or .gltf \
    (`shafts render model.glb`, `shafts-editor model.glb`), or make a scene file from it: \
    `shafts new model.glb -o scene.ron`";
const IMAGE_HINT: &str =
    "Scenes are RON text. To shine a light through this image, name it in the light's `map: Image(path: \"…\")`";
const IES_HINT: &str = "Scenes are RON text. To give a light this profile, name it in the light's \
    `map: Ies(path: \"…\")`";

/// What a file that is not a RON scene looks like, from its first bytes, and what to do with it; `None` when it
/// looks like nothing in particular.
fn looks_like(bytes: &[u8]) -> Option<(&'static str, &'static str)> {
    let text = bytes.iter().position(|b| !b.is_ascii_whitespace()).map_or(&[][..], |i| &bytes[i..]);
    let head = &text[..text.len().min(4096)];
    let contains = |needle: &[u8]| head.windows(needle.len()).any(|w| w == needle);
    if bytes.starts_with(b"glTF") {
        Some(("a binary glTF (.glb) file", GLTF_HINT))
    } else if text.starts_with(b"{") && contains(b"\"asset\"") {
        Some(("a glTF (.gltf) JSON file", GLTF_HINT))
    } else if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some(("a PNG image", IMAGE_HINT))
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some(("a JPEG image", IMAGE_HINT))
    } else if bytes.starts_with(&[0x76, 0x2F, 0x31, 0x01]) {
        Some(("an OpenEXR image", IMAGE_HINT))
    } else if bytes.starts_with(b"#?RADIANCE") || bytes.starts_with(b"#?RGBE") {
        Some(("a Radiance HDR image", IMAGE_HINT))
    } else if text.starts_with(b"IESNA") || text.starts_with(b"IES:") {
        Some(("an IES photometric profile", IES_HINT))
    } else {
        None
    }
}

/// Writes the scene to `path` atomically: the text goes to a temporary file in the same directory, which is flushed
/// to disk and then renamed over `path`. A crash or error at any point leaves either the old file or the new one,
/// never a mixture; on error the temporary file is removed. The scene is checked first: an invalid scene is not
/// written.
pub fn save(scene: &Scene, path: &Path) -> Result<(), SceneError> {
    if let Some(e) = unlocated_problems(&scene.problems(), path).into_iter().next() {
        return Err(e);
    }
    let text = to_ron_string(scene)?;
    atomic_write(path, |f| f.write_all(text.as_bytes()))
}

/// Writes a file atomically through `write`, which fills the temporary file: see [`save`].
pub fn atomic_write(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), SceneError> {
    let fail = |source| SceneError::Write { path: path.to_path_buf(), source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| fail(std::io::Error::other("the path has no file name")))?;
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".");
    let mut temp = tempfile::Builder::new().prefix(&prefix).suffix(".tmp").tempfile_in(dir).map_err(fail)?;
    // Keep the permissions of the file being replaced; a new file gets the usual rw-r--r--.
    let permissions = match std::fs::metadata(path) {
        Ok(m) => Some(m.permissions()),
        Err(_) => default_permissions(),
    };
    if let Some(permissions) = permissions {
        temp.as_file().set_permissions(permissions).map_err(fail)?;
    }
    write(temp.as_file_mut()).map_err(fail)?;
    temp.as_file_mut().flush().map_err(fail)?;
    temp.as_file().sync_all().map_err(fail)?;
    temp.persist(path).map_err(|e| fail(e.error))?;
    sync_dir(dir);
    Ok(())
}

#[cfg(unix)]
fn default_permissions() -> Option<std::fs::Permissions> {
    use std::os::unix::fs::PermissionsExt;
    Some(std::fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn default_permissions() -> Option<std::fs::Permissions> {
    None
}

/// Flushes the directory entry of the rename, where the platform allows it; failure only weakens durability, not
/// atomicity, so it is ignored.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}
