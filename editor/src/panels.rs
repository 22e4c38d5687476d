//! The side panels: the outliner and light inspector (left); medium, quality, illumination map and statistics
//! (right); and the status line. Every input is named for AccessKit, so screen readers and tests find it by label.

use crate::app::EditorApp;
use crate::maps::{self, NEW_MAP_SIZE};
use egui::{DragValue, RichText, Ui};
use glam::Vec3;
use shafts_scene::{
    Aim, LightKind, MapPreset, MapRef, Method, PhaseSettings, PlaneSpacing, Quality, ScatterResolution, SlabWeights,
};

/// A label followed by inputs that it names.
fn row<R>(ui: &mut Ui, label: &str, add: impl FnOnce(&mut Ui) -> R) -> R {
    ui.horizontal(|ui| {
        let l = ui.label(label);
        ui.label_inputs_by(l.id, add)
    })
    .inner
}

/// A label followed by one value widget that it names.
fn value_row(ui: &mut Ui, label: &str, widget: impl egui::Widget) -> egui::Response {
    ui.horizontal(|ui| {
        let l = ui.label(label);
        ui.add(widget).labelled_by(l.id)
    })
    .inner
}

fn vec3_row(ui: &mut Ui, label: &str, v: &mut Vec3, speed: f64) {
    ui.horizontal(|ui| {
        ui.label(label);
        for (axis, c) in ["x", "y", "z"].iter().zip([&mut v.x, &mut v.y, &mut v.z]) {
            ui.add(DragValue::new(c).speed(speed).max_decimals(3).prefix(format!("{axis} ")))
                .accessible_name(format!("{label} {axis}"));
        }
    });
}

/// The left panel: lights and geometry, then the selected light.
pub fn scene_panel(app: &mut EditorApp, ui: &mut Ui) {
    ui.heading("Lights");
    ui.horizontal_wrapped(|ui| {
        if ui.button("+ Spot").on_hover_text("Add a spot light").clicked() {
            app.add_light(false);
        }
        if ui.button("+ Point").on_hover_text("Add a point light").clicked() {
            app.add_light(true);
        }
        let selected = app.doc.selected;
        if ui.add_enabled(selected.is_some(), egui::Button::new("Duplicate")).clicked()
            && let Some(i) = selected
        {
            app.doc.duplicate_light(i);
        }
        if ui.add_enabled(selected.is_some(), egui::Button::new("Delete")).clicked()
            && let Some(i) = selected
        {
            app.doc.remove_light(i);
        }
    });
    let mut clicked = None;
    for (i, light) in app.doc.scene.lights.iter().enumerate() {
        let icon = match light.kind {
            LightKind::Spot { .. } => "spot",
            LightKind::Point => "point",
            LightKind::Directional { .. } => "sun",
        };
        let name = if light.name.is_empty() { format!("Light {}", i + 1) } else { light.name.clone() };
        let warn = if app.doc.maps.get(i).is_some_and(|m| m.will_alias()) { "  (aliases)" } else { "" };
        if ui.selectable_label(app.doc.selected == Some(i), format!("{name}  ({icon}){warn}")).clicked() {
            clicked = Some(i);
        }
    }
    if let Some(i) = clicked {
        app.doc.selected = Some(i);
    }
    if app.doc.scene.lights.is_empty() {
        ui.label(RichText::new("No lights: the scene renders dark.").weak());
    }

    ui.separator();
    ui.heading("Geometry");
    let mut remove = None;
    for (i, g) in app.doc.scene.geometry.iter().enumerate() {
        ui.horizontal(|ui| {
            if ui.small_button("×").on_hover_text(format!("Remove {}", g.path)).clicked() {
                remove = Some(i);
            }
            ui.label(&g.path);
        });
    }
    if let Some(i) = remove {
        app.doc.edit(|doc| {
            doc.scene.geometry.remove(i);
        });
    }
    if let Some(e) = &app.assets.error {
        ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
    }
    if ui.button("Add glTF…").clicked()
        && let Some(path) = app_pick(app, crate::dialogs::FileKind::OpenGltf)
    {
        app.import_gltf(&path);
    }

    ui.separator();
    if let Some(index) = app.doc.selected.filter(|&i| i < app.doc.scene.lights.len()) {
        light_inspector(app, ui, index);
    }
}

fn app_pick(app: &mut EditorApp, kind: crate::dialogs::FileKind) -> Option<std::path::PathBuf> {
    app.pick_file(kind)
}

fn light_inspector(app: &mut EditorApp, ui: &mut Ui, index: usize) {
    ui.heading("Light");
    let peak = app.doc.maps.get(index).and_then(|m| m.ies_peak_candela);
    let light = &mut app.doc.scene.lights[index];
    row(ui, "Name", |ui| ui.text_edit_singleline(&mut light.name));
    row(ui, "Type", |ui| {
        let spot = matches!(light.kind, LightKind::Spot { .. });
        let point = matches!(light.kind, LightKind::Point);
        let sun = matches!(light.kind, LightKind::Directional { .. });
        if ui.selectable_label(spot, "Spot").clicked() && !spot {
            light.kind = LightKind::default();
        }
        if ui.selectable_label(point, "Point").clicked() && !point {
            light.kind = LightKind::Point;
        }
        if ui
            .selectable_label(sun, "Sun")
            .on_hover_text("A directional light: parallel rays, lux; it lights the medium inside fog volumes")
            .clicked()
            && !sun
        {
            light.kind = LightKind::Directional { illuminance_lux: 10.0 };
            light.map = MapRef::None;
        }
    });
    if let LightKind::Directional { illuminance_lux } = &mut light.kind {
        value_row(
            ui,
            "Illuminance",
            DragValue::new(illuminance_lux).speed(0.1).range(0.0..=200_000.0).suffix(" lx").max_decimals(2),
        );
    }
    vec3_row(ui, "Position", &mut light.position, 0.01);
    let look_at = matches!(light.aim, Aim::LookAt(_));
    row(ui, "Aim", |ui| {
        if ui.selectable_label(look_at, "Look at").clicked() && !look_at {
            light.aim = Aim::LookAt(crate::gizmo::aim_point(light));
        }
        if ui.selectable_label(!look_at, "Direction").clicked() && look_at {
            light.aim = Aim::Direction(crate::plots::light_direction(light));
        }
    });
    match &mut light.aim {
        Aim::LookAt(target) => vec3_row(ui, "Target", target, 0.01),
        Aim::Direction(d) => vec3_row(ui, "Direction", d, 0.005),
        Aim::Orientation(q) => {
            // Shown as a direction; editing it turns the aim into one.
            let mut d = *q * Vec3::NEG_Z;
            let before = d;
            vec3_row(ui, "Direction", &mut d, 0.005);
            if d != before {
                light.aim = Aim::Direction(d);
            }
        }
    }
    if let LightKind::Spot { inner_angle_degrees, outer_angle_degrees } = &mut light.kind {
        let (inner_before, outer_before) = (*inner_angle_degrees, *outer_angle_degrees);
        value_row(
            ui,
            "Inner angle",
            DragValue::new(inner_angle_degrees).speed(0.1).range(0.0..=89.9).suffix("°").max_decimals(2),
        );
        value_row(
            ui,
            "Outer angle",
            DragValue::new(outer_angle_degrees).speed(0.1).range(0.01..=89.9).suffix("°").max_decimals(2),
        );
        // Inner never above outer: dragging one pushes the other.
        if *inner_angle_degrees != inner_before && *inner_angle_degrees > *outer_angle_degrees {
            *outer_angle_degrees = *inner_angle_degrees;
        }
        if *outer_angle_degrees != outer_before && *outer_angle_degrees < *inner_angle_degrees {
            *inner_angle_degrees = *outer_angle_degrees;
        }
    }
    value_row(
        ui,
        "Intensity",
        DragValue::new(&mut light.intensity_candela).speed(1.0).range(0.0..=1.0e7).suffix(" cd").max_decimals(1),
    );
    if let (MapRef::Ies { keep_candela: true, .. }, Some(peak)) = (&light.map, peak) {
        ui.label(RichText::new(format!("The IES profile sets the intensity: {peak:.0} cd")).weak());
    }
    row(ui, "Colour", |ui| {
        let mut rgb = light.color.to_array();
        let response = ui.color_edit_button_rgb(&mut rgb);
        if response.changed() {
            light.color = Vec3::from_array(rgb).max(Vec3::ZERO);
        }
        response
    });
    ui.checkbox(&mut light.casts_volumetric_shadows, "Casts volumetric shadows");
    value_row(
        ui,
        "Volumetric multiplier",
        DragValue::new(&mut light.volumetric_multiplier).speed(0.01).range(0.0..=1000.0).max_decimals(3),
    );
    ui.horizontal(|ui| {
        let mut limited = light.range.is_some();
        if ui.checkbox(&mut limited, "Range").changed() {
            light.range = limited.then(|| crate::plots::cone_length(light).max(1.0));
        }
        if let Some(range) = &mut light.range {
            ui.add(DragValue::new(range).speed(0.05).range(0.01..=10_000.0).suffix(" m"))
                .accessible_name("Range distance");
        }
    });
    value_row(
        ui,
        "Radius ε",
        DragValue::new(&mut light.radius).speed(0.001).range(0.0..=10.0).suffix(" m").max_decimals(4),
    );
    ui.horizontal(|ui| {
        if ui.button("View from light").clicked() {
            app.view_from_light();
        }
        if ui.button("Frame").on_hover_text("Frame the light (F)").clicked() {
            app.frame_selection();
        }
    });
}

/// The right panel: medium, quality, the selected light's map, statistics.
pub fn settings_panel(app: &mut EditorApp, ui: &mut Ui) {
    egui::CollapsingHeader::new("Medium").default_open(true).show(ui, |ui| medium(app, ui));
    egui::CollapsingHeader::new("Quality").default_open(true).show(ui, |ui| quality(app, ui));
    egui::CollapsingHeader::new("Illumination map").default_open(true).show(ui, |ui| map_panel(app, ui));
    egui::CollapsingHeader::new("Statistics").default_open(true).show(ui, |ui| statistics(app, ui));
    egui::CollapsingHeader::new(format!("Fog volumes ({})", app.doc.scene.medium.volumes.len()))
        .id_salt("fog volumes")
        .show(ui, |ui| fog_volume_list(&mut app.doc.scene.medium, ui));
}

fn medium(app: &mut EditorApp, ui: &mut Ui) {
    let medium = &mut app.doc.scene.medium;
    value_row(
        ui,
        "σ extinction",
        DragValue::new(&mut medium.extinction).speed(0.005).range(0.0..=100.0).suffix(" /m").max_decimals(4),
    );
    value_row(
        ui,
        "σs scattering",
        DragValue::new(&mut medium.scattering).speed(0.005).range(0.0..=100.0).suffix(" /m").max_decimals(4),
    );
    if medium.scattering > medium.extinction {
        ui.label(RichText::new("σs above σ: the medium creates light (albedo > 1)").color(ui.visuals().warn_fg_color));
    }
    let kind = match medium.phase {
        PhaseSettings::Nishita { .. } => 0,
        PhaseSettings::HenyeyGreenstein { .. } => 1,
        PhaseSettings::Isotropic => 2,
    };
    let names = ["Nishita (K)", "Henyey–Greenstein (g)", "Isotropic"];
    let mut choice = kind;
    row(ui, "Phase function", |ui| {
        egui::ComboBox::from_id_salt("phase").selected_text(names[kind]).show_ui(ui, |ui| {
            for (i, name) in names.iter().enumerate() {
                ui.selectable_value(&mut choice, i, *name);
            }
        })
    });
    if choice != kind {
        medium.phase = match choice {
            0 => PhaseSettings::Nishita { k: shafts_model::phase::NISHITA_NORMALIZED_K },
            1 => PhaseSettings::HenyeyGreenstein { g: 0.6 },
            _ => PhaseSettings::Isotropic,
        };
    }
    match &mut medium.phase {
        PhaseSettings::Nishita { k } => {
            value_row(ui, "K", DragValue::new(k).speed(0.001).range(0.0..=1000.0).max_decimals(4));
            ui.label(RichText::new("F(α) = K (1 + 9 cos¹⁶(α/2)); K = 1/(8π) ≈ 0.0398 is normalised").weak().small());
        }
        PhaseSettings::HenyeyGreenstein { g } => {
            value_row(ui, "g", egui::Slider::new(g, -0.99..=0.99));
        }
        PhaseSettings::Isotropic => {
            ui.label(RichText::new("F(α) = 1/(4π)").weak().small());
        }
    }
    let phase: shafts_model::Phase = medium.phase.into();
    ui.horizontal(|ui| {
        crate::plots::phase_polar_plot(ui, phase, 120.0, app.prefs.phase_log_scale)
            .on_hover_text("F(α), normalised to its peak; the light travels to the right");
        ui.checkbox(&mut app.prefs.phase_log_scale, "log");
    });
}

/// The medium's fog volumes: a list with add and remove, each box's centre, size, yaw and density.
fn fog_volume_list(medium: &mut shafts_scene::MediumSettings, ui: &mut Ui) {
    let full = medium.volumes.len() >= shafts_model::MAX_FOG_VOLUMES;
    if ui.add_enabled(!full, egui::Button::new("Add volume")).on_hover_text("A 10 m box at the origin").clicked() {
        medium.volumes.push(shafts_scene::FogVolumeSettings::default());
    }
    if medium.volumes.is_empty() {
        ui.label(RichText::new("None: the medium fills space (a sun needs a volume)").weak().small());
    }
    let mut remove = None;
    for (i, volume) in medium.volumes.iter_mut().enumerate() {
        egui::CollapsingHeader::new(format!("Volume {}", i + 1)).id_salt(("fog volume", i)).show(ui, |ui| {
            vec3_row(ui, "Centre", &mut volume.center, 0.01);
            vec3_row(ui, "Size", &mut volume.size, 0.01);
            volume.size = volume.size.max(Vec3::splat(1e-3));
            value_row(ui, "Yaw", DragValue::new(&mut volume.yaw_degrees).speed(0.5).suffix("°").max_decimals(1));
            value_row(ui, "Pitch", DragValue::new(&mut volume.pitch_degrees).speed(0.5).suffix("°").max_decimals(1));
            value_row(ui, "Roll", DragValue::new(&mut volume.roll_degrees).speed(0.5).suffix("°").max_decimals(1));
            value_row(ui, "Density", DragValue::new(&mut volume.density).speed(0.01).range(0.0..=100.0));
            if ui.button("Remove").clicked() {
                remove = Some(i);
            }
        });
    }
    if let Some(i) = remove {
        medium.volumes.remove(i);
    }
}

fn quality(app: &mut EditorApp, ui: &mut Ui) {
    let plan = app.viewport.stats.as_ref().and_then(|s| s.quality_plan.clone());
    let render = &mut app.doc.scene.render;
    let auto = matches!(render.quality, Quality::Auto { .. });
    row(ui, "Quality mode", |ui| {
        egui::ComboBox::from_id_salt("quality mode")
            .selected_text(if auto { "Auto: error target" } else { "Manual" })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut render.quality, Quality::Manual, "Manual");
                if ui.selectable_label(auto, "Auto: error target").clicked() && !auto {
                    render.quality = Quality::Auto { error: 0.01 };
                }
            })
    });
    if let Quality::Auto { error } = &mut render.quality {
        let (lo, hi) = Quality::ERROR_RANGE;
        let mut percent = *error * 100.0;
        let target = value_row(
            ui,
            "Error target",
            DragValue::new(&mut percent).speed(0.02).range(lo * 100.0..=hi * 100.0).suffix(" %").max_decimals(2),
        );
        if target.changed() {
            *error = percent / 100.0;
        }
        ui.label(
            RichText::new(plan.unwrap_or_else(|| "Predicted: after the next full-quality frame".to_owned())).weak(),
        )
        .on_hover_text(
            "Per light, the cheapest method and knob predicted to reach the target relative RMSE of I_s, from a \
                 CPU pilot of a few hundred pixels against the reference integral (shadows included).",
        );
    }
    let methods = [
        (Method::Planes, "Planes"),
        (Method::PlanesFragment, "Planes, ξ per fragment"),
        (Method::Raymarch, "Ray march"),
    ];
    // With Auto the method, its knob and the scattering resolution are the plan's.
    if !auto {
        row(ui, "Method", |ui| {
            egui::ComboBox::from_id_salt("method")
                .selected_text(methods.iter().find(|m| m.0 == render.method).map_or("?", |m| m.1))
                .show_ui(ui, |ui| {
                    for (m, name) in methods {
                        ui.selectable_value(&mut render.method, m, name);
                    }
                })
        });
    }
    if !auto && render.method == Method::Raymarch {
        value_row(ui, "Ray-march steps", DragValue::new(&mut render.raymarch_steps).range(1..=4096));
    } else {
        if !auto {
            value_row(ui, "Number of planes", DragValue::new(&mut render.plane_count).range(1..=4096));
        }
        let spacing_name = match render.plane_spacing {
            PlaneSpacing::FitToLight => "Fit to light",
            PlaneSpacing::Uniform { .. } => "Uniform Δt",
            PlaneSpacing::ConcentrateNearLight { .. } => "Denser near light",
        };
        row(ui, "Plane spacing", |ui| {
            egui::ComboBox::from_id_salt("spacing").selected_text(spacing_name).show_ui(ui, |ui| {
                let fit = PlaneSpacing::FitToLight;
                ui.selectable_value(&mut render.plane_spacing, fit, "Fit to light");
                if ui
                    .selectable_label(matches!(render.plane_spacing, PlaneSpacing::Uniform { .. }), "Uniform Δt")
                    .clicked()
                    && !matches!(render.plane_spacing, PlaneSpacing::Uniform { .. })
                {
                    render.plane_spacing = PlaneSpacing::Uniform { delta_t: 0.07 };
                }
                if ui
                    .selectable_label(
                        matches!(render.plane_spacing, PlaneSpacing::ConcentrateNearLight { .. }),
                        "Denser near light",
                    )
                    .clicked()
                    && !matches!(render.plane_spacing, PlaneSpacing::ConcentrateNearLight { .. })
                {
                    render.plane_spacing = PlaneSpacing::ConcentrateNearLight { strength: 0.5 };
                }
            })
        });
        match &mut render.plane_spacing {
            PlaneSpacing::Uniform { delta_t } => {
                value_row(
                    ui,
                    "Δt",
                    DragValue::new(delta_t).speed(0.001).range(0.0005..=100.0).suffix(" m").max_decimals(4),
                );
            }
            PlaneSpacing::ConcentrateNearLight { strength } => {
                value_row(ui, "Strength", egui::Slider::new(strength, 0.0..=0.95));
            }
            PlaneSpacing::FitToLight => {}
        }
        row(ui, "Slab weights", |ui| {
            egui::ComboBox::from_id_salt("slab")
                .selected_text(match render.slab_weights {
                    SlabWeights::Integrated => "Integrated",
                    SlabWeights::PointSampled => "Point sampled (paper)",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut render.slab_weights, SlabWeights::Integrated, "Integrated");
                    ui.selectable_value(&mut render.slab_weights, SlabWeights::PointSampled, "Point sampled (paper)");
                })
        });
        if render.slab_weights == SlabWeights::Integrated && render.method == Method::Planes {
            let mut set = render.piece_angle_degrees.is_some();
            let toggle = ui.checkbox(&mut set, "Set the piece angle").on_hover_text(
                "Under a spot light's map each fragment integrates its stretch of view ray in pieces, one shadow \
                 lookup a piece; off, the plane count sets their width. One plane with narrower pieces can be \
                 cheaper than more planes.",
            );
            if toggle.changed() {
                render.piece_angle_degrees = set.then_some(4.5);
            }
            if let Some(degrees) = &mut render.piece_angle_degrees {
                let (lo, hi) = shafts_scene::RenderSettings::PIECE_ANGLE_DEGREES;
                value_row(ui, "Piece angle", DragValue::new(degrees).speed(0.05).range(lo..=hi).suffix("°"));
            }
        }
        ui.horizontal(|ui| {
            let l = ui.label("Quad grid");
            ui.add(DragValue::new(&mut render.quad_grid.0).range(1..=1024).prefix("x ")).labelled_by(l.id);
            ui.label("×");
            ui.add(DragValue::new(&mut render.quad_grid.1).range(1..=1024).prefix("y ")).accessible_name("Quad grid y");
        });
    }
    row(ui, "Shadow map", |ui| {
        egui::ComboBox::from_id_salt("shadow")
            .selected_text(format!("{0} × {0}", render.shadow_map_resolution))
            .show_ui(ui, |ui| {
                for r in [256, 512, 1024, 2048, 4096, 8192] {
                    ui.selectable_value(&mut render.shadow_map_resolution, r, format!("{r} × {r}"));
                }
            })
    });
    if !auto {
        row(ui, "Scattering resolution", |ui| {
            egui::ComboBox::from_id_salt("scatter resolution")
                .selected_text(scatter_resolution_name(render.scatter_resolution))
                .show_ui(ui, |ui| {
                    for r in ScatterResolution::ALL {
                        ui.selectable_value(&mut render.scatter_resolution, r, scatter_resolution_name(r));
                    }
                })
        });
        if render.scatter_resolution != ScatterResolution::Full {
            ui.checkbox(&mut render.refine_edges, "Refine edges at full resolution").on_hover_text(
                "March again at full resolution the pixels where the reduced in-scattering changes fast (the \
                 shafts' edges); for ray-marched lights",
            );
        }
    }
    value_row(ui, "Exposure", DragValue::new(&mut render.exposure_ev).speed(0.02).range(-20.0..=20.0).suffix(" EV"));
    ui.checkbox(&mut render.bloom, "Bloom");
    ui.horizontal(|ui| {
        let l = ui.label("Render size");
        ui.add(DragValue::new(&mut render.image_size.0).range(1..=16384).suffix(" px")).labelled_by(l.id);
        ui.label("×");
        ui.add(DragValue::new(&mut render.image_size.1).range(1..=16384).suffix(" px"))
            .accessible_name("Render height");
    });
    ui.horizontal(|ui| {
        if ui.button("Render to file…").on_hover_text("PNG (tone-mapped) or EXR (linear, scene-referred)").clicked() {
            app.render_to_file();
        }
        ui.checkbox(&mut app.prefs.render_scene_camera, "from scene camera");
    });
}

fn scatter_resolution_name(r: ScatterResolution) -> &'static str {
    match r {
        ScatterResolution::Full => "Full",
        ScatterResolution::Half => "Half (¼ of the pixels)",
        ScatterResolution::Quarter => "Quarter (1/16 of the pixels)",
    }
}

fn preset_name(p: &MapPreset) -> &'static str {
    match p {
        MapPreset::Uniform => "Uniform",
        MapPreset::SmoothRadial => "Smooth radial",
        MapPreset::Window { .. } => "Window gobo",
        MapPreset::HighFrequency { .. } => "Checkerboard (high frequency)",
    }
}

fn map_panel(app: &mut EditorApp, ui: &mut Ui) {
    let Some(index) = app.doc.selected.filter(|&i| i < app.doc.scene.lights.len()) else {
        ui.label(RichText::new("Select a light to edit its map.").weak());
        return;
    };
    // Source.
    let current = app.doc.scene.lights[index].map.clone();
    let label = match &current {
        MapRef::None => "None (uniform)".to_owned(),
        MapRef::Preset { preset, .. } => format!("Preset: {}", preset_name(preset)),
        MapRef::Image { path } => format!("Image: {path}"),
        MapRef::Ies { path, .. } => format!("IES: {path}"),
    };
    let presets = [
        MapPreset::Uniform,
        MapPreset::SmoothRadial,
        MapPreset::Window { panes_x: 3, panes_y: 3, bar_width: 0.06, softness: 0.02 },
        MapPreset::HighFrequency { cells: 16 },
    ];
    let mut new_map = None;
    row(ui, "Map", |ui| {
        egui::ComboBox::from_id_salt("map-source").selected_text(label).width(200.0).show_ui(ui, |ui| {
            if ui.selectable_label(current == MapRef::None, "None (uniform)").clicked() {
                new_map = Some(MapRef::None);
            }
            for p in presets {
                let on = matches!(&current, MapRef::Preset { preset, .. } if std::mem::discriminant(preset) == std::mem::discriminant(&p));
                if ui.selectable_label(on, format!("Preset: {}", preset_name(&p))).clicked() {
                    new_map = Some(MapRef::Preset { preset: p, resolution: 256 });
                }
            }
        })
    });
    if let Some(map) = new_map
        && map != current
    {
        app.doc.scene.lights[index].map = map;
    }
    if let MapRef::Preset { preset, resolution } = &mut app.doc.scene.lights[index].map {
        match preset {
            MapPreset::Window { panes_x, panes_y, bar_width, softness } => {
                ui.horizontal(|ui| {
                    let l = ui.label("Panes");
                    ui.add(DragValue::new(panes_x).range(1..=64).prefix("x ")).labelled_by(l.id);
                    ui.add(DragValue::new(panes_y).range(1..=64).prefix("y ")).accessible_name("Panes y");
                });
                value_row(ui, "Bar width", egui::Slider::new(bar_width, 0.0..=0.49));
                value_row(ui, "Softness", egui::Slider::new(softness, 0.0..=0.2));
            }
            MapPreset::HighFrequency { cells } => {
                value_row(ui, "Cells", DragValue::new(cells).range(1..=512));
            }
            MapPreset::Uniform | MapPreset::SmoothRadial => {}
        }
        value_row(ui, "Resolution", DragValue::new(resolution).range(1..=maps::MAX_MAP_SIZE).suffix(" px"));
    }
    if let MapRef::Ies { keep_candela, resolution, .. } = &mut app.doc.scene.lights[index].map {
        ui.checkbox(keep_candela, "Use the profile's candela");
        value_row(ui, "Resolution", DragValue::new(resolution).range(1..=maps::MAX_MAP_SIZE).suffix(" px"));
    }
    ui.horizontal_wrapped(|ui| {
        if ui.button("Import…").on_hover_text("PNG, JPEG, EXR, HDR or IES").clicked()
            && let Some(path) = app.pick_file(crate::dialogs::FileKind::OpenMap)
        {
            app.import_map(&path);
        }
        let has = app.doc.maps.get(index).is_some_and(|m| m.pixels.is_some());
        if ui.add_enabled(has, egui::Button::new("Save as PNG…")).clicked() {
            app.save_map("png");
        }
        if ui.add_enabled(has, egui::Button::new("Save as EXR…")).clicked() {
            app.save_map("exr");
        }
    });

    // Canvas.
    let state = app.doc.maps.get(index).cloned().unwrap_or_default();
    if let Some(e) = &state.error {
        ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
    }
    for w in &state.warnings {
        ui.label(RichText::new(w).color(ui.visuals().warn_fg_color));
    }
    if let Some(hf) = state.high_frequency {
        let predicted = app.viewport.stats.as_ref().and_then(|s| s.predicted_error);
        let render = &app.doc.scene.render;
        // The planes with integrated slab weights look the map up prefiltered over each fragment's stretch of ray,
        // and the ray march over each step's (a spot's while its steps are fewer than the map's larger side, from
        // its epipolar table); the paper's point-sampled weights and ξ per fragment sample it at points.
        let side = state.pixels.as_ref().map_or(0, |m| m.width().max(m.height()));
        let prefiltered = match render.method {
            Method::Planes => render.slab_weights == SlabWeights::Integrated,
            Method::Raymarch => {
                matches!(app.doc.scene.lights[index].kind, LightKind::Point) || render.raymarch_steps < side
            }
            Method::PlanesFragment => false,
        };
        if state.will_alias() {
            let figure = match predicted {
                Some(e) => format!("predicted I_s error at these settings {:.2}%", 100.0 * e),
                None => "predicted I_s error: after the next full-quality frame".to_owned(),
            };
            let how = if prefiltered {
                "aliasing: none, the map is looked up prefiltered over each fragment's or step's stretch of ray"
            } else {
                "these settings sample the map at points and can alias: the planes with integrated slab weights \
                 prefilter it, and so does the ray march with fewer steps than the map's side"
            };
            ui.label(
                RichText::new(format!("High-frequency content {hf:.2}: {figure}; {how}.")).color(if prefiltered {
                    ui.visuals().text_color()
                } else {
                    ui.visuals().warn_fg_color
                }),
            );
        } else {
            ui.label(RichText::new(format!("High-frequency content {hf:.2}: smooth enough")).weak());
        }
    }
    // Brush.
    let brush = &mut app.prefs.brush;
    value_row(ui, "Brush size", egui::Slider::new(&mut brush.radius, 0.005..=0.5).logarithmic(true));
    value_row(ui, "Hardness", egui::Slider::new(&mut brush.hardness, 0.0..=1.0));
    value_row(ui, "Strength", egui::Slider::new(&mut brush.strength, 0.01..=1.0));
    ui.horizontal(|ui| {
        ui.checkbox(&mut brush.erase, "Erase").on_hover_text("Erase paints darkness (0); paint adds the colour");
        let l = ui.label("Brush colour");
        ui.color_edit_button_rgb(&mut brush.color).labelled_by(l.id);
    });
    let side = ui.available_width().clamp(64.0, 280.0);
    // The canvas has the map's aspect (a point light's lat-long map is 2:1); a new map follows the light's kind.
    let aspect = match (&state.pixels, app.doc.scene.lights[index].kind) {
        (Some(p), _) => p.height() as f32 / p.width().max(1) as f32,
        (None, LightKind::Point) => 0.5,
        (None, LightKind::Spot { .. } | LightKind::Directional { .. }) => 1.0,
    };
    let size = egui::vec2(side, (side * aspect).clamp(16.0, 560.0));
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
    let response =
        response.accessible_name("Map canvas").on_hover_text("Paint with the brush; the viewport updates live");
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(30));
    if let Some(pixels) = &state.pixels {
        // Upload again when the pixels are new, and on every frame of a stroke (which paints them in place).
        let stroke = if app.canvas.painting { app.doc.generation } else { 0 };
        let key = (index, std::sync::Arc::as_ptr(pixels) as usize, stroke);
        if app.canvas.texture_key != Some(key) || app.canvas.texture.is_none() {
            let image = maps::to_color_image(pixels, pixels.max_value().max(1.0));
            match &mut app.canvas.texture {
                Some(t) => t.set(image, egui::TextureOptions::NEAREST),
                None => {
                    app.canvas.texture = Some(ui.ctx().load_texture("map-canvas", image, egui::TextureOptions::NEAREST))
                }
            }
            app.canvas.texture_key = Some(key);
        }
        if let Some(t) = &app.canvas.texture {
            painter.image(
                t.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
    } else {
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "Uniform: paint to start a map",
            egui::FontId::proportional(12.0),
            egui::Color32::from_gray(150),
        );
    }
    // The spot's outer cone is the inscribed circle of the projective square.
    if matches!(app.doc.scene.lights[index].kind, LightKind::Spot { .. }) {
        painter.circle_stroke(
            rect.center(),
            rect.width().min(rect.height()) * 0.5,
            egui::Stroke::new(1.0, egui::Color32::from_white_alpha(60)),
        );
    }
    let brush = app.prefs.brush.clone();
    if let Some(pos) = response.hover_pos() {
        painter.circle_stroke(
            pos,
            brush.radius * rect.width(),
            egui::Stroke::new(1.0, egui::Color32::from_rgb(255, 210, 90)),
        );
    }
    let down = response.is_pointer_button_down_on() && ui.input(|i| i.pointer.primary_down());
    if down && let Some(pos) = response.interact_pointer_pos() {
        let uv = glam::Vec2::new((pos.x - rect.left()) / rect.width(), (pos.y - rect.top()) / rect.height());
        app.doc.begin_map_edit();
        let from = app.canvas.last_uv;
        if let Some(map) = app.doc.map_for_painting(index, NEW_MAP_SIZE) {
            match from {
                Some(from) if from != uv => {
                    brush.stroke(map, from, uv);
                }
                Some(_) => {}
                None => {
                    brush.dab(map, uv);
                }
            }
        }
        app.canvas.last_uv = Some(uv);
        app.canvas.painting = true;
        app.doc.touch();
    } else {
        app.canvas.last_uv = None;
    }

    if state.unsaved {
        ui.label(RichText::new("Painted: saved with the scene, as EXR beside it").weak());
    }
}

fn statistics(app: &mut EditorApp, ui: &mut Ui) {
    match &app.viewport.stats {
        Some(stats) => {
            let gpu = stats.gpu_ms.map_or_else(|| "n/a".to_owned(), |g| format!("{g:.2} ms"));
            ui.label(format!("Frame: {:.2} ms CPU, GPU {gpu}", stats.cpu_ms));
            ui.label(format!("Planes: {} drawn, {} skipped", stats.planes_drawn, stats.planes_skipped));
            let skipped =
                if stats.passes_skipped.is_empty() { "none".to_owned() } else { stats.passes_skipped.join(", ") };
            ui.label(format!("Passes skipped: {skipped}"));
            if let Some(plan) = &stats.quality_plan {
                ui.label(format!("Auto quality: {plan}"));
            }
        }
        None => {
            ui.label(RichText::new("No frame rendered yet").weak());
        }
    }
    ui.label(format!("Frames rendered: {}", app.viewport.frames_rendered));
    let spacing =
        app.viewport.stats.as_ref().and_then(|s| s.plane_spacing).map(|s| (s, true)).or_else(|| {
            crate::plots::plane_spacing(&app.doc.scene.render, &app.doc.scene.lights, &app.viewport.camera)
        });
    if app.doc.scene.render.method == Method::Raymarch {
        ui.label(RichText::new("Ray march: the plane-sum bound does not apply").weak());
    } else if let Some((dt, uniform)) = spacing {
        let approx = if uniform { "" } else { "about " };
        ui.label(format!("Plane spacing Δt: {approx}{dt:.4} m"));
        ui.label(format!(
            "Poisson bound: ±{:.2} % at 5 cm from the light, ±{:.3} % at 20 cm",
            100.0 * crate::plots::plane_error(0.05, dt),
            100.0 * crate::plots::plane_error(0.2, dt)
        ));
        ui.label(format!("Within 1 % beyond {:.3} m of the light", crate::plots::distance_for_error(dt, 0.01)));
    } else {
        ui.label(RichText::new("No light volume in view").weak());
    }
    for p in &app.assets.problems {
        ui.label(RichText::new(p).color(ui.visuals().error_fg_color));
    }
}

/// The status line: frame time, planes, passes, error estimate, or why there is no frame.
pub fn stats_line(app: &mut EditorApp, ui: &mut Ui) {
    if let Some(problem) = app.assets.problems.first() {
        ui.label(RichText::new(format!("Not rendered: {problem}")).color(ui.visuals().error_fg_color));
        return;
    }
    if app.viewport.error.is_some() {
        ui.label(RichText::new("GPU error (see the viewport)").color(ui.visuals().error_fg_color));
        return;
    }
    match &app.viewport.stats {
        Some(s) => {
            let gpu = s.gpu_ms.map_or_else(String::new, |g| format!(" (GPU {g:.2} ms)"));
            ui.label(format!("{:.1} ms{gpu}", s.cpu_ms));
            ui.separator();
            ui.label(format!("planes {} drawn / {} skipped", s.planes_drawn, s.planes_skipped));
            ui.separator();
            let names = if s.passes_skipped.is_empty() { "none".to_owned() } else { s.passes_skipped.join("\n") };
            ui.label(format!("passes skipped: {}", s.passes_skipped.len())).on_hover_text(names);
        }
        None => {
            ui.label(RichText::new("no frame yet").weak());
        }
    }
    if app.doc.scene.render.method != Method::Raymarch
        && let Some((dt, _)) =
            crate::plots::plane_spacing(&app.doc.scene.render, &app.doc.scene.lights, &app.viewport.camera)
    {
        ui.separator();
        ui.label(format!("Δt {dt:.3} m: ±{:.1} % at 5 cm", 100.0 * crate::plots::plane_error(0.05, dt)));
    }
}
