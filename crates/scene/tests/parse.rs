//! Parsing scene files: defaults, every field, and errors that name the file, the line:column and the field.

use glam::Vec3;
use shafts_scene::{
    Aim, LightKind, MapPreset, MapRef, Method, PhaseSettings, PlaneSpacing, Position, Quality, Scene, SceneError,
    SlabWeights, check_source, parse,
};
use std::path::Path;

fn file() -> &'static Path {
    Path::new("scenes/test.ron")
}

/// The error's scene location as (line, column, field).
fn located(e: &SceneError) -> (usize, usize, String) {
    let l = e.scene_location().unwrap_or_else(|| panic!("no location in {e:?}"));
    let p = l.position.unwrap_or_else(|| panic!("no position in {e:?}"));
    (p.line, p.column, l.field.clone().unwrap_or_default())
}

#[test]
fn a_file_with_only_a_version_takes_every_default() {
    let scene = parse("(version: 1)", file()).unwrap();
    assert_eq!(scene, Scene::default());
    assert_eq!(scene.camera.fov_y_degrees, 45.0);
    assert_eq!(scene.render.plane_count, 40);
    assert!(scene.lights.is_empty());
}

#[test]
fn quality_is_an_error_target_unless_a_scene_says_manual() {
    let auto = Quality::Auto { error: Quality::DEFAULT_ERROR };
    assert_eq!(parse("(version: 1)", file()).unwrap().render.quality, auto);
    assert_eq!(parse("(version: 1, render: (raymarch_steps: 16))", file()).unwrap().render.quality, auto);
    let manual = parse("(version: 1, render: (raymarch_steps: 16, quality: Manual))", file()).unwrap();
    assert_eq!(manual.render.quality, Quality::Manual);
    assert_eq!(manual.render.raymarch_steps, 16);
    let tighter = parse("(version: 1, render: (quality: Auto(error: 0.003)))", file()).unwrap();
    assert_eq!(tighter.render.quality, Quality::Auto { error: 0.003 });
}

#[test]
fn every_field_parses() {
    let text = r#"
// comment
(
    version: 1,
    description: "all fields",
    camera: (position: (1.0, 2.0, 3.0), aim: Orientation((0.0, 0.0, 0.0, 1.0)), fov_y_degrees: 60.0, near: 0.1, far: 50.0),
    medium: (extinction: 0.5, scattering: 0.4, phase: HenyeyGreenstein(g: 0.3)),
    lights: [
        (
            name: "spot",
            kind: Spot(inner_angle_degrees: 10.0, outer_angle_degrees: 20.0),
            position: (0.0, 4.0, 0.0),
            aim: LookAt((0.0, 0.0, 0.0)),
            intensity_candela: 250.0,
            color: (1.0, 0.5, 0.25),
            map: Preset(preset: Window(panes_x: 2, panes_y: 3, bar_width: 0.1, softness: 0.0), resolution: 64),
            casts_volumetric_shadows: false,
            volumetric_multiplier: 2.0,
            range: 12.0,
            radius: 0.05,
        ),
        (kind: Point, aim: Direction((1.0, 0.0, 0.0)), map: Ies(path: "a.ies", keep_candela: false)),
        (map: Image(path: "maps/x.png"), range: Some(3.0)),
    ],
    geometry: [(path: "stage.glb", transform: (translation: (1.0, 0.0, 0.0), scale: (2.0, 2.0, 2.0)), import_lights: true)],
    render: (
        method: Raymarch,
        image_size: (640, 480),
        plane_count: 55,
        plane_spacing: Uniform(delta_t: 0.05),
        slab_weights: PointSampled,
        quad_grid: (10, 12),
        piece_angle_degrees: 3.5,
        shadow_map_resolution: 2048,
        exposure_ev: -1.5,
        bloom: true,
        raymarch_steps: 128,
    ),
)"#;
    let s = parse(text, file()).unwrap();
    assert_eq!(s.description, "all fields");
    assert_eq!(s.camera.position, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(s.camera.far, 50.0);
    assert_eq!(s.medium.phase, PhaseSettings::HenyeyGreenstein { g: 0.3 });
    assert_eq!(s.lights.len(), 3);
    let spot = &s.lights[0];
    assert_eq!(spot.kind, LightKind::Spot { inner_angle_degrees: 10.0, outer_angle_degrees: 20.0 });
    assert_eq!(spot.aim, Aim::LookAt(Vec3::ZERO));
    assert_eq!(
        spot.map,
        MapRef::Preset {
            preset: MapPreset::Window { panes_x: 2, panes_y: 3, bar_width: 0.1, softness: 0.0 },
            resolution: 64
        }
    );
    assert!(!spot.casts_volumetric_shadows);
    assert_eq!((spot.volumetric_multiplier, spot.range, spot.radius), (2.0, Some(12.0), 0.05));
    assert_eq!(s.lights[1].kind, LightKind::Point);
    // Fields of a struct variant take their defaults.
    assert_eq!(s.lights[1].map, MapRef::Ies { path: "a.ies".into(), keep_candela: false, resolution: 256 });
    // `implicit_some` is on, and explicit `Some(…)` works too.
    assert_eq!(s.lights[2].range, Some(3.0));
    assert_eq!(s.lights[2].intensity_candela, 100.0);
    assert_eq!(s.geometry[0].transform.scale, Vec3::splat(2.0));
    assert!(s.geometry[0].import_lights);
    let r = &s.render;
    assert_eq!((r.method, r.image_size, r.plane_count), (Method::Raymarch, (640, 480), 55));
    assert_eq!(r.plane_spacing, PlaneSpacing::Uniform { delta_t: 0.05 });
    assert_eq!(r.slab_weights, SlabWeights::PointSampled);
    assert_eq!(r.piece_angle_degrees, Some(3.5));
    assert_eq!(
        (r.quad_grid, r.shadow_map_resolution, r.exposure_ev, r.bloom, r.raymarch_steps),
        ((10, 12), 2048, -1.5, true, 128)
    );
}

#[test]
fn malformed_ron_is_located() {
    let text = "(\n    version: 1,\n    camera: (\n        near: 0.1\n        far: 10.0,\n    ),\n)";
    let e = parse(text, file()).unwrap_err();
    assert!(matches!(e, SceneError::Syntax { .. }), "{e:?}");
    let (line, column, field) = located(&e);
    assert_eq!(line, 5, "{e}");
    assert!(column >= 9, "{e}");
    assert!(field.starts_with("camera"), "{e}");
    assert!(e.to_string().starts_with("scenes/test.ron:5:"), "{e}");

    let e = parse("(version: 1, lights: [(name: \"unterminated)])", file()).unwrap_err();
    assert!(matches!(e, SceneError::Syntax { .. }), "{e:?}");
    assert_eq!(located(&e).0, 1);
}

#[test]
fn unknown_fields_are_errors_naming_the_field() {
    let text = "(\n    version: 1,\n    lights: [\n        (colour: (1.0, 0.0, 0.0)),\n    ],\n)";
    let e = parse(text, file()).unwrap_err();
    let (line, column, field) = located(&e);
    assert_eq!((line, column), (4, 10), "{e}");
    assert_eq!(field, "lights[0].colour");
    let message = e.to_string();
    assert!(message.contains("colour") && message.contains("color"), "{message}");

    // Also inside enum variants.
    let e = parse("(version: 1, medium: (phase: Nishita(k: 1.0, g: 0.5)))", file()).unwrap_err();
    assert_eq!(located(&e).2, "medium.phase.g", "{e}");
    // And at the top level.
    let e = parse("(version: 1, lihgts: [])", file()).unwrap_err();
    assert_eq!(located(&e), (1, 14, "lihgts".to_string()), "{e}");
}

#[test]
fn missing_required_fields_are_named() {
    let e = parse("(version: 1, medium: (phase: Nishita()))", file()).unwrap_err();
    let (line, _, field) = located(&e);
    assert_eq!(line, 1);
    assert_eq!(field, "medium.phase.k", "{e}");
    let e = parse("(camera: (fov_y_degrees: 30.0))", file()).unwrap_err();
    assert!(e.to_string().contains("missing field `version`"), "{e}");
    assert_eq!(located(&e).2, "version");
}

#[test]
fn versions_are_checked_first() {
    // A newer file with fields this build does not know fails on the version, not on the fields.
    let text = "(\n  volumetric_clouds: true,\n  version: 7,\n)";
    match parse(text, file()) {
        Err(SceneError::UnsupportedVersion { location, found: 7, supported: 1 }) => {
            assert_eq!(location.position, Some(Position { line: 3, column: 3 }));
            assert_eq!(location.field.as_deref(), Some("version"));
        }
        other => panic!("{other:?}"),
    }
    let e = parse("(version: 0)", file()).unwrap_err();
    assert!(e.to_string().contains("unsupported scene version 0"), "{e}");
    let e = parse("(version: -1)", file()).unwrap_err();
    assert!(matches!(e, SceneError::Syntax { .. }), "{e:?}");
    let e = parse("(version: \"one\")", file()).unwrap_err();
    assert_eq!(located(&e).2, "version", "{e}");
}

#[test]
fn nan_and_negative_sigma_are_located() {
    let text = "(\n    version: 1,\n    medium: (\n        extinction: NaN,\n        scattering: -0.5,\n    ),\n)";
    let e = parse(text, file()).unwrap_err();
    assert!(matches!(e, SceneError::Invalid { .. }));
    assert_eq!(located(&e), (4, 9, "medium.extinction".to_string()), "{e}");
    assert!(e.to_string().contains("NaN"), "{e}");
    let all = check_source(text, file());
    assert_eq!(all.len(), 2);
    assert_eq!(located(&all[1]), (5, 9, "medium.scattering".to_string()), "{}", all[1]);
}

#[test]
fn bad_cones_are_located() {
    let text = "(version: 1, lights: [\n  (kind: Spot(inner_angle_degrees: 10, outer_angle_degrees: 90)),\n  (kind: Spot(inner_angle_degrees: 35, outer_angle_degrees: 30)),\n  (kind: Spot(inner_angle_degrees: 95, outer_angle_degrees: 120)),\n])";
    let errors = check_source(text, file());
    let found: Vec<(usize, usize, String)> = errors.iter().map(located).collect();
    assert_eq!(
        found,
        vec![
            (2, 40, "lights[0].kind.outer_angle_degrees".to_string()),
            (3, 15, "lights[1].kind.inner_angle_degrees".to_string()),
            (4, 40, "lights[2].kind.outer_angle_degrees".to_string()),
            (4, 15, "lights[2].kind.inner_angle_degrees".to_string()),
        ],
        "{errors:#?}"
    );
    assert!(errors[0].to_string().contains("(0, 90) degrees"));
    assert!(errors[1].to_string().contains("greater than the outer"));
}

#[test]
fn other_ranges_are_checked() {
    let text = r#"(
    version: 1,
    camera: (position: (0.0, 1.0, 0.0), aim: LookAt((0.0, 1.0, 0.0)), fov_y_degrees: 180.0, near: 0.0, far: -1.0),
    medium: (phase: HenyeyGreenstein(g: 1.0)),
    lights: [(
        intensity_candela: -1.0,
        color: (1.0, inf, 0.0),
        volumetric_multiplier: NaN,
        range: 0.0,
        radius: -0.1,
        aim: Direction((0.0, 0.0, 0.0)),
        map: Preset(preset: HighFrequency(cells: 0), resolution: 0),
    ), (map: Image(path: ""))],
    geometry: [(path: "g.gltf", transform: (rotation: (0.0, 0.0, 0.0, 2.0), scale: (1.0, 0.0, 1.0)))],
    render: (image_size: (0, 10), plane_count: 0, plane_spacing: Uniform(delta_t: -0.07), quad_grid: (0, 2000),
             piece_angle_degrees: 40.0,
             shadow_map_resolution: 8, exposure_ev: inf, raymarch_steps: 0,
             quality: Auto(error: 2.0)),
)"#;
    let errors = check_source(text, file());
    let fields: Vec<String> = errors.iter().map(|e| located(e).2).collect();
    for expected in [
        "camera.aim",
        "camera.fov_y_degrees",
        "camera.near",
        "camera.far",
        "medium.phase.g",
        "lights[0].aim",
        "lights[0].intensity_candela",
        "lights[0].color[1]",
        "lights[0].volumetric_multiplier",
        "lights[0].radius",
        "lights[0].range",
        "lights[0].map.resolution",
        "lights[0].map.preset.cells",
        "lights[1].map.path",
        "geometry[0].transform.rotation",
        "geometry[0].transform.scale[1]",
        "render.image_size[0]",
        "render.plane_count",
        "render.plane_spacing.delta_t",
        "render.quad_grid[0]",
        "render.quad_grid[1]",
        "render.piece_angle_degrees",
        "render.shadow_map_resolution",
        "render.exposure_ev",
        "render.raymarch_steps",
        "render.quality.error",
    ] {
        assert!(fields.iter().any(|f| f == expected), "no error for {expected}: {fields:#?}");
    }
    // Every error is positioned on its own line of the source.
    for e in &errors {
        let (line, _, field) = located(e);
        let source_line = text.lines().nth(line - 1).unwrap();
        let leaf = field.rsplit('.').next().unwrap().split('[').next().unwrap();
        assert!(source_line.contains(leaf), "{field} located at line {line}: {source_line}");
    }
}

#[test]
fn an_error_in_a_defaulted_field_points_at_its_parent() {
    // The default camera's aim is fine, but a camera placed on its default target is degenerate: the aim is not
    // written, so the error points at the camera.
    let text = "(\n  version: 1,\n  camera: (position: (0.0, 1.2, 0.0)),\n)";
    let e = parse(text, file()).unwrap_err();
    assert_eq!(located(&e), (3, 3, "camera.aim".to_string()), "{e}");
}

#[test]
fn invalid_utf8_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.ron");
    std::fs::write(&p, b"(version: 1, description: \"\xff\")").unwrap();
    let e = shafts_scene::read(&p).unwrap_err();
    assert!(e.to_string().contains("UTF-8"), "{e}");
    assert_eq!(e.scene_location().unwrap().position, Some(Position { line: 1, column: 28 }));
    let e = shafts_scene::read(&dir.path().join("missing.ron")).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
}

#[test]
fn fog_volumes_turn_by_yaw_pitch_and_roll() {
    let text = r#"(
    version: 1,
    medium: (volumes: [
        (name: "tilted", center: (1.0, 2.0, 3.0), size: (4.0, 1.0, 2.0), pitch_degrees: 90.0),
        (name: "turned", yaw_degrees: 90.0, roll_degrees: 90.0),
    ]),
)"#;
    let s = parse(text, file()).unwrap();
    let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;
    // Pitch about the box's X turns its −Z face up.
    let tilted = s.medium.volumes[0].model_volume();
    assert!(close(tilted.orientation * Vec3::NEG_Z, Vec3::Y), "{}", tilted.orientation * Vec3::NEG_Z);
    assert!(close(tilted.orientation * Vec3::X, Vec3::X));
    assert_eq!(tilted.half_extents, Vec3::new(2.0, 0.5, 1.0));
    // Yaw about world +Y first, then roll about the box's own (turned) Z.
    let turned = s.medium.volumes[1].model_volume();
    assert!(close(turned.orientation * Vec3::Z, Vec3::X), "{}", turned.orientation * Vec3::Z);
    assert!(close(turned.orientation * Vec3::X, Vec3::Y), "{}", turned.orientation * Vec3::X);
    // A file that names none of the three keeps the box upright.
    let upright = parse("(version: 1, medium: (volumes: [(size: (1.0, 1.0, 1.0))]))", file()).unwrap();
    assert_eq!(upright.medium.volumes[0].model_volume().orientation, glam::Quat::IDENTITY);
}
