//! The viewport's renderer: `shafts-render`'s [`Renderer`] on the window's own device, behind
//! [`SceneRenderer`].

use crate::viewport::{FrameStats, RenderedImage, SceneRenderer};
use shafts_render::{FrameOptions, FrameReport, GpuContext, QualityPlan, Renderer};
use shafts_scene::{Camera, LoadedScene, Quality};

/// The format of the renderer's display image: sRGB RGBA8, encoded on write; the viewport shows it through an
/// `Rgba8Unorm` view, as egui shows its own textures (their bytes read as encoded values).
pub const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The viewport's HDR format: half floats blend faster than `Rgba32Float` and keep a 1920×1080 frame with a 2048²
/// shadow map under 64 MiB (`shafts memory`); the editor never reads I_s back alone, so it is added to the
/// surfaces.
pub const EDITOR_HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// A renderer on `render_state`'s device and queue (the window's, or a test harness's).
pub fn create(render_state: &egui_wgpu::RenderState) -> Result<Box<dyn SceneRenderer>, String> {
    let gpu = GpuContext::from_parts(
        render_state.adapter.get_info(),
        render_state.device.clone(),
        render_state.queue.clone(),
    );
    let measure = gpu.has_timestamps();
    let renderer = gpu
        .capture("creating the renderer", || Renderer::with_hdr_format(gpu.clone(), DISPLAY_FORMAT, EDITOR_HDR_FORMAT))
        .map_err(|e| e.to_string())?;
    Ok(Box::new(ViewportRenderer { renderer, options: FrameOptions::default(), measure, auto: None, prediction: None }))
}

struct ViewportRenderer {
    renderer: Renderer,
    options: FrameOptions,
    measure: bool,
    /// With `quality: Auto`: the scene, its target, and the last plan with the view and size it was made for.
    auto: Option<AutoQuality>,
    /// With a map that may alias between planes, and manual quality: the scene, and the last predicted I_s error
    /// with the view and size it was made for.
    prediction: Option<Prediction>,
}

/// The predicted error of manual settings ([`shafts_render::auto::predict`]) for a scene with a high-frequency map.
struct Prediction {
    scene: LoadedScene,
    last: Option<(shafts_render::Camera, [u32; 2], f64)>,
}

/// What `quality: Auto` needs between frames: planning reads the scene on the CPU, and a plan holds while the view
/// and the size do not change.
struct AutoQuality {
    scene: LoadedScene,
    target: f64,
    plan: Option<(shafts_render::Camera, [u32; 2], QualityPlan)>,
}

/// The reduced quality the viewport renders at while something is dragged, by whatever method the scene names:
/// the image at a third of the viewport's width and height (shown stretched), its in-scattering ray-marched in 16 steps
/// at a quarter of that (a light in view too, no edge refinement), a shadow map of at most 512² looked up with one filtered tap. On lavapipe this is the
/// cheapest of the methods at that size (`docs/benchmarks.md` gives the frame rate it reaches); the first frame
/// after the drag renders the scene's own settings again.
pub fn preview_options(full: &FrameOptions) -> FrameOptions {
    FrameOptions {
        method: shafts_render::Method::Raymarch,
        raymarch_steps: full.raymarch_steps.min(PREVIEW_STEPS),
        raymarch_jitter: false,
        scatter_resolution: shafts_render::ScatterResolution::Quarter,
        lights_in_view_at_full: false,
        refine_edges: false,
        shadow_resolution: full.shadow_resolution.min(PREVIEW_SHADOW),
        pcf_radius: 0,
        lights: Vec::new(),
        ..full.clone()
    }
}

/// The preview's image size for a viewport of `size` pixels.
pub fn preview_size([width, height]: [u32; 2]) -> [u32; 2] {
    [width.div_ceil(PREVIEW_DIVISOR).max(1), height.div_ceil(PREVIEW_DIVISOR).max(1)]
}

const PREVIEW_DIVISOR: u32 = 3;
const PREVIEW_STEPS: u32 = 16;
const PREVIEW_SHADOW: u32 = 512;

/// The skipped passes of a frame, by name, for the status bar.
pub fn skipped_passes(report: &FrameReport) -> Vec<String> {
    let s = &report.stats;
    let mut out = Vec::new();
    if s.shadow_maps_skipped > 0 {
        out.push(format!("shadow ×{} (no caster in the volume)", s.shadow_maps_skipped));
    }
    if s.shadow_maps_reused > 0 {
        out.push(format!("shadow ×{} (reused)", s.shadow_maps_reused));
    }
    let uniform = s.lights.saturating_sub(s.map_fetches);
    if uniform > 0 {
        out.push(format!("map fetch ×{uniform} (uniform map)"));
    }
    if s.scatter_pass_skipped {
        out.push("scattering (no scattering or no light in view)".to_owned());
    } else if s.scatter_skipped > 0 {
        out.push(format!("scattering ×{} (light out of view)", s.scatter_skipped));
    }
    out
}

impl ViewportRenderer {
    fn frame(&mut self, camera: &Camera, size: [u32; 2], preview: bool) -> Result<FrameReport, String> {
        let [width, height] = if preview { preview_size(size) } else { size };
        let camera = camera.view(1.0).for_image(width, height);
        let options = match (&mut self.auto, preview) {
            (_, true) => preview_options(&self.options),
            (None, false) => self.options.clone(),
            (Some(auto), false) => {
                let fresh = auto.plan.as_ref().is_some_and(|(c, s, _)| *c == camera && *s == [width, height]);
                if !fresh {
                    let plan =
                        shafts_render::auto::plan(&auto.scene, &camera, width, height, &self.options, auto.target);
                    auto.plan = Some((camera, [width, height], plan));
                }
                auto.plan.as_ref().map_or_else(|| self.options.clone(), |(_, _, p)| p.options.clone())
            }
        };
        if let (Some(p), false) = (&mut self.prediction, preview)
            && !p.last.as_ref().is_some_and(|(c, s, _)| *c == camera && *s == [width, height])
        {
            let error = shafts_render::auto::predict(&p.scene, &camera, width, height, &options);
            p.last = Some((camera, [width, height], error));
        }
        self.renderer.render(&camera, width, height, &options).map_err(|e| e.to_string())
    }

    /// The current plan's summary, with `quality: Auto`.
    fn plan_summary(&self) -> Option<String> {
        self.auto.as_ref().and_then(|a| a.plan.as_ref()).map(|(_, _, p)| p.summary())
    }
}

impl SceneRenderer for ViewportRenderer {
    fn set_scene(&mut self, scene: &LoadedScene) -> Result<(), String> {
        self.options = FrameOptions::from_settings(&scene.render);
        self.options.measure = self.measure;
        self.auto = match scene.render.quality {
            Quality::Manual => None,
            Quality::Auto { error } => Some(AutoQuality { scene: scene.clone(), target: f64::from(error), plan: None }),
        };
        let aliasing = scene.lights.iter().any(|l| l.high_frequency > shafts_scene::maps::DEFAULT_ALIAS_THRESHOLD);
        self.prediction = (aliasing && self.auto.is_none()).then(|| Prediction { scene: scene.clone(), last: None });
        self.renderer.set_scene(scene).map_err(|e| e.to_string())
    }

    fn render(&mut self, camera: &Camera, size: [u32; 2], preview: bool) -> Result<FrameStats, String> {
        let report = self.frame(camera, size, preview)?;
        Ok(FrameStats {
            cpu_ms: report.cpu_ms as f32,
            gpu_ms: report.gpu_ms().map(|g| g as f32),
            planes_drawn: report.stats.planes_drawn,
            planes_skipped: report.stats.planes_skipped,
            passes_skipped: skipped_passes(&report),
            plane_spacing: None,
            quality_plan: if preview { None } else { self.plan_summary() },
            predicted_error: if preview {
                None
            } else {
                self.prediction.as_ref().and_then(|p| p.last.as_ref()).map(|(_, _, e)| *e as f32)
            },
        })
    }

    fn display(&self) -> Option<wgpu::Texture> {
        self.renderer.display_texture().cloned()
    }

    fn render_image(&mut self, camera: &Camera, size: [u32; 2], linear: bool) -> Result<RenderedImage, String> {
        self.frame(camera, size, false)?;
        let [width, height] = size;
        if linear {
            let pixels = self.renderer.read_linear().map_err(|e| e.to_string())?;
            Ok(RenderedImage::Linear { width, height, rgb: pixels.iter().map(|p| [p[0], p[1], p[2]]).collect() })
        } else {
            let pixels = self.renderer.read_display().map_err(|e| e.to_string())?;
            Ok(RenderedImage::Display { width, height, rgba: pixels.into_iter().flatten().collect() })
        }
    }
}
