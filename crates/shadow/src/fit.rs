//! Where a directional light's orthographic map goes: around the casters, narrowed to the part of the world this
//! frame reads it in (the fog volumes and the visible receivers, each clipped to the view frustum).

use glam::{Mat4, Quat, Vec3, Vec4};

/// A box with a rotation, world space: a fog volume, or the receivers' bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    /// The box's centre.
    pub center: Vec3,
    /// Box-to-world rotation.
    pub orientation: Quat,
    /// Half its size along each of its own axes, ≥ 0.
    pub half_extents: Vec3,
}

impl OrientedBox {
    /// An axis-aligned box from its corners.
    pub fn from_min_max(lo: Vec3, hi: Vec3) -> Self {
        Self { center: (lo + hi) * 0.5, orientation: Quat::IDENTITY, half_extents: ((hi - lo) * 0.5).max(Vec3::ZERO) }
    }

    fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            let s = Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            );
            self.center + self.orientation * (s * self.half_extents)
        })
    }

    /// The six inward planes `(n, d)`: inside where `n·p + d ≥ 0`.
    fn planes(&self) -> [Vec4; 6] {
        let axes = [self.orientation * Vec3::X, self.orientation * Vec3::Y, self.orientation * Vec3::Z];
        std::array::from_fn(|i| {
            let (axis, h) = (axes[i / 2], self.half_extents[i / 2]);
            let n = if i % 2 == 0 { axis } else { -axis };
            n.extend(h - n.dot(self.center))
        })
    }
}

/// The corners of the six faces of a convex solid with corners indexed as in [`OrientedBox::corners`] (bit 0: x,
/// bit 1: y, bit 2: z), each face in winding order.
const FACES: [[usize; 4]; 6] = [[0, 2, 6, 4], [1, 5, 7, 3], [0, 4, 5, 1], [2, 3, 7, 6], [0, 1, 3, 2], [4, 6, 7, 5]];

/// The vertices of `frustum ∩ bounds`, where `view_proj` is a camera's view-projection (WebGPU depth 0..1); empty
/// when they do not meet. Both are convex, so the intersection is the convex hull of these points: each solid's
/// faces clipped to the other's planes.
pub fn frustum_box_intersection(view_proj: Mat4, bounds: &OrientedBox) -> Vec<Vec3> {
    let inverse = view_proj.inverse();
    if !inverse.is_finite() {
        return Vec::new();
    }
    let frustum: [Vec3; 8] = std::array::from_fn(|i| {
        let x = if i & 1 == 0 { -1.0 } else { 1.0 };
        let y = if i & 2 == 0 { -1.0 } else { 1.0 };
        let z = if i & 4 == 0 { 0.0 } else { 1.0 };
        inverse.project_point3(Vec3::new(x, y, z))
    });
    let m = view_proj.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    let frustum_planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2];
    let box_corners = bounds.corners();
    let box_planes = bounds.planes();
    let mut points = Vec::new();
    for (corners, planes) in [(&box_corners, &frustum_planes), (&frustum, &box_planes)] {
        for face in FACES {
            let mut polygon: Vec<Vec3> = face.iter().map(|&i| corners[i]).collect();
            for plane in planes {
                polygon = clip(&polygon, *plane);
                if polygon.is_empty() {
                    break;
                }
            }
            points.extend(polygon);
        }
    }
    points.retain(|p| p.is_finite());
    points
}

/// Sutherland–Hodgman: the part of a convex polygon where `n·p + d ≥ 0`.
fn clip(polygon: &[Vec3], plane: Vec4) -> Vec<Vec3> {
    let scale = plane.truncate().length();
    if scale == 0.0 || !scale.is_finite() {
        return polygon.to_vec();
    }
    clip_polygon(polygon, |p: Vec3| (plane.truncate().dot(p) + plane.w) / scale)
}

/// One Sutherland–Hodgman step: the part of a convex polygon (of points or homogeneous coordinates) where the
/// signed `distance`, linear in the point, is ≥ 0.
pub(crate) fn clip_polygon<P>(polygon: &[P], distance: impl Fn(P) -> f32) -> Vec<P>
where
    P: Copy + std::ops::Add<Output = P> + std::ops::Sub<Output = P> + std::ops::Mul<f32, Output = P>,
{
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        let (da, db) = (distance(a), distance(b));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// A directional light's view-projection: an orthographic box along the light's −Z, WebGPU depth 0..1, and the
/// box's width in metres (the larger of its two sides).
///
/// Its depth range holds every point of `casters` (the corners of the casters' bounding boxes, world space), with
/// a 1% margin. Across the light, it
/// holds the casters' shadow, narrowed to the light-space rectangle of `focus` (the points where the map is read
/// this frame, [`frustum_box_intersection`]; empty: no narrowing). Each side is rounded up to a step of 2^⅛ and
/// the rectangle's corner snapped to whole texels of `resolution`, so that a moving camera leaves the map alone
/// until the rectangle must grow, and shadow edges do not crawl when it does.
///
/// Receivers outside its rectangle are beside every caster or outside the focus, and receivers beyond its far
/// plane are behind all casters, so the lookup's rules (outside: lit; beyond far: compared at the far plane) stay
/// right.
pub fn directional_view_projection(
    orientation: Quat,
    casters: &[Vec3],
    focus: &[Vec3],
    resolution: u32,
) -> (Mat4, f32) {
    let to_light = Mat4::from_quat(orientation.inverse());
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in casters {
        let c = to_light.transform_point3(*p);
        lo = lo.min(c);
        hi = hi.max(c);
    }
    if !(lo.cmple(hi).all()) {
        (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
    }
    let margin = 0.01 * (hi - lo).max_element().max(1e-3);
    (lo, hi) = (lo - Vec3::splat(margin), hi + Vec3::splat(margin));
    if !focus.is_empty() {
        let (mut flo, mut fhi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for p in focus {
            let q = to_light.transform_point3(*p);
            flo = flo.min(q);
            fhi = fhi.max(q);
        }
        let fmargin = 0.01 * (fhi - flo).max_element().max(1e-3);
        let (nlo, nhi) = (lo.max(flo - Vec3::splat(fmargin)), hi.min(fhi + Vec3::splat(fmargin)));
        // Narrow across the light only; the depth range keeps every caster between the light and the focus.
        if nlo.x < nhi.x && nlo.y < nhi.y {
            (lo.x, lo.y, hi.x, hi.y) = (nlo.x, nlo.y, nhi.x, nhi.y);
        }
    }
    let texels = resolution.max(1) as f32;
    for axis in 0..2 {
        let side = (hi[axis] - lo[axis]).max(1e-3);
        let stepped = 2f32.powf((side.log2() * 8.0).ceil() / 8.0).max(side);
        let texel = stepped / texels;
        let corner = ((lo[axis] - 0.5 * (stepped - side)) / texel).floor() * texel;
        lo[axis] = corner;
        hi[axis] = corner + stepped + texel;
    }
    // Light space looks down −Z: near is the largest z.
    let width = (hi.x - lo.x).max(hi.y - lo.y);
    (Mat4::orthographic_rh(lo.x, hi.x, lo.y, hi.y, -hi.z, -lo.z) * to_light, width)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Mat4 {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 1.0, 10.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
        Mat4::perspective_rh(0.8, 1.5, 0.1, 50.0) * view
    }

    fn inside_frustum(view_proj: Mat4, p: Vec3) -> bool {
        let c = view_proj * p.extend(1.0);
        let n = c.truncate() / c.w;
        c.w > 0.0 && n.x.abs() <= 1.0 + 1e-4 && n.y.abs() <= 1.0 + 1e-4 && (-1e-4..=1.0 + 1e-4).contains(&n.z)
    }

    fn inside_box(b: &OrientedBox, p: Vec3) -> bool {
        let local = b.orientation.inverse() * (p - b.center);
        local.abs().cmple(b.half_extents * 1.0001 + 1e-4).all()
    }

    #[test]
    fn intersection_points_lie_in_both_and_bound_every_point_of_both() {
        let vp = camera();
        let b = OrientedBox {
            center: Vec3::new(1.0, 0.5, -2.0),
            orientation: Quat::from_rotation_y(0.4) * Quat::from_rotation_x(0.2),
            half_extents: Vec3::new(4.0, 1.5, 3.0),
        };
        let points = frustum_box_intersection(vp, &b);
        assert!(points.len() >= 4, "{points:?}");
        for p in &points {
            assert!(inside_frustum(vp, *p) && inside_box(&b, *p), "{p}");
        }
        let (lo, hi) = points.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        // Every point of a grid inside both lies within the points' bounds.
        let mut inside = 0;
        for i in 0..20 {
            for j in 0..20 {
                for k in 0..20 {
                    let local = (Vec3::new(i as f32, j as f32, k as f32) / 19.0 * 2.0 - 1.0) * b.half_extents;
                    let p = b.center + b.orientation * local;
                    if inside_frustum(vp, p) {
                        inside += 1;
                        assert!(p.cmpge(lo - 1e-3).all() && p.cmple(hi + 1e-3).all(), "{p} outside {lo}..{hi}");
                    }
                }
            }
        }
        assert!(inside > 100, "{inside}");
    }

    #[test]
    fn a_box_behind_the_camera_meets_nothing() {
        let b = OrientedBox::from_min_max(Vec3::new(-1.0, 0.0, 12.0), Vec3::new(1.0, 2.0, 14.0));
        assert!(frustum_box_intersection(camera(), &b).is_empty());
    }

    #[test]
    fn a_box_around_the_camera_gives_the_frustum_clipped_to_it() {
        let b = OrientedBox::from_min_max(Vec3::splat(-100.0), Vec3::splat(100.0));
        let points = frustum_box_intersection(camera(), &b);
        // The far plane is 50 m away, its corners 50 √(1 + tan²(0.4) (1 + 1.5²)) = 62.87 m: the intersection is
        // the frustum itself.
        let far = points.iter().map(|p| (*p - Vec3::new(0.0, 1.0, 10.0)).length()).fold(0.0f32, f32::max);
        let corner = 50.0 * (1.0 + 0.4f32.tan().powi(2) * (1.0 + 1.5 * 1.5)).sqrt();
        assert!((far - corner).abs() < 0.05, "{far} against {corner}");
    }

    #[test]
    fn the_focus_narrows_the_map_and_snapping_keeps_it_still() {
        let down = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        let casters = [Vec3::splat(-20.0), Vec3::splat(20.0)];
        let (_, wide) = directional_view_projection(down, &casters, &[], 1024);
        let focus = [Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.5, 1.0)];
        let (narrow_vp, narrow) = directional_view_projection(down, &casters, &focus, 1024);
        assert!(wide > 40.0 && narrow < 3.0, "{wide} {narrow}");
        // The focus lies inside the narrowed map; the casters' depth range is kept.
        for p in focus {
            let n = narrow_vp.project_point3(p);
            assert!(n.x.abs() < 1.0 && n.y.abs() < 1.0 && (0.0..1.0).contains(&n.z), "{n}");
        }
        let top = narrow_vp.project_point3(Vec3::new(0.0, 19.5, 0.0));
        assert!((0.0..1.0).contains(&top.z), "{top}");
        // A focus a fraction of a texel away leaves the matrix as it was.
        let nudged = focus.map(|p| p + Vec3::new(1e-4, 0.0, 0.0));
        assert_eq!(directional_view_projection(down, &casters, &nudged, 1024).0, narrow_vp);
    }
}
