//! Atomic saves: an interrupted save never damages the previous file.

use shafts_scene::file::atomic_write;
use shafts_scene::{Scene, SceneError, read, save};
use std::io::Write;
use std::path::Path;

fn scene(description: &str) -> Scene {
    Scene { description: description.into(), ..Scene::default() }
}

/// The directory's entries other than `keep`.
fn others(dir: &Path, keep: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != keep)
        .collect();
    names.sort();
    names
}

#[test]
fn save_writes_and_replaces() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    save(&scene("first"), &path).unwrap();
    assert_eq!(read(&path).unwrap(), scene("first"));
    save(&scene("second"), &path).unwrap();
    assert_eq!(read(&path).unwrap(), scene("second"));
    assert!(others(dir.path(), "s.ron").is_empty(), "temporary files left: {:?}", others(dir.path(), "s.ron"));
}

#[test]
fn a_write_that_fails_midway_leaves_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    save(&scene("old"), &path).unwrap();
    let before = std::fs::read(&path).unwrap();
    let e = atomic_write(&path, |f| {
        f.write_all(b"(version: 1, descr")?;
        Err(std::io::Error::other("disk full (simulated)"))
    })
    .unwrap_err();
    assert!(matches!(e, SceneError::Write { .. }), "{e:?}");
    assert!(e.to_string().contains("disk full"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert_eq!(read(&path).unwrap(), scene("old"));
    assert!(others(dir.path(), "s.ron").is_empty(), "{:?}", others(dir.path(), "s.ron"));
}

#[test]
fn a_panic_midway_leaves_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    save(&scene("old"), &path).unwrap();
    let result = std::panic::catch_unwind(|| {
        let _ = atomic_write(&path, |f| {
            f.write_all(b"(version: 1, descr").unwrap();
            panic!("simulated crash while writing");
        });
    });
    assert!(result.is_err());
    assert_eq!(read(&path).unwrap(), scene("old"));
}

/// Run in a child process by `a_killed_process_leaves_the_old_file`: writes half a file, then aborts the process
/// before the rename, as a crash or power cut would.
#[test]
#[ignore = "run as a child process by a_killed_process_leaves_the_old_file"]
fn crash_helper() {
    let Ok(target) = std::env::var("SHAFTS_SCENE_CRASH_TARGET") else { return };
    let _ = atomic_write(Path::new(&target), |f| {
        f.write_all(b"(version: 1, description: \"new but cut sh")?;
        f.sync_all()?;
        std::process::abort();
    });
}

#[test]
fn a_killed_process_leaves_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    save(&scene("old"), &path).unwrap();
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "crash_helper", "--test-threads=1"])
        .env("SHAFTS_SCENE_CRASH_TARGET", &path)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(!status.success(), "the helper should have aborted");
    // The old file is whole; the half-written temporary file is still there, as after a real crash.
    assert_eq!(read(&path).unwrap(), scene("old"));
    let leftovers = others(dir.path(), "s.ron");
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
    assert!(leftovers[0].starts_with(".s.ron.") && leftovers[0].ends_with(".tmp"), "{leftovers:?}");
    // A later save works regardless.
    save(&scene("after"), &path).unwrap();
    assert_eq!(read(&path).unwrap(), scene("after"));
}

#[test]
fn invalid_scenes_are_not_saved() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    save(&scene("old"), &path).unwrap();
    let mut bad = scene("bad");
    bad.medium.extinction = -1.0;
    let e = save(&bad, &path).unwrap_err();
    assert!(e.to_string().contains("medium.extinction"), "{e}");
    assert_eq!(read(&path).unwrap(), scene("old"));
}

#[test]
fn saving_into_a_missing_directory_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let e = save(&scene("x"), &dir.path().join("no/such/dir/s.ron")).unwrap_err();
    assert!(matches!(e, SceneError::Write { .. }), "{e:?}");
}

#[cfg(unix)]
#[test]
fn permissions_are_kept() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    save(&scene("old"), &path).unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o644);
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
    save(&scene("new"), &path).unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o640);
}
