//! `shafts-editor [SCENE.ron] [--frames N] [--screenshot out.png]`: the shafts editor in a window.

use anyhow::{Context as _, bail};
use clap::Parser;
use shafts_editor::{Automation, EditorApp, EditorOptions, Prefs};
use std::path::PathBuf;

/// The shafts editor: author volumetric light setups on glTF scenes, paint illumination maps, save RON scenes.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// A scene file (RON) or a glTF file (.gltf, .glb) to open; without one the editor opens its embedded default
    /// scene.
    scene: Option<PathBuf>,
    /// Run this many frames, then exit (with --screenshot, after saving a screenshot of the window).
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Save a screenshot of the window as PNG after --frames frames (default 10) and exit; fails when the
    /// screenshot or its viewport is blank.
    #[arg(long, value_name = "PNG")]
    screenshot: Option<PathBuf>,
    /// With --frames: after a few frames, drag the first light for N frames as a handle drag would (the preview
    /// quality), release it, and print each drag frame's time and how long the full-quality render took after
    /// the release.
    #[arg(long, value_name = "N")]
    drag: Option<u64>,
    /// The window's size in points, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1280x800", value_parser = parse_size)]
    size: [f32; 2],
}

fn parse_size(s: &str) -> Result<[f32; 2], String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or("expected WIDTHxHEIGHT, e.g. 1280x800")?;
    let parse = |v: &str| v.trim().parse::<f32>().ok().filter(|v| *v >= 200.0 && *v <= 16384.0);
    Ok([parse(w).ok_or("bad width")?, parse(h).ok_or("bad height")?])
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if let Some(scene) = &args.scene
        && !scene.exists()
    {
        bail!("{}: no such scene file", scene.display());
    }
    let automation = match (args.frames, &args.screenshot, args.drag) {
        (None, None, None) => None,
        (frames, screenshot, drag) => {
            let automation = Automation::new(frames.unwrap_or(10), screenshot.clone());
            Some(match drag {
                Some(n) => automation.with_drag(n),
                None => automation,
            })
        }
    };
    let result = automation.as_ref().map(|a| a.result.clone());
    if let Some(a) = &automation {
        a.spawn_watchdog();
    }
    let mut wgpu_options =
        egui_wgpu::WgpuConfiguration { wgpu_setup: shafts_editor::wgpu_setup(), ..Default::default() };
    // Fifo waits for the compositor; under automation the frames should run as fast as they render.
    if automation.is_some() {
        wgpu_options.surface.present_mode = wgpu::PresentMode::AutoNoVsync;
    }
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        wgpu_options,
        viewport: egui::ViewportBuilder::default()
            .with_title("shafts editor")
            .with_inner_size(args.size)
            .with_min_inner_size([640.0, 400.0])
            .with_drag_and_drop(true),
        // The scene file is the document; eframe's storage holds only preferences (recent files, brush).
        persist_window: automation.is_none(),
        ..Default::default()
    };
    let scene = args.scene.clone();
    eframe::run_native(
        "shafts-editor",
        options,
        Box::new(move |cc| {
            let prefs: Prefs =
                cc.storage.and_then(|s| eframe::get_value(s, shafts_editor::app::PREFS_KEY)).unwrap_or_default();
            Ok(Box::new(EditorApp::new(EditorOptions {
                scene,
                dialogs: Box::new(shafts_editor::dialogs::NativeDialogs),
                render_state: cc.wgpu_render_state.clone(),
                prefs,
                automation,
            })))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window could not run: {e}"))
    .context(
        "the editor needs a GPU adapter (on a machine without a GPU install Mesa's software Vulkan driver: \
         apt-get install mesa-vulkan-drivers) and a display (X11 or Wayland; xvfb-run for a virtual one)",
    )?;
    if let Some(result) = result {
        let outcome = result.lock().unwrap_or_else(|e| e.into_inner()).take();
        match outcome {
            Some(Ok(description)) => println!("shafts-editor: {description}"),
            Some(Err(e)) => bail!("{e}"),
            None => bail!("the window closed before the automated frames finished"),
        }
    }
    Ok(())
}
