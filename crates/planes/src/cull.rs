//! Culling the planes to the light's volume.
//!
//! # The light's volume
//!
//! A spot light reaches the solid cone of its outer half-angle; a point light reaches everywhere. Either is cut at
//! the *influence radius* R ([`influence_radius`]): the light's `range` (beyond which glTF's window makes ξ exactly
//! zero), or the [`cutoff_radius`] of an intensity cutoff, whichever is smaller; unbounded with neither. The view
//! frustum bounds the rest, so a spot light with neither still gives a finite volume.
//!
//! # What is culled
//!
//! - Depth: a plane is skipped when its cross-section of the frustum cannot contribute.
//! - Quads: on each plane, a quad is kept when it meets both the cone's cross-section and the ball's. Both sets
//!   matter separately: the falloff I(θ,Φ) is evaluated per fragment, but the range window is in the vertex
//!   weights, which Gouraud interpolation spreads over the quad, so a quad that meets both but not their
//!   intersection still contributes. (Only [`crate::WeightMode::Fragment`] could cull to the intersection; it is
//!   not worth a second code path.)
//! - The test is exact, not a bounding sphere. Each cross-section S is convex (a conic section, a disc), so within
//!   a row of quads S's x-extent is reached on the row's bottom or top grid line, at S's leftmost or rightmost
//!   point (where its boundary has a vertical tangent) if that lies within the row, or on the rectangle's side
//!   edges. So the chords of S on the horizontal grid lines and the two side edges, each a quadratic solved once,
//!   and S's two extreme points give every row's span of kept quads exactly, in O(rows) per plane: a section
//!   smaller than a quad is kept through its extreme points.
//! - All of it is conservative: the cone's half-angle is widened by 0.1% + 2·10⁻⁴ rad, R by 0.01%, chords by 10⁻⁶
//!   in NDC, and a ball of 10⁻³·(1 + |light| + |camera|) metres around the apex is always kept, which covers the
//!   rounding of f32 fragment positions (the falloff and ξ a GPU computes in f32 are exactly zero outside these
//!   margins). In slab mode a vertex stands for its whole slab, so R grows by the slab's half-length along the
//!   steepest ray of the frustum.
//!
//! So a dropped quad contributes exactly zero: with culling on and off, the [CPU evaluator](crate::PlaneMesh::radiance)
//! returns bit-identical values (without an intensity cutoff; with one, the difference is bounded by the cutoff).
//! A volume out of view gives no planes at all.

use glam::DVec3;
use shafts_model::reference::LitMedium;
use shafts_model::{IlluminationMap, Light};
use std::f64::consts::PI;

/// Relative widening of the cone's half-angle for culling.
const ANGLE_MARGIN_REL: f64 = 1e-3;
/// Absolute widening of the cone's half-angle for culling, radians.
const ANGLE_MARGIN_ABS: f64 = 2e-4;
/// Relative widening of the influence radius for culling.
const RADIUS_MARGIN_REL: f64 = 1e-4;
/// The radius of the ball kept around the apex, relative to 1 + |light| + |camera| (metres).
const APEX_MARGIN_REL: f64 = 1e-3;
/// Widening of every chord and box, in NDC units.
const NDC_MARGIN: f64 = 1e-6;

/// The distance (metres) beyond which no metre of any view ray can gather more in-scattered radiance than `cutoff`
/// (the light's intensity unit per m³), even unshadowed: the r that solves E σ_s F_max e^{−σr} / r² = cutoff, where
/// E is the light's largest channel of emission times the map's largest texel, σ_s the scattering and σ the
/// extinction coefficient, and F_max the phase function's maximum. 0 when the light cannot scatter anything;
/// infinite when `cutoff` is not a positive number.
pub fn cutoff_radius(lit: &LitMedium<'_>, cutoff: f32) -> f64 {
    let map_max = lit.map.map_or(1.0, IlluminationMap::max_value);
    let peak = f64::from(lit.light.emission().max_element() * map_max)
        * f64::from(lit.medium.scattering)
        * lit.phase.max_value();
    let cutoff = f64::from(cutoff);
    if !(cutoff > 0.0) || !peak.is_finite() {
        return f64::INFINITY;
    }
    if !(peak > 0.0) {
        return 0.0;
    }
    // σ r + 2 ln r = L, increasing in r. With u = ln r: σ eᵘ + 2u = L, bracketed by u ≤ L/2 (σ = 0).
    let target = (peak / cutoff).ln();
    let sigma = f64::from(lit.medium.extinction).max(0.0);
    let (mut lo, mut hi) = (target / 2.0 - 800.0, target / 2.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if sigma * mid.exp() + 2.0 * mid < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi.exp()
}

/// The light's influence radius R in metres: the smaller of its `range` and the [`cutoff_radius`] of `cutoff`;
/// infinite with neither, and for a directional light.
pub fn influence_radius(lit: &LitMedium<'_>, cutoff: Option<f32>) -> f64 {
    if lit.light.is_directional() {
        return f64::INFINITY;
    }
    let range = lit.light.range().map_or(f64::INFINITY, f64::from);
    let cut = cutoff.map_or(f64::INFINITY, |c| cutoff_radius(lit, c));
    range.min(cut)
}

/// Where a medium bounded by fog volumes can be, as the planes see it: the view depths of the volumes' corners and,
/// when every corner is in front of the camera, the NDC rectangle of their projections (which holds every plane's
/// cross-section of the volumes, the boxes being convex and the projection of a cross-section lying inside the
/// projection of its box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FogCull {
    /// View depths [nearest, farthest] of the corners.
    pub depths: (f64, f64),
    /// NDC [x0, y0, x1, y1], or `None` when some corner is at or behind the camera.
    pub rect: Option<[f64; 4]>,
}

impl FogCull {
    /// `None` when the medium fills space.
    pub fn new(view: &View, volumes: &shafts_model::FogVolumes) -> Option<Self> {
        if !volumes.is_bounded() {
            return None;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut rect = Some([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY]);
        for volume in volumes.as_slice().iter().filter(|v| v.density > 0.0) {
            for corner in volume.corners() {
                let v = corner.as_dvec3() - view.eye;
                let z = v.dot(view.forward);
                lo = lo.min(z);
                hi = hi.max(z);
                if z <= 0.0 {
                    rect = None;
                }
                if let Some(r) = rect.as_mut() {
                    let (x, y) = (v.dot(view.right) / (z * view.tx), v.dot(view.up) / (z * view.ty));
                    *r = [r[0].min(x), r[1].min(y), r[2].max(x), r[3].max(y)];
                }
            }
        }
        Some(Self { depths: (lo, hi), rect })
    }
}

/// An interval of a line parameter; empty when `lo > hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub const EMPTY: Self = Self { lo: f64::INFINITY, hi: f64::NEG_INFINITY };
    pub const ALL: Self = Self { lo: f64::NEG_INFINITY, hi: f64::INFINITY };

    #[inline]
    pub fn is_empty(&self) -> bool {
        !(self.lo <= self.hi)
    }

    #[inline]
    pub fn intersect(self, other: Self) -> Self {
        Self {
            lo: if other.lo > self.lo { other.lo } else { self.lo },
            hi: if other.hi < self.hi { other.hi } else { self.hi },
        }
    }

    #[inline]
    fn hull(self, other: Self) -> Self {
        match (self.is_empty(), other.is_empty()) {
            (true, _) => other,
            (_, true) => self,
            _ => Self {
                lo: if other.lo < self.lo { other.lo } else { self.lo },
                hi: if other.hi > self.hi { other.hi } else { self.hi },
            },
        }
    }

    #[inline]
    fn widen(self, by: f64) -> Self {
        if self.is_empty() { self } else { Self { lo: self.lo - by, hi: self.hi + by } }
    }
}

/// {s : a s² + b s + c ≥ 0} as up to two intervals. Coefficients below 10⁻¹³ of the largest count as zero.
#[inline]
fn quadratic_nonnegative(a: f64, b: f64, c: f64) -> [Interval; 2] {
    let disc = b * b - 4.0 * a * c;
    // The common case first: a downward parabola that never reaches zero (a line that misses the section).
    if a < 0.0 && disc < 0.0 && -a > 1e-13 * (b.abs() + c.abs()) {
        return [Interval::EMPTY, Interval::EMPTY];
    }
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale.is_nan() || scale == 0.0 {
        return [Interval::ALL, Interval::EMPTY];
    }
    let tiny = 1e-13 * scale;
    if a.abs() <= tiny {
        if b.abs() <= tiny {
            return [if c >= -tiny { Interval::ALL } else { Interval::EMPTY }, Interval::EMPTY];
        }
        let root = -c / b;
        let half = if b > 0.0 {
            Interval { lo: root, hi: f64::INFINITY }
        } else {
            Interval { lo: f64::NEG_INFINITY, hi: root }
        };
        return [half, Interval::EMPTY];
    }
    if disc < 0.0 {
        return [if a > 0.0 { Interval::ALL } else { Interval::EMPTY }, Interval::EMPTY];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (r1, r2) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    let (r1, r2) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
    if a > 0.0 {
        [Interval { lo: f64::NEG_INFINITY, hi: r1 }, Interval { lo: r2, hi: f64::INFINITY }]
    } else {
        [Interval { lo: r1, hi: r2 }, Interval::EMPTY]
    }
}

/// The camera's frame in f64: the point at NDC (x, y) and view depth z is `eye + z (forward + x tx right + y ty up)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct View {
    pub eye: DVec3,
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub tx: f64,
    pub ty: f64,
}

impl View {
    pub fn new(camera: &crate::Camera) -> Self {
        let q = camera.orientation.normalize().as_dquat();
        let ty = (0.5 * f64::from(camera.fov_y)).tan();
        Self {
            eye: camera.position.as_dvec3(),
            forward: q * DVec3::NEG_Z,
            right: q * DVec3::X,
            up: q * DVec3::Y,
            tx: ty * f64::from(camera.aspect),
            ty,
        }
    }

    /// The length of the frustum's steepest ray per unit of view depth: 1/cos ψ at the image's corners.
    pub fn max_ray_stretch(&self) -> f64 {
        (1.0 + self.tx * self.tx + self.ty * self.ty).sqrt()
    }
}

/// The culling cone: axis, widened half-angle and tan² of it.
#[derive(Clone, Copy, Debug)]
struct Cone {
    axis: DVec3,
    angle: f64,
    tan2: f64,
}

/// The light's volume, widened for conservative culling.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Volume {
    apex: DVec3,
    cone: Option<Cone>,
    /// The widened influence radius, or infinity.
    pub radius: f64,
    apex_margin: f64,
}

/// A row of kept cells, `[start, end)`; empty when `start >= end`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    const NONE: Self = Self { start: u32::MAX, end: 0 };

    fn include(&mut self, first: usize, last: usize) {
        self.start = self.start.min(first as u32);
        self.end = self.end.max(last as u32 + 1);
    }

    pub fn len(&self) -> u32 {
        self.end.saturating_sub(self.start)
    }
}

/// The cells `first..=last` whose closed extent `[lines[i], lines[i+1]]` overlaps `iv` (clipped to the lines), or
/// `None`. The lines are nearly uniform (at most one inserted), so the cells are guessed arithmetically and the
/// guesses corrected against the lines.
#[inline]
fn cells_overlapping(lines: &[f64], iv: Interval) -> Option<(usize, usize)> {
    let n = lines.len() - 1;
    let (first_line, last_line) = (lines[0], lines[n]);
    let lo = if iv.lo > first_line { iv.lo } else { first_line };
    let hi = if iv.hi < last_line { iv.hi } else { last_line };
    if !(lo <= hi) {
        return None;
    }
    // Both lie in [first_line, last_line], so the guesses are in 0..=n before the clamp.
    let scale = n as f64 / (last_line - first_line);
    let guess = |x: f64| (((x - first_line) * scale) as usize).min(n - 1);
    // first: the smallest i with lines[i + 1] >= lo.
    let mut first = guess(lo);
    while first > 0 && lines[first] >= lo {
        first -= 1;
    }
    while first < n - 1 && lines[first + 1] < lo {
        first += 1;
    }
    // last: the largest i with lines[i] <= hi.
    let mut last = guess(hi);
    while last < n - 1 && lines[last + 1] <= hi {
        last += 1;
    }
    while last > 0 && lines[last] > hi {
        last -= 1;
    }
    (first <= last).then_some((first, last))
}

impl Volume {
    /// The volume of `lit`'s light bounded by `radius` (metres, possibly infinite), widened for culling, for a
    /// camera at `eye`.
    pub fn new(lit: &LitMedium<'_>, radius: f64, eye: DVec3) -> Self {
        let apex = crate::apex(lit.light).as_dvec3();
        let cone = match lit.light {
            Light::Spot(spot) => {
                let angle =
                    (f64::from(spot.outer_angle) * (1.0 + ANGLE_MARGIN_REL) + ANGLE_MARGIN_ABS).min(0.5 * PI - 1e-9);
                let axis = (lit.light.orientation_f64() * DVec3::NEG_Z).normalize();
                Some(Cone { axis, angle, tan2: angle.tan().powi(2) })
            }
            Light::Point(_) | Light::Directional(_) => None,
        };
        let scale = 1.0 + apex.length() + eye.length();
        let radius = if radius.is_finite() { radius * (1.0 + RADIUS_MARGIN_REL) + 1e-5 * scale } else { radius };
        Self { apex, cone, radius, apex_margin: APEX_MARGIN_REL * scale }
    }

    /// The volume grown to hold every point within `distance` of it: a spot's cone with its apex moved back along
    /// the axis by `distance / sin(angle)` (a cone holds the points within that distance of the cone of the same
    /// angle whose apex is that far ahead), the ball by as much again. A slab's fragments under a spot sample the
    /// beam anywhere along their ray through the slab, up to `distance` from their plane.
    pub fn grown(&self, distance: f64) -> Self {
        let Some(cone) = self.cone else {
            return Self { radius: self.radius + distance, ..*self };
        };
        let back = distance / cone.angle.sin().max(1e-9);
        Self { apex: self.apex - cone.axis * back, radius: self.radius + distance + back, ..*self }
    }

    /// Whether the volume reaches everywhere (a point light with no bound): nothing can be culled.
    pub fn is_everywhere(&self, radius: f64) -> bool {
        self.cone.is_none() && radius.is_infinite()
    }

    /// The range of view depths the volume spans with influence radius `radius` (before the frustum): exact for
    /// the widened spherical sector, plus the apex margin.
    ///
    /// With `joint` false it is the range where a plane meets both the (unbounded) cone and the ball, which may
    /// be wider: see [`Volume::footprint`].
    pub fn depth_extent(&self, view: &View, radius: f64, joint: bool) -> (f64, f64) {
        let za = (self.apex - view.eye).dot(view.forward);
        if !joint && radius.is_finite() {
            let (lo, hi) = self.depth_extent(view, f64::INFINITY, true);
            return (lo.max(za - radius - self.apex_margin), hi.min(za + radius + self.apex_margin));
        }
        let (m_lo, m_hi) = match self.cone {
            Some(cone) => {
                let cos_phi = view.forward.dot(cone.axis);
                let sin_phi = view.forward.cross(cone.axis).length();
                let phi = sin_phi.atan2(cos_phi);
                ((phi + cone.angle).min(PI).cos(), (phi - cone.angle).max(0.0).cos())
            }
            None => (-1.0, 1.0),
        };
        let (lo, hi) = if radius.is_finite() {
            (za + radius * m_lo.min(0.0), za + radius * m_hi.max(0.0))
        } else {
            (if m_lo < 0.0 { f64::NEG_INFINITY } else { za }, if m_hi > 0.0 { f64::INFINITY } else { za })
        };
        (lo - self.apex_margin, hi + self.apex_margin)
    }

    /// Fills `spans` (one per row of cells) with the cells of the plane at view depth `z` that may contribute, for
    /// influence radius `radius` and a grid with lines `xs` and `ys` (NDC, increasing, from −1 to 1). Returns
    /// whether any cell is kept. `scratch` is working memory.
    ///
    /// A cell is kept when it meets the cone's cross-section and, separately, the ball's: the falloff I(θ,Φ) is
    /// per fragment, but with per-vertex weights the range window is interpolated across the quad, so a quad that
    /// meets both but not their intersection still contributes.
    pub fn footprint(
        &self,
        view: &View,
        z: f64,
        radius: f64,
        (xs, ys): (&[f64], &[f64]),
        spans: &mut [Span],
        scratch: &mut FootprintScratch,
    ) -> bool {
        let (nx, ny) = (xs.len() - 1, ys.len() - 1);
        debug_assert_eq!(spans.len(), ny);
        let (lo, hi) = self.depth_extent(view, radius, false);
        if !(z >= lo && z <= hi) {
            spans.fill(Span::default());
            return false;
        }
        let full = Span { start: 0, end: nx as u32 };
        if self.is_everywhere(radius) {
            spans.fill(full);
            return true;
        }
        let o = view.eye + z * view.forward - self.apex;
        let (ex, ey) = (z * view.tx * view.right, z * view.ty * view.up);
        let section = Section::new(self, o, ex, ey, radius);
        let FootprintScratch { cells, other } = scratch;
        // The cone's cells, then the ball's, intersected row by row.
        // A convex set that holds the rectangle's four corners holds all of it.
        let corners = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)];
        match section.cone {
            Some(cone) if !corners.iter().all(|&(x, y)| cone.contains(x, y)) => {
                convex_spans(|line| cone.chord(line), cone.extremes(), (xs, ys), spans, cells)
            }
            _ => spans.fill(full),
        }
        if let Some(disc) = section.disc {
            other.clear();
            other.resize(ny, Span::NONE);
            match disc {
                Some(disc) if corners.iter().all(|&(x, y)| disc.contains(x, y)) => other.fill(full),
                Some(disc) => convex_spans(|line| disc.chord(line), disc.extremes(), (xs, ys), other, cells),
                None => other.fill(Span::default()),
            }
            for (span, o) in spans.iter_mut().zip(other.iter()) {
                *span = Span { start: span.start.max(o.start), end: span.end.min(o.end) };
            }
        }
        // The ball around the apex, which f32 rounding blurs.
        let dz = o.dot(view.forward);
        if dz.abs() <= self.apex_margin {
            let rho = (self.apex_margin * self.apex_margin - dz * dz).max(0.0).sqrt();
            let (cx, cy) = (-o.dot(ex) / ex.length_squared(), -o.dot(ey) / ey.length_squared());
            let (hx, hy) = (rho / ex.length(), rho / ey.length());
            let bbox = (Interval { lo: cx - hx, hi: cx + hx }, Interval { lo: cy - hy, hi: cy + hy });
            include_box(bbox, (xs, ys), spans);
        }
        let mut any = false;
        for span in spans.iter_mut() {
            if span.start >= span.end {
                *span = Span::default();
            } else {
                any = true;
            }
        }
        any
    }
}

/// A grid line of a plane, in NDC.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Line {
    /// y = const, parametrised by x.
    Horizontal(f64),
    /// x = const, parametrised by y.
    Vertical(f64),
}

/// A plane's cross-sections of the cone and of the ball, in its NDC (x, y), with `P − apex = o + x ex + y ey`.
#[derive(Clone, Copy, Debug)]
struct Section {
    /// The forward cone's section, `None` for a point light (everything).
    cone: Option<ConeSection>,
    /// The ball's section: `None` for an unbounded ball (everything), `Some(None)` when the plane misses it.
    disc: Option<Option<Disc>>,
}

/// The forward cone's cross-section: q(x, y) = tan²θ ((P − a)·d)² − |(P − a)⊥|² ≥ 0 with l = (P − a)·d ≥ 0.
#[derive(Clone, Copy, Debug)]
struct ConeSection {
    /// q's coefficients, in the order [xx, yy, xy, x, y, 1].
    q: [f64; 6],
    /// l's coefficients, [1, x, y].
    l: [f64; 3],
}

/// The ball's cross-section: an axis-aligned ellipse in NDC, centre and radii.
#[derive(Clone, Copy, Debug)]
struct Disc {
    cx: f64,
    cy: f64,
    rx: f64,
    ry: f64,
}

impl Section {
    fn new(volume: &Volume, o: DVec3, ex: DVec3, ey: DVec3, radius: f64) -> Self {
        let cone = volume.cone.map(|cone| {
            let d = cone.axis;
            let t = cone.tan2;
            let (lo, lx, ly) = (o.dot(d), ex.dot(d), ey.dot(d));
            let (po, px, py) = (o - lo * d, ex - lx * d, ey - ly * d);
            let q = [
                t * lx * lx - px.dot(px),
                t * ly * ly - py.dot(py),
                2.0 * (t * lx * ly - px.dot(py)),
                2.0 * (t * lo * lx - po.dot(px)),
                2.0 * (t * lo * ly - po.dot(py)),
                t * lo * lo - po.dot(po),
            ];
            ConeSection { q, l: [lo, lx, ly] }
        });
        let disc = radius.is_finite().then(|| {
            // ex ⊥ ey, both ⊥ the plane's normal.
            let normal = ex.cross(ey).normalize();
            let dz = o.dot(normal);
            let rho2 = radius * radius - dz * dz;
            (rho2 >= 0.0).then(|| {
                let rho = rho2.sqrt();
                let (cx, cy) = (-o.dot(ex) / ex.length_squared(), -o.dot(ey) / ey.length_squared());
                Disc { cx, cy, rx: rho / ex.length(), ry: rho / ey.length() }
            })
        });
        Self { cone, disc }
    }
}

impl ConeSection {
    /// Whether (x, y) lies in the section (strictly inside the forward nappe).
    fn contains(&self, x: f64, y: f64) -> bool {
        let [xx, yy, xy, qx, qy, c] = self.q;
        let [lo, lx, ly] = self.l;
        (xx * x + xy * y + qx) * x + (yy * y + qy) * y + c > 0.0 && lo + lx * x + ly * y > 0.0
    }

    /// The chord on `line`, within the plane's rectangle (s ∈ [−1, 1]), widened.
    #[inline]
    fn chord(&self, line: Line) -> Interval {
        let [xx, yy, xy, x, y, c] = self.q;
        let [lo, lx, ly] = self.l;
        let ((a, b, c), (l0, l1)) = match line {
            Line::Horizontal(k) => ((xx, xy * k + x, (yy * k + y) * k + c), (lo + k * ly, lx)),
            Line::Vertical(k) => ((yy, xy * k + y, (xx * k + x) * k + c), (lo + k * lx, ly)),
        };
        let pieces = quadratic_nonnegative(a, b, c);
        if pieces[0].is_empty() {
            return Interval::EMPTY;
        }
        // The forward nappe: l0 + l1 s ≥ 0.
        let forward = if l1.abs() <= 1e-15 * (lo.abs() + lx.abs() + ly.abs()) {
            if l0 >= 0.0 { Interval::ALL } else { Interval::EMPTY }
        } else if l1 > 0.0 {
            Interval { lo: -l0 / l1, hi: f64::INFINITY }
        } else {
            Interval { lo: f64::NEG_INFINITY, hi: -l0 / l1 }
        };
        let chord = pieces[0].intersect(forward).hull(pieces[1].intersect(forward));
        Interval { lo: -1.0, hi: 1.0 }.intersect(chord).widen(NDC_MARGIN)
    }

    /// The points of the section's boundary with a vertical tangent (its leftmost and rightmost points, when it
    /// has them): where q = 0 and ∂q/∂y = 0, on the forward nappe.
    fn extremes(&self) -> [Option<(f64, f64)>; 2] {
        let [axx, ayy, axy, ax, ay, a0] = self.q;
        let [lo, lx, ly] = self.l;
        let scale = self.q.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        if !(ayy.abs() > 1e-12 * scale) {
            // Linear in y along vertical lines: no vertical tangent at a finite point.
            return [None, None];
        }
        // ∂q/∂y = 0: y = −(axy x + ay) / (2 ayy); then q = 0 is (axy x + ay)² − 4 ayy (axx x² + ax x + a0) = 0.
        let (a, b, c) = (axy * axy - 4.0 * ayy * axx, 2.0 * axy * ay - 4.0 * ayy * ax, ay * ay - 4.0 * ayy * a0);
        let roots = if a.abs() > 1e-12 * (b.abs() + c.abs()) {
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                return [None, None];
            }
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            if q == 0.0 { [Some(0.0), None] } else { [Some(q / a), Some(c / q)] }
        } else if b != 0.0 {
            [Some(-c / b), None]
        } else {
            [None, None]
        };
        let tol = 1e-9 * (lo.abs() + lx.abs() + ly.abs());
        roots.map(|root| {
            let x = root?;
            let y = -(axy * x + ay) / (2.0 * ayy);
            (x.is_finite() && y.is_finite() && lo + lx * x + ly * y >= -tol).then_some((x, y))
        })
    }
}

impl Disc {
    /// Whether (x, y) lies in the disc.
    fn contains(&self, x: f64, y: f64) -> bool {
        let (u, v) = ((x - self.cx) / self.rx, (y - self.cy) / self.ry);
        u * u + v * v <= 1.0
    }

    /// The chord on `line`, within the plane's rectangle, widened.
    #[inline]
    fn chord(&self, line: Line) -> Interval {
        let (centre, radius, offset) = match line {
            Line::Horizontal(k) => (self.cx, self.rx, (k - self.cy) / self.ry),
            Line::Vertical(k) => (self.cy, self.ry, (k - self.cx) / self.rx),
        };
        let h2 = 1.0 - offset * offset;
        if !(h2 >= 0.0) {
            return Interval::EMPTY;
        }
        let half = radius * h2.sqrt();
        Interval { lo: -1.0, hi: 1.0 }.intersect(Interval { lo: centre - half, hi: centre + half }).widen(NDC_MARGIN)
    }

    /// The leftmost and rightmost points.
    fn extremes(&self) -> [Option<(f64, f64)>; 2] {
        [Some((self.cx - self.rx, self.cy)), Some((self.cx + self.rx, self.cy))]
    }
}

/// Working memory for [`Volume::footprint`].
#[derive(Clone, Debug, Default)]
pub(crate) struct FootprintScratch {
    cells: Vec<Option<(usize, usize)>>,
    other: Vec<Span>,
}

/// Sets `spans` to the cells of the grid that meet a closed convex set S, given its chords on lines and the points
/// of its boundary with a vertical tangent. `cells` is scratch space.
///
/// S's part in a row's band is convex, so the cells it meets there are those overlapping its x-extent, and that
/// extent is reached on the band's bottom or top line, at S's leftmost or rightmost point if that lies within the
/// band (a local extreme of x over a convex set is its global one), or, when S runs out of the rectangle, on the
/// rectangle's left or right edge. So the chords on the horizontal lines, on the two side edges and the two
/// extreme points find every cell, in O(rows) per plane.
fn convex_spans(
    chord: impl Fn(Line) -> Interval,
    extremes: [Option<(f64, f64)>; 2],
    (xs, ys): (&[f64], &[f64]),
    spans: &mut [Span],
    cells: &mut Vec<Option<(usize, usize)>>,
) {
    let nx = xs.len() - 1;
    spans.fill(Span::NONE);
    cells.clear();
    cells.extend(ys.iter().map(|&y| cells_overlapping(xs, chord(Line::Horizontal(y)))));
    for (j, span) in spans.iter_mut().enumerate() {
        for (a, b) in [cells[j], cells[j + 1]].into_iter().flatten() {
            span.include(a, b);
        }
    }
    for (i, x) in [(0, xs[0]), (nx - 1, xs[nx])] {
        if let Some((a, b)) = cells_overlapping(ys, chord(Line::Vertical(x))) {
            for span in &mut spans[a..=b] {
                span.include(i, i);
            }
        }
    }
    for (x, y) in extremes.into_iter().flatten() {
        let point = (Interval { lo: x, hi: x }, Interval { lo: y, hi: y });
        include_box(point, (xs, ys), spans);
    }
    #[cfg(test)]
    check_spans(&chord, (xs, ys), spans);
}

/// The tests' oracle for [`convex_spans`]: the cells whose edges overlap the chords of every grid line, which
/// [`convex_spans`] must include. The oracle's chords are narrowed by twice the margin both are widened by, so that
/// a boundary passing within the margin of a grid corner (where widening along x and along y disagree) does not
/// count.
#[cfg(test)]
fn check_spans(chord: &impl Fn(Line) -> Interval, (xs, ys): (&[f64], &[f64]), spans: &[Span]) {
    let nx = xs.len() - 1;
    let narrow = |line: Line| {
        let c = chord(line);
        if c.is_empty() { c } else { Interval { lo: c.lo + 2.0 * NDC_MARGIN, hi: c.hi - 2.0 * NDC_MARGIN } }
    };
    let mut plain = vec![Span::NONE; spans.len()];
    for (j, span) in plain.iter_mut().enumerate() {
        for y in [ys[j], ys[j + 1]] {
            if let Some((a, b)) = cells_overlapping(xs, narrow(Line::Horizontal(y))) {
                span.include(a, b);
            }
        }
    }
    for (i, &x) in xs.iter().enumerate() {
        if let Some((a, b)) = cells_overlapping(ys, narrow(Line::Vertical(x))) {
            for span in &mut plain[a..=b] {
                span.include(i.saturating_sub(1), i.min(nx - 1));
            }
        }
    }
    for (j, (p, s)) in plain.iter().zip(spans).enumerate() {
        if p.start < p.end {
            assert!(s.start <= p.start && s.end >= p.end, "row {j}: {s:?} misses cells of {p:?}");
        }
    }
}

/// Marks the cells overlapping `bbox` (x and y intervals in NDC), widened.
fn include_box((bx, by): (Interval, Interval), (xs, ys): (&[f64], &[f64]), spans: &mut [Span]) {
    let (Some((a, b)), Some((c, d))) =
        (cells_overlapping(xs, bx.widen(NDC_MARGIN)), cells_overlapping(ys, by.widen(NDC_MARGIN)))
    else {
        return;
    };
    for span in &mut spans[c..=d] {
        span.include(a, b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use shafts_model::{Medium, Phase, PointLight, SpotLight};

    #[test]
    fn quadratic_sets() {
        let [a, b] = quadratic_nonnegative(-1.0, 0.0, 1.0);
        assert_eq!((a.lo, a.hi), (-1.0, 1.0));
        assert!(b.is_empty());
        let [a, b] = quadratic_nonnegative(1.0, 0.0, -4.0);
        assert_eq!((a.hi, b.lo), (-2.0, 2.0));
        assert!(quadratic_nonnegative(-1.0, 0.0, -1.0)[0].is_empty());
        assert_eq!(quadratic_nonnegative(1.0, 0.0, 1.0)[0], Interval::ALL);
        let [lin, _] = quadratic_nonnegative(0.0, 2.0, -1.0);
        assert_eq!((lin.lo, lin.hi), (0.5, f64::INFINITY));
    }

    #[test]
    fn cells_overlapping_matches_a_binary_search() {
        let reference = |lines: &[f64], iv: Interval| {
            let n = lines.len() - 1;
            let iv = iv.intersect(Interval { lo: lines[0], hi: lines[n] });
            if iv.is_empty() {
                return None;
            }
            let first = lines[1..].partition_point(|&x| x < iv.lo).min(n - 1);
            let last = lines[..n].partition_point(|&x| x <= iv.hi).saturating_sub(1);
            (first <= last).then_some((first, last))
        };
        for n in [1usize, 2, 5, 30, 64] {
            let mut lines: Vec<f64> = (0..=n).map(|i| f64::from((-1.0 + 2.0 * i as f64 / n as f64) as f32)).collect();
            for inserted in [None, Some(0.123), Some(-0.999), Some(0.9999)] {
                if let Some(x) = inserted {
                    let at = lines.partition_point(|&l| l < x);
                    lines.insert(at, x);
                }
                let mut k = 0u64;
                for a in -120..=120 {
                    for w in [0.0, 1e-9, 0.01, 0.3, 3.0] {
                        k += 1;
                        let lo = f64::from(a) / 100.0 + (k % 7) as f64 * 1e-7;
                        let iv = Interval { lo, hi: lo + w };
                        assert_eq!(cells_overlapping(&lines, iv), reference(&lines, iv), "{lines:?} {iv:?}");
                    }
                }
                for &l in &lines {
                    let iv = Interval { lo: l, hi: l };
                    assert_eq!(cells_overlapping(&lines, iv), reference(&lines, iv));
                }
            }
        }
    }

    #[test]
    fn cells_overlap_closed_extents() {
        let lines = [-1.0, -0.5, 0.0, 0.5, 1.0];
        assert_eq!(cells_overlapping(&lines, Interval { lo: -0.2, hi: 0.1 }), Some((1, 2)));
        assert_eq!(cells_overlapping(&lines, Interval { lo: 0.0, hi: 0.0 }), Some((1, 2)));
        assert_eq!(cells_overlapping(&lines, Interval { lo: -5.0, hi: -1.0 }), Some((0, 0)));
        assert_eq!(cells_overlapping(&lines, Interval { lo: 1.5, hi: 2.0 }), None);
        assert_eq!(cells_overlapping(&lines, Interval::ALL), Some((0, 3)));
    }

    #[test]
    fn cutoff_radius_solves_its_equation() {
        let light = Light::Point(PointLight { intensity: 50.0, ..PointLight::default() });
        for sigma in [0.0f32, 0.1, 2.0] {
            let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(sigma), phase: Phase::Isotropic };
            let cutoff = 1e-3f32;
            let r = cutoff_radius(&lit, cutoff);
            let peak = 50.0 * f64::from(sigma) / (4.0 * PI);
            if sigma == 0.0 {
                assert_eq!(r, 0.0);
                continue;
            }
            let at = peak * (-f64::from(sigma) * r).exp() / (r * r);
            assert!((at / f64::from(cutoff) - 1.0).abs() < 1e-9, "σ = {sigma}: {at}");
            assert_eq!(influence_radius(&lit, Some(cutoff)), r);
        }
        let ranged = Light::Point(PointLight { range: Some(2.0), ..PointLight::default() });
        let lit = LitMedium { light: &ranged, map: None, medium: Medium::uniform(0.1), phase: Phase::Isotropic };
        assert_eq!(influence_radius(&lit, None), 2.0);
        assert_eq!(influence_radius(&lit, Some(1e9)), cutoff_radius(&lit, 1e9));
        assert!(cutoff_radius(&lit, 1e9) < 2.0);
    }

    #[test]
    fn depth_extent_of_a_sector() {
        // A spot at depth 5 pointing straight away from the camera, 30°, range 2: depths [5, 7].
        let cam = crate::Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
        let view = View::new(&cam);
        let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 0.0, -5.0), Vec3::NEG_Z, 30f32.to_radians()));
        let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.1), phase: Phase::Isotropic };
        let vol = Volume::new(&lit, 2.0, view.eye);
        let (lo, hi) = vol.depth_extent(&view, 2.0, true);
        assert!((lo - 5.0).abs() < 0.01 && (hi - 7.0).abs() < 0.01, "{lo} {hi}");
        // Pointing sideways (+X): depths 5 ± 2 sin 30°.
        let side = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 0.0, -5.0), Vec3::X, 30f32.to_radians()));
        let lit = LitMedium { light: &side, ..lit };
        let vol = Volume::new(&lit, 2.0, view.eye);
        let (lo, hi) = vol.depth_extent(&view, 2.0, true);
        assert!((lo - 4.0).abs() < 0.01 && (hi - 6.0).abs() < 0.01, "{lo} {hi}");
        // Unbounded, pointing at the camera: everything up to the apex.
        let back = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 30f32.to_radians()));
        let lit = LitMedium { light: &back, ..lit };
        let vol = Volume::new(&lit, f64::INFINITY, view.eye);
        let (lo, hi) = vol.depth_extent(&view, f64::INFINITY, true);
        assert!(lo == f64::NEG_INFINITY && (hi - 5.0).abs() < 0.01);
    }
}
