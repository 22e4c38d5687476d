//! The 3D viewport: camera navigation, the light handles, and the live render, drawn into egui's render pass by a
//! paint callback ([`crate::viewport_image`]).
//!
//! The renderer sits behind [`SceneRenderer`], so that the viewport knows nothing of its passes. The viewport renders
//! only when something changed: the document's generation, the view, or the viewport's size in pixels.

use crate::camera::{Projector, ViewCamera};
use crate::document::Document;
use crate::gizmo::Gizmo;
use egui::{Color32, Rect};
use glam::{Vec2, Vec3};
use shafts_scene::{Camera, LoadedScene};
use std::sync::{Arc, Mutex};

/// What one rendered frame cost and what it skipped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// CPU time to record and submit the frame, milliseconds.
    pub cpu_ms: f32,
    /// GPU time of the frame from timestamp queries, milliseconds, where the adapter has them.
    pub gpu_ms: Option<f32>,
    /// Sampling planes drawn, all lights together.
    pub planes_drawn: u32,
    /// Sampling planes culled (outside the lights' volumes).
    pub planes_skipped: u32,
    /// The passes skipped this frame, by name (a shadow pass with no caster, a scattering pass out of view…).
    pub passes_skipped: Vec<String>,
    /// The plane spacing used, metres, when the renderer reports it.
    pub plane_spacing: Option<f32>,
    /// With `quality: Auto`, what the renderer chose and the error it predicts; `None` otherwise and for previews.
    pub quality_plan: Option<String>,
    /// With manual quality and a map that may alias between planes, the relative RMSE of I_s predicted for the
    /// current settings (`shafts_render::auto::predict`); `None` otherwise and for previews.
    pub predicted_error: Option<f32>,
}

/// An image rendered to be written to a file.
#[derive(Clone, Debug)]
pub enum RenderedImage {
    /// Tone-mapped, sRGB-encoded RGBA8, row by row from the top.
    Display {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// `width × height × 4` bytes.
        rgba: Vec<u8>,
    },
    /// Linear, scene-referred RGB (before exposure and tone mapping).
    Linear {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// `width × height` texels.
        rgb: Vec<[f32; 3]>,
    },
}

/// The renderer the viewport drives: `shafts-render`'s façade behind a small interface.
pub trait SceneRenderer {
    /// Takes a new version of the scene (lights, maps, medium, settings, geometry).
    fn set_scene(&mut self, scene: &LoadedScene) -> Result<(), String>;
    /// Renders a frame for `camera` at `size` pixels into the display texture.
    /// Renders a frame; `preview` asks for the reduced quality the viewport shows while something is dragged.
    fn render(&mut self, camera: &Camera, size: [u32; 2], preview: bool) -> Result<FrameStats, String>;
    /// The display texture, tone-mapped, in a format egui can sample (sRGB RGBA8); `None` before the first frame.
    fn display(&self) -> Option<wgpu::Texture>;
    /// Renders the current scene at `size` for a file: tone-mapped (`linear` false) or scene-referred.
    fn render_image(&mut self, camera: &Camera, size: [u32; 2], linear: bool) -> Result<RenderedImage, String>;
}

/// Errors the device reported outside any error scope, and whether it was lost: filled by wgpu's callbacks.
#[derive(Clone, Debug, Default)]
pub struct DeviceHealth {
    inner: Arc<Mutex<DeviceHealthInner>>,
}

#[derive(Debug, Default)]
struct DeviceHealthInner {
    errors: Vec<String>,
    lost: Option<String>,
}

impl DeviceHealth {
    /// Installs the callbacks on `device`. wgpu's default handler panics on an uncaptured error; this one records
    /// it for the UI instead.
    pub fn watch(device: &wgpu::Device) -> Self {
        let health = Self::default();
        let errors = health.inner.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut inner = errors.lock().unwrap_or_else(|p| p.into_inner());
            if inner.errors.len() < 100 {
                inner.errors.push(e.to_string());
            }
        }));
        let lost = health.inner.clone();
        device.set_device_lost_callback(move |reason, message| {
            lost.lock().unwrap_or_else(|p| p.into_inner()).lost = Some(format!("{reason:?}: {message}"));
        });
        health
    }

    /// The errors reported since the last call.
    pub fn take_errors(&self) -> Vec<String> {
        std::mem::take(&mut self.inner.lock().unwrap_or_else(|p| p.into_inner()).errors)
    }

    /// Why the device was lost, if it was.
    pub fn lost(&self) -> Option<String> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner()).lost.clone()
    }
}

/// The GPU side of the viewport.
pub struct GpuViewport {
    render_state: egui_wgpu::RenderState,
    renderer: Box<dyn SceneRenderer>,
    image: crate::viewport_image::ViewportImagePass,
    /// The display texture the image is bound to, and its bind group.
    bound: Option<(wgpu::Texture, wgpu::BindGroup)>,
    /// Set when the renderer panicked: it is not called again.
    broken: Option<String>,
    /// The device's error callbacks.
    pub health: DeviceHealth,
}

impl GpuViewport {
    /// Wraps a renderer on `render_state`'s device.
    pub fn new(render_state: egui_wgpu::RenderState, renderer: Box<dyn SceneRenderer>) -> Self {
        let health = DeviceHealth::watch(&render_state.device);
        let image = crate::viewport_image::ViewportImagePass::new(&render_state.device, render_state.target_format);
        Self { render_state, renderer, image, bound: None, broken: None, health }
    }

    /// The renderer.
    pub fn renderer_mut(&mut self) -> &mut dyn SceneRenderer {
        self.renderer.as_mut()
    }

    /// Binds the image to the renderer's display texture, when that texture is new (the first frame, a resize).
    fn bind_display(&mut self) {
        let Some(texture) = self.renderer.display() else { return };
        if self.bound.as_ref().is_some_and(|(bound, _)| *bound == texture) {
            return;
        }
        let group = self.image.bind(&self.render_state.device, &texture);
        self.bound = Some((texture, group));
    }

    /// The paint callback that draws the last render over `rect`, once there is one.
    fn image_callback(&self, rect: Rect) -> Option<egui::PaintCallback> {
        self.bound.as_ref().map(|(_, group)| self.image.callback(rect, group))
    }
}

/// What a rendered frame depended on: when none of it changes, the viewport does not render.
#[derive(Clone, Debug, PartialEq)]
struct RenderKey {
    generation: u64,
    camera: ViewCamera,
    size: [u32; 2],
    preview: bool,
}

/// The viewport's state.
pub struct Viewport {
    /// The view.
    pub camera: ViewCamera,
    /// Light handles.
    pub gizmo: Gizmo,
    /// Fog volume handles.
    pub volume_gizmo: crate::gizmo::VolumeGizmo,
    /// Fly mode: WASD (and Q/E) move, dragging looks around.
    pub fly_mode: bool,
    /// The GPU renderer, when there is a device.
    pub gpu: Option<GpuViewport>,
    /// The last frame's statistics.
    pub stats: Option<FrameStats>,
    /// The last GPU or render error, shown over the viewport.
    pub error: Option<String>,
    /// Frames rendered so far.
    pub frames_rendered: u64,
    /// Wall time of the last render call (recording, submission and, where the GPU is timed, the wait for it), ms.
    pub last_render_ms: Option<f64>,
    /// Whether the last frame rendered was a preview.
    pub last_was_preview: bool,
    last: Option<RenderKey>,
    scene_generation: Option<u64>,
    size_px: [u32; 2],
    rect: Rect,
}

/// What the viewport asks the app to do after its frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ViewportOutput {
    /// The user pressed F over the viewport.
    pub frame_selection: bool,
}

impl Viewport {
    /// A viewport on `camera`, with an optional GPU renderer.
    pub fn new(camera: ViewCamera, gpu: Option<GpuViewport>) -> Self {
        Self {
            camera,
            gizmo: Gizmo::default(),
            volume_gizmo: crate::gizmo::VolumeGizmo::default(),
            fly_mode: false,
            gpu,
            stats: None,
            error: None,
            frames_rendered: 0,
            last_render_ms: None,
            last_was_preview: false,
            last: None,
            scene_generation: None,
            size_px: [0, 0],
            rect: Rect::NOTHING,
        }
    }

    /// The viewport's rectangle on screen during the last frame.
    pub fn rect(&self) -> Rect {
        self.rect
    }

    /// The size the viewport renders at, in physical pixels.
    pub fn size_px(&self) -> [u32; 2] {
        self.size_px
    }

    /// Lays out the viewport in `ui`'s remaining space: the last render, the handles, navigation.
    pub fn ui(&mut self, ui: &mut egui::Ui, doc: &mut Document) -> ViewportOutput {
        let mut output = ViewportOutput::default();
        let rect = ui.available_rect_before_wrap();
        self.rect = rect;
        let ppp = ui.ctx().pixels_per_point();
        self.size_px = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag()).accessible_name("3D viewport");
        let painter = ui.painter_at(rect);
        // The rendered image is opaque and covers the rect: the background only shows without one (each full
        // layer egui draws costs about 17 ms here at 960×540 on lavapipe).
        match self.gpu.as_ref().and_then(|g| g.image_callback(rect)) {
            Some(image) if self.error.is_none() || self.frames_rendered > 0 => {
                painter.add(image);
            }
            _ => {
                painter.rect_filled(rect, 0.0, Color32::from_gray(18));
            }
        }
        if self.gpu.is_none() {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "No GPU renderer: the scene can still be edited and saved",
                egui::FontId::proportional(14.0),
                Color32::from_gray(170),
            );
        }

        let projector = Projector::new(&self.camera, rect);
        let selected = doc.selected;
        crate::gizmo::draw_fog_volumes(&ui.painter_at(projector.rect), &projector, &doc.scene.medium.volumes);
        let gizmo = self.gizmo.ui(ui, &response, &projector, &mut doc.scene.lights, selected);
        if let Some(i) = gizmo.clicked_light {
            doc.selected = Some(i);
        }
        // A light's handle wins; otherwise a volume's may take the drag.
        let volume_dragging =
            !gizmo.dragging && self.volume_gizmo.ui(ui, &response, &projector, &mut doc.scene.medium.volumes);
        if !gizmo.dragging && !volume_dragging {
            self.navigate(ui, &response);
        }
        if response.hovered() && ui.input(|i| i.key_pressed(egui::Key::F)) && !ui.ctx().egui_wants_keyboard_input() {
            output.frame_selection = true;
        }
        if let Some(error) = &self.error {
            let banner =
                Rect::from_min_size(rect.left_top() + egui::vec2(8.0, 8.0), egui::vec2(rect.width() - 16.0, 0.0));
            let galley = painter.layout(
                format!("GPU error: {error}\nThe scene stays editable and can be saved."),
                egui::FontId::proportional(13.0),
                Color32::from_rgb(255, 140, 120),
                banner.width(),
            );
            let bg = Rect::from_min_size(banner.min, galley.size() + egui::vec2(12.0, 8.0));
            painter.rect_filled(bg, 4.0, Color32::from_black_alpha(200));
            painter.galley(bg.min + egui::vec2(6.0, 4.0), galley, Color32::WHITE);
        }
        if rect.width() > 600.0 && rect.height() > 200.0 {
            painter.text(
                rect.left_bottom() + egui::vec2(8.0, -6.0),
                egui::Align2::LEFT_BOTTOM,
                "drag: orbit · shift/middle drag: pan · scroll: zoom · right drag + WASD: fly · F: frame",
                egui::FontId::proportional(11.0),
                Color32::from_white_alpha(70),
            );
        }
        if self.fly_mode || response.dragged_by(egui::PointerButton::Secondary) {
            painter.text(
                rect.right_top() + egui::vec2(-8.0, 8.0),
                egui::Align2::RIGHT_TOP,
                "FLY  WASD move · Q/E down/up · Shift faster",
                egui::FontId::monospace(12.0),
                Color32::from_rgb(140, 200, 255),
            );
        }
        output
    }

    fn navigate(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let (shift, dt) = ui.input(|i| (i.modifiers.shift, i.stable_dt.clamp(0.0, 0.1)));
        let delta = response.drag_delta();
        let delta = Vec2::new(delta.x, delta.y);
        let flying = self.fly_mode || response.dragged_by(egui::PointerButton::Secondary);
        if response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary) && shift && !self.fly_mode)
        {
            self.camera.pan(delta, self.rect.height());
        } else if flying
            && (response.dragged_by(egui::PointerButton::Secondary)
                || response.dragged_by(egui::PointerButton::Primary))
        {
            self.camera.look(delta);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            self.camera.orbit(delta);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom(scroll / 50.0);
            }
        }
        if flying && !ui.ctx().egui_wants_keyboard_input() {
            let key = |k| ui.input(|i| i.key_down(k));
            let mut motion = Vec3::ZERO;
            motion.z += f32::from(key(egui::Key::W)) - f32::from(key(egui::Key::S));
            motion.x += f32::from(key(egui::Key::D)) - f32::from(key(egui::Key::A));
            motion.y += f32::from(key(egui::Key::E)) - f32::from(key(egui::Key::Q));
            if motion != Vec3::ZERO {
                let speed = if shift { 8.0 } else { 2.0 };
                self.camera.fly(motion.normalize() * speed * dt);
                ui.ctx().request_repaint();
            }
        }
    }

    /// Renders a frame if the document, the view, the size or `preview` changed since the last one. `scene` builds
    /// the renderer's scene, called only when the document changed. `preview` (while a handle, the view or a field
    /// is dragged) renders at the renderer's reduced preview quality; the first frame after it renders at full
    /// quality again.
    pub fn render_if_needed<'a>(
        &mut self,
        generation: u64,
        preview: bool,
        scene: impl FnOnce() -> Option<&'a LoadedScene>,
    ) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        if gpu.broken.is_none() {
            // Polling delivers a pending device-lost callback before anything is recorded on a dead device.
            let _ = gpu.render_state.device.poll(wgpu::PollType::Poll);
        }
        if let Some(lost) = gpu.health.lost() {
            self.error = Some(format!("the GPU device was lost ({lost}); restart the editor to render again"));
            return;
        }
        if let Some(broken) = &gpu.broken {
            self.error = Some(broken.clone());
            return;
        }
        let key = RenderKey { generation, camera: self.camera.clone(), size: self.size_px, preview };
        if self.last.as_ref() == Some(&key) || self.size_px[0] == 0 {
            return;
        }
        self.last = Some(key);
        let new_scene = if self.scene_generation != Some(generation) {
            match scene() {
                Some(loaded) => Some(loaded),
                None => return,
            }
        } else {
            None
        };
        let camera = self.camera.to_scene_camera();
        let size = self.size_px;
        let started = std::time::Instant::now();
        // The renderer returns errors as values; a panic inside it (a wgpu call on a device that died mid-frame)
        // must not take the editor, and the unsaved scene, with it.
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if let Some(loaded) = new_scene {
                gpu.renderer.set_scene(loaded)?;
            }
            gpu.renderer.render(&camera, size, preview)
        }));
        self.last_render_ms = Some(started.elapsed().as_secs_f64() * 1e3);
        self.last_was_preview = preview;
        let result = match outcome {
            Ok(result) => result,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_else(|| "unknown panic".to_owned());
                let message = match gpu.health.lost() {
                    Some(lost) => format!("the GPU device was lost ({lost}); restart the editor to render again"),
                    None => format!("the renderer failed ({what}); restart the editor to render again"),
                };
                gpu.broken = Some(message.clone());
                self.error = Some(message);
                return;
            }
        };
        if new_scene.is_some() && result.is_ok() {
            self.scene_generation = Some(generation);
        }
        let uncaptured = gpu.health.take_errors();
        match result {
            Ok(stats) if uncaptured.is_empty() => {
                self.stats = Some(stats);
                self.error = None;
                self.frames_rendered += 1;
                gpu.bind_display();
            }
            Ok(stats) => {
                self.stats = Some(stats);
                self.error = Some(uncaptured.join("; "));
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Forces the next [`Viewport::render_if_needed`] to render.
    pub fn invalidate(&mut self) {
        self.last = None;
        self.scene_generation = None;
    }
}
