//! The CPU twin of the caster pass (`depth.wgsl` and its pipeline): a light's map drawn from world-space triangles,
//! and H looked up in it as the volume passes do. `shafts_render::auto` plans with it, so that its predicted error
//! includes the map's resolution; `crates/shadow/tests/visibility.rs` holds it to the GPU's map.

use crate::fit::clip_polygon;
use crate::lookup::{filtered_tap, lookup};
use crate::{DEPTH_BIAS, MapProjection, SLOPE_BIAS, layers_for};
use glam::{DVec3, Mat4, Vec3, Vec4};
use shafts_model::Light;

/// One layer's depths, `resolution`² texels row by row from the top, WebGPU's 0..1, cleared to 1: every triangle
/// of `triangles` (world space) projected by `view_proj`, clipped to 0 ≤ z ≤ w, its depth offset by the pass's
/// bias ([`DEPTH_BIAS`] units of the 32-bit float depth at the triangle's largest depth, plus [`SLOPE_BIAS`] times
/// its largest depth slope per texel), kept where it is nearer or equal (`LessEqual`). A texel is covered where
/// its centre lies inside the triangle or on its edge.
pub fn rasterize_layer(view_proj: &Mat4, triangles: &[[Vec3; 3]], resolution: u32) -> Vec<f32> {
    let n = resolution.max(1) as usize;
    let mut depths = vec![1.0f32; n * n];
    let size = n as f64;
    for triangle in triangles {
        let clip = triangle.map(|p| *view_proj * p.extend(1.0));
        let polygon = clip_depth(&clip);
        if polygon.len() < 3 {
            continue;
        }
        // Framebuffer coordinates (x right, y down, texels) and depth, in f64: a triangle clipped at the light's
        // near plane can reach far outside the map, where f32 would lose the depth plane's slope.
        let points: Vec<DVec3> = polygon
            .iter()
            .map(|c| {
                let c = c.as_dvec4();
                let ndc = c.truncate() / c.w;
                DVec3::new((0.5 + 0.5 * ndc.x) * size, (0.5 - 0.5 * ndc.y) * size, ndc.z)
            })
            .collect();
        if points.iter().any(|p| !p.is_finite()) {
            continue;
        }
        for k in 1..points.len() - 1 {
            draw(&mut depths, n, [points[0], points[k], points[k + 1]]);
        }
    }
    depths
}

/// The polygon left of a clip-space triangle by 0 ≤ z ≤ w (Sutherland–Hodgman).
fn clip_depth(triangle: &[Vec4; 3]) -> Vec<Vec4> {
    let mut polygon: Vec<Vec4> = triangle.to_vec();
    for plane in [|c: Vec4| c.z, |c: Vec4| c.w - c.z] {
        polygon = clip_polygon(&polygon, plane);
        if polygon.is_empty() {
            break;
        }
    }
    polygon
}

/// One screen-space triangle into `depths`.
fn draw(depths: &mut [f32], n: usize, [a, b, c]: [DVec3; 3]) {
    let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    // Depth as a plane over the texels: z = a.z + dzdx (x − a.x) + dzdy (y − a.y).
    let dzdx = ((b.z - a.z) * (c.y - a.y) - (c.z - a.z) * (b.y - a.y)) / area;
    let dzdy = ((c.z - a.z) * (b.x - a.x) - (b.z - a.z) * (c.x - a.x)) / area;
    let largest = (a.z.max(b.z).max(c.z) as f32).clamp(f32::MIN_POSITIVE, 1.0);
    let unit = 2f64.powi(largest.log2().floor() as i32 - 23);
    let bias = f64::from(DEPTH_BIAS) * unit + f64::from(SLOPE_BIAS) * dzdx.abs().max(dzdy.abs());
    let last = n as f64 - 1.0;
    let lo_x = (a.x.min(b.x).min(c.x) - 0.5).ceil().clamp(0.0, n as f64);
    let hi_x = (a.x.max(b.x).max(c.x) - 0.5).floor().min(last);
    let lo_y = (a.y.min(b.y).min(c.y) - 0.5).ceil().clamp(0.0, n as f64);
    let hi_y = (a.y.max(b.y).max(c.y) - 0.5).floor().min(last);
    if hi_x < lo_x || hi_y < lo_y {
        return;
    }
    let sign = area.signum();
    let edge = |p: DVec3, q: DVec3, x: f64, y: f64| sign * ((q.x - p.x) * (y - p.y) - (q.y - p.y) * (x - p.x));
    for y in lo_y as usize..=hi_y as usize {
        let cy = y as f64 + 0.5;
        for x in lo_x as usize..=hi_x as usize {
            let cx = x as f64 + 0.5;
            if edge(a, b, cx, cy) < 0.0 || edge(b, c, cx, cy) < 0.0 || edge(c, a, cx, cy) < 0.0 {
                continue;
            }
            let z = (a.z + dzdx * (cx - a.x) + dzdy * (cy - a.y) + bias).clamp(0.0, 1.0) as f32;
            let stored = &mut depths[y * n + x];
            if z <= *stored {
                *stored = z;
            }
        }
    }
}

/// A light's map drawn on the CPU ([`rasterize_layer`] per layer), with the lookup the volume passes make.
#[derive(Clone, Debug)]
pub struct CpuShadowMap {
    projection: MapProjection,
    layers: Vec<Vec<f32>>,
    resolution: u32,
    point_light: Option<Vec3>,
}

impl CpuShadowMap {
    /// `light`'s map at `resolution`² texels per layer, projected by `projection` ([`crate::map_projection`]),
    /// with the world-space `triangles` of the casters that meet the light.
    pub fn new(light: &Light, projection: MapProjection, triangles: &[[Vec3; 3]], resolution: u32) -> Self {
        let count = layers_for(light) as usize;
        let resolution = resolution.max(1);
        let layers = std::thread::scope(|scope| {
            let handles: Vec<_> = projection.view_projs[..count]
                .iter()
                .map(|vp| scope.spawn(move || rasterize_layer(vp, triangles, resolution)))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
        });
        let point_light = matches!(light, Light::Point(_)).then(|| light.position()).flatten();
        Self { projection, layers, resolution, point_light }
    }

    /// The volume passes' H at `world` (`shadow_visibility_tap`): one comparison filtered over 2×2 texels, 1 lit;
    /// 1 outside the map.
    pub fn tap(&self, world: Vec3) -> f32 {
        let count = self.layers.len();
        match lookup(&self.projection.view_projs[..count], self.point_light, world) {
            Some(at) => self.layers.get(at.layer as usize).map_or(1.0, |d| filtered_tap(d, self.resolution, &at)),
            None => 1.0,
        }
    }

    /// Each layer's depths.
    pub fn layers(&self) -> &[Vec<f32>] {
        &self.layers
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_facing_the_map_covers_its_texels_at_its_depth() {
        // Orthographic: depth = z. A square over the middle half of a 16² map at depth 0.5, facing it.
        let vp = Mat4::IDENTITY;
        let (lo, hi) = (-0.5, 0.5);
        let square = [
            [Vec3::new(lo, lo, 0.5), Vec3::new(hi, lo, 0.5), Vec3::new(hi, hi, 0.5)],
            [Vec3::new(lo, lo, 0.5), Vec3::new(hi, hi, 0.5), Vec3::new(lo, hi, 0.5)],
        ];
        let d = rasterize_layer(&vp, &square, 16);
        let unit = 2f32.powi(-1 - 23);
        for y in 0..16 {
            for x in 0..16 {
                let inside = (4..12).contains(&x) && (4..12).contains(&y);
                let want = if inside { 0.5 + DEPTH_BIAS as f32 * unit } else { 1.0 };
                assert_eq!(d[y * 16 + x], want, "texel {x} {y}");
            }
        }
    }

    #[test]
    fn the_nearer_triangle_wins_and_a_slope_adds_its_bias() {
        // A ramp in x over the whole map, and a smaller flat triangle in front of part of it.
        let ramp = [
            [Vec3::new(-1.0, -1.0, 0.2), Vec3::new(1.0, -1.0, 0.6), Vec3::new(1.0, 1.0, 0.6)],
            [Vec3::new(-1.0, -1.0, 0.2), Vec3::new(1.0, 1.0, 0.6), Vec3::new(-1.0, 1.0, 0.2)],
        ];
        let front = [Vec3::new(0.0, -1.0, 0.1), Vec3::new(1.0, -1.0, 0.1), Vec3::new(1.0, 0.0, 0.1)];
        let n = 8;
        let d = rasterize_layer(&Mat4::IDENTITY, &[ramp[0], ramp[1], front], n);
        let slope = 0.4 / n as f32;
        // Texel (1, 1) (y down: upper half, x = 0.375 of the way): on the ramp only.
        let x = (1.5 / n as f32) * 2.0 - 1.0;
        let z = 0.2 + 0.4 * (x + 1.0) / 2.0;
        let unit = 2f32.powi(z.max(0.6).log2().floor() as i32 - 23);
        let want = z + SLOPE_BIAS * slope + DEPTH_BIAS as f32 * unit;
        assert!((d[n as usize + 1] - want).abs() < 1e-6, "{} {want}", d[n as usize + 1]);
        // Texel (7, 7) (lower right): the flat triangle's, nearer.
        let unit = 2f32.powi(0.1f32.log2().floor() as i32 - 23);
        assert!((d[7 * n as usize + 7] - (0.1 + DEPTH_BIAS as f32 * unit)).abs() < 1e-7);
    }

    #[test]
    fn triangles_behind_the_near_plane_are_clipped() {
        // A perspective map looking down −Z from the origin; a triangle spanning from behind the light to in front
        // of it draws only its part in front, and nothing is non-finite.
        let vp = Mat4::perspective_rh(1.5, 1.0, 0.1, 10.0);
        let triangle = [Vec3::new(-5.0, -5.0, 1.0), Vec3::new(5.0, -5.0, 1.0), Vec3::new(0.0, 5.0, -5.0)];
        let d = rasterize_layer(&vp, &[triangle], 32);
        assert!(d.iter().all(|z| z.is_finite() && (0.0..=1.0).contains(z)));
        let covered = d.iter().filter(|&&z| z < 1.0).count();
        assert!(covered > 32 && covered < 32 * 32, "{covered}");
    }
}
