//! Illumination maps as the editor holds them: resolved to pixels (so they can be painted and shown), with the
//! brush that paints them and the aliasing measure the scene crate gives.

use shafts_model::IlluminationMap;
use shafts_scene::source::AssetSource;
use shafts_scene::{LightKind, LightSettings, MapRef, maps as scene_maps};
use std::path::Path;
use std::sync::Arc;

/// The largest map the editor imports, a side (larger files are refused with a message).
pub const MAX_MAP_SIZE: u32 = 4096;

/// The side of a map created for painting on a light that has none.
pub const NEW_MAP_SIZE: u32 = 256;

/// A light's map, resolved.
#[derive(Clone, Debug, Default)]
pub struct MapState {
    /// The reference the pixels were resolved from (or will be saved to, when `unsaved`).
    pub source: MapRef,
    /// The light kind they were resolved for (IES profiles are resampled to the light's cone).
    pub kind: Option<LightKind>,
    /// The pixels; `None` for no map (the light is uniform) or when resolving failed.
    pub pixels: Option<Arc<IlluminationMap>>,
    /// The peak candela of an IES profile, when the map came from one.
    pub ies_peak_candela: Option<f32>,
    /// Painted pixels not yet written to the file `source` names.
    pub unsaved: bool,
    /// Why the pixels could not be resolved.
    pub error: Option<String>,
    /// What the scene crate warned about (alpha ignored, …).
    pub warnings: Vec<String>,
    /// The fraction of the map's contrast at high spatial frequency ([`scene_maps::high_frequency_fraction`]).
    pub high_frequency: Option<f32>,
}

impl MapState {
    /// Whether both hold the very same pixels (or both none).
    pub fn same_pixels(&self, other: &MapState) -> bool {
        match (&self.pixels, &other.pixels) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }

    /// Whether the map's high-frequency content will alias between sampling planes (the paper's Figure 4).
    pub fn will_alias(&self) -> bool {
        self.high_frequency.is_some_and(|hf| hf > scene_maps::DEFAULT_ALIAS_THRESHOLD)
    }

    /// Recomputes the aliasing measure after the pixels changed.
    pub fn measure(&mut self) {
        self.high_frequency = self.pixels.as_deref().map(scene_maps::high_frequency_fraction);
    }

    /// Whether this state was resolved for `light` as it is now.
    pub fn matches(&self, light: &LightSettings) -> bool {
        self.source == light.map && (!matches!(self.source, MapRef::Ies { .. }) || self.kind == Some(light.kind))
    }
}

/// Resolves a light's map reference to pixels, as the scene loader does: relative paths are taken from the directory
/// of `scene_path` and read through `source`. Never fails: a file that cannot be read gives a state with its error and
/// no pixels (the light then renders uniform).
pub fn resolve(light: &LightSettings, scene_path: &Path, source: &dyn AssetSource) -> MapState {
    let mut state = MapState { source: light.map.clone(), kind: Some(light.kind), ..MapState::default() };
    let result: Result<(IlluminationMap, Vec<String>), String> = match &light.map {
        MapRef::None => return state,
        MapRef::Preset { preset, resolution } => {
            Ok((scene_maps::preset(preset, (*resolution).clamp(1, MAX_MAP_SIZE)), Vec::new()))
        }
        MapRef::Image { path } => {
            let full = shafts_scene::source::resolve(scene_path, path);
            read(source, &full)
                .and_then(|bytes| scene_maps::decode_map(&bytes, &full, MAX_MAP_SIZE).map_err(|e| e.to_string()))
                .map(|(map, warnings)| (map, warnings.iter().map(|w| w.kind.to_string()).collect()))
        }
        MapRef::Ies { path, resolution, .. } => {
            let full = shafts_scene::source::resolve(scene_path, path);
            let profile = read(source, &full)
                .and_then(|bytes| shafts_scene::ies::IesProfile::from_bytes(&bytes, &full).map_err(|e| e.to_string()));
            profile.map(|profile| {
                let ies = match light.kind {
                    LightKind::Spot { outer_angle_degrees, .. } => {
                        profile.to_spot_map(outer_angle_degrees.to_radians(), (*resolution).clamp(1, MAX_MAP_SIZE))
                    }
                    LightKind::Point | LightKind::Directional { .. } => {
                        profile.to_latlong_map((*resolution).clamp(1, MAX_MAP_SIZE))
                    }
                };
                state.ies_peak_candela = Some(ies.peak_candela);
                (ies.map, Vec::new())
            })
        }
    };
    match result {
        Ok((map, warnings)) => {
            state.pixels = Some(Arc::new(map));
            state.warnings = warnings;
            state.measure();
        }
        Err(e) => state.error = Some(e),
    }
    state
}

fn read(source: &dyn AssetSource, path: &Path) -> Result<Vec<u8>, String> {
    source
        .read(path, 1 << 30)
        .map(std::borrow::Cow::into_owned)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))
}

/// Where a light's painted map is saved, relative to the scene file: `<scene>-maps/<light>.exr` (EXR keeps the
/// painted values exactly).
pub fn painted_map_path(scene_path: Option<&Path>, lights: &[LightSettings], index: usize) -> String {
    let stem = scene_path.and_then(Path::file_stem).map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into());
    let name = lights.get(index).map_or("", |l| l.name.as_str());
    let mut file: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c.to_ascii_lowercase() } else { '-' })
        .collect();
    if file.trim_matches('-').is_empty() {
        file = format!("light-{index}");
    }
    // Another light may have the same name: keep paths distinct.
    let taken = |candidate: &str| {
        lights
            .iter()
            .enumerate()
            .any(|(i, l)| i != index && matches!(&l.map, MapRef::Image { path } if path == candidate))
    };
    let mut path = format!("{}-maps/{file}.exr", sanitize(&stem));
    let mut n = 2;
    while taken(&path) {
        path = format!("{}-maps/{file}-{n}.exr", sanitize(&stem));
        n += 1;
    }
    path
}

fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c == '/' || c == '\\' { '-' } else { c }).collect()
}

/// The brush that paints on a map canvas.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Brush {
    /// Radius as a fraction of the map's width.
    pub radius: f32,
    /// 1 for a hard edge, 0 for a soft falloff from the centre.
    pub hardness: f32,
    /// How far one dab moves a texel towards the brush value, in (0, 1].
    pub strength: f32,
    /// Erase (towards 0, no light) rather than paint (towards the colour).
    pub erase: bool,
    /// The painted value, linear RGB factors on the light's intensity (1 = the light's full intensity).
    pub color: [f32; 3],
}

impl Default for Brush {
    fn default() -> Self {
        Self { radius: 0.06, hardness: 0.5, strength: 0.5, erase: false, color: [1.0; 3] }
    }
}

impl Brush {
    /// The brush's weight at distance `d` from its centre, in units of its radius: 1 inside the hard core, a smooth
    /// fall to 0 at the rim.
    pub fn falloff(&self, d: f32) -> f32 {
        if d >= 1.0 {
            return 0.0;
        }
        let core = self.hardness.clamp(0.0, 1.0);
        if d <= core || core >= 1.0 {
            return 1.0;
        }
        let t = (d - core) / (1.0 - core);
        let s = 1.0 - t;
        s * s * (3.0 - 2.0 * s)
    }

    /// Paints one dab centred at `uv` (0..1 across the map). Returns whether a texel changed.
    pub fn dab(&self, map: &mut IlluminationMap, uv: glam::Vec2) -> bool {
        self.paint(map, &[uv])
    }

    /// Paints dabs along the segment from `from` to `to` (uv), spaced a quarter of the radius apart, not including
    /// `from` (which the previous segment painted). Returns whether a texel changed.
    pub fn stroke(&self, map: &mut IlluminationMap, from: glam::Vec2, to: glam::Vec2) -> bool {
        let spacing = (self.radius * 0.25).max(0.5 / map.width() as f32);
        let steps = ((to - from).length() / spacing).ceil().clamp(1.0, 10_000.0) as u32;
        let dabs: Vec<glam::Vec2> = (1..=steps).map(|i| from.lerp(to, i as f32 / steps as f32)).collect();
        self.paint(map, &dabs)
    }

    /// Paints a dab at each of `dabs`, in order, rebuilding the map once.
    fn paint(&self, map: &mut IlluminationMap, dabs: &[glam::Vec2]) -> bool {
        let (width, height) = (map.width(), map.height());
        let mut texels = map.texels().to_vec();
        let mut changed = false;
        for &uv in dabs {
            changed |= self.dab_texels(&mut texels, width, height, uv);
        }
        if changed && let Ok(updated) = IlluminationMap::new(width, height, texels) {
            *map = updated;
        }
        changed
    }

    fn dab_texels(&self, texels: &mut [[f32; 3]], width: u32, height: u32, uv: glam::Vec2) -> bool {
        let (w, h) = (width as f32, height as f32);
        let r = (self.radius * w).max(0.5);
        let (cx, cy) = (uv.x * w, uv.y * h);
        if !(cx.is_finite() && cy.is_finite()) {
            return false;
        }
        let x0 = (cx - r).floor().clamp(0.0, w) as u32;
        let x1 = (cx + r).ceil().clamp(0.0, w) as u32;
        let y0 = (cy - r).floor().clamp(0.0, h) as u32;
        let y1 = (cy + r).ceil().clamp(0.0, h) as u32;
        let target =
            if self.erase { [0.0; 3] } else { self.color.map(|c| if c.is_finite() { c.max(0.0) } else { 0.0 }) };
        let strength = self.strength.clamp(0.0, 1.0);
        let mut changed = false;
        for y in y0..y1 {
            for x in x0..x1 {
                let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt() / r;
                let a = strength * self.falloff(d);
                if a <= 0.0 {
                    continue;
                }
                let t = &mut texels[(y * width + x) as usize];
                for (v, goal) in t.iter_mut().zip(target) {
                    let new = *v + (goal - *v) * a;
                    if new != *v {
                        *v = new;
                        changed = true;
                    }
                }
            }
        }
        changed
    }
}

/// The map as an egui image for the canvas: linear values scaled so that `scale` shows as white, sRGB-encoded.
pub fn to_color_image(map: &IlluminationMap, scale: f32) -> egui::ColorImage {
    let inv = if scale > 0.0 && scale.is_finite() { 1.0 / scale } else { 1.0 };
    let to_u8 = |v: f32| (scene_maps::linear_to_srgb(v * inv) * 255.0 + 0.5) as u8;
    let pixels = map.texels().iter().map(|t| egui::Color32::from_rgb(to_u8(t[0]), to_u8(t[1]), to_u8(t[2]))).collect();
    egui::ColorImage::new([map.width() as usize, map.height() as usize], pixels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;
    use shafts_scene::source::FileSystem;

    #[test]
    fn a_hard_dab_sets_the_centre_and_leaves_the_far_corner() {
        let mut map = IlluminationMap::from_fn(32, 32, |_| [1.0; 3]);
        let brush = Brush { radius: 0.1, hardness: 1.0, strength: 1.0, erase: true, color: [1.0; 3] };
        assert!(brush.dab(&mut map, Vec2::splat(0.5)));
        assert_eq!(map.texel(16, 16), [0.0; 3]);
        assert_eq!(map.texel(0, 0), [1.0; 3]);
        // Erasing again changes nothing at the centre, and a dab off the map changes nothing.
        assert!(!brush.dab(&mut map, Vec2::splat(5.0)));
    }

    #[test]
    fn soft_brushes_fall_off_and_strength_blends() {
        let brush = Brush { radius: 0.2, hardness: 0.0, strength: 0.5, erase: false, color: [2.0, 0.0, 0.0] };
        assert_eq!(brush.falloff(0.0), 1.0);
        assert!(brush.falloff(0.5) > 0.0 && brush.falloff(0.5) < 1.0);
        assert_eq!(brush.falloff(1.0), 0.0);
        let mut map = IlluminationMap::from_fn(16, 16, |_| [0.0; 3]);
        // On a texel centre: half way from 0 to the brush's 2.
        brush.dab(&mut map, Vec2::splat(8.5 / 16.0));
        let centre = map.texel(8, 8);
        assert!((centre[0] - 1.0).abs() < 1e-6, "{centre:?}");
        assert_eq!(centre[1], 0.0);
        // Off centre, the soft edge blends less.
        let near = map.texel(10, 8)[0];
        assert!(near > 0.0 && near < centre[0], "{near}");
    }

    #[test]
    fn a_stroke_paints_along_its_path() {
        let mut map = IlluminationMap::from_fn(64, 64, |_| [0.0; 3]);
        let brush = Brush { radius: 0.03, hardness: 1.0, strength: 1.0, ..Brush::default() };
        brush.stroke(&mut map, Vec2::new(0.1, 0.5), Vec2::new(0.9, 0.5));
        for x in [10, 32, 57] {
            assert_eq!(map.texel(x, 32), [1.0; 3], "x = {x}");
        }
        assert_eq!(map.texel(32, 5), [0.0; 3]);
    }

    #[test]
    fn painted_paths_are_distinct_and_tidy() {
        let mut lights = vec![
            LightSettings { name: "Key Light".into(), ..Default::default() },
            LightSettings { name: "Key Light".into(), ..Default::default() },
        ];
        let first = painted_map_path(Some(Path::new("/x/stage.ron")), &lights, 0);
        assert_eq!(first, "stage-maps/key-light.exr");
        lights[0].map = MapRef::Image { path: first.clone() };
        assert_eq!(painted_map_path(Some(Path::new("/x/stage.ron")), &lights, 1), "stage-maps/key-light-2.exr");
        assert_eq!(painted_map_path(None, &[LightSettings::default()], 0), "scene-maps/light-0.exr");
    }

    #[test]
    fn presets_resolve_and_checkerboards_alias() {
        let mut light = LightSettings {
            map: MapRef::Preset { preset: shafts_scene::MapPreset::HighFrequency { cells: 32 }, resolution: 128 },
            ..Default::default()
        };
        let state = resolve(&light, Path::new("./scene.ron"), &FileSystem);
        assert!(state.pixels.is_some() && state.will_alias(), "{:?}", state.high_frequency);
        light.map = MapRef::Preset { preset: shafts_scene::MapPreset::SmoothRadial, resolution: 64 };
        assert!(!resolve(&light, Path::new("./scene.ron"), &FileSystem).will_alias());
        light.map = MapRef::Image { path: "does-not-exist.png".into() };
        let missing = resolve(&light, Path::new("./scene.ron"), &FileSystem);
        assert!(missing.pixels.is_none() && missing.error.unwrap().contains("does-not-exist.png"));
    }
}
