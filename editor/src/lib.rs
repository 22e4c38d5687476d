//! The shafts editor: author volumetric light setups on glTF scenes, paint illumination maps, save RON scenes.
//!
//! The application state ([`EditorApp`]) is independent of eframe's window: [`EditorApp::ui`] draws a frame into
//! any [`egui::Ui`], so the tests drive the real UI in `egui_kittest`'s harness, and `main.rs` runs it in an eframe
//! window on the wgpu renderer whose device it shares with `shafts-render`.
//!
//! | module | what |
//! |---|---|
//! | [`app`] | the application: menus, shortcuts, files, the unsaved-changes guard, automation |
//! | [`document`] | the scene, its maps, undo/redo (one step per drag) |
//! | [`viewport`] | navigation, handles, the live render as a registered texture; re-renders only on change |
//! | [`camera`] | orbit / pan / zoom / fly camera and the projection the handles use |
//! | [`gizmo`] | light handles and cone wireframes drawn with egui's painter |
//! | [`maps`] | illumination maps as pixels, the brush, the aliasing measure |
//! | [`panels`] | the side panels and status line |
//! | [`plots`] | the phase function's polar plot and the plane sum's error estimate |
//! | [`renderer`] | `shafts-render` behind the viewport's [`viewport::SceneRenderer`] |
//!
//! Conventions are the workspace's (`docs/ARCHITECTURE.md`): right-handed, +Y up, metres; angles in degrees in the
//! UI, as in scene files; intensity in candela; linear colour.

pub mod app;
pub mod assets;
pub mod camera;
pub mod default_scene;
pub mod dialogs;
pub mod document;
pub mod gizmo;
pub mod maps;
pub mod panels;
pub mod plots;
pub mod renderer;
pub mod save;
pub mod viewport;

pub use app::{Automation, EditorApp, EditorOptions, Prefs};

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
