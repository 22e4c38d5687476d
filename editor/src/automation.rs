//! The automated run (`--frames`, `--screenshot`, `--drag`): a fixed number of frames, a checked screenshot, a
//! scripted light drag and its timings, every error reported on the way, and a watchdog that ends a run that hangs.

use crate::app::EditorApp;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Runs a fixed number of frames, takes a screenshot of the window and closes it (the `--frames` and `--screenshot`
/// flags).
#[derive(Clone, Debug)]
pub struct Automation {
    /// Frames to run before the screenshot.
    pub frames: u64,
    /// Where to write the screenshot (PNG); without one the window closes after the frames.
    pub screenshot: Option<PathBuf>,
    /// The outcome, for the binary's exit status.
    pub result: Arc<Mutex<Option<Result<String, String>>>>,
    /// A scripted drag of the first light, when asked for ([`Automation::with_drag`]).
    pub drag: Option<ScriptedDrag>,
    /// Every error reported during the run (a failed load, a failed save, no renderer): any makes the run fail.
    pub errors: Vec<String>,
    frame: u64,
    requested: bool,
    image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
}

impl Automation {
    /// Frames after the request within which the screenshot must arrive.
    pub const SCREENSHOT_GRACE_FRAMES: u64 = 60;

    /// Runs `frames` frames, then writes `screenshot`.
    pub fn new(frames: u64, screenshot: Option<PathBuf>) -> Self {
        Self {
            frames: frames.max(1),
            screenshot,
            result: Arc::default(),
            drag: None,
            errors: Vec::new(),
            frame: 0,
            requested: false,
            image: Arc::default(),
        }
    }

    /// Also drags the first light for `frames` frames, as a handle drag would (the preview quality, one undo
    /// step), then releases it; the run lasts long enough for the release to be rendered at full quality, and
    /// prints every drag frame's time and the refinement's ([`ScriptedDrag::summary`]).
    pub fn with_drag(mut self, frames: u64) -> Self {
        let drag = ScriptedDrag::new(frames);
        self.frames = self.frames.max(drag.end() + 3);
        self.drag = Some(drag);
        self
    }

    /// Ends the process (status 2) if the run has not finished long after its frames should have (60 s + 5 s a
    /// frame): automation never hangs, whatever state the window is in.
    pub fn spawn_watchdog(&self) {
        let limit = std::time::Duration::from_secs(60 + 5 * self.frames);
        std::thread::spawn(move || {
            std::thread::sleep(limit);
            eprintln!("shafts-editor: the automated run did not finish within {} s; exiting", limit.as_secs());
            std::process::exit(2);
        });
    }

    /// The run's failure, when any error was reported.
    fn failure(&self) -> Option<String> {
        match self.errors.as_slice() {
            [] => None,
            [one] => Some(one.clone()),
            [first, ..] => Some(format!("{first} (and {} more errors)", self.errors.len() - 1)),
        }
    }
}

/// A drag of the first light along +X, scripted for `--frames` runs, and the times it measured.
#[derive(Clone, Debug, Default)]
pub struct ScriptedDrag {
    /// Frames the drag lasts.
    pub frames: u64,
    /// Wall time from one drag frame to the next (the whole editor frame: UI, render, present), ms.
    pub frame_ms: Vec<f64>,
    /// The render calls' own wall times during the drag, ms.
    pub render_ms: Vec<f64>,
    /// Wall time from the release to the end of the first full-quality render, ms.
    pub refine_ms: Option<f64>,
    /// The viewport's size in pixels during the drag.
    pub viewport: [u32; 2],
    last_frame: Option<std::time::Instant>,
    released: Option<std::time::Instant>,
}

impl ScriptedDrag {
    /// Frames of warm-up before the drag starts (the first renders build pipelines and shadow maps).
    pub const WARMUP: u64 = 5;
    /// Metres the light moves per frame.
    pub const STEP: f32 = 0.01;

    fn new(frames: u64) -> Self {
        Self { frames: frames.max(1), ..Self::default() }
    }

    fn end(&self) -> u64 {
        Self::WARMUP + self.frames
    }

    /// Whether frame `frame` (counted from 1) is part of the drag.
    fn dragging(&self, frame: u64) -> bool {
        frame > Self::WARMUP && frame <= self.end()
    }

    /// The lines a `--frames` run prints: each drag frame, the median and its rate, and the refinement.
    pub fn summary(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        for (i, (frame, render)) in self.frame_ms.iter().zip(&self.render_ms).enumerate() {
            let _ = writeln!(out, "drag frame {}: {frame:.1} ms (render {render:.1} ms, preview)", i + 1);
        }
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        if let (Some(frame), Some(render)) = (median(&self.frame_ms), median(&self.render_ms)) {
            let [w, h] = self.viewport;
            let _ = writeln!(
                out,
                "drag: {} frames of a {w}×{h} viewport, median {frame:.1} ms per frame ({:.1} fps), render {render:.1} \
                 ms",
                self.frame_ms.len(),
                1e3 / frame
            );
        }
        match self.refine_ms {
            Some(ms) => {
                let _ = writeln!(out, "refined to full quality {ms:.1} ms after the release");
            }
            None => out.push_str("the release was not rendered at full quality\n"),
        }
        out
    }
}

impl EditorApp {
    /// Moves the first light as a handle drag would, on the scripted drag's frames.
    pub(crate) fn scripted_drag_step(&mut self) {
        if self.scripted_drag_frame()
            && let Some(light) = self.doc.scene.lights.first_mut()
        {
            light.position.x += ScriptedDrag::STEP;
        }
    }

    /// Whether this frame is one of the scripted drag's (`--frames` with a drag).
    pub(crate) fn scripted_drag_frame(&self) -> bool {
        self.automation.as_ref().and_then(|a| a.drag.as_ref().map(|d| d.dragging(a.frame + 1))).unwrap_or(false)
    }

    /// Records the scripted drag's frame times, and the time from its release to the full-quality render.
    pub(crate) fn time_scripted_drag(&mut self, dragging: bool, rendered: bool) {
        let Some(drag) = self.automation.as_mut().and_then(|a| a.drag.as_mut()) else { return };
        let now = std::time::Instant::now();
        if dragging {
            drag.viewport = self.viewport.size_px();
            if let Some(last) = drag.last_frame {
                drag.frame_ms.push((now - last).as_secs_f64() * 1e3);
                drag.render_ms.push(self.viewport.last_render_ms.unwrap_or(0.0));
            }
            drag.last_frame = Some(now);
        } else if drag.last_frame.is_some() && drag.refine_ms.is_none() {
            let released = *drag.released.get_or_insert(drag.last_frame.unwrap_or(now));
            if rendered && !self.viewport.last_was_preview {
                drag.refine_ms = Some((now - released).as_secs_f64() * 1e3);
            }
        }
    }

    /// Counts the frame; after the last one, asks for the screenshot, writes it when it arrives, records the
    /// outcome and closes the window.
    pub(crate) fn automate(&mut self, ctx: &egui::Context) {
        let Some(auto) = self.automation.as_mut() else { return };
        auto.frame += 1;
        ctx.request_repaint();
        let screenshot = auto.image.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(image) = screenshot {
            let ppp = ctx.pixels_per_point();
            let r = self.viewport.rect().shrink(4.0);
            let region = [r.left(), r.top(), r.right(), r.bottom()].map(|v| (v * ppp).max(0.0) as usize);
            let outcome = match &auto.screenshot {
                Some(path) => crate::save::write_screenshot(&image, path, Some(region)),
                None => Ok(String::new()),
            };
            let drag = auto.drag.as_ref().map_or_else(String::new, |d| format!("\n{}", d.summary()));
            let outcome = auto.failure().map_or_else(|| outcome.map(|s| s + &drag), Err);
            *auto.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
            self.allow_close = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        // The screenshot comes back a frame or two after it is asked for; a run whose screenshot never arrives
        // still ends.
        if auto.requested && auto.frame >= auto.frames + Automation::SCREENSHOT_GRACE_FRAMES {
            *auto.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(Err(format!(
                "the screenshot did not arrive within {} frames of being asked for",
                Automation::SCREENSHOT_GRACE_FRAMES
            )));
            self.allow_close = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if auto.frame >= auto.frames && !auto.requested {
            auto.requested = true;
            if auto.screenshot.is_some() {
                let (slot, ctx2) = (auto.image.clone(), ctx.clone());
                ctx.request_screenshot(move |image| {
                    *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(image);
                    ctx2.request_repaint();
                });
            } else {
                let drag = auto.drag.as_ref().map_or_else(String::new, |d| format!("\n{}", d.summary()));
                let outcome = match auto.failure() {
                    Some(e) => Err(e),
                    None => Ok(format!("{} frames{drag}", self.viewport.frames_rendered)),
                };
                *auto.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
                self.allow_close = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }
}
