//! Renders a scene file to a PNG: `cargo run -p shafts-render --example snapshot -- SCENE.ron OUT.png [SIZE]`.

use shafts_render::{FrameOptions, GpuContext, Renderer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(scene), Some(out)) = (args.get(1), args.get(2)) else {
        return Err("usage: snapshot SCENE.ron OUT.png [SIZE]".into());
    };
    let size: u32 = args.get(3).map_or(Ok(256), |s| s.parse())?;
    let (scene, warnings) = shafts_scene::load(scene)?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let gpu = GpuContext::headless()?;
    let mut renderer = Renderer::new(gpu, wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene)?;
    let mut options = FrameOptions { measure: true, ..FrameOptions::from_settings(&scene.render) };
    match std::env::var("SHAFTS_METHOD").as_deref() {
        Ok("raymarch") => options.method = shafts_render::Method::Raymarch,
        Ok("planes-fragment") => options.method = shafts_render::Method::PlanesFragment,
        _ => {}
    }
    if let Some(steps) = std::env::var("SHAFTS_STEPS").ok().and_then(|s| s.parse().ok()) {
        options.raymarch_steps = steps;
    }
    let camera = scene.camera.for_image(size, size);
    // The first frame compiles shaders and fills the shadow map; report a later one.
    let frames: u32 = std::env::var("SHAFTS_FRAMES").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    for _ in 1..frames.max(1) {
        renderer.render(&camera, size, size, &options)?;
    }
    let report = renderer.render(&camera, size, size, &options)?;
    eprintln!("{:?}\n{:.2} ms on the CPU clock, {:?} ms on the GPU", report.stats, report.cpu_ms, report.gpu_ms());
    for pass in &report.passes {
        eprintln!("  {:>8}: {:.2} ms", pass.name, pass.milliseconds);
    }
    let pixels = renderer.read_display()?;
    image::RgbaImage::from_raw(size, size, pixels.concat()).ok_or("bad image size")?.save(out)?;
    Ok(())
}
