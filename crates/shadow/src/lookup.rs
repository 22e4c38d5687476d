//! CPU twins of `visibility.wgsl`'s lookups into a spot or point light's map: which layer a point falls in, its
//! map coordinates and reference depth, the one hardware-filtered comparison the volume passes take, and the
//! surfaces' percentage-closer filter.
//! `crates/shadow/tests/visibility.rs` holds them to the WGSL on the GPU.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// Where a point falls in a shadow map: what `shadow_lookup` returns when the point is inside the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapLookup {
    /// Map coordinates in [0, 1]², v from the top.
    pub uv: Vec2,
    /// Reference depth, WebGPU's 0..1, kept just inside the far plane.
    pub depth: f32,
    /// The array layer: 0 for a spot light, the cube face (+X, −X, +Y, −Y, +Z, −Z) for a point light.
    pub layer: u32,
}

/// The cube face a direction from a point light falls on (`shadow_cube_face`): the axis of its largest
/// component, ties going to x, then y.
pub fn cube_face(d: Vec3) -> u32 {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        return if d.x > 0.0 { 0 } else { 1 };
    }
    if a.y >= a.z {
        return if d.y > 0.0 { 2 } else { 3 };
    }
    if d.z > 0.0 { 4 } else { 5 }
}

/// [`lookup`] from the point's clip coordinates in `layer`'s map (`shadow_lookup_clip`); `None` outside the map.
pub fn lookup_clip(clip: Vec4, layer: u32) -> Option<MapLookup> {
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    let uv = Vec2::new(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y);
    if uv.cmplt(Vec2::ZERO).any() || uv.cmpgt(Vec2::ONE).any() || ndc.z < 0.0 {
        return None;
    }
    Some(MapLookup { uv, depth: ndc.z.min(0.999_999), layer })
}

/// Where `world` falls in a map with these view-projections (`shadow_lookup`): a point light's six layers when
/// `point_light` is set, from `light_position`; otherwise layer 0. `None` outside the map (lit).
pub fn lookup(view_projections: &[Mat4], point_light: Option<Vec3>, world: Vec3) -> Option<MapLookup> {
    let layer = point_light.map_or(0, |position| cube_face(world - position));
    let view_projection = view_projections.get(layer as usize)?;
    lookup_clip(*view_projection * world.extend(1.0), layer)
}

/// One comparison filtered bilinearly over the 2×2 texels around `at` (a `LessEqual` comparison sampler with
/// linear filtering and clamp-to-edge, as `shadow_visibility_tap` samples): `layer_depths` is the layer's
/// `resolution`² stored depths, row by row from the top. 1 is lit.
pub fn filtered_tap(layer_depths: &[f32], resolution: u32, at: &MapLookup) -> f32 {
    let n = resolution.max(1) as i64;
    let x = at.uv.x * resolution as f32 - 0.5;
    let y = at.uv.y * resolution as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let lit = |i: f32, j: f32| {
        let (i, j) = ((i as i64).clamp(0, n - 1), (j as i64).clamp(0, n - 1));
        let stored = layer_depths.get((j * n + i) as usize).copied().unwrap_or(1.0);
        if at.depth <= stored { 1.0 } else { 0.0 }
    };
    let top = lit(x0, y0) * (1.0 - fx) + lit(x0 + 1.0, y0) * fx;
    let bottom = lit(x0, y0 + 1.0) * (1.0 - fx) + lit(x0 + 1.0, y0 + 1.0) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The surfaces' percentage-closer filter (`shadow_visibility`): the mean of the (2r + 1)² [`filtered_tap`]s a
/// texel apart around `at`, r = `radius`. The WGSL takes the same sum in (r + 1)² filtered taps.
pub fn pcf_visibility(layer_depths: &[f32], resolution: u32, at: &MapLookup, radius: u32) -> f32 {
    let r = radius as i32;
    let texel = 1.0 / resolution.max(1) as f32;
    let mut lit = 0.0;
    for y in -r..=r {
        for x in -r..=r {
            let uv = at.uv + Vec2::new(x as f32, y as f32) * texel;
            lit += filtered_tap(layer_depths, resolution, &MapLookup { uv, ..*at });
        }
    }
    let taps = (2 * r + 1) as f32;
    lit / (taps * taps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_follow_the_largest_component() {
        assert_eq!(cube_face(Vec3::new(2.0, 1.0, -1.0)), 0);
        assert_eq!(cube_face(Vec3::new(-2.0, 1.0, -1.0)), 1);
        assert_eq!(cube_face(Vec3::new(0.1, 1.0, -0.5)), 2);
        assert_eq!(cube_face(Vec3::new(0.1, -1.0, -0.5)), 3);
        assert_eq!(cube_face(Vec3::new(0.1, 0.2, 0.5)), 4);
        assert_eq!(cube_face(Vec3::new(0.1, 0.2, -0.5)), 5);
        assert_eq!(cube_face(Vec3::new(1.0, 1.0, 1.0)), 0, "ties go to x");
    }

    #[test]
    fn filtered_taps_blend_the_comparisons_of_four_texels() {
        // Left column at depth 0.2 (an occluder), right column at 1.0.
        let depths = [0.2, 1.0, 0.2, 1.0];
        let at = |u: f32| MapLookup { uv: Vec2::new(u, 0.5), depth: 0.5, layer: 0 };
        assert_eq!(filtered_tap(&depths, 2, &at(0.25)), 0.0);
        assert_eq!(filtered_tap(&depths, 2, &at(0.75)), 1.0);
        assert!((filtered_tap(&depths, 2, &at(0.5)) - 0.5).abs() < 1e-6);
        assert_eq!(filtered_tap(&depths, 2, &at(0.0)), 0.0, "clamped to the edge");
        assert!(lookup_clip(Vec4::new(0.0, 0.0, 0.5, -1.0), 0).is_none(), "behind the light");
        assert!(lookup_clip(Vec4::new(2.0, 0.0, 0.5, 1.0), 0).is_none(), "outside the map");
    }
}
