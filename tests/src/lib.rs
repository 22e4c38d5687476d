//! What the end-to-end tests of shafts share: the GPU (failing loudly without one), the sample scenes, one error
//! metric, and golden-image comparison.
//!
//! The tests themselves are in `tests/tests/`: `golden.rs` (the display image of the paper's Figure 6 scenes against
//! committed images, and finiteness by every method) and `commands.rs` (every `shafts` command through the library
//! functions the binary calls, and the renderer against `shafts reference`).
//!
//! ```
//! let scene = shafts_tests::load("benchmark");
//! assert_eq!(scene.lights.len(), 1);
//! let same = vec![[0.5f32, 0.25, 1.0]; 4];
//! let truth = vec![glam::DVec3::new(0.5, 0.25, 1.0); 4];
//! assert_eq!(shafts_tests::compare(&same, &truth).rel_rmse, 0.0);
//! ```

pub use shafts_cli::metrics::{ErrorMetrics, compare};
use shafts_render::{GpuContext, Renderer};
use shafts_scene::LoadedScene;
use std::path::{Path, PathBuf};

/// The GPU the tests render on. Without an adapter this panics with the GPU error, which names the package to
/// install (`mesa-vulkan-drivers`): these tests never pass without a GPU.
pub fn gpu() -> GpuContext {
    shafts_cli::render::gpu().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e:#}"))
}

/// A file under the repository's `assets/`.
pub fn asset(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets").join(path)
}

/// The path of the sample scene `name` (`assets/scenes/NAME.ron`).
pub fn scene_file(name: &str) -> PathBuf {
    asset(&format!("scenes/{name}.ron"))
}

/// The sample scene `name` with its assets; panics with the loader's error.
pub fn load(name: &str) -> LoadedScene {
    let path = scene_file(name);
    shafts_scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).0
}

/// A renderer on `gpu` holding `scene`, its display image sRGB.
pub fn renderer(gpu: &GpuContext, scene: &LoadedScene) -> Renderer {
    let mut r = Renderer::new(gpu.clone(), wgpu::TextureFormat::Rgba8UnormSrgb);
    r.set_scene(scene).unwrap_or_else(|e| panic!("{}: {e}", scene.path.display()));
    r
}

/// The value of a command, or a panic with its whole error chain.
pub fn ok<T, E: Into<anyhow::Error>>(r: Result<T, E>) -> T {
    r.map_err(Into::into).unwrap_or_else(|e: anyhow::Error| panic!("{e:#}"))
}

/// An EXR file's size and RGB pixels, row by row from the top.
pub fn exr(path: &Path) -> (u32, u32, Vec<[f32; 3]>) {
    let image = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb32f();
    (image.width(), image.height(), image.pixels().map(|p| p.0).collect())
}

/// How closely an image must match its golden image: per pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoldenTolerance {
    /// Levels of 255 by which a channel may differ (rounding of the display image).
    pub levels: u8,
    /// The fraction of pixels that may differ by more (rasterisation of silhouettes).
    pub differing: f64,
}

/// Compares `actual` with the golden image at `golden`. On a mismatch it writes `{tag}-actual.png` and
/// `{tag}-difference.png` (differences × 16) beside the golden image and says what differs and where they are.
///
/// # Panics
///
/// When the golden image cannot be read (naming `SHAFTS_UPDATE_GOLDEN=1`, which writes it), or has another size.
pub fn compare_golden(
    golden: &Path,
    tag: &str,
    actual: &image::RgbaImage,
    tolerance: GoldenTolerance,
) -> Result<(), String> {
    let reference = image::open(golden)
        .unwrap_or_else(|e| panic!("{}: {e} (run with SHAFTS_UPDATE_GOLDEN=1 to create it)", golden.display()))
        .to_rgba8();
    assert_eq!(reference.dimensions(), actual.dimensions(), "{}", golden.display());
    let (w, h) = actual.dimensions();
    let mut differing = 0usize;
    let mut largest = 0u8;
    let mut difference = image::RgbaImage::new(w, h);
    for ((a, b), d) in actual.pixels().zip(reference.pixels()).zip(difference.pixels_mut()) {
        let diff = |c: usize| a[c].abs_diff(b[c]);
        let worst = diff(0).max(diff(1)).max(diff(2));
        largest = largest.max(worst);
        differing += usize::from(worst > tolerance.levels);
        *d = image::Rgba([diff(0).saturating_mul(16), diff(1).saturating_mul(16), diff(2).saturating_mul(16), 255]);
    }
    let fraction = differing as f64 / f64::from(w * h);
    if fraction <= tolerance.differing {
        return Ok(());
    }
    let dir = golden.parent().unwrap_or(Path::new("."));
    let actual_path = dir.join(format!("{tag}-actual.png"));
    let difference_path = dir.join(format!("{tag}-difference.png"));
    actual.save(&actual_path).map_err(|e| format!("{}: {e}", actual_path.display()))?;
    difference.save(&difference_path).map_err(|e| format!("{}: {e}", difference_path.display()))?;
    Err(format!(
        "{tag}: {differing} pixels ({:.2}%) differ from the golden image by more than {}/255 (up to {largest}/255); \
         wrote {} and {}",
        100.0 * fraction,
        tolerance.levels,
        actual_path.display(),
        difference_path.display()
    ))
}
