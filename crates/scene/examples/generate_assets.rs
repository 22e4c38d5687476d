//! Writes the generated sample assets (glTF stage, floor and sphere, the Figure 4 maps, an IES profile) into
//! `assets/` at the workspace root, or into the directory given as the first argument.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets"));
    let root = root.canonicalize().unwrap_or(root);
    for (relative, bytes) in shafts_scene::generate::generated_assets() {
        let path = root.join(&relative);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        shafts_scene::file::atomic_write(&path, |f| std::io::Write::write_all(f, &bytes))?;
        println!("wrote {} ({} bytes)", path.display(), bytes.len());
    }
    Ok(())
}
