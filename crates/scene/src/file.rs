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

/// Reads and parses a scene file, without opening its assets (see [`crate::load`] for that).
pub fn read(path: &Path) -> Result<Scene, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| SceneError::read(path, e))?;
    let source = std::str::from_utf8(&bytes).map_err(|e| SceneError::Syntax {
        location: Location::file(path).at(Position::from_offset(
            // The valid prefix positions the first bad byte.
            std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or(""),
            e.valid_up_to(),
        )),
        message: format!("the file is not valid UTF-8: {e}"),
    })?;
    parse(source, path)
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
