//! Small plots and estimates for the side panels: the phase function's polar plot, and the plane sum's error for the
//! current spacing (the Poisson bound of [`shafts_model::poisson`]).

use crate::camera::ViewCamera;
use egui::{Color32, Pos2, Stroke, Vec2};
use glam::Vec3;
use shafts_model::Phase;
use shafts_scene::{LightKind, LightSettings, PlaneSpacing, RenderSettings};

/// Draws F(α) as a polar plot in a square of `size` points: the light travels left to right, so forward scattering
/// (α = 0) points right. The curve is normalised to its peak; with `log` it shows 3 decades on a log scale.
pub fn phase_polar_plot(ui: &mut egui::Ui, phase: Phase, size: f32, log: bool) -> egui::Response {
    let (response, painter) = ui.allocate_painter(Vec2::splat(size), egui::Sense::hover());
    let rect = response.rect;
    let centre = rect.center();
    let radius = size * 0.45;
    let visuals = ui.visuals();
    let faint = visuals.widgets.noninteractive.bg_stroke;
    painter.circle_stroke(centre, radius, faint);
    painter.circle_stroke(centre, radius * 0.5, Stroke::new(faint.width, faint.color.gamma_multiply(0.5)));
    painter.line_segment([centre - Vec2::X * radius, centre + Vec2::X * radius], faint);
    painter.line_segment([centre - Vec2::Y * radius, centre + Vec2::Y * radius], faint);
    // The direction of travel.
    let arrow = Stroke::new(1.0, visuals.weak_text_color());
    painter.arrow(rect.left_bottom() + egui::vec2(6.0, -8.0), Vec2::X * size * 0.25, arrow);

    let samples = 180;
    let values: Vec<f64> = (0..=samples)
        .map(|i| {
            let alpha = std::f64::consts::TAU * i as f64 / samples as f64;
            phase.eval(alpha.cos()).max(0.0)
        })
        .collect();
    let peak = values.iter().copied().fold(0.0f64, f64::max);
    if peak > 0.0 && peak.is_finite() {
        let scale = |v: f64| -> f32 {
            let r = v / peak;
            if log { ((r.max(1e-3).log10() + 3.0) / 3.0) as f32 } else { r as f32 }
        };
        let points: Vec<Pos2> = values
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let alpha = std::f32::consts::TAU * i as f32 / samples as f32;
                let r = scale(v).clamp(0.0, 1.0) * radius;
                centre + egui::vec2(alpha.cos(), -alpha.sin()) * r
            })
            .collect();
        painter.add(egui::Shape::line(points, Stroke::new(1.5, Color32::from_rgb(255, 190, 80))));
    }
    response
}

/// The plane spacing Δt the renderer uses for these settings and this view, metres, with whether it is uniform:
/// a `Uniform` Δt as given; otherwise the depth range of the lights' volumes in view divided by the plane count.
pub fn plane_spacing(settings: &RenderSettings, lights: &[LightSettings], camera: &ViewCamera) -> Option<(f32, bool)> {
    match settings.plane_spacing {
        PlaneSpacing::Uniform { delta_t } => Some((delta_t, true)),
        PlaneSpacing::FitToLight | PlaneSpacing::ConcentrateNearLight { .. } => {
            let (near, far) = light_depth_range(lights, camera)?;
            let n = settings.plane_count.max(1) as f32;
            Some(((far - near) / n, matches!(settings.plane_spacing, PlaneSpacing::FitToLight)))
        }
    }
}

/// The range of view depths that the lights' volumes cover, clipped to the camera's near and far planes.
pub fn light_depth_range(lights: &[LightSettings], camera: &ViewCamera) -> Option<(f32, f32)> {
    let (eye, forward) = (camera.eye(), camera.forward());
    let mut range: Option<(f32, f32)> = None;
    for light in lights {
        let (centre, radius) = light_bounds(light);
        let depth = (centre - eye).dot(forward);
        let (a, b) = ((depth - radius).max(camera.near), (depth + radius).min(camera.far));
        if b > a {
            range = Some(range.map_or((a, b), |(lo, hi)| (lo.min(a), hi.max(b))));
        }
    }
    range
}

/// A bounding sphere of a light's volume: its range sphere, or for a spot its cone out to `cone_length`.
pub fn light_bounds(light: &LightSettings) -> (Vec3, f32) {
    let length = cone_length(light);
    match light.kind {
        LightKind::Point | LightKind::Directional { .. } => (light.position, length),
        LightKind::Spot { outer_angle_degrees, .. } => {
            let dir = light_direction(light);
            let half = outer_angle_degrees.to_radians().clamp(0.0, 1.55);
            // The sphere through the apex and the cone's end cap.
            let cap_radius = length * half.tan();
            let centre_t = 0.5 * (length + cap_radius * cap_radius / length.max(1e-3));
            let centre_t = centre_t.min(length);
            let radius = centre_t.max((cap_radius * cap_radius + (length - centre_t).powi(2)).sqrt());
            (light.position + dir * centre_t, radius)
        }
    }
}

/// The unit direction a light points (its local −Z).
pub fn light_direction(light: &LightSettings) -> Vec3 {
    light.aim.orientation(light.position).map_or(Vec3::NEG_Y, |q| q * Vec3::NEG_Z)
}

/// How far a light's cone is drawn and considered: its range, else its look-at distance, else where it meets the
/// floor (y = 0), else 4 m.
pub fn cone_length(light: &LightSettings) -> f32 {
    if let Some(range) = light.range.filter(|r| r.is_finite() && *r > 0.0) {
        return range;
    }
    if let shafts_scene::Aim::LookAt(target) = light.aim {
        let d = (target - light.position).length();
        if d.is_finite() && d > 1e-3 {
            return d;
        }
    }
    let dir = light_direction(light);
    if dir.y < -1e-3 && light.position.y > 0.0 {
        let t = light.position.y / -dir.y;
        if t < 50.0 {
            return t;
        }
    }
    4.0
}

/// The plane sum's relative error bound for spacing `spacing` at `distance` from the light (both metres).
pub fn plane_error(distance: f32, spacing: f32) -> f64 {
    shafts_model::poisson::plane_sum_relative_error(f64::from(distance), f64::from(spacing))
}

/// The distance from the light beyond which view rays are within `max_error` for `spacing`.
pub fn distance_for_error(spacing: f32, max_error: f64) -> f64 {
    shafts_model::poisson::distance_for_error(f64::from(spacing), max_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shafts_scene::Aim;

    #[test]
    fn cone_length_prefers_range_then_target_then_floor() {
        let mut light = LightSettings { position: Vec3::new(0.0, 3.0, 0.0), ..Default::default() };
        assert!((cone_length(&light) - 3.0).abs() < 1e-4, "straight down onto the floor");
        light.aim = Aim::LookAt(Vec3::new(0.0, 3.0, -2.0));
        assert!((cone_length(&light) - 2.0).abs() < 1e-4);
        light.range = Some(7.0);
        assert_eq!(cone_length(&light), 7.0);
    }

    #[test]
    fn spot_bounds_hold_apex_and_cap() {
        let light = LightSettings {
            position: Vec3::new(1.0, 4.0, 0.0),
            kind: LightKind::Spot { inner_angle_degrees: 20.0, outer_angle_degrees: 30.0 },
            ..Default::default()
        };
        let (c, r) = light_bounds(&light);
        assert!((c - light.position).length() <= r + 1e-4);
        let cap_edge = light.position + Vec3::new(4.0 * 30f32.to_radians().tan(), -4.0, 0.0);
        assert!((c - cap_edge).length() <= r + 1e-3);
    }

    #[test]
    fn spacing_and_error_follow_the_settings() {
        let camera = ViewCamera::default();
        let lights = vec![LightSettings::default()];
        let mut settings =
            RenderSettings { plane_spacing: PlaneSpacing::Uniform { delta_t: 0.07 }, ..Default::default() };
        assert_eq!(plane_spacing(&settings, &lights, &camera), Some((0.07, true)));
        settings.plane_spacing = PlaneSpacing::FitToLight;
        let (dt, uniform) = plane_spacing(&settings, &lights, &camera).unwrap();
        assert!(uniform && dt > 0.0 && dt < 1.0, "{dt}");
        // docs/model.md: ±2.3 % at h = 0.05 for Δt = 0.07.
        assert!((plane_error(0.05, 0.07) - 0.023).abs() < 0.002);
        assert!(plane_error(0.2, 0.07) < plane_error(0.05, 0.07));
        assert!(plane_spacing(&settings, &[], &camera).is_none());
    }
}
