//! On-viewport handles for lights, drawn with egui's painter: every light's cone as a wireframe and an icon to
//! click; for the selected light a centre handle (move in the view plane), three axis arrows (move along world X, Y,
//! Z) and an aim handle (drag where the light points). Drags are screen-space pointer motion mapped back onto a plane
//! or an axis through the handle's point when the drag began.

use crate::camera::Projector;
use crate::plots::{cone_length, light_direction};
use egui::{Color32, Pos2, Stroke};
use glam::{Quat, Vec3};
use shafts_scene::{Aim, LightKind, LightSettings};

/// How close, in points, the pointer must be to grab a handle.
const GRAB_RADIUS: f32 = 9.0;

/// The length of the axis arrows on screen, points.
const AXIS_POINTS: f32 = 70.0;

/// A handle of the selected light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handle {
    /// The light's position: moves it in the plane facing the camera.
    Move,
    /// An axis arrow: moves it along world X (0), Y (1) or Z (2).
    Axis(usize),
    /// The aim point: re-aims the light.
    Aim,
}

#[derive(Clone, Debug)]
struct Drag {
    light: usize,
    handle: Handle,
    start: LightSettings,
    /// The handle's world point when the drag began.
    anchor: Vec3,
    /// Where the pointer's ray met the drag plane or axis when the drag began, minus `anchor`.
    grab: Vec3,
}

/// The handles' state across frames.
#[derive(Clone, Debug, Default)]
pub struct Gizmo {
    drag: Option<Drag>,
}

/// What the pointer did to the handles this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GizmoOutput {
    /// A handle is being dragged: the camera must not move.
    pub dragging: bool,
    /// The pointer is over a handle or a light icon.
    pub hovered: bool,
    /// A light icon was clicked.
    pub clicked_light: Option<usize>,
}

/// The aim point of a light: its look-at target, or a point along its axis.
pub fn aim_point(light: &LightSettings) -> Vec3 {
    match light.aim {
        Aim::LookAt(target) if (target - light.position).length_squared() > 1e-8 => target,
        _ => light.position + light_direction(light) * cone_length(light).min(3.0),
    }
}

fn axis_vector(i: usize) -> Vec3 {
    [Vec3::X, Vec3::Y, Vec3::Z][i.min(2)]
}

fn axis_color(i: usize) -> Color32 {
    [Color32::from_rgb(235, 80, 80), Color32::from_rgb(100, 210, 90), Color32::from_rgb(90, 140, 245)][i.min(2)]
}

fn distance_to_segment(p: Pos2, [a, b]: [Pos2; 2]) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-6)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

/// A light's colour for drawing: its colour factor, scaled to a displayable maximum of 1.
fn display_color(light: &LightSettings, alpha: f32) -> Color32 {
    let c = light.color.max(Vec3::ZERO);
    let m = c.max_element();
    let c = if m > 0.0 { c / m } else { Vec3::splat(0.6) };
    Color32::from_rgba_unmultiplied(
        (c.x * 255.0) as u8,
        (c.y * 255.0) as u8,
        (c.z * 255.0) as u8,
        (alpha * 255.0) as u8,
    )
}

impl Gizmo {
    /// Whether a handle is being dragged.
    pub fn is_dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// Screen-space places of the selected light's handles.
    fn handles(projector: &Projector, light: &LightSettings) -> Vec<(Handle, Vec<Pos2>)> {
        let mut out = Vec::new();
        let Some(centre) = projector.project(light.position) else { return out };
        let scale = projector.metres_per_point(light.position) * AXIS_POINTS;
        for i in 0..3 {
            if let Some(seg) = projector.project_segment(light.position, light.position + axis_vector(i) * scale) {
                out.push((Handle::Axis(i), seg.to_vec()));
            }
        }
        if let Some(aim) = projector.project(aim_point(light)) {
            out.push((Handle::Aim, vec![aim]));
        }
        out.push((Handle::Move, vec![centre]));
        out
    }

    /// The handle under `pos`, nearest first: points before arrows.
    fn hit(projector: &Projector, light: &LightSettings, pos: Pos2) -> Option<Handle> {
        let handles = Self::handles(projector, light);
        let points = handles.iter().filter(|(_, p)| p.len() == 1).map(|(h, p)| (*h, (p[0] - pos).length()));
        let arrows =
            handles.iter().filter(|(_, p)| p.len() == 2).map(|(h, p)| (*h, distance_to_segment(pos, [p[0], p[1]])));
        let best = |it: &mut dyn Iterator<Item = (Handle, f32)>| {
            it.filter(|(_, d)| *d <= GRAB_RADIUS).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(h, _)| h)
        };
        best(&mut points.into_iter()).or_else(|| best(&mut arrows.into_iter()))
    }

    /// Handles input and draws. `response` is the viewport's (click and drag); `lights` are edited in place.
    pub fn ui(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        projector: &Projector,
        lights: &mut [LightSettings],
        selected: Option<usize>,
    ) -> GizmoOutput {
        let mut out = GizmoOutput::default();
        let pointer = ui.input(|i| i.pointer.hover_pos());
        let press_origin = ui.input(|i| i.pointer.press_origin());
        let selected = selected.filter(|&s| s < lights.len());

        // Start a drag where the button went down, not where the drag threshold was crossed.
        if response.drag_started_by(egui::PointerButton::Primary)
            && let (Some(index), Some(origin)) = (selected, press_origin)
            && let Some(handle) = Self::hit(projector, &lights[index], origin)
        {
            let light = &lights[index];
            let anchor = if handle == Handle::Aim { aim_point(light) } else { light.position };
            let grabbed = match handle {
                Handle::Axis(i) => projector.on_axis(origin, anchor, axis_vector(i)),
                Handle::Move | Handle::Aim => projector.on_plane(origin, anchor, projector.forward),
            };
            self.drag = Some(Drag {
                light: index,
                handle,
                start: light.clone(),
                anchor,
                grab: grabbed.map_or(Vec3::ZERO, |g| g - anchor),
            });
        }
        if let Some(drag) = &self.drag {
            if response.dragged_by(egui::PointerButton::Primary) && drag.light < lights.len() {
                if let Some(pos) = pointer {
                    Self::apply(drag, projector, pos, &mut lights[drag.light]);
                }
                out.dragging = true;
            } else {
                self.drag = None;
            }
        }

        // Icon clicks select.
        if response.clicked_by(egui::PointerButton::Primary)
            && let Some(pos) = response.interact_pointer_pos()
        {
            out.clicked_light = lights
                .iter()
                .enumerate()
                .filter_map(|(i, l)| projector.project(l.position).map(|p| (i, (p - pos).length())))
                .filter(|(_, d)| *d <= GRAB_RADIUS)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i);
        }

        let hovered_handle = match (&self.drag, selected, pointer) {
            (Some(d), _, _) => Some(d.handle),
            (None, Some(s), Some(p)) if response.hovered() => Self::hit(projector, &lights[s], p),
            _ => None,
        };
        let over_icon = pointer.is_some_and(|p| {
            response.hovered()
                && lights.iter().any(|l| projector.project(l.position).is_some_and(|q| (q - p).length() <= GRAB_RADIUS))
        });
        out.hovered = hovered_handle.is_some() || over_icon;
        if out.hovered {
            ui.ctx().set_cursor_icon(if out.dragging { egui::CursorIcon::Grabbing } else { egui::CursorIcon::Grab });
        }

        let painter = ui.painter_at(projector.rect);
        for (i, light) in lights.iter().enumerate() {
            draw_light(&painter, projector, light, Some(i) == selected);
        }
        if let Some(s) = selected {
            draw_handles(&painter, projector, &lights[s], hovered_handle);
        }
        out
    }

    fn apply(drag: &Drag, projector: &Projector, pos: Pos2, light: &mut LightSettings) {
        let start = &drag.start;
        let hit = match drag.handle {
            Handle::Axis(i) => projector.on_axis(pos, drag.anchor, axis_vector(i)),
            Handle::Move | Handle::Aim => projector.on_plane(pos, drag.anchor, projector.forward),
        };
        let Some(hit) = hit else { return };
        let target = hit - drag.grab;
        // A ray almost along the axis throws the point far away: ignore such jumps.
        if !target.is_finite() || (target - drag.anchor).length() > 1000.0 {
            return;
        }
        match drag.handle {
            Handle::Move | Handle::Axis(_) => {
                light.position = target;
                // Keep an explicit orientation or direction as it was; a look-at light keeps its target.
                light.aim = start.aim;
            }
            Handle::Aim => {
                let direction = target - light.position;
                if direction.length_squared() < 1e-8 {
                    return;
                }
                light.aim = match start.aim {
                    Aim::LookAt(_) => Aim::LookAt(target),
                    Aim::Direction(_) | Aim::Orientation(_) => Aim::Direction(direction.normalize()),
                };
            }
        }
    }
}

/// A polyline in world space, clipped to the near plane.
/// A handle of a fog volume.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeHandle {
    /// The centre: moves the box in the plane facing the camera.
    Move,
    /// The centre of the box's +X (0), +Y (1) or +Z (2) face in its own frame: resizes it along that axis,
    /// symmetrically about the centre.
    Size(usize),
}

#[derive(Clone, Debug)]
struct VolumeDrag {
    volume: usize,
    handle: VolumeHandle,
    start: shafts_scene::FogVolumeSettings,
    anchor: Vec3,
    grab: Vec3,
}

/// The fog volumes' handles across frames: each volume's centre and three face handles, always shown. A drag is
/// one undo step (the document gathers the changes made while the button is held).
#[derive(Clone, Debug, Default)]
pub struct VolumeGizmo {
    drag: Option<VolumeDrag>,
}

impl VolumeGizmo {
    /// Whether a volume handle is being dragged.
    pub fn is_dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// World points of a volume's handles.
    fn handle_points(volume: &shafts_scene::FogVolumeSettings) -> Vec<(VolumeHandle, Vec3)> {
        let model = volume.model_volume();
        let mut out = vec![(VolumeHandle::Move, volume.center)];
        for i in 0..3 {
            let axis = model.orientation * axis_vector(i);
            out.push((VolumeHandle::Size(i), volume.center + axis * model.half_extents[i]));
        }
        out
    }

    /// The handle under `pos`: (volume, handle), nearest first.
    fn hit(
        projector: &Projector,
        volumes: &[shafts_scene::FogVolumeSettings],
        pos: Pos2,
    ) -> Option<(usize, VolumeHandle, Vec3)> {
        volumes
            .iter()
            .enumerate()
            .flat_map(|(i, v)| Self::handle_points(v).into_iter().map(move |(h, p)| (i, h, p)))
            .filter_map(|(i, h, p)| projector.project(p).map(|q| (i, h, p, (q - pos).length())))
            .filter(|(.., d)| *d <= GRAB_RADIUS)
            .min_by(|a, b| a.3.total_cmp(&b.3))
            .map(|(i, h, p, _)| (i, h, p))
    }

    /// Handles input and draws the handles; `volumes` are edited in place. Returns whether a handle is dragged.
    pub fn ui(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        projector: &Projector,
        volumes: &mut [shafts_scene::FogVolumeSettings],
    ) -> bool {
        let press_origin = ui.input(|i| i.pointer.press_origin());
        if response.drag_started_by(egui::PointerButton::Primary)
            && let Some(origin) = press_origin
            && let Some((index, handle, anchor)) = Self::hit(projector, volumes, origin)
        {
            let volume = &volumes[index];
            let grabbed = match handle {
                VolumeHandle::Move => projector.on_plane(origin, anchor, projector.forward),
                VolumeHandle::Size(i) => {
                    projector.on_axis(origin, anchor, volume.model_volume().orientation * axis_vector(i))
                }
            };
            self.drag = Some(VolumeDrag {
                volume: index,
                handle,
                start: volume.clone(),
                anchor,
                grab: grabbed.map_or(Vec3::ZERO, |g| g - anchor),
            });
        }
        let mut dragging = false;
        if let Some(drag) = &self.drag {
            if response.dragged_by(egui::PointerButton::Primary) && drag.volume < volumes.len() {
                if let Some(pos) = ui.input(|i| i.pointer.hover_pos()) {
                    Self::apply(drag, projector, pos, &mut volumes[drag.volume]);
                }
                dragging = true;
            } else {
                self.drag = None;
            }
        }
        let painter = ui.painter_at(projector.rect);
        let color = Color32::from_rgb(120, 170, 220);
        for volume in volumes.iter() {
            for (handle, p) in Self::handle_points(volume) {
                if let Some(q) = projector.project(p) {
                    let r = if handle == VolumeHandle::Move { 4.0 } else { 3.0 };
                    painter.rect_filled(egui::Rect::from_center_size(q, egui::vec2(2.0 * r, 2.0 * r)), 1.0, color);
                }
            }
        }
        dragging
    }

    fn apply(drag: &VolumeDrag, projector: &Projector, pos: Pos2, volume: &mut shafts_scene::FogVolumeSettings) {
        let start = &drag.start;
        match drag.handle {
            VolumeHandle::Move => {
                if let Some(hit) = projector.on_plane(pos, drag.anchor, projector.forward) {
                    volume.center = start.center + (hit - drag.grab - drag.anchor);
                }
            }
            VolumeHandle::Size(i) => {
                let axis = start.model_volume().orientation * axis_vector(i);
                if let Some(hit) = projector.on_axis(pos, drag.anchor, axis) {
                    let half = (hit - drag.grab - start.center).dot(axis).abs().max(0.005);
                    volume.size[i] = 2.0 * half;
                }
            }
        }
    }
}

/// Draws each fog volume's box as a wireframe.
pub fn draw_fog_volumes(painter: &egui::Painter, projector: &Projector, volumes: &[shafts_scene::FogVolumeSettings]) {
    let stroke = Stroke::new(1.0, Color32::from_rgb(120, 170, 220).gamma_multiply(0.7));
    for volume in volumes {
        let corners = volume.model_volume().corners();
        // Corner i has bit 0 for +x, bit 1 for +y, bit 2 for +z: an edge joins corners one bit apart.
        for i in 0..8usize {
            for bit in [1usize, 2, 4] {
                if i & bit == 0 {
                    world_line(painter, projector, &[corners[i], corners[i | bit]], stroke);
                }
            }
        }
    }
}

fn world_line(painter: &egui::Painter, projector: &Projector, points: &[Vec3], stroke: Stroke) {
    for pair in points.windows(2) {
        if let Some(seg) = projector.project_segment(pair[0], pair[1]) {
            painter.line_segment(seg, stroke);
        }
    }
}

fn circle(centre: Vec3, u: Vec3, v: Vec3, radius: f32, segments: usize) -> Vec<Vec3> {
    (0..=segments)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / segments as f32;
            centre + (u * a.cos() + v * a.sin()) * radius
        })
        .collect()
}

/// Draws a light's volume as a wireframe and its icon.
fn draw_light(painter: &egui::Painter, projector: &Projector, light: &LightSettings, selected: bool) {
    let color = if selected { Color32::from_rgb(255, 210, 90) } else { display_color(light, 0.55) };
    let stroke = Stroke::new(if selected { 1.5 } else { 1.0 }, color);
    let faint = Stroke::new(1.0, color.gamma_multiply(0.5));
    let q = light.aim.orientation(light.position).unwrap_or(Quat::IDENTITY);
    let (x, y, z) = (q * Vec3::X, q * Vec3::Y, q * Vec3::NEG_Z);
    let length = cone_length(light);
    match light.kind {
        LightKind::Spot { inner_angle_degrees, outer_angle_degrees } => {
            let outer = length * outer_angle_degrees.to_radians().clamp(0.0, 1.55).tan();
            let inner = length * inner_angle_degrees.to_radians().clamp(0.0, 1.55).tan();
            let end = light.position + z * length;
            world_line(painter, projector, &circle(end, x, y, outer, 48), stroke);
            if inner > 1e-4 && inner < outer * 0.999 {
                world_line(painter, projector, &circle(end, x, y, inner, 48), faint);
            }
            for k in 0..8 {
                let a = std::f32::consts::TAU * k as f32 / 8.0;
                let rim = end + (x * a.cos() + y * a.sin()) * outer;
                world_line(painter, projector, &[light.position, rim], if k % 2 == 0 { stroke } else { faint });
            }
            world_line(painter, projector, &[light.position, end], faint);
        }
        LightKind::Point => {
            let r = light.range.unwrap_or(projector.metres_per_point(light.position) * 30.0);
            for (u, v) in [(Vec3::X, Vec3::Y), (Vec3::Y, Vec3::Z), (Vec3::Z, Vec3::X)] {
                world_line(painter, projector, &circle(light.position, u, v, r, 48), faint);
            }
        }
        LightKind::Directional { .. } => {
            // Parallel rays around the handle: the sun has no position, only a direction.
            let spread = projector.metres_per_point(light.position) * 24.0;
            world_line(painter, projector, &circle(light.position, x, y, spread, 32), faint);
            for k in 0..4 {
                let a = std::f32::consts::TAU * k as f32 / 4.0;
                let start = light.position + (x * a.cos() + y * a.sin()) * spread;
                world_line(painter, projector, &[start, start + z * length], stroke);
            }
            world_line(painter, projector, &[light.position, light.position + z * length], stroke);
        }
    }
    if let Some(p) = projector.project(light.position) {
        painter.circle(
            p,
            6.0,
            display_color(light, 1.0),
            Stroke::new(if selected { 2.0 } else { 1.0 }, Color32::WHITE),
        );
    }
}

fn draw_handles(painter: &egui::Painter, projector: &Projector, light: &LightSettings, hot: Option<Handle>) {
    let handles = Gizmo::handles(projector, light);
    let width = |h: Handle| if hot == Some(h) { 3.5 } else { 2.0 };
    for (handle, points) in &handles {
        match handle {
            Handle::Axis(i) => {
                let color = if hot == Some(*handle) { Color32::WHITE } else { axis_color(*i) };
                painter.arrow(points[0], points[1] - points[0], Stroke::new(width(*handle), color));
            }
            Handle::Aim => {
                if let Some(from) = projector.project(light.position) {
                    painter.add(egui::Shape::dashed_line(
                        &[from, points[0]],
                        Stroke::new(1.0, Color32::from_rgb(255, 210, 90)),
                        4.0,
                        3.0,
                    ));
                }
                let p = points[0];
                let r = if hot == Some(*handle) { 8.0 } else { 6.0 };
                let diamond = vec![
                    p + egui::vec2(0.0, -r),
                    p + egui::vec2(r, 0.0),
                    p + egui::vec2(0.0, r),
                    p + egui::vec2(-r, 0.0),
                ];
                painter.add(egui::Shape::convex_polygon(
                    diamond,
                    Color32::from_rgb(255, 210, 90),
                    Stroke::new(1.0, Color32::BLACK),
                ));
            }
            Handle::Move => {
                let r = if hot == Some(*handle) { 10.0 } else { 8.0 };
                painter.circle_stroke(points[0], r, Stroke::new(width(*handle), Color32::WHITE));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ViewCamera;

    fn setup() -> (Projector, LightSettings) {
        let view = ViewCamera::default();
        let rect = egui::Rect::from_min_size(Pos2::ZERO, egui::vec2(640.0, 480.0));
        let light = LightSettings {
            position: Vec3::new(0.0, 1.2, 0.0),
            aim: Aim::LookAt(Vec3::new(0.0, 0.0, 0.0)),
            ..LightSettings::default()
        };
        (Projector::new(&view, rect), light)
    }

    #[test]
    fn handles_are_hit_where_they_are_drawn() {
        let (p, light) = setup();
        let centre = p.project(light.position).unwrap();
        assert_eq!(Gizmo::hit(&p, &light, centre), Some(Handle::Move));
        let x_tip = p.project(light.position + Vec3::X * p.metres_per_point(light.position) * AXIS_POINTS).unwrap();
        assert_eq!(Gizmo::hit(&p, &light, centre.lerp(x_tip, 0.7)), Some(Handle::Axis(0)));
        assert_eq!(Gizmo::hit(&p, &light, p.project(aim_point(&light)).unwrap()), Some(Handle::Aim));
        assert_eq!(Gizmo::hit(&p, &light, centre + egui::vec2(-60.0, -60.0)), None);
    }

    #[test]
    fn dragging_maps_screen_motion_back_to_the_world() {
        let (p, light) = setup();
        let centre = p.project(light.position).unwrap();
        let drag =
            Drag { light: 0, handle: Handle::Axis(1), start: light.clone(), anchor: light.position, grab: Vec3::ZERO };
        let mut moved = light.clone();
        Gizmo::apply(&drag, &p, centre + egui::vec2(30.0, -40.0), &mut moved);
        assert_eq!(moved.position.x, 0.0, "the Y axis keeps x");
        assert!(moved.position.y > light.position.y);
        let target = p.project(Vec3::new(0.5, 1.2, 0.0)).unwrap();
        let mut free = light.clone();
        let drag = Drag { handle: Handle::Move, ..drag };
        Gizmo::apply(&drag, &p, target, &mut free);
        assert!((free.position - Vec3::new(0.5, 1.2, 0.0)).length() < 1e-3, "{:?}", free.position);
        // Aiming a look-at light moves its target.
        let aim = Drag { handle: Handle::Aim, anchor: aim_point(&light), ..drag };
        let mut aimed = light.clone();
        Gizmo::apply(&aim, &p, p.project(Vec3::new(1.0, 0.0, 0.0)).unwrap(), &mut aimed);
        let Aim::LookAt(t) = aimed.aim else { panic!("still a look-at light") };
        assert!((t - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-2, "{t:?}");
    }
}
