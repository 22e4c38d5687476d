//! Integrals of a spot light's I(θ,Φ) along the lines of its map that pass through the camera's image, the
//! epipole (`docs/model.md`, "Line integrals of the map").
//!
//! A view ray and the light span one plane, which meets the spot's map plane in a line through the epipole e, the
//! camera's own map coordinates. Every stretch of every view ray in that plane maps onto that line. So the
//! integral of the falloff × map over a stretch, taken in the angle a seen from the light, is the difference of
//! one cumulative sum along the line at the stretch's two ends:
//!
//!   ∫ f(a) da over the stretch = T(uv₁) − T(uv₀),  T(uv) = ∫ from the line's start to uv of f da.
//!
//! [`EpipolarTable`] stores T for lines sampled by where they leave the map's unit square (its perimeter, four
//! sides of 2 `side` rows each), each sampled at `columns` points from where it enters the square (or from e, when e
//! is inside) to where it leaves. Lookups are bilinear in (line, position along it). The falloff is the spot's, the
//! map the pyramid level whose larger side is at most [`MAX_SIDE`] texels, sampled bilinearly. Beside T the table
//! holds M = ∫ â f_lum dâ, the first moment of T's luminance in the angle â from the line's start, so that
//! ΔM / ΔT_lum is where the light of a stretch lies along it ([`EpipolarTable::angle_on`]).

use crate::{IlluminationMap, Light};
use glam::{Vec2, Vec3, Vec4};

/// The most texels across of the map level a table samples: larger maps are sampled at the pyramid level of this
/// size, which keeps a table at most 2048 lines of 364 samples (11.4 MiB on the GPU, with two lines repeated).
pub const MAX_SIDE: u32 = 256;

/// Texels a side of [`EpipolarTable::falloff_map`], the uniform map a spot without a map of its own is tabulated
/// with: lines at most half a texel apart, a sixty-fourth of the cone's width, resolve the falloff between the
/// cones.
pub const FALLOFF_MAP_SIDE: u32 = 64;

/// Cumulative integrals of a spot light's falloff × map along the lines of its map through the epipole: see the
/// [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct EpipolarTable {
    /// What the table was made from ([`EpipolarTable::is_for`]): the spot's position, orientation and angles, the
    /// camera's position, and the map.
    inputs: (Vec3, glam::Quat, f32, f32, Vec3),
    map: IlluminationMap,
    rows: u32,
    columns: u32,
    /// The camera's map coordinates, homogeneous: e = xy / z (z = 0: e is at infinity).
    epipole: Vec3,
    tan_outer: f32,
    /// Row-major, `rows` × `columns`: T per channel in radians × map value, and in w the first moment
    /// M = ∫ â f_lum dâ of T's luminance ([`LUMINANCE`]) in the angle â from the line's start.
    values: Vec<[f32; 4]>,
}

/// The weights of the luminance whose first moment the table's w channel holds (Rec. 709).
pub const LUMINANCE: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

/// Where a map point's line leaves the square and where the point lies along it: [`EpipolarTable::locate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinePosition {
    /// The perimeter coordinate of the exit point in [0, 4): side 0 is v = 0 (u from 0 to 1), side 1 u = 1, side 2
    /// v = 1, side 3 u = 0, going round.
    pub perimeter: f32,
    /// The point's position along the line, 0 at its start and 1 at its exit.
    pub along: f32,
}

impl EpipolarTable {
    /// The uniform map of [`FALLOFF_MAP_SIDE`]² texels of 1 whose table holds a spot's falloff alone: the table of
    /// a spot without a map of its own.
    pub fn falloff_map() -> &'static IlluminationMap {
        static MAP: std::sync::LazyLock<IlluminationMap> =
            std::sync::LazyLock::new(|| IlluminationMap::from_fn(FALLOFF_MAP_SIDE, FALLOFF_MAP_SIDE, |_| [1.0; 3]));
        &MAP
    }

    /// The table for `light` with `map`, seen from `camera` (world space); `None` unless the light is a spot and the
    /// camera is away from its apex.
    pub fn new(light: &Light, map: &IlluminationMap, camera: Vec3) -> Option<Self> {
        let Light::Spot(spot) = light else {
            return None;
        };
        let local = spot.orientation.inverse() * (camera - spot.position);
        let tan_outer = spot.outer_angle.tan();
        let epipole = homogeneous_uv(local, tan_outer);
        if !(epipole.length_squared() > 0.0 && epipole.is_finite()) {
            return None;
        }
        let level = sampled_level(map);
        let (rows, columns) = Self::dimensions(map);
        let inputs = table_inputs(spot, camera);
        let values = vec![[0.0; 4]; (rows * columns) as usize];
        let mut table = Self { inputs, map: map.clone(), rows, columns, epipole, tan_outer, values };
        let direction = |m: Vec2| map_direction(m, tan_outer);
        for row in 0..rows {
            let exit = perimeter_point(4.0 * (row as f32 + 0.5) / rows as f32);
            let Some(line) = table.line_through(exit) else {
                continue;
            };
            // Only lines that leave the square at this row's point: the others meet it there on the way in.
            if line.exit_lambda > 1e-4 {
                continue;
            }
            let start = exit + line.delta * line.start_lambda;
            let (d0, d1) = (direction(start), direction(exit) - direction(start));
            let rate = d0.cross(d1).length();
            let step = 1.0 / (columns - 1) as f32;
            // f dâ/ds and dâ/ds at s.
            let integrand = |s: f32| {
                let dir = d0 + d1 * s;
                let m = start + (exit - start) * s;
                let rate_at = rate / dir.length_squared();
                let factor = light.angular_factor(dir);
                if factor <= 0.0 {
                    return (Vec3::ZERO, rate_at);
                }
                (level.sample(m) * (factor * rate_at), rate_at)
            };
            let base = (row * columns) as usize;
            let (mut sum, mut moment, mut angle) = (Vec3::ZERO, 0.0f32, 0.0f32);
            let mut previous = integrand(0.0);
            for k in 1..columns {
                let next = integrand(k as f32 * step);
                let next_angle = angle + (previous.1 + next.1) * (0.5 * step);
                sum += (previous.0 + next.0) * (0.5 * step);
                moment += (angle * previous.0.dot(LUMINANCE) + next_angle * next.0.dot(LUMINANCE)) * (0.5 * step);
                table.values[base + k as usize] = [sum.x, sum.y, sum.z, moment];
                (previous, angle) = (next, next_angle);
            }
        }
        Some(table)
    }

    /// The number of lines and of samples along each of the table for `map`: 8 s lines (s texels a side of the
    /// sampled level, so that the lines are at most half a texel apart where they leave the square) of ⌈√2 s⌉ + 2
    /// samples (at most a texel apart along the diagonal).
    pub fn dimensions(map: &IlluminationMap) -> (u32, u32) {
        let level = sampled_level(map);
        let side = level.width().max(level.height()).max(1);
        (8 * side, (std::f32::consts::SQRT_2 * side as f32).ceil() as u32 + 2)
    }

    /// Whether this is the table [`EpipolarTable::new`] makes for `light`, `map` and `camera`: the same spot
    /// position, orientation and cone angles (its intensity and colour do not enter), camera position and map.
    pub fn is_for(&self, light: &Light, map: &IlluminationMap, camera: Vec3) -> bool {
        matches!(light, Light::Spot(spot) if table_inputs(spot, camera) == self.inputs) && *map == self.map
    }

    /// The number of lines.
    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// The number of samples along each line.
    pub fn columns(&self) -> u32 {
        self.columns
    }

    /// The camera's map coordinates, homogeneous (uv = xy / z).
    pub fn epipole(&self) -> Vec3 {
        self.epipole
    }

    /// The cumulative integrals, row-major (`rows` × `columns`; w unused).
    pub fn values(&self) -> &[[f32; 4]] {
        &self.values
    }

    /// The line through the map point `uv` and where `uv` lies on it; `None` at the epipole.
    pub fn locate(&self, uv: Vec2) -> Option<LinePosition> {
        Some(self.line(uv)?.position(uv))
    }

    /// The line through the map point `uv` (clamped to the unit square) and the epipole; `None` at the epipole.
    /// Every point of one view ray maps onto one such line, so a march along the ray finds it once and then
    /// looks its points up on it ([`EpipolarTable::cumulative_on`]).
    pub fn line(&self, uv: Vec2) -> Option<EpipolarLine> {
        let m = uv.clamp(Vec2::ZERO, Vec2::ONE);
        let line = self.line_through(m)?;
        let exit = m + line.delta * line.exit_lambda;
        let perimeter = match line.exit_face {
            0 => exit.x,
            1 => 1.0 + exit.y,
            2 => 3.0 - exit.x,
            _ => 4.0 - exit.y,
        };
        let start = m + line.delta * line.start_lambda;
        Some(EpipolarLine {
            origin: m,
            start_direction: map_direction(start, self.tan_outer),
            step: line.delta / line.delta.length_squared(),
            start: line.start_lambda,
            length: line.exit_lambda - line.start_lambda,
            perimeter: perimeter.clamp(0.0, 4.0),
        })
    }

    /// T (xyz) and its luminance's first moment M (w) at the map point `uv` (clamped to the unit square) of
    /// `line`, bilinear between the two nearest lines and the two nearest samples along them. `scatter.wgsl`'s
    /// `epipolar_cumulative_on` is the GPU twin.
    pub fn cumulative_on(&self, line: &EpipolarLine, uv: Vec2) -> Vec4 {
        let p = line.position(uv);
        let row = p.perimeter / 4.0 * self.rows as f32 - 0.5;
        let column = p.along * (self.columns - 1) as f32;
        let (r0, c0) = (row.floor(), column.floor().min((self.columns - 2) as f32));
        let (fr, fc) = (row - r0, column - c0);
        let rows = self.rows as i64;
        let at = |r: i64, c: u32| Vec4::from(self.values[(r.rem_euclid(rows) as u32 * self.columns + c) as usize]);
        let (r0, c0) = (r0 as i64, c0 as u32);
        let near = at(r0, c0).lerp(at(r0, c0 + 1), fc);
        let far = at(r0 + 1, c0).lerp(at(r0 + 1, c0 + 1), fc);
        near.lerp(far, fr)
    }

    /// T at the map point `uv`, bilinear between the two nearest lines and the two nearest samples along them;
    /// zero at the epipole.
    pub fn cumulative(&self, uv: Vec2) -> Vec3 {
        self.line(uv).map_or(Vec3::ZERO, |line| self.cumulative_on(&line, uv).truncate())
    }

    /// The angle â, seen from the light, from the start of `line` to the map point `uv`: the variable of the
    /// moment M. `scatter.wgsl`'s `epipolar_angle` is the GPU twin.
    pub fn angle_on(&self, line: &EpipolarLine, uv: Vec2) -> f32 {
        let d = map_direction(uv, self.tan_outer);
        line.start_direction.cross(d).length().atan2(line.start_direction.dot(d))
    }

    /// ∫ falloff × map da between the map points `a` and `b` of one line through the epipole: |T(b) − T(a)| per
    /// channel.
    pub fn integral_between(&self, a: Vec2, b: Vec2) -> Vec3 {
        (self.cumulative(b) - self.cumulative(a)).abs()
    }

    /// The line through `m` away from the epipole, as m + λ δ, and where it starts and leaves the unit square.
    fn line_through(&self, m: Vec2) -> Option<Line> {
        let e = self.epipole;
        // δ = (m − e)·|e.z| without dividing by e.z, which vanishes when e is at infinity.
        let sign = if e.z < 0.0 { -1.0 } else { 1.0 };
        let delta = (m * e.z - e.truncate()) * sign;
        if !delta.is_finite() || delta.length_squared() <= 1e-20 {
            return None;
        }
        let (mut lo, mut hi, mut exit_face) = (f32::NEG_INFINITY, f32::INFINITY, 0u32);
        for (axis, faces) in [(0usize, [3u32, 1]), (1, [0, 2])] {
            let (p, d) = (m[axis], delta[axis]);
            if d == 0.0 {
                continue;
            }
            let (to0, to1) = (-p / d, (1.0 - p) / d);
            let (near, far, far_face) = if d > 0.0 { (to0, to1, faces[1]) } else { (to1, to0, faces[0]) };
            lo = lo.max(near);
            if far < hi {
                hi = far;
                exit_face = far_face;
            }
        }
        // The epipole is at λ = −1/|e.z|: the line starts there when that is inside the square.
        let at_epipole = if e.z != 0.0 { -1.0 / e.z.abs() } else { f32::NEG_INFINITY };
        Some(Line { delta, start_lambda: lo.max(at_epipole).min(0.0), exit_lambda: hi.max(0.0), exit_face })
    }
}

/// A line of the table through the epipole, found from one of its points: [`EpipolarTable::line`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpipolarLine {
    /// The point it was found from, clamped to the unit square.
    origin: Vec2,
    /// The light's local direction towards the line's start.
    start_direction: Vec3,
    /// δ / |δ|², δ its direction away from the epipole (scaled as [`EpipolarTable`] finds it): a point m of the
    /// line lies at λ = (m − origin) · step.
    step: Vec2,
    /// λ where the line starts (where it enters the square, or at the epipole) and its length to where it leaves.
    start: f32,
    length: f32,
    /// [`LinePosition::perimeter`] of its exit point.
    perimeter: f32,
}

impl EpipolarLine {
    /// Where the map point `uv` (clamped to the unit square), taken to lie on the line, lies along it.
    pub fn position(&self, uv: Vec2) -> LinePosition {
        let lambda = (uv.clamp(Vec2::ZERO, Vec2::ONE) - self.origin).dot(self.step);
        let along = if self.length > 0.0 { ((lambda - self.start) / self.length).clamp(0.0, 1.0) } else { 1.0 };
        LinePosition { perimeter: self.perimeter, along }
    }
}

struct Line {
    delta: Vec2,
    start_lambda: f32,
    exit_lambda: f32,
    exit_face: u32,
}

/// The inputs a table depends on, besides the map.
fn table_inputs(spot: &crate::SpotLight, camera: Vec3) -> (Vec3, glam::Quat, f32, f32, Vec3) {
    (spot.position, spot.orientation, spot.inner_angle, spot.outer_angle, camera)
}

/// The pyramid level of `map` a table samples: the first whose larger side is at most [`MAX_SIDE`].
fn sampled_level(map: &IlluminationMap) -> &IlluminationMap {
    let level = (0..map.level_count()).map(|l| map.level(l)).find(|l| l.width().max(l.height()) <= MAX_SIDE);
    level.unwrap_or_else(|| map.level(map.level_count() - 1))
}

/// The spot's map coordinates of the local-frame point `local`, homogeneous: uv = xy / z, with z = −local.z
/// (the distance in front of the light), so that a point behind the light has z < 0.
pub fn homogeneous_uv(local: Vec3, tan_outer: f32) -> Vec3 {
    let forward = -local.z;
    let half = 0.5 / tan_outer;
    Vec3::new(0.5 * forward + half * local.x, 0.5 * forward - half * local.y, forward)
}

/// The spot's local direction (not normalised) towards map point `m`: the inverse of the projective map.
fn map_direction(m: Vec2, tan_outer: f32) -> Vec3 {
    Vec3::new((2.0 * m.x - 1.0) * tan_outer, (1.0 - 2.0 * m.y) * tan_outer, -1.0)
}

/// The point of the unit square's perimeter at perimeter coordinate `p` in [0, 4) ([`LinePosition::perimeter`]).
fn perimeter_point(p: f32) -> Vec2 {
    match p {
        p if p < 1.0 => Vec2::new(p, 0.0),
        p if p < 2.0 => Vec2::new(1.0, p - 1.0),
        p if p < 3.0 => Vec2::new(3.0 - p, 1.0),
        p => Vec2::new(0.0, 4.0 - p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SpotLight;
    use glam::Quat;

    fn spot() -> Light {
        Light::Spot(SpotLight {
            position: Vec3::new(0.0, 5.0, 0.0),
            orientation: Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
            inner_angle: 24f32.to_radians(),
            outer_angle: 30f32.to_radians(),
            intensity: 100.0,
            color: Vec3::ONE,
            range: None,
            radius: 0.0,
        })
    }

    fn stripes() -> IlluminationMap {
        IlluminationMap::from_fn(64, 64, |uv| {
            let v = if ((uv.x * 16.0).floor() + (uv.y * 8.0).floor()) as i32 % 2 == 0 { 1.0 } else { 0.2 };
            [v, 0.5 * v, 1.0]
        })
    }

    /// ∫ falloff × map da along the world segment p0–p1, by fine midpoint steps in t.
    fn brute_force(light: &Light, map: &IlluminationMap, p0: Vec3, p1: Vec3) -> Vec3 {
        let Light::Spot(s) = light else { unreachable!() };
        let to_local = s.orientation.inverse();
        let n = 20_000;
        let mut sum = Vec3::ZERO;
        let mut previous = to_local * (p0 - s.position);
        for k in 1..=n {
            let local = to_local * (p0.lerp(p1, k as f32 / n as f32) - s.position);
            let mid = (previous + local) * 0.5;
            let da = previous.cross(local).length().atan2(previous.dot(local));
            let factor = light.angular_factor(mid);
            if let (true, Some(uv)) = (factor > 0.0, light.map_uv(mid)) {
                sum += map.sample(uv) * (factor * da);
            }
            previous = local;
        }
        sum
    }

    #[test]
    fn differences_of_the_table_are_the_integrals_along_view_rays() {
        let light = spot();
        let map = stripes();
        let Light::Spot(s) = &light else { unreachable!() };
        let to_local = s.orientation.inverse();
        let mut checked = 0;
        for_each_crossing_ray(&light, &map, |table, camera, target, d, [t0, t1]| {
            let (p0, p1) = (camera + d * t0, camera + d * t1);
            let uv = |p: Vec3| light.map_uv(to_local * (p - s.position)).unwrap();
            let expected = brute_force(&light, &map, p0, p1);
            let got = table.integral_between(uv(p0), uv(p1));
            let error = (got - expected).abs().max_element() / expected.max_element().max(1e-3);
            assert!(error < 0.02, "camera {camera}, target {target}: {got} against {expected}");
            checked += 1;
        });
        assert!(checked >= 7, "only {checked} rays crossed the cone");
    }

    #[test]
    fn a_view_ray_is_looked_up_on_the_line_found_from_any_of_its_points() {
        let light = spot();
        let map = stripes();
        let Light::Spot(s) = &light else { unreachable!() };
        let to_local = s.orientation.inverse();
        let mut checked = 0;
        for_each_crossing_ray(&light, &map, |table, camera, target, d, [t0, t1]| {
            let uv = |t: f32| light.map_uv(to_local * (camera + d * t - s.position)).unwrap();
            let line = table.line(uv(0.5 * (t0 + t1))).expect("a line through the cone");
            for k in 0..=8 {
                let at = uv(t0 + (t1 - t0) * k as f32 / 8.0);
                let (on_line, own) = (table.cumulative_on(&line, at).truncate(), table.cumulative(at));
                let scale = table.cumulative(uv(t1)).max(table.cumulative(uv(t0))).max_element().max(1e-3);
                assert!(
                    (on_line - own).abs().max_element() <= 1e-4 * scale,
                    "camera {camera}, target {target}, point {k}: {on_line} on the line against {own}"
                );
                checked += 1;
            }
        });
        assert!(checked >= 63, "only {checked} points checked");
    }

    #[test]
    fn the_moment_places_the_light_of_a_stretch_at_its_centroid() {
        let light = spot();
        let map = stripes();
        let Light::Spot(s) = &light else { unreachable!() };
        let to_local = s.orientation.inverse();
        let mut checked = 0;
        for_each_crossing_ray(&light, &map, |table, camera, target, d, [t0, t1]| {
            let uv = |t: f32| light.map_uv(to_local * (camera + d * t - s.position)).unwrap();
            let line = table.line(uv(0.5 * (t0 + t1))).expect("a line through the cone");
            // Each third of the stretch: ΔM / ΔT_lum against the brute-force centroid in â.
            for k in 0..3 {
                let (ta, tb) = (t0 + (t1 - t0) * k as f32 / 3.0, t0 + (t1 - t0) * (k + 1) as f32 / 3.0);
                let (a, b) = (table.cumulative_on(&line, uv(ta)), table.cumulative_on(&line, uv(tb)));
                let lum = (b.truncate() - a.truncate()).dot(LUMINANCE);
                if lum.abs() < 1e-3 {
                    continue;
                }
                let centroid = (b.w - a.w) / lum;
                let (mut weighted, mut total) = (0.0f32, 0.0f32);
                let n = 4000;
                for j in 0..n {
                    let t = ta + (tb - ta) * (j as f32 + 0.5) / n as f32;
                    let local = to_local * (camera + d * t - s.position);
                    let factor = light.angular_factor(local);
                    let Some(m) = light.map_uv(local) else { continue };
                    // da along the ray: |p × p'| / |p|² dt.
                    let da = local.cross(to_local * d).length() / local.length_squared();
                    let f = map.sample(m).dot(LUMINANCE) * factor * da;
                    weighted += table.angle_on(&line, m) * f;
                    total += f;
                }
                let expected = weighted / total;
                let span = (table.angle_on(&line, uv(tb)) - table.angle_on(&line, uv(ta))).abs();
                assert!(
                    (centroid - expected).abs() <= 0.02 * span + 2e-3,
                    "camera {camera}, target {target}, third {k}: centroid {centroid} against {expected} \
                     (span {span})"
                );
                checked += 1;
            }
        });
        assert!(checked >= 15, "only {checked} stretches checked");
    }

    /// `f(table, camera, target, d, [t0, t1])` for each view ray from three cameras (outside the cone, inside it,
    /// and behind the light's plane) towards three targets that crosses the cone, over [t0, t1].
    fn for_each_crossing_ray(
        light: &Light,
        map: &IlluminationMap,
        mut f: impl FnMut(&EpipolarTable, Vec3, Vec3, Vec3, [f32; 2]),
    ) {
        for camera in [Vec3::new(0.0, 1.6, 7.0), Vec3::new(0.3, 1.0, 0.4), Vec3::new(2.0, 6.0, 3.0)] {
            let table = EpipolarTable::new(light, map, camera).expect("a spot away from the camera");
            for target in [Vec3::new(0.0, 2.0, 0.0), Vec3::new(-1.2, 0.5, -0.8), Vec3::new(0.9, 3.0, -2.0)] {
                let d = (target - camera).normalize();
                if let Some(interval) = clip_to_outer_cone(light, camera, d) {
                    f(&table, camera, target, d, interval);
                }
            }
        }
    }

    /// The view ray camera + t d inside the spot's outer cone, by bisection on fine steps.
    fn clip_to_outer_cone(light: &Light, camera: Vec3, d: Vec3) -> Option<[f32; 2]> {
        let Light::Spot(s) = light else { unreachable!() };
        let inside = |t: f32| light.angular_factor(s.orientation.inverse() * (camera + d * t - s.position)) > 0.0;
        let steps: Vec<f32> = (0..4000).map(|k| k as f32 * 0.005).filter(|&t| inside(t)).collect();
        Some([*steps.first()?, *steps.last()?])
    }

    #[test]
    fn every_line_position_is_inside_the_square_and_the_epipole_has_none() {
        let light = spot();
        let map = IlluminationMap::uniform(1.0);
        let table = EpipolarTable::new(&light, &map, Vec3::new(0.2, 2.0, 0.1)).unwrap();
        let e = table.epipole();
        assert_eq!(table.locate(e.truncate() / e.z), None);
        for k in 0..200 {
            let uv = Vec2::new((k % 20) as f32 / 19.0, (k / 20) as f32 / 9.0);
            if let Some(p) = table.locate(uv) {
                assert!((0.0..=4.0).contains(&p.perimeter) && (0.0..=1.0).contains(&p.along), "{uv}: {p:?}");
            } else {
                assert!((uv - e.truncate() / e.z).length() < 1e-3, "{uv} has no line");
            }
        }
    }

    #[test]
    fn a_table_is_for_its_own_inputs_only() {
        let light = spot();
        let map = stripes();
        let camera = Vec3::new(0.0, 1.6, 7.0);
        let table = EpipolarTable::new(&light, &map, camera).unwrap();
        assert!(table.is_for(&light, &map, camera));
        let Light::Spot(s) = light else { unreachable!() };
        let brighter = Light::Spot(SpotLight { intensity: 5.0 * s.intensity, ..s });
        assert!(table.is_for(&brighter, &map, camera), "intensity does not enter the table");
        let wider = Light::Spot(SpotLight { outer_angle: s.outer_angle + 0.01, ..s });
        assert!(!table.is_for(&wider, &map, camera));
        assert!(!table.is_for(&light, &map, camera + Vec3::X * 1e-3));
        let painted = IlluminationMap::from_fn(64, 64, |uv| if uv.x < 0.1 { [0.0; 3] } else { [1.0; 3] });
        assert!(!table.is_for(&light, &painted, camera));
    }

    #[test]
    fn a_camera_at_the_apex_or_a_light_other_than_a_spot_has_no_table() {
        let light = spot();
        let map = stripes();
        assert!(EpipolarTable::new(&light, &map, Vec3::new(0.0, 5.0, 0.0)).is_none());
        let point = Light::Point(crate::PointLight {
            position: Vec3::ZERO,
            orientation: Quat::IDENTITY,
            intensity: 1.0,
            color: Vec3::ONE,
            range: None,
            radius: 0.0,
        });
        assert!(EpipolarTable::new(&point, &map, Vec3::ONE).is_none());
    }
}
