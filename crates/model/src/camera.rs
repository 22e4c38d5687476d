//! The pinhole camera: what the planes are built for, the renderer draws with and the reference traces through.
//!
//! # Conventions
//!
//! - Right-handed world space, +Y up, metres. The camera looks down its local −Z; local +X is the image's right and
//!   local +Y its up. `orientation` rotates local into world space.
//! - Normalised device coordinates (NDC): x ∈ [−1, 1] from left to right, y ∈ [−1, 1] from bottom to top, depth
//!   ∈ [0, 1] from the near plane to the far plane (WebGPU), as [`glam::Mat4::perspective_rh`] produces.
//! - *View depth* z is the distance from the camera along its forward axis, so the point at NDC (x, y) and view
//!   depth z is `position + z (forward + x tan(fov_y/2) aspect · right + y tan(fov_y/2) · up)`.
//! - Pixel (i, j) of a W×H image, rows counted from the top, has its centre at NDC
//!   ((i + ½) 2/W − 1, 1 − (j + ½) 2/H), as a rasteriser samples it ([`Camera::pixel_ndc`]).

// Range checks are written `!(x > 0.0)` on purpose: unlike `x <= 0.0`, they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::ModelError;
use glam::{DVec2, DVec3, Mat4, Quat, UVec2, Vec2, Vec3};

/// A perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Position in world space, metres.
    pub position: Vec3,
    /// Rotation from the camera's local frame (looking down −Z, +Y up) into world space. A unit quaternion.
    pub orientation: Quat,
    /// Full vertical field of view, radians, in (0, π).
    pub fov_y: f32,
    /// Width over height of the viewport, > 0.
    pub aspect: f32,
    /// View depth of the near clipping plane, metres, > 0.
    pub near: f32,
    /// View depth of the far clipping plane, metres, finite and > `near`.
    pub far: f32,
}

impl Default for Camera {
    /// The benchmark scene (`assets/scenes/benchmark.ron`, `docs/benchmarks.md`): at (0, 1.5, 6) looking at (0, 1.2, 0), a 50° vertical field
    /// of view, a square viewport, near 0.1 m and far 20 m.
    fn default() -> Self {
        Self::looking_at(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y)
    }
}

impl Camera {
    /// A camera at `position` looking at `target`, with `up` as the image's up as far as it can be (any
    /// perpendicular when `up` is parallel to the view), and the defaults' field of view, aspect and clip planes.
    pub fn looking_at(position: Vec3, target: Vec3, up: Vec3) -> Self {
        let forward = (target - position).try_normalize().unwrap_or(Vec3::NEG_Z);
        let right = forward.cross(up).try_normalize().unwrap_or_else(|| forward.any_orthonormal_vector());
        let true_up = right.cross(forward);
        let orientation = Quat::from_mat3(&glam::Mat3::from_cols(right, true_up, -forward)).normalize();
        Self { position, orientation, fov_y: 50f32.to_radians(), aspect: 1.0, near: 0.1, far: 20.0 }
    }

    /// The unit viewing direction, local −Z in world space.
    pub fn forward(&self) -> Vec3 {
        self.orientation * Vec3::NEG_Z
    }

    /// The image's right, local +X in world space.
    pub fn right(&self) -> Vec3 {
        self.orientation * Vec3::X
    }

    /// The image's up, local +Y in world space.
    pub fn up(&self) -> Vec3 {
        self.orientation * Vec3::Y
    }

    /// tan(fov_y / 2) · aspect and tan(fov_y / 2): the half-extents of the frustum's cross-section at view depth 1.
    pub fn half_extents(&self) -> Vec2 {
        let ty = (0.5 * self.fov_y).tan();
        Vec2::new(ty * self.aspect, ty)
    }

    /// The world-to-view matrix (right-handed, looking down −Z).
    pub fn view_matrix(&self) -> Mat4 {
        Mat4::from_rotation_translation(self.orientation, self.position).inverse()
    }

    /// The view-to-clip matrix: right-handed perspective with WebGPU's depth range, 0 at `near` and 1 at `far`.
    pub fn projection_matrix(&self) -> Mat4 {
        Mat4::perspective_rh(self.fov_y, self.aspect, self.near, self.far)
    }

    /// The world-to-clip matrix, projection × view.
    pub fn view_projection(&self) -> Mat4 {
        self.projection_matrix() * self.view_matrix()
    }

    /// View depth of a world-space point: its distance in front of the camera along [`Camera::forward`].
    pub fn view_depth(&self, point: Vec3) -> f32 {
        (point - self.position).dot(self.forward())
    }

    /// The direction through NDC point `ndc`, scaled so that its forward component is 1: the point at view depth z
    /// on that ray is `position + z · direction`.
    pub fn ndc_direction(&self, ndc: Vec2) -> Vec3 {
        let half = self.half_extents();
        self.forward() + ndc.x * half.x * self.right() + ndc.y * half.y * self.up()
    }

    /// [`Camera::ndc_direction`] in f64.
    pub fn ndc_direction_f64(&self, ndc: DVec2) -> DVec3 {
        let q = self.orientation.as_dquat();
        let ty = (0.5 * f64::from(self.fov_y)).tan();
        let tx = ty * f64::from(self.aspect);
        q * DVec3::NEG_Z + ndc.x * tx * (q * DVec3::X) + ndc.y * ty * (q * DVec3::Y)
    }

    /// The world point at NDC `ndc` and view depth `depth`.
    pub fn ndc_point(&self, ndc: Vec2, depth: f32) -> Vec3 {
        self.position + depth * self.ndc_direction(ndc)
    }

    /// NDC (x, y) of a world-space point in front of the camera, or `None` when its view depth is not positive.
    pub fn project(&self, point: Vec3) -> Option<Vec2> {
        let v = point - self.position;
        let z = v.dot(self.forward());
        if !(z > 0.0) {
            return None;
        }
        let half = self.half_extents();
        Some(Vec2::new(v.dot(self.right()) / (z * half.x), v.dot(self.up()) / (z * half.y)))
    }

    /// The NDC position of the centre of pixel `pixel` (column, row from the top; fractional values allowed) in an
    /// image of `size` pixels.
    pub fn pixel_ndc(pixel: Vec2, size: UVec2) -> Vec2 {
        Self::pixel_ndc_f64(pixel.as_dvec2(), size).as_vec2()
    }

    /// [`Camera::pixel_ndc`] in f64: what the reference and the CPU twins trace through.
    pub fn pixel_ndc_f64(pixel: DVec2, size: UVec2) -> DVec2 {
        let size = size.max(UVec2::ONE).as_dvec2();
        DVec2::new((pixel.x + 0.5) / size.x * 2.0 - 1.0, 1.0 - (pixel.y + 0.5) / size.y * 2.0)
    }

    /// This camera with the aspect of a `width`×`height` image (a zero size counts as one pixel).
    pub fn for_image(self, width: u32, height: u32) -> Self {
        Self { aspect: width.max(1) as f32 / height.max(1) as f32, ..self }
    }

    /// Checks the documented ranges: a finite position, a unit orientation, 0 < fov_y < π, a finite aspect > 0,
    /// frustum half-extents at unit depth in [1e-6, 1e6], and 0 < near < far < ∞.
    ///
    /// # Errors
    ///
    /// [`ModelError::InvalidCamera`] naming the first field out of range. `near == far` and a zero-area viewport
    /// (`fov_y == 0` or `aspect == 0`) are errors.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |field: &'static str, value: f32, expected: &'static str| {
            Err(ModelError::InvalidCamera { field, value: f64::from(value), expected })
        };
        if !self.position.is_finite() {
            return bad("position", f32::NAN, "finite coordinates");
        }
        let len = self.orientation.length();
        if !self.orientation.is_finite() || (len - 1.0).abs() > 1e-3 {
            return bad("orientation", len, "a unit quaternion");
        }
        if !(self.fov_y > 0.0 && self.fov_y < std::f32::consts::PI) {
            return bad("fov_y", self.fov_y, "an angle in (0, π) radians");
        }
        if !(self.aspect.is_finite() && self.aspect > 0.0) {
            return bad("aspect", self.aspect, "a finite width/height > 0");
        }
        let half = self.half_extents();
        if let Some(extent) = [half.x, half.y].into_iter().find(|h| !(*h >= 1e-6 && *h <= 1e6)) {
            return bad("viewport", extent, "half-extents tan(fov_y/2)·aspect and tan(fov_y/2) in [1e-6, 1e6]");
        }
        if !(self.near.is_finite() && self.near > 0.0) {
            return bad("near", self.near, "a finite depth > 0");
        }
        if !(self.far.is_finite() && self.far > self.near) {
            return bad("far", self.far, "a finite depth > near");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looking_at_aims_and_keeps_up() {
        let cam = Camera::looking_at(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y);
        let expected = (Vec3::new(0.0, 1.2, 0.0) - cam.position).normalize();
        assert!((cam.forward() - expected).length() < 1e-6);
        assert!(cam.up().y > 0.99 && cam.right().x > 0.99);
        assert!(cam.forward().cross(cam.up()).dot(cam.right()) > 0.999, "right-handed: forward × up = right");
        // Straight down with +Y as the hint still gives an orthonormal frame.
        let down = Camera::looking_at(Vec3::ZERO, Vec3::NEG_Y, Vec3::Y);
        assert!((down.forward() - Vec3::NEG_Y).length() < 1e-6);
        assert!(down.right().dot(down.up()).abs() < 1e-6);
        assert!(down.validate().is_ok());
    }

    #[test]
    fn projection_follows_webgpu_depth_and_ndc() {
        let cam = Camera { aspect: 1.5, ..Camera::default() };
        let vp = cam.view_projection();
        for (ndc, depth) in [(Vec2::new(0.3, -0.7), cam.near), (Vec2::new(-1.0, 1.0), cam.far), (Vec2::ZERO, 3.0)] {
            let p = cam.ndc_point(ndc, depth);
            let clip = vp * p.extend(1.0);
            let ndc3 = clip.truncate() / clip.w;
            assert!((ndc3.truncate() - ndc).length() < 1e-5, "{ndc} -> {ndc3}");
            assert!((cam.view_depth(p) - depth).abs() < 1e-4 * depth);
            assert!((cam.project(p).unwrap() - ndc).length() < 1e-5);
            if depth == cam.near {
                assert!(ndc3.z.abs() < 1e-5);
            }
            if depth == cam.far {
                assert!((ndc3.z - 1.0).abs() < 1e-5);
            }
        }
        assert!(cam.project(cam.position - cam.forward()).is_none());
    }

    #[test]
    fn pixel_centres() {
        let size = UVec2::new(4, 2);
        assert_eq!(Camera::pixel_ndc(Vec2::new(0.0, 0.0), size), Vec2::new(-0.75, 0.5));
        assert_eq!(Camera::pixel_ndc(Vec2::new(3.0, 1.0), size), Vec2::new(0.75, -0.5));
        assert_eq!(Camera::pixel_ndc_f64(DVec2::new(1.0, 0.0), size), DVec2::new(-0.25, 0.5));
        let wide = Camera::default().for_image(1920, 1080);
        assert!((wide.aspect - 16.0 / 9.0).abs() < 1e-6);
        assert_eq!(Camera::default().for_image(0, 0).aspect, 1.0);
    }

    #[test]
    fn degenerate_cameras_are_errors() {
        let ok = Camera::default();
        assert!(ok.validate().is_ok());
        let cases = [
            Camera { near: 1.0, far: 1.0, ..ok },
            Camera { near: 2.0, far: 1.0, ..ok },
            Camera { near: 0.0, ..ok },
            Camera { far: f32::INFINITY, ..ok },
            Camera { fov_y: 0.0, ..ok },
            Camera { fov_y: std::f32::consts::PI, ..ok },
            Camera { aspect: 0.0, ..ok },
            Camera { aspect: f32::NAN, ..ok },
            Camera { aspect: 1e-45, ..ok },
            Camera { position: Vec3::new(f32::NAN, 0.0, 0.0), ..ok },
            Camera { orientation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), ..ok },
        ];
        for cam in cases {
            assert!(matches!(cam.validate(), Err(ModelError::InvalidCamera { .. })), "{cam:?}");
        }
    }
}
