//! `shafts reference`: the ground truth of a scene ([`shafts_reference`]) written as an image.

use crate::progress::Progress;
use anyhow::Result;
use shafts_reference::{Reference, ReferenceImage, ReferenceOptions};

/// What the `reference` command did.
#[derive(Clone, Debug)]
pub struct ReferenceOutcome {
    /// The image written.
    pub output: std::path::PathBuf,
    /// The image.
    pub image: ReferenceImage,
}

/// [`Reference::render`] with a progress bar on stderr (shown after a second).
///
/// # Errors
///
/// A quadrature failure at some pixel.
pub fn render_with_progress(
    reference: &Reference<'_>,
    camera: &shafts_model::Camera,
    width: u32,
    height: u32,
) -> Result<ReferenceImage> {
    let progress = Progress::new(u64::from(height), "reference rows");
    Ok(reference.render_with_progress(camera, width, height, &|| progress.inc(1))?)
}

/// `shafts reference`: computes the reference of `args.scene` and writes it (linear EXR, or a PNG through the
/// renderer's exposure and tone curve), I_s alone with `--scatter-only`.
///
/// # Errors
///
/// A scene that does not load, a quadrature failure, or an unwritable output.
pub fn reference(args: &crate::args::ReferenceArgs) -> Result<ReferenceOutcome> {
    crate::images::ImageFormat::of(&args.output)?;
    let scene = crate::scenes::load(&args.scene)?;
    let (width, height) = crate::scenes::image_size(&scene, args.width, args.height);
    let options = ReferenceOptions {
        rel_tol: args.tolerance,
        visibility_samples: args.visibility_samples,
        ..ReferenceOptions::default()
    };
    let reference = Reference::new(&scene, options);
    let camera = scene.camera.for_image(width, height);
    let image = render_with_progress(&reference, &camera, width, height)?;
    let pixels = if args.scatter_only { image.scatter_f32() } else { image.linear_f32() };
    let exposure = shafts_render::FrameOptions::from_settings(&scene.render).exposure;
    crate::images::write_linear(&args.output, width, height, &pixels, exposure)?;
    let s = &image.stats;
    println!(
        "wrote {} ({width}×{height}{}) in {:.2} s: {} triangles, {} pixels hit a surface, {} not converged, \
         {} through a point light, {:.0} integrand evaluations per pixel",
        args.output.display(),
        if args.scatter_only { ", I_s only" } else { "" },
        s.seconds,
        s.triangles,
        s.hits,
        s.not_converged,
        s.through_light,
        s.evaluations as f64 / f64::from(width * height).max(1.0)
    );
    Ok(ReferenceOutcome { output: args.output.clone(), image })
}
