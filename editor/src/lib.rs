#![doc = include_str!("../README.md")]

pub mod app;
pub mod assets;
pub mod automation;
pub mod camera;
pub mod default_scene;
pub mod dialogs;
pub mod document;
pub mod file_commands;
pub mod gizmo;
pub mod maps;
pub mod panels;
pub mod plots;
pub mod renderer;
pub mod save;
pub mod viewport;
pub mod viewport_image;

pub use app::{EditorApp, EditorOptions, Prefs};
pub use automation::Automation;

/// The window's wgpu setup: a new device on the best adapter (or the one `WGPU_ADAPTER_NAME` / `WGPU_BACKEND`
/// name), with the adapter's own limits and the optional features [`shafts_gpu::GpuContext::OPTIONAL_FEATURES`]
/// it supports, so that the renderer gets what it would ask for on a device of its own.
/// eframe fills in the window's display handle; tests run without one.
pub fn wgpu_setup() -> egui_wgpu::WgpuSetup {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    setup.power_preference = wgpu::PowerPreference::HighPerformance;
    setup.device_descriptor = std::sync::Arc::new(|adapter: &wgpu::Adapter| wgpu::DeviceDescriptor {
        label: Some("shafts-editor"),
        required_features: adapter.features() & shafts_gpu::GpuContext::OPTIONAL_FEATURES,
        required_limits: adapter.limits(),
        ..Default::default()
    });
    egui_wgpu::WgpuSetup::CreateNew(setup)
}
