//! File dialogs behind a trait, so that tests can answer them: [`NativeDialogs`] opens the desktop's dialogs (rfd,
//! through the XDG desktop portal on Linux); [`ScriptedDialogs`] answers from a queue.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// What a dialog is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// Open a `.ron` scene.
    OpenScene,
    /// Save a `.ron` scene.
    SaveScene,
    /// Open a `.gltf` / `.glb` file.
    OpenGltf,
    /// Import an illumination map: PNG, JPEG, EXR, HDR or IES.
    OpenMap,
    /// Save an illumination map as PNG or EXR.
    SaveMap,
    /// Save a rendered image as PNG or EXR.
    SaveRender,
}

impl FileKind {
    /// Whether the dialog picks a file to write.
    pub fn is_save(self) -> bool {
        matches!(self, FileKind::SaveScene | FileKind::SaveMap | FileKind::SaveRender)
    }

    /// The dialog's title.
    pub fn title(self) -> &'static str {
        match self {
            FileKind::OpenScene => "Open scene",
            FileKind::SaveScene => "Save scene as",
            FileKind::OpenGltf => "Open glTF",
            FileKind::OpenMap => "Import illumination map",
            FileKind::SaveMap => "Save illumination map",
            FileKind::SaveRender => "Render to file",
        }
    }

    /// Filters: a name and the extensions it accepts.
    pub fn filters(self) -> &'static [(&'static str, &'static [&'static str])] {
        match self {
            FileKind::OpenScene | FileKind::SaveScene => &[("shafts scene", &["ron"])],
            FileKind::OpenGltf => &[("glTF", &["gltf", "glb"])],
            FileKind::OpenMap => &[
                ("Illumination maps", &["png", "jpg", "jpeg", "exr", "hdr", "ies"]),
                ("Images", &["png", "jpg", "jpeg", "exr", "hdr"]),
                ("IES profiles", &["ies"]),
            ],
            FileKind::SaveMap | FileKind::SaveRender => &[("PNG", &["png"]), ("OpenEXR", &["exr"])],
        }
    }
}

/// A request for a path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileRequest {
    /// What for.
    pub kind: FileKind,
    /// The folder to start in.
    pub directory: Option<PathBuf>,
    /// The suggested file name, for saving.
    pub file_name: Option<String>,
}

/// Something that asks the user for paths.
pub trait Dialogs {
    /// A path, or `None` when the user cancels.
    fn pick(&mut self, request: &FileRequest) -> Option<PathBuf>;
}

/// The desktop's own file dialogs (blocking).
#[derive(Debug, Default)]
pub struct NativeDialogs;

impl Dialogs for NativeDialogs {
    fn pick(&mut self, request: &FileRequest) -> Option<PathBuf> {
        let mut dialog = rfd::FileDialog::new().set_title(request.kind.title());
        for (name, extensions) in request.kind.filters() {
            dialog = dialog.add_filter(*name, extensions);
        }
        if let Some(dir) = request.directory.as_deref().filter(|d| d.is_dir()) {
            dialog = dialog.set_directory(dir);
        }
        if let Some(name) = &request.file_name {
            dialog = dialog.set_file_name(name);
        }
        if request.kind.is_save() { dialog.save_file() } else { dialog.pick_file() }
    }
}

/// Answers dialogs from a queue, and records what was asked: for tests and automation. An empty queue answers
/// "cancel".
#[derive(Clone, Debug, Default)]
pub struct ScriptedDialogs {
    answers: Arc<Mutex<VecDeque<Option<PathBuf>>>>,
    asked: Arc<Mutex<Vec<FileRequest>>>,
}

impl ScriptedDialogs {
    /// An empty script.
    pub fn new() -> Self {
        Self::default()
    }

    /// Queues the answer to the next dialog (`None` cancels it). Clones share the queue.
    pub fn answer(&self, path: Option<&Path>) {
        self.answers.lock().unwrap_or_else(|e| e.into_inner()).push_back(path.map(Path::to_path_buf));
    }

    /// The requests made so far.
    pub fn asked(&self) -> Vec<FileRequest> {
        self.asked.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

impl Dialogs for ScriptedDialogs {
    fn pick(&mut self, request: &FileRequest) -> Option<PathBuf> {
        self.asked.lock().unwrap_or_else(|e| e.into_inner()).push(request.clone());
        self.answers.lock().unwrap_or_else(|e| e.into_inner()).pop_front().flatten()
    }
}

/// The extension of `path`, lower-case.
pub fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

/// `path` with `extension` when it has none of `accepted`.
pub fn with_extension(path: PathBuf, accepted: &[&str], extension: &str) -> PathBuf {
    match self::extension(&path) {
        Some(e) if accepted.contains(&e.as_str()) => path,
        _ => {
            let mut s = path.into_os_string();
            s.push(".");
            s.push(extension);
            PathBuf::from(s)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extensions_are_added_when_missing() {
        assert_eq!(with_extension("a/b".into(), &["ron"], "ron"), PathBuf::from("a/b.ron"));
        assert_eq!(with_extension("a/b.RON".into(), &["ron"], "ron"), PathBuf::from("a/b.RON"));
        assert_eq!(with_extension("a/b.txt".into(), &["png", "exr"], "png"), PathBuf::from("a/b.txt.png"));
    }

    #[test]
    fn scripted_dialogs_answer_in_order_and_record() {
        let script = ScriptedDialogs::new();
        script.answer(Some(Path::new("/tmp/x.ron")));
        let mut d = script.clone();
        let req = FileRequest { kind: FileKind::SaveScene, directory: None, file_name: None };
        assert_eq!(d.pick(&req), Some(PathBuf::from("/tmp/x.ron")));
        assert_eq!(d.pick(&req), None);
        assert_eq!(script.asked().len(), 2);
    }
}
