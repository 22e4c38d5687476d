//! Where asset bytes come from: the file system, or the assets embedded in the binary.

use std::borrow::Cow;
use std::io::{self, Read};
use std::path::{Component, Path, PathBuf};

/// A source of files for the loader: scenes, glTF files and their buffers and images, maps and IES profiles.
pub trait AssetSource {
    /// The whole of the file at `path`; files over `max_bytes` fail with [`io::ErrorKind::FileTooLarge`] (or
    /// `InvalidData`) rather than being read.
    fn read(&self, path: &Path, max_bytes: u64) -> io::Result<Cow<'static, [u8]>>;
}

/// Reads from the file system.
#[derive(Clone, Copy, Debug, Default)]
pub struct FileSystem;

impl AssetSource for FileSystem {
    fn read(&self, path: &Path, max_bytes: u64) -> io::Result<Cow<'static, [u8]>> {
        let file = std::fs::File::open(path)?;
        let len = file.metadata()?.len();
        if len > max_bytes {
            return Err(too_large(len, max_bytes));
        }
        let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
        // A file that grows while being read is still capped.
        file.take(max_bytes.saturating_add(1)).read_to_end(&mut bytes)?;
        if bytes.len() as u64 > max_bytes {
            return Err(too_large(bytes.len() as u64, max_bytes));
        }
        Ok(Cow::Owned(bytes))
    }
}

pub(crate) fn too_large(len: u64, max: u64) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, format!("the file is {len} bytes, over the {max}-byte limit"))
}

/// `relative` resolved against the directory of `base` (a file). Absolute paths stay as they are.
pub fn resolve(base: &Path, relative: &str) -> PathBuf {
    match base.parent() {
        Some(dir) => dir.join(relative),
        None => PathBuf::from(relative),
    }
}

/// `path` relative to `base` (a directory) when it lies inside it or near it, with `/` separators; otherwise the
/// absolute path. Scene files store asset paths this way.
pub fn relative_to(path: &Path, base: &Path) -> String {
    let path = absolute(path);
    let base = absolute(base);
    let p: Vec<_> = path.components().collect();
    let b: Vec<_> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    // Different roots (drives), or nothing but the root in common: keep it absolute.
    if common <= 1 {
        return path.to_string_lossy().replace('\\', "/");
    }
    let mut parts: Vec<String> = std::iter::repeat_n("..".to_owned(), b.len() - common).collect();
    parts.extend(p[common..].iter().map(|c| c.as_os_str().to_string_lossy().into_owned()));
    parts.join("/")
}

fn absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(path)).unwrap_or_else(|_| path.to_path_buf())
    };
    // Lexical clean-up of `.` and `..`.
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// `path` with `.` and `..` components removed lexically, as a `/`-separated string: the key of an embedded file.
pub(crate) fn normalize(path: &Path) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir | Component::RootDir | Component::Prefix(_) => {}
            Component::ParentDir => {
                parts.pop();
            }
            Component::Normal(s) => parts.push(s.to_string_lossy().into_owned()),
        }
    }
    parts.join("/")
}

/// Decodes standard or URL-safe base64, with or without padding. `None` when it is neither.
pub(crate) fn base64_decode(text: &str) -> Option<Vec<u8>> {
    use base64::Engine as _;
    use base64::engine::{DecodePaddingMode, GeneralPurpose, GeneralPurposeConfig};
    const CONFIG: GeneralPurposeConfig =
        GeneralPurposeConfig::new().with_decode_padding_mode(DecodePaddingMode::Indifferent);
    const STANDARD: GeneralPurpose = GeneralPurpose::new(&base64::alphabet::STANDARD, CONFIG);
    const URL_SAFE: GeneralPurpose = GeneralPurpose::new(&base64::alphabet::URL_SAFE, CONFIG);
    STANDARD.decode(text).or_else(|_| URL_SAFE.decode(text)).ok()
}

/// Encodes standard base64 with padding.
pub(crate) fn base64_encode(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// Decodes `%XX` escapes in a URI (a `%` without two hex digits stays as written); `None` when the result is not
/// UTF-8.
pub(crate) fn percent_decode(uri: &str) -> Option<String> {
    percent_encoding::percent_decode_str(uri).decode_utf8().ok().map(std::borrow::Cow::into_owned)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths() {
        assert_eq!(relative_to(Path::new("/a/b/c.glb"), Path::new("/a/b")), "c.glb");
        assert_eq!(relative_to(Path::new("/a/x/c.glb"), Path::new("/a/b")), "../x/c.glb");
        assert_eq!(relative_to(Path::new("/a/b/./m/../c.png"), Path::new("/a/b/")), "c.png");
        assert_eq!(relative_to(Path::new("/z/c.glb"), Path::new("/a/b")), "/z/c.glb");
    }

    #[test]
    fn base64_round_trips() {
        for len in 0..40 {
            let bytes: Vec<u8> = (0..len).map(|i| (i * 37 + 11) as u8).collect();
            let text = base64_encode(&bytes);
            assert_eq!(text.len() % 4, 0);
            assert_eq!(base64_decode(&text).unwrap(), bytes);
            assert_eq!(base64_decode(text.trim_end_matches('=')).unwrap(), bytes);
        }
        assert_eq!(base64_encode(b"Man"), "TWFu");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert!(base64_decode("TW!u").is_none());
        assert_eq!(base64_decode("-_-_").unwrap(), base64_decode("+/+/").unwrap());
        assert!(base64_decode("T").is_none());
    }

    #[test]
    fn paths_normalize_and_decode() {
        assert_eq!(normalize(Path::new("scenes/../gltf/./stage.gltf")), "gltf/stage.gltf");
        assert_eq!(normalize(&resolve(Path::new("scenes/a.ron"), "../maps/m.png")), "maps/m.png");
        assert_eq!(percent_decode("my%20file.bin").unwrap(), "my file.bin");
        assert_eq!(percent_decode("bad%zz").unwrap(), "bad%zz");
        assert_eq!(percent_decode("cut%2").unwrap(), "cut%2");
        assert!(percent_decode("%FF").is_none());
    }

    #[test]
    fn file_system_reads_respect_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, [1u8; 100]).unwrap();
        assert_eq!(FileSystem.read(&p, 100).unwrap().len(), 100);
        assert!(FileSystem.read(&p, 99).is_err());
        assert!(FileSystem.read(&dir.path().join("missing"), 100).is_err());
    }
}
