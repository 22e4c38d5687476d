//! What the editor's UI tests share: a wgpu render state on the test adapter (lavapipe in CI) and a harness that
//! draws the real editor into it.

#![allow(dead_code)]

use egui_kittest::Harness;
use shafts_editor::dialogs::ScriptedDialogs;
use shafts_editor::{EditorApp, EditorOptions, Prefs};
use std::path::PathBuf;

/// A render state on the adapter the tests use. Without an adapter this fails, naming the package to install:
/// these tests never pass without a GPU.
pub fn render_state() -> egui_wgpu::RenderState {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
    assert!(
        !adapters.is_empty(),
        "{}",
        shafts_gpu::GpuError::NoAdapter { backends: format!("{:?}", wgpu::Backends::PRIMARY) }
    );
    egui_kittest::wgpu::create_render_state(shafts_editor::wgpu_setup(), egui_wgpu::RendererOptions::PREDICTABLE)
}

/// The editor on `scene` (the embedded default when `None`), answering file dialogs from `dialogs`.
pub fn app(
    scene: Option<PathBuf>,
    dialogs: &ScriptedDialogs,
    render_state: Option<egui_wgpu::RenderState>,
) -> EditorApp {
    EditorApp::new(EditorOptions {
        scene,
        dialogs: Box::new(dialogs.clone()),
        render_state,
        prefs: Prefs::default(),
        automation: None,
    })
}

/// A harness drawing the whole editor at `size` points, rendering with the app's own render state.
pub fn harness(app: EditorApp, render_state: egui_wgpu::RenderState, size: [f32; 2]) -> Harness<'static, EditorApp> {
    Harness::builder()
        .with_size(size)
        .with_max_steps(12)
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(render_state))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app)
}
