//! The viewport's camera: an orbit camera (orbit, pan, zoom about a pivot) with a fly mode (WASD + mouse look),
//! and the projection helpers the on-viewport handles use.
//!
//! Conventions are the workspace's: right-handed, +Y up, metres; the camera looks down its local −Z; the projection
//! is glam's `perspective_rh` (WebGPU depth 0..1).

use glam::{Mat4, Quat, Vec2, Vec3, Vec4, Vec4Swizzles};
use shafts_scene::{Aim, Camera};

/// The largest pitch, short of straight up or down, so the view never flips over.
const MAX_PITCH: f32 = 89.0 * std::f32::consts::PI / 180.0;

/// The editor's view: where it looks from, where it orbits about, and its lens.
///
/// It is not the scene's camera: navigating the viewport is not an edit. "Set scene camera from view" copies it
/// into the scene; loading a scene starts the view at the scene's camera.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewCamera {
    /// The orbit pivot, world space, metres.
    pub target: Vec3,
    /// Rotation about world +Y, radians; 0 looks down world −Z.
    pub yaw: f32,
    /// Elevation, radians, in (−89°, 89°); positive looks up.
    pub pitch: f32,
    /// Distance from the eye to the pivot, metres, > 0.
    pub distance: f32,
    /// Vertical field of view, degrees.
    pub fov_y_degrees: f32,
    /// Near clipping distance, metres.
    pub near: f32,
    /// Far clipping distance, metres.
    pub far: f32,
}

impl Default for ViewCamera {
    fn default() -> Self {
        Self::from_scene_camera(&Camera::default())
    }
}

impl ViewCamera {
    /// The view through a scene camera; the pivot goes to its look-at point, or 5 m ahead.
    pub fn from_scene_camera(camera: &Camera) -> Self {
        let orientation = camera.aim.orientation(camera.position).unwrap_or(Quat::IDENTITY);
        let forward = orientation * Vec3::NEG_Z;
        let distance = match camera.aim {
            Aim::LookAt(t) => (t - camera.position).length(),
            _ => 5.0,
        };
        let distance = if distance.is_finite() && distance > 1e-3 { distance } else { 5.0 };
        let mut view = Self {
            target: camera.position + forward * distance,
            yaw: 0.0,
            pitch: 0.0,
            distance,
            fov_y_degrees: camera.fov_y_degrees,
            near: camera.near,
            far: camera.far,
        };
        view.set_forward(forward);
        view
    }

    /// This view as a scene camera (a look-at camera on the pivot).
    pub fn to_scene_camera(&self) -> Camera {
        Camera {
            position: self.eye(),
            aim: Aim::LookAt(self.target),
            fov_y_degrees: self.fov_y_degrees,
            near: self.near,
            far: self.far,
        }
    }

    /// The unit direction the camera looks along.
    pub fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sy * cp, sp, -cy * cp)
    }

    /// The camera's right, unit, horizontal.
    pub fn right(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        Vec3::new(cy, 0.0, -sy)
    }

    /// The camera's up, unit.
    pub fn up(&self) -> Vec3 {
        self.right().cross(self.forward())
    }

    /// Points the camera along `forward` (need not be unit); the pivot stays, the eye moves.
    fn set_forward(&mut self, forward: Vec3) {
        let f = forward.normalize_or(Vec3::NEG_Z);
        self.pitch = f.y.clamp(-1.0, 1.0).asin().clamp(-MAX_PITCH, MAX_PITCH);
        self.yaw = (-f.x).atan2(-f.z);
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        self.target - self.forward() * self.distance
    }

    /// Rotates about the pivot by a screen drag of `delta` points (drag right turns the scene right).
    pub fn orbit(&mut self, delta: Vec2) {
        const RADIANS_PER_POINT: f32 = 0.008;
        self.yaw -= delta.x * RADIANS_PER_POINT;
        self.pitch = (self.pitch - delta.y * RADIANS_PER_POINT).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves pivot and eye so that the point under the cursor follows a drag of `delta` points in a viewport
    /// `viewport_height` points tall.
    pub fn pan(&mut self, delta: Vec2, viewport_height: f32) {
        let metres_per_point =
            2.0 * self.distance * (self.fov_y_degrees.to_radians() * 0.5).tan() / viewport_height.max(1.0);
        self.target += (-self.right() * delta.x + self.up() * delta.y) * metres_per_point;
    }

    /// Moves the eye towards the pivot: `steps` > 0 zooms in (one scroll notch is about 1).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * (-steps * 0.15).exp()).clamp(0.01, 10_000.0);
    }

    /// Fly mode's mouse look: turns the camera about its eye by a drag of `delta` points.
    pub fn look(&mut self, delta: Vec2) {
        let eye = self.eye();
        self.orbit(delta);
        self.target = eye + self.forward() * self.distance;
    }

    /// Fly mode's motion: moves eye and pivot by `local` (x right, y up, z forward), metres.
    pub fn fly(&mut self, local: Vec3) {
        self.target += self.right() * local.x + Vec3::Y * local.y + self.forward() * local.z;
    }

    /// Places the camera at `eye` looking along `forward`, with the pivot `distance` ahead.
    pub fn look_from(&mut self, eye: Vec3, forward: Vec3, distance: f32) {
        self.set_forward(forward);
        self.distance = distance.max(0.01);
        self.target = eye + self.forward() * self.distance;
    }

    /// Keeps the direction and moves the pivot to `centre`, far enough back that a sphere of `radius` fills the
    /// view.
    pub fn frame(&mut self, centre: Vec3, radius: f32) {
        let half_fov = (self.fov_y_degrees.to_radians() * 0.5).clamp(0.05, 1.5);
        self.target = centre;
        self.distance = (radius.max(0.05) / half_fov.sin() * 1.1).max(self.near * 2.0);
    }

    /// The view matrix (world to camera).
    pub fn view_matrix(&self) -> Mat4 {
        Mat4::look_to_rh(self.eye(), self.forward(), Vec3::Y)
    }

    /// The projection for a viewport of this aspect ratio (width / height).
    pub fn projection_matrix(&self, aspect: f32) -> Mat4 {
        let fov = self.fov_y_degrees.to_radians().clamp(1e-3, 3.1);
        Mat4::perspective_rh(fov, aspect.max(1e-3), self.near.max(1e-5), self.far.max(self.near * 2.0))
    }

    /// Projection × view.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection_matrix(aspect) * self.view_matrix()
    }
}

/// Maps between world space and a viewport rectangle on screen, for one frame.
#[derive(Clone, Copy, Debug)]
pub struct Projector {
    /// Projection × view.
    pub view_projection: Mat4,
    /// Its inverse.
    pub inverse: Mat4,
    /// The viewport's rectangle on screen, in egui points.
    pub rect: egui::Rect,
    /// The eye.
    pub eye: Vec3,
    /// The view direction, unit.
    pub forward: Vec3,
}

impl Projector {
    /// The projector of `camera` drawn into `rect`.
    pub fn new(camera: &ViewCamera, rect: egui::Rect) -> Self {
        let aspect = rect.width().max(1.0) / rect.height().max(1.0);
        let view_projection = camera.view_projection(aspect);
        Self { view_projection, inverse: view_projection.inverse(), rect, eye: camera.eye(), forward: camera.forward() }
    }

    fn clip(&self, p: Vec3) -> Vec4 {
        self.view_projection * p.extend(1.0)
    }

    fn clip_to_screen(&self, c: Vec4) -> egui::Pos2 {
        let ndc = c.xy() / c.w;
        egui::pos2(
            self.rect.left() + (ndc.x + 1.0) * 0.5 * self.rect.width(),
            self.rect.top() + (1.0 - ndc.y) * 0.5 * self.rect.height(),
        )
    }

    /// Where a world point lands on screen; `None` behind the near plane.
    pub fn project(&self, p: Vec3) -> Option<egui::Pos2> {
        let c = self.clip(p);
        (c.z >= 0.0 && c.w > 0.0).then(|| self.clip_to_screen(c))
    }

    /// A world segment on screen, clipped to the near plane; `None` when it lies wholly behind it.
    pub fn project_segment(&self, a: Vec3, b: Vec3) -> Option<[egui::Pos2; 2]> {
        let (mut ca, mut cb) = (self.clip(a), self.clip(b));
        // perspective_rh puts the near plane at z_clip = 0.
        if ca.z < 0.0 && cb.z < 0.0 {
            return None;
        }
        if ca.z < 0.0 {
            ca = ca.lerp(cb, ca.z / (ca.z - cb.z));
        } else if cb.z < 0.0 {
            cb = cb.lerp(ca, cb.z / (cb.z - ca.z));
        }
        if ca.w <= 0.0 || cb.w <= 0.0 {
            return None;
        }
        Some([self.clip_to_screen(ca), self.clip_to_screen(cb)])
    }

    /// The ray through a screen point: origin on the near plane and unit direction.
    pub fn ray(&self, pos: egui::Pos2) -> (Vec3, Vec3) {
        let ndc = Vec2::new(
            (pos.x - self.rect.left()) / self.rect.width().max(1.0) * 2.0 - 1.0,
            1.0 - (pos.y - self.rect.top()) / self.rect.height().max(1.0) * 2.0,
        );
        let near = self.inverse * Vec4::new(ndc.x, ndc.y, 0.0, 1.0);
        let far = self.inverse * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
        let near = near.xyz() / near.w;
        let far = far.xyz() / far.w;
        (near, (far - near).normalize_or(self.forward))
    }

    /// Where the ray through a screen point meets the plane through `point` with `normal`; `None` when the ray
    /// runs parallel to it or the plane is behind the eye.
    pub fn on_plane(&self, pos: egui::Pos2, point: Vec3, normal: Vec3) -> Option<Vec3> {
        let (origin, dir) = self.ray(pos);
        let denom = dir.dot(normal);
        if denom.abs() < 1e-6 {
            return None;
        }
        let t = (point - origin).dot(normal) / denom;
        (t > 0.0 && t.is_finite()).then(|| origin + dir * t)
    }

    /// The point of the line through `point` along `axis` (unit) nearest to the ray through a screen point.
    pub fn on_axis(&self, pos: egui::Pos2, point: Vec3, axis: Vec3) -> Option<Vec3> {
        let (origin, dir) = self.ray(pos);
        // Closest points of two lines.
        let w = point - origin;
        let b = axis.dot(dir);
        let denom = 1.0 - b * b;
        if denom.abs() < 1e-6 {
            return None;
        }
        let s = (b * w.dot(dir) - w.dot(axis)) / denom;
        s.is_finite().then(|| point + axis * s)
    }

    /// The world size of one screen point at `p`'s depth: to size handles so they look the same on screen.
    pub fn metres_per_point(&self, p: Vec3) -> f32 {
        let depth = (p - self.eye).dot(self.forward).max(1e-3);
        let a = self.ray(self.rect.center());
        let b = self.ray(self.rect.center() + egui::vec2(0.0, 1.0));
        let cos_a = a.1.dot(self.forward).max(1e-3);
        let cos_b = b.1.dot(self.forward).max(1e-3);
        (a.1 / cos_a - b.1 / cos_b).length() * depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
        (a - b).length() < eps
    }

    #[test]
    fn scene_camera_round_trips() {
        let camera = Camera {
            position: Vec3::new(1.0, 2.0, 5.0),
            aim: Aim::LookAt(Vec3::new(0.0, 1.0, 0.0)),
            ..Camera::default()
        };
        let view = ViewCamera::from_scene_camera(&camera);
        assert!(close(view.eye(), camera.position, 1e-4), "{:?}", view.eye());
        assert!(close(view.target, Vec3::new(0.0, 1.0, 0.0), 1e-4));
        let back = view.to_scene_camera();
        assert!(close(back.position, camera.position, 1e-4));
        let Aim::LookAt(t) = back.aim else { panic!("expected a look-at camera") };
        assert!(close(t, Vec3::new(0.0, 1.0, 0.0), 1e-4));
    }

    #[test]
    fn the_pivot_projects_to_the_centre_and_rays_come_back() {
        let view = ViewCamera::default();
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(400.0, 300.0));
        let p = Projector::new(&view, rect);
        let centre = p.project(view.target).expect("in front");
        assert!((centre - rect.center()).length() < 1e-3, "{centre:?}");
        let q = Vec3::new(0.7, 0.4, -0.3);
        let screen = p.project(q).unwrap();
        let hit = p.on_plane(screen, q, view.forward()).unwrap();
        assert!(close(hit, q, 1e-3), "{hit:?}");
        // Behind the camera: no projection; a segment crossing the near plane is clipped.
        let behind = view.eye() - view.forward() * 2.0;
        assert!(p.project(behind).is_none());
        assert!(p.project_segment(behind, q).is_some());
        assert!(p.project_segment(behind, behind - Vec3::X).is_none());
    }

    #[test]
    fn orbit_keeps_the_pivot_and_look_keeps_the_eye() {
        let mut view = ViewCamera::default();
        let (target, eye) = (view.target, view.eye());
        view.orbit(Vec2::new(50.0, 20.0));
        assert!(close(view.target, target, 1e-6));
        assert!((view.eye() - target).length() - view.distance < 1e-4);
        let eye2 = view.eye();
        view.look(Vec2::new(-30.0, 10.0));
        assert!(close(view.eye(), eye2, 1e-4));
        assert!(!close(eye2, eye, 1e-3));
        view.pitch = 0.0;
        view.orbit(Vec2::new(0.0, -1e6));
        assert!(view.pitch <= MAX_PITCH && view.forward().is_finite());
    }

    #[test]
    fn axis_drag_finds_the_nearest_point() {
        let view = ViewCamera::default();
        let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(200.0, 200.0));
        let p = Projector::new(&view, rect);
        let on = Vec3::new(0.5, 1.2, 0.0);
        let hit = p.on_axis(p.project(on).unwrap(), Vec3::new(0.0, 1.2, 0.0), Vec3::X).unwrap();
        assert!(close(hit, on, 1e-3), "{hit:?}");
    }
}
