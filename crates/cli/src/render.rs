//! `shafts render`: a scene rendered headless on the GPU, written as a display PNG or a linear EXR.

use crate::args::RenderArgs;
use crate::images::{ImageFormat, display_pixel, write_exr, write_png};
use crate::scenes;
use anyhow::{Context, Result};
use shafts_render::{FrameOptions, FrameReport, GpuContext, Renderer};
use shafts_scene::Quality;
use std::path::PathBuf;

/// A headless GPU device, or an error that says which package provides a software adapter.
///
/// # Errors
///
/// No adapter (the message names `mesa-vulkan-drivers`), or a device the adapter refuses.
pub fn gpu() -> Result<GpuContext> {
    GpuContext::headless().context("shafts needs a GPU adapter for this command")
}

/// What `render` did.
#[derive(Clone, Debug)]
pub struct RenderOutcome {
    /// The image written.
    pub output: PathBuf,
    /// Its size.
    pub width: u32,
    /// Its size.
    pub height: u32,
    /// The frame's timings and statistics.
    pub report: FrameReport,
    /// The adapter it ran on.
    pub adapter: String,
    /// With `quality: Auto` (the scene's or `--auto`), the plan's summary.
    pub plan: Option<String>,
}

/// Renders `args.scene` and writes `args.output`.
///
/// - `.exr`: linear, scene-referred RGB radiance before exposure and tone mapping
///   ([`Renderer::read_linear`]), or I_s alone with `--scatter-only` ([`Renderer::read_scatter`]).
/// - `.png`: the renderer's display image (exposure, bloom if the scene asks for it, ACES filmic, sRGB); with
///   `--scatter-only`, I_s alone through the same exposure and tone curve without bloom ([`display_pixel`]).
///
/// # Errors
///
/// A scene that does not load, no GPU, a GPU error, or an unwritable output.
pub fn render(args: &RenderArgs) -> Result<RenderOutcome> {
    let format = ImageFormat::of(&args.output)?;
    let scene = scenes::load(&args.scene)?;
    let (width, height) = scenes::image_size(&scene, args.width, args.height);
    let gpu = gpu()?;
    let adapter = gpu.adapter_summary();
    let mut options = FrameOptions::from_settings(&scene.render);
    if let Some(method) = args.method {
        options.method = method;
    }
    args.quality.apply(&mut options);
    options.measure = true;
    options.separate_scatter = args.scatter_only;
    let camera = scene.camera.for_image(width, height);
    let quality = match (args.auto, scene.render.quality) {
        (Some(error), _) => Quality::Auto { error },
        (None, _) if args.method.is_some() || args.quality.sets_auto_knobs() => Quality::Manual,
        (None, quality) => quality,
    };
    let mut plan_summary = None;
    if let Quality::Auto { error } = quality {
        let plan = shafts_render::auto::plan(&scene, &camera, width, height, &options, f64::from(error));
        println!("auto quality: {} ({} pilot pixels)", plan.summary(), plan.pilot_pixels);
        plan_summary = Some(plan.summary());
        options = plan.options;
    }
    let mut renderer = Renderer::new(gpu, wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene)?;
    let mut report = renderer.render(&camera, width, height, &options)?;
    if args.timings {
        let mut frames = Vec::with_capacity(args.frames as usize);
        for _ in 0..args.frames.max(1) {
            frames.push(renderer.render(&camera, width, height, &options)?);
        }
        print!("{}", timings_table(&frames));
        report = frames.pop().context("no frame rendered")?;
    }
    let rgb = |p: Vec<[f32; 4]>| p.into_iter().map(|[r, g, b, _]| [r, g, b]).collect::<Vec<_>>();
    match (format, args.scatter_only) {
        (ImageFormat::Exr, false) => write_exr(&args.output, width, height, &rgb(renderer.read_linear()?))?,
        (ImageFormat::Exr, true) => write_exr(&args.output, width, height, &rgb(renderer.read_scatter()?))?,
        (ImageFormat::Png, false) => write_png(&args.output, width, height, &renderer.read_display()?)?,
        (ImageFormat::Png, true) => {
            let pixels: Vec<[u8; 4]> =
                rgb(renderer.read_scatter()?).into_iter().map(|p| display_pixel(p, options.exposure)).collect();
            write_png(&args.output, width, height, &pixels)?;
        }
    }
    let gpu_ms = report.gpu_ms().map_or_else(|| "no GPU timestamps".to_owned(), |ms| format!("GPU {ms:.2} ms"));
    println!(
        "wrote {} ({width}×{height}, {}{}, {gpu_ms}, CPU {:.2} ms) on {adapter}",
        args.output.display(),
        if plan_summary.is_some() { "auto" } else { options.method.name() },
        if args.scatter_only { ", I_s only" } else { "" },
        report.cpu_ms
    );
    Ok(RenderOutcome { output: args.output.clone(), width, height, report, adapter, plan: plan_summary })
}

/// Each pass's median GPU time over `frames`, the frame's total and its CPU wall time, as a table.
pub fn timings_table(frames: &[FrameReport]) -> String {
    use std::fmt::Write as _;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() { None } else { Some(v[v.len() / 2]) }
    };
    let mut names: Vec<&str> = Vec::new();
    for f in frames {
        for p in &f.passes {
            if !names.contains(&p.name) {
                names.push(p.name);
            }
        }
    }
    let mut out = format!("{:<12} {:>10}   (median of {} frames)\n", "pass", "GPU ms", frames.len());
    if names.is_empty() {
        out.push_str("(the adapter has no GPU timestamps)\n");
    }
    for name in names {
        let ms = median(
            frames.iter().map(|f| f.passes.iter().filter(|p| p.name == name).map(|p| p.milliseconds).sum()).collect(),
        );
        let _ = writeln!(out, "{name:<12} {:>10.3}", ms.unwrap_or(0.0));
    }
    if let Some(total) = median(frames.iter().filter_map(FrameReport::gpu_ms).collect()) {
        let _ = writeln!(out, "{:<12} {total:>10.3}", "GPU total");
    }
    if let Some(cpu) = median(frames.iter().map(|f| f.cpu_ms).collect()) {
        let _ = writeln!(out, "{:<12} {cpu:>10.3}", "CPU wall");
    }
    if let Some(generation) = median(frames.iter().map(|f| f.plane_generation_ms).collect()) {
        let _ = writeln!(out, "{:<12} {generation:>10.3}", "planes (CPU)");
    }
    out
}
