//! Shared set-up for the renderer tests.

#![allow(dead_code)]

use shafts_render::{FrameOptions, GpuContext, Renderer};
use shafts_scene::LoadedScene;
use std::path::PathBuf;

pub fn gpu() -> GpuContext {
    GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

pub fn asset(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(path)
}

pub fn load(name: &str) -> LoadedScene {
    let path = asset(&format!("scenes/{name}.ron"));
    shafts_scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).0
}

pub fn renderer(gpu: &GpuContext, scene: &LoadedScene) -> Renderer {
    let mut r = Renderer::new(gpu.clone(), wgpu::TextureFormat::Rgba8UnormSrgb);
    r.set_scene(scene).unwrap();
    r
}

pub fn options(scene: &LoadedScene) -> FrameOptions {
    FrameOptions { shadow_resolution: 256, separate_scatter: true, ..FrameOptions::from_settings(&scene.render) }
}
