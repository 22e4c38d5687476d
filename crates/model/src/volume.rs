//! Fog volumes: oriented boxes that bound where the medium is, as Bevy's and Godot's `FogVolume` do.
//!
//! A medium with no volumes fills all of space (the paper's setting). A medium with volumes exists only inside
//! them: at a point, σ_t and σ_s are the medium's coefficients times the sum of the `density` of every volume that
//! contains the point, so overlapping volumes add, as they do in those engines. The optical depth along a segment
//! is then σ_t Σᵢ densityᵢ · |segment ∩ boxᵢ|.
//!
//! A box is `center`, `orientation` (local to world) and `half_extents` along its local axes, metres.

use glam::{DQuat, DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

/// The most fog volumes a medium holds (the GPU passes keep them in one uniform block).
pub const MAX_FOG_VOLUMES: usize = 8;

/// An oriented box of medium.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FogVolume {
    /// The box's centre, world space, metres.
    pub center: Vec3,
    /// Rotation from the box's local axes into world space (unit quaternion).
    pub orientation: Quat,
    /// Half the box's size along its local X, Y and Z, metres, each > 0.
    pub half_extents: Vec3,
    /// Factor on the medium's coefficients inside the box, finite and ≥ 0.
    pub density: f32,
}

impl Default for FogVolume {
    /// A 2 m cube at the origin, density 1.
    fn default() -> Self {
        Self { center: Vec3::ZERO, orientation: Quat::IDENTITY, half_extents: Vec3::ONE, density: 1.0 }
    }
}

impl FogVolume {
    /// An axis-aligned box from its corners (in any order), density 1.
    pub fn from_corners(a: Vec3, b: Vec3) -> Self {
        Self { center: 0.5 * (a + b), orientation: Quat::IDENTITY, half_extents: 0.5 * (a - b).abs(), density: 1.0 }
    }

    fn in_box_frame(&self, point: DVec3, direction: DVec3) -> (DVec3, DVec3) {
        let inverse: DQuat = self.orientation.as_dquat().normalize().inverse();
        (inverse * (point - self.center.as_dvec3()), inverse * direction)
    }

    /// Whether `point` is inside the box (its faces included).
    pub fn contains(&self, point: DVec3) -> bool {
        let (local, _) = self.in_box_frame(point, DVec3::ZERO);
        let h = self.half_extents.as_dvec3();
        local.x.abs() <= h.x && local.y.abs() <= h.y && local.z.abs() <= h.z
    }

    /// The parameters `[t_in, t_out]` where the line `origin + t direction` is inside the box, or `None` when it
    /// misses it (the slab method in the box's frame; `direction` need not be unit).
    pub fn line_interval(&self, origin: DVec3, direction: DVec3) -> Option<[f64; 2]> {
        let (o, d) = self.in_box_frame(origin, direction);
        let h = self.half_extents.as_dvec3();
        let (mut t_in, mut t_out) = (f64::NEG_INFINITY, f64::INFINITY);
        for axis in 0..3 {
            if d[axis] == 0.0 {
                if o[axis].abs() > h[axis] {
                    return None;
                }
                continue;
            }
            let a = (-h[axis] - o[axis]) / d[axis];
            let b = (h[axis] - o[axis]) / d[axis];
            t_in = t_in.max(a.min(b));
            t_out = t_out.min(a.max(b));
        }
        (t_in <= t_out).then_some([t_in, t_out])
    }

    /// How much of `origin + s direction`, s in [0, `limit`], lies inside the box, in units of s (`fog_unit_extent`
    /// in `model.wgsl`, in the box's unit frame); with `direction` = b − a and `limit` 1, the fraction of the segment
    /// from a to b inside it.
    pub fn ray_extent(&self, origin: DVec3, direction: DVec3, limit: f64) -> f64 {
        match self.line_interval(origin, direction) {
            Some([t_in, t_out]) => (t_out.min(limit) - t_in.max(0.0)).max(0.0),
            None => 0.0,
        }
    }

    /// The eight corners, world space.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            let sign = Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            );
            self.center + self.orientation * (sign * self.half_extents)
        })
    }

    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<(), crate::ModelError> {
        let bad =
            |field, value: f32, expected| crate::ModelError::OutOfRange { field, value: f64::from(value), expected };
        if !self.center.is_finite() {
            return Err(bad("center", f32::NAN, "finite coordinates"));
        }
        if !self.orientation.is_finite() || (self.orientation.length() - 1.0).abs() > 1e-3 {
            return Err(bad("orientation", self.orientation.length(), "a unit quaternion"));
        }
        if let Some(h) = self.half_extents.to_array().into_iter().find(|h| !(h.is_finite() && *h > 0.0)) {
            return Err(bad("half_extents", h, "finite values > 0 metres"));
        }
        if !(self.density.is_finite() && self.density >= 0.0) {
            return Err(bad("density", self.density, "a finite value >= 0"));
        }
        Ok(())
    }
}

/// Where a medium is: everywhere, or inside up to [`MAX_FOG_VOLUMES`] boxes. `Copy`, so a
/// [`Medium`](crate::Medium) stays a plain value.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct FogVolumes {
    len: u8,
    items: [FogVolume; MAX_FOG_VOLUMES],
}

impl Default for FogVolumes {
    fn default() -> Self {
        Self::EVERYWHERE
    }
}

impl PartialEq for FogVolumes {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

const UNIT_VOLUME: FogVolume =
    FogVolume { center: Vec3::ZERO, orientation: Quat::IDENTITY, half_extents: Vec3::ONE, density: 1.0 };

impl FogVolumes {
    /// No volumes: the medium fills all of space.
    pub const EVERYWHERE: Self = Self { len: 0, items: [UNIT_VOLUME; MAX_FOG_VOLUMES] };

    /// The medium inside `volumes`; an empty slice is [`FogVolumes::EVERYWHERE`].
    ///
    /// # Errors
    ///
    /// [`crate::ModelError::OutOfRange`] for more than [`MAX_FOG_VOLUMES`] volumes or one outside its ranges.
    pub fn new(volumes: &[FogVolume]) -> Result<Self, crate::ModelError> {
        if volumes.len() > MAX_FOG_VOLUMES {
            return Err(crate::ModelError::OutOfRange {
                field: "volumes",
                value: volumes.len() as f64,
                expected: "at most 8 fog volumes",
            });
        }
        let mut out = Self::EVERYWHERE;
        for (slot, volume) in out.items.iter_mut().zip(volumes) {
            volume.validate()?;
            *slot = *volume;
        }
        out.len = volumes.len() as u8;
        Ok(out)
    }

    /// The volumes; empty when the medium is everywhere.
    pub fn as_slice(&self) -> &[FogVolume] {
        &self.items[..usize::from(self.len).min(MAX_FOG_VOLUMES)]
    }

    /// Whether the medium is limited to boxes.
    pub fn is_bounded(&self) -> bool {
        self.len > 0
    }

    /// Whether there is one volume and it contains `point`: a box being convex, the way from any point inside it
    /// to `point` then lies inside it, and its optical length is the density times the distance.
    pub fn only_one_holds(&self, point: DVec3) -> bool {
        matches!(self.as_slice(), [volume] if volume.contains(point))
    }

    /// The density factor at `point`: 1 everywhere without volumes, else the sum over the volumes containing it.
    pub fn density_at(&self, point: DVec3) -> f64 {
        if !self.is_bounded() {
            return 1.0;
        }
        self.as_slice().iter().filter(|v| v.contains(point)).map(|v| f64::from(v.density)).sum()
    }

    /// ∫ density dt over `origin + t direction`, t ∈ [t0, t1] (`direction` unit, so the result is in metres);
    /// t1 − t0 without volumes. `t1` may be infinite: without volumes the result is then infinite.
    pub fn optical_length(&self, origin: DVec3, direction: DVec3, t0: f64, t1: f64) -> f64 {
        if t1 <= t0 {
            return 0.0;
        }
        if !self.is_bounded() {
            return t1 - t0;
        }
        let mut sum = 0.0;
        for volume in self.as_slice() {
            if let Some([a, b]) = volume.line_interval(origin, direction) {
                let (a, b) = (a.max(t0), b.min(t1));
                if b > a {
                    sum += f64::from(volume.density) * (b - a);
                }
            }
        }
        sum
    }

    /// The optical length of the straight segment from `a` to `b`.
    pub fn optical_length_between(&self, a: DVec3, b: DVec3) -> f64 {
        let offset = b - a;
        let length = offset.length();
        if length == 0.0 {
            return 0.0;
        }
        self.optical_length(a, offset / length, 0.0, length)
    }

    /// Pushes every t in (t0, t1) where the line enters or leaves a volume.
    pub fn push_boundaries(&self, origin: DVec3, direction: DVec3, t0: f64, t1: f64, out: &mut Vec<f64>) {
        for volume in self.as_slice() {
            if let Some(interval) = volume.line_interval(origin, direction) {
                out.extend(interval.into_iter().filter(|t| *t > t0 && *t < t1));
            }
        }
    }

    /// The parameter interval of `origin + t direction` inside any volume, within [t0, t1]: the first entry and the
    /// last exit; [t0, t1] without volumes; `None` when the segment misses them all.
    pub fn span(&self, origin: DVec3, direction: DVec3, t0: f64, t1: f64) -> Option<[f64; 2]> {
        if !self.is_bounded() {
            return (t1 > t0).then_some([t0, t1]);
        }
        let mut span: Option<[f64; 2]> = None;
        for volume in self.as_slice().iter().filter(|v| v.density > 0.0) {
            if let Some([a, b]) = volume.line_interval(origin, direction) {
                let (a, b) = (a.max(t0), b.min(t1));
                if b > a {
                    span = Some(span.map_or([a, b], |[s, e]| [s.min(a), e.max(b)]));
                }
            }
        }
        span
    }

    /// The axis-aligned bounds of all volumes, `None` without volumes.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let corners = self.as_slice().iter().flat_map(FogVolume::corners);
        corners.fold(None, |acc, c| Some(acc.map_or((c, c), |(lo, hi): (Vec3, Vec3)| (lo.min(c), hi.max(c)))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_through_a_rotated_box_crosses_its_width() {
        let v = FogVolume {
            center: Vec3::new(1.0, 2.0, 3.0),
            orientation: Quat::from_rotation_y(0.7),
            half_extents: Vec3::new(1.0, 0.5, 2.0),
            density: 1.0,
        };
        // Along the box's own local X axis the line is inside for exactly 2 half-extents.
        let dir = (v.orientation * Vec3::X).as_dvec3();
        let origin = v.center.as_dvec3() - 5.0 * dir;
        let [a, b] = v.line_interval(origin, dir).expect("hits");
        assert!((a - 4.0).abs() < 1e-6 && (b - 6.0).abs() < 1e-6, "{a} {b}");
        assert!(v.contains(v.center.as_dvec3()));
        assert!(!v.contains(origin));
        assert!(v.line_interval(origin + DVec3::new(0.0, 10.0, 0.0), dir).is_none());
    }

    #[test]
    fn overlapping_volumes_add_their_density() {
        let a = FogVolume::from_corners(Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0));
        let b =
            FogVolume { density: 0.5, ..FogVolume::from_corners(Vec3::new(1.0, 0.0, 0.0), Vec3::new(3.0, 1.0, 1.0)) };
        let volumes = FogVolumes::new(&[a, b]).unwrap();
        let origin = DVec3::new(-1.0, 0.5, 0.5);
        // [0,2] × 1 and [1,3] × 0.5 along x, from x = −1.
        let length = volumes.optical_length(origin, DVec3::X, 0.0, 10.0);
        assert!((length - 3.0).abs() < 1e-12, "{length}");
        assert!((volumes.density_at(DVec3::new(1.5, 0.5, 0.5)) - 1.5).abs() < 1e-12);
        assert_eq!(volumes.density_at(DVec3::new(5.0, 0.5, 0.5)), 0.0);
        assert_eq!(volumes.span(origin, DVec3::X, 0.0, 10.0), Some([1.0, 4.0]));
        let mut breaks = Vec::new();
        volumes.push_boundaries(origin, DVec3::X, 0.0, 10.0, &mut breaks);
        breaks.sort_by(f64::total_cmp);
        assert_eq!(breaks, vec![1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn the_way_to_a_point_held_by_the_only_volume_lies_inside_it() {
        let v = FogVolume {
            center: Vec3::new(1.0, 2.0, 3.0),
            orientation: Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.3),
            half_extents: Vec3::new(1.0, 0.5, 2.0),
            density: 0.8,
        };
        let one = FogVolumes::new(&[v]).unwrap();
        let light = v.center.as_dvec3() + (v.orientation * Vec3::new(0.9, -0.45, 1.7)).as_dvec3();
        assert!(one.only_one_holds(light));
        assert!(!one.only_one_holds(light + DVec3::new(0.0, 3.0, 0.0)));
        assert!(!FogVolumes::new(&[v, v]).unwrap().only_one_holds(light));
        assert!(!FogVolumes::EVERYWHERE.only_one_holds(light));
        // Points on a grid over the box, its faces included: the optical length to the light is density × distance.
        let mut checked = 0;
        for i in 0..=8 {
            for j in 0..=8 {
                for k in 0..=8 {
                    let unit = Vec3::new(i as f32, j as f32, k as f32) / 4.0 - Vec3::ONE;
                    let p = v.center.as_dvec3() + (v.orientation * (unit * v.half_extents)).as_dvec3();
                    let (offset, r) = ((light - p).normalize(), light.distance(p));
                    let length = one.optical_length(p, offset, 0.0, r);
                    assert!((length - 0.8 * r).abs() < 1e-5 * r.max(1.0), "{p}: {length} against {}", 0.8 * r);
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 729);
    }

    #[test]
    fn no_volumes_is_everywhere() {
        let v = FogVolumes::EVERYWHERE;
        assert!(!v.is_bounded());
        assert_eq!(v.density_at(DVec3::splat(1e9)), 1.0);
        assert_eq!(v.optical_length(DVec3::ZERO, DVec3::X, 1.0, 4.0), 3.0);
        assert!(v.optical_length(DVec3::ZERO, DVec3::X, 0.0, f64::INFINITY).is_infinite());
        assert!(FogVolumes::new(&[FogVolume::default(); 9]).is_err());
        let bad = FogVolume { half_extents: Vec3::new(1.0, 0.0, 1.0), ..FogVolume::default() };
        assert!(FogVolumes::new(&[bad]).is_err());
    }
}
