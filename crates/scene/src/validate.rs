//! Semantic checks on a parsed [`Scene`]: every range the schema documents.

use crate::ronpath::FieldPath;
use crate::schema::{
    Aim, CURRENT_VERSION, LightKind, MapPreset, MapRef, PhaseSettings, PlaneSpacing, Quality, RenderSettings, Scene,
};
use glam::{Quat, Vec3};

/// The largest width or height of a procedural or IES map, texture or image the schema accepts; the loader's
/// configurable limit ([`crate::LoadOptions::max_map_size`]) is usually lower.
pub const MAX_RESOLUTION: u32 = 16384;

/// One problem with a scene's values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// The field, as a path such as `lights[0].kind.outer_angle_degrees`.
    pub field: String,
    /// What is wrong and what is expected.
    pub message: String,
    pub(crate) path: FieldPath,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn push(&mut self, path: FieldPath, message: String) {
        self.problems.push(Problem { field: path.to_string(), message, path });
    }

    /// Finite and ≥ 0.
    fn non_negative(&mut self, path: FieldPath, value: f32) {
        if !(value.is_finite() && value >= 0.0) {
            self.push(path, format!("{value} is out of range: expected a finite value >= 0"));
        }
    }

    /// Finite and > 0.
    fn positive(&mut self, path: FieldPath, value: f32) {
        if !(value.is_finite() && value > 0.0) {
            self.push(path, format!("{value} is out of range: expected a finite value > 0"));
        }
    }

    fn finite(&mut self, path: FieldPath, value: f32) {
        if !value.is_finite() {
            self.push(path, format!("{value} is not a finite number"));
        }
    }

    fn finite_vec(&mut self, path: FieldPath, v: Vec3) {
        for (i, c) in v.to_array().into_iter().enumerate() {
            self.finite(path.i(i), c);
        }
    }

    fn non_negative_vec(&mut self, path: FieldPath, v: Vec3) {
        for (i, c) in v.to_array().into_iter().enumerate() {
            self.non_negative(path.i(i), c);
        }
    }

    fn count(&mut self, path: FieldPath, value: u32, min: u32, max: u32) {
        if !(min..=max).contains(&value) {
            self.push(path, format!("{value} is out of range: expected {min} to {max}"));
        }
    }

    fn unit_quat(&mut self, path: FieldPath, q: Quat) {
        if !(q.is_finite() && (q.length() - 1.0).abs() <= 1e-3) {
            self.push(path, format!("{q} is not a unit quaternion (x, y, z, w)"));
        }
    }

    fn aim(&mut self, path: FieldPath, aim: &Aim, position: Vec3) {
        match *aim {
            Aim::LookAt(t) => self.finite_vec(path.clone(), t),
            Aim::Direction(d) => self.finite_vec(path.clone(), d),
            Aim::Orientation(q) => self.unit_quat(path.clone(), q),
        }
        if position.is_finite() && aim.orientation(position).is_none() && !matches!(aim, Aim::Orientation(_)) {
            let what = match aim {
                Aim::LookAt(_) => "the target is at the position itself",
                _ => "the direction is zero",
            };
            self.push(path, format!("no direction to aim in: {what}"));
        }
    }

    fn path_string(&mut self, path: FieldPath, s: &str) {
        if s.trim().is_empty() {
            self.push(path, "the path is empty".to_string());
        }
    }
}

impl Scene {
    /// Every problem with the scene's values, in file order; empty when the scene is valid. Parsing already
    /// enforces the types; this checks the ranges the schema documents (NaN or negative σ, inner angle above the
    /// outer, angles of 90° or more, zero-sized maps, …). Assets are not opened: see [`crate::validate_file`].
    pub fn problems(&self) -> Vec<Problem> {
        let mut c = Checker { problems: Vec::new() };
        let root = FieldPath::root();
        if self.version == 0 || self.version > CURRENT_VERSION {
            c.push(
                root.f("version"),
                format!("unsupported scene version {}: expected 1 to {CURRENT_VERSION}", self.version),
            );
        }

        let cam = &self.camera;
        let p = root.f("camera");
        c.finite_vec(p.f("position"), cam.position);
        c.aim(p.f("aim"), &cam.aim, cam.position);
        if !(cam.fov_y_degrees.is_finite() && cam.fov_y_degrees > 0.0 && cam.fov_y_degrees < 180.0) {
            c.push(p.f("fov_y_degrees"), format!("{}° is out of range: expected (0, 180) degrees", cam.fov_y_degrees));
        }
        c.positive(p.f("near"), cam.near);
        if !(cam.far.is_finite() && cam.far > cam.near) {
            c.push(p.f("far"), format!("{} is out of range: expected a finite value > near ({})", cam.far, cam.near));
        }

        let m = &self.medium;
        let p = root.f("medium");
        c.non_negative(p.f("extinction"), m.extinction);
        c.non_negative(p.f("scattering"), m.scattering);
        match m.phase {
            PhaseSettings::Nishita { k } => c.non_negative(p.f("phase").f("k"), k),
            PhaseSettings::Isotropic => {}
            PhaseSettings::HenyeyGreenstein { g } => {
                if !(g.is_finite() && g.abs() < 1.0) {
                    c.push(p.f("phase").f("g"), format!("{g} is out of range: expected a value in (-1, 1)"));
                }
            }
        }

        if m.volumes.len() > shafts_model::MAX_FOG_VOLUMES {
            c.push(
                p.f("volumes"),
                format!("{} fog volumes: at most {} are supported", m.volumes.len(), shafts_model::MAX_FOG_VOLUMES),
            );
        }
        for (i, v) in m.volumes.iter().enumerate() {
            let vp = p.f("volumes").i(i);
            c.finite_vec(vp.f("center"), v.center);
            if !v.size.to_array().iter().all(|x| x.is_finite() && *x > 0.0) {
                c.push(vp.f("size"), format!("{} is out of range: expected sizes > 0 metres", v.size));
            }
            c.finite(vp.f("yaw_degrees"), v.yaw_degrees);
            c.finite(vp.f("pitch_degrees"), v.pitch_degrees);
            c.finite(vp.f("roll_degrees"), v.roll_degrees);
            c.non_negative(vp.f("density"), v.density);
        }

        for (i, light) in self.lights.iter().enumerate() {
            let p = root.f("lights").i(i);
            if let LightKind::Directional { illuminance_lux } = light.kind {
                c.non_negative(p.f("kind").f("illuminance_lux"), illuminance_lux);
                if m.volumes.is_empty() {
                    c.push(
                        p.f("kind"),
                        "a directional light needs a fog volume to light: add one to medium.volumes (in a medium \
                         that fills space its light would cross an infinite path)"
                            .to_string(),
                    );
                }
                if light.map != MapRef::None {
                    c.push(p.f("map"), "a directional light takes no illumination map: expected None".to_string());
                }
            }
            c.finite_vec(p.f("position"), light.position);
            c.aim(p.f("aim"), &light.aim, light.position);
            c.non_negative(p.f("intensity_candela"), light.intensity_candela);
            c.non_negative_vec(p.f("color"), light.color);
            c.non_negative(p.f("volumetric_multiplier"), light.volumetric_multiplier);
            c.non_negative(p.f("radius"), light.radius);
            if let Some(range) = light.range {
                c.positive(p.f("range"), range);
            }
            if let LightKind::Spot { inner_angle_degrees: inner, outer_angle_degrees: outer } = light.kind {
                let k = p.f("kind");
                if !(outer.is_finite() && outer > 0.0 && outer < 90.0) {
                    c.push(
                        k.f("outer_angle_degrees"),
                        format!("{outer}° is out of range: a spot's outer half-angle must lie in (0, 90) degrees"),
                    );
                }
                if !(0.0..90.0).contains(&inner) {
                    c.push(
                        k.f("inner_angle_degrees"),
                        format!("{inner}° is out of range: a spot's inner half-angle must lie in [0, 90) degrees"),
                    );
                } else if inner > outer {
                    c.push(
                        k.f("inner_angle_degrees"),
                        format!("the inner half-angle {inner}° is greater than the outer half-angle {outer}°"),
                    );
                }
            }
            let mp = p.f("map");
            match &light.map {
                MapRef::None => {}
                MapRef::Image { path } => c.path_string(mp.f("path"), path),
                MapRef::Preset { preset, resolution } => {
                    c.count(mp.f("resolution"), *resolution, 1, MAX_RESOLUTION);
                    let pp = mp.f("preset");
                    match *preset {
                        MapPreset::Uniform | MapPreset::SmoothRadial => {}
                        MapPreset::Window { panes_x, panes_y, bar_width, softness } => {
                            c.count(pp.f("panes_x"), panes_x, 1, 1024);
                            c.count(pp.f("panes_y"), panes_y, 1, 1024);
                            if !(bar_width.is_finite() && (0.0..0.5).contains(&bar_width)) {
                                c.push(pp.f("bar_width"), format!("{bar_width} is out of range: expected [0, 0.5)"));
                            }
                            c.non_negative(pp.f("softness"), softness);
                        }
                        MapPreset::HighFrequency { cells } => c.count(pp.f("cells"), cells, 1, 4096),
                    }
                }
                MapRef::Ies { path, resolution, .. } => {
                    c.path_string(mp.f("path"), path);
                    c.count(mp.f("resolution"), *resolution, 1, MAX_RESOLUTION);
                }
            }
        }

        for (i, g) in self.geometry.iter().enumerate() {
            let p = root.f("geometry").i(i);
            c.path_string(p.f("path"), &g.path);
            let t = p.f("transform");
            c.finite_vec(t.f("translation"), g.transform.translation);
            c.unit_quat(t.f("rotation"), g.transform.rotation);
            for (j, s) in g.transform.scale.to_array().into_iter().enumerate() {
                if !(s.is_finite() && s != 0.0) {
                    c.push(t.f("scale").i(j), format!("{s} is out of range: expected a finite, non-zero factor"));
                }
            }
        }

        let r = &self.render;
        let p = root.f("render");
        c.count(p.f("image_size").i(0), r.image_size.0, 1, MAX_RESOLUTION);
        c.count(p.f("image_size").i(1), r.image_size.1, 1, MAX_RESOLUTION);
        c.count(p.f("plane_count"), r.plane_count, 1, 4096);
        match r.plane_spacing {
            PlaneSpacing::Uniform { delta_t } => c.positive(p.f("plane_spacing").f("delta_t"), delta_t),
            PlaneSpacing::FitToLight => {}
            PlaneSpacing::ConcentrateNearLight { strength } => {
                if !(strength.is_finite() && (0.0..1.0).contains(&strength)) {
                    c.push(p.f("plane_spacing").f("strength"), format!("{strength} is out of range: expected [0, 1)"));
                }
            }
        }
        c.count(p.f("quad_grid").i(0), r.quad_grid.0, 1, 1024);
        c.count(p.f("quad_grid").i(1), r.quad_grid.1, 1, 1024);
        if let Some(degrees) = r.piece_angle_degrees {
            let (lo, hi) = RenderSettings::PIECE_ANGLE_DEGREES;
            if !(degrees.is_finite() && (lo..=hi).contains(&degrees)) {
                c.push(p.f("piece_angle_degrees"), format!("{degrees} is out of range: expected [{lo}, {hi}] degrees"));
            }
        }
        c.count(p.f("shadow_map_resolution"), r.shadow_map_resolution, 16, MAX_RESOLUTION);
        c.finite(p.f("exposure_ev"), r.exposure_ev);
        c.count(p.f("raymarch_steps"), r.raymarch_steps, 1, 4096);
        if let Quality::Auto { error } = r.quality {
            let (lo, hi) = Quality::ERROR_RANGE;
            if !(error.is_finite() && (lo..=hi).contains(&error)) {
                c.push(p.f("quality").f("error"), format!("{error} is out of range: expected [{lo}, {hi}]"));
            }
        }
        c.problems
    }
}
