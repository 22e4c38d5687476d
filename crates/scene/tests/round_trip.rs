//! load(save(scene)) == scene, as properties.

use glam::{Quat, Vec3};
use proptest::prelude::*;
use shafts_scene::{
    Aim, Camera, FogVolumeSettings, GeometryRef, LightKind, LightSettings, MapPreset, MapRef, MediumSettings, Method,
    PhaseSettings, PlaneSpacing, Quality, RenderSettings, ScatterResolution, Scene, SlabWeights, Transform,
    parse_unchecked, read, save, to_ron_string,
};
use std::path::Path;

/// Any f32 but NaN (which is not equal to itself): infinities, subnormals, -0.0, huge and tiny values.
fn float() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>().prop_filter("not NaN", |v| !v.is_nan()),
        Just(0.0f32),
        Just(-0.0f32),
        Just(f32::INFINITY),
        Just(f32::MIN_POSITIVE / 8.0),
        -1e3f32..1e3,
    ]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (float(), float(), float()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn quat() -> impl Strategy<Value = Quat> {
    (float(), float(), float(), float()).prop_map(|(x, y, z, w)| Quat::from_xyzw(x, y, z, w))
}

fn aim() -> impl Strategy<Value = Aim> {
    prop_oneof![vec3().prop_map(Aim::LookAt), vec3().prop_map(Aim::Direction), quat().prop_map(Aim::Orientation)]
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![any::<String>(), "[a-z/._ \"\\\\(){}\\[\\],:#!]{0,20}", Just(String::new())]
}

fn preset() -> impl Strategy<Value = MapPreset> {
    prop_oneof![
        Just(MapPreset::Uniform),
        Just(MapPreset::SmoothRadial),
        (any::<u32>(), any::<u32>(), float(), float()).prop_map(|(panes_x, panes_y, bar_width, softness)| {
            MapPreset::Window { panes_x, panes_y, bar_width, softness }
        }),
        any::<u32>().prop_map(|cells| MapPreset::HighFrequency { cells }),
    ]
}

fn map() -> impl Strategy<Value = MapRef> {
    prop_oneof![
        Just(MapRef::None),
        text().prop_map(|path| MapRef::Image { path }),
        (preset(), any::<u32>()).prop_map(|(preset, resolution)| MapRef::Preset { preset, resolution }),
        (text(), any::<bool>(), any::<u32>()).prop_map(|(path, keep_candela, resolution)| MapRef::Ies {
            path,
            keep_candela,
            resolution
        }),
    ]
}

fn light() -> impl Strategy<Value = LightSettings> {
    let kind = prop_oneof![
        Just(LightKind::Point),
        (float(), float()).prop_map(|(i, o)| LightKind::Spot { inner_angle_degrees: i, outer_angle_degrees: o }),
        float().prop_map(|illuminance_lux| LightKind::Directional { illuminance_lux }),
    ];
    (
        (text(), kind, vec3(), aim(), float(), vec3()),
        (map(), any::<bool>(), float(), proptest::option::of(float()), float()),
    )
        .prop_map(
            |(
                (name, kind, position, aim, intensity_candela, color),
                (map, casts_volumetric_shadows, volumetric_multiplier, range, radius),
            )| LightSettings {
                name,
                kind,
                position,
                aim,
                intensity_candela,
                color,
                map,
                casts_volumetric_shadows,
                volumetric_multiplier,
                range,
                radius,
            },
        )
}

fn render() -> impl Strategy<Value = RenderSettings> {
    let method = prop_oneof![Just(Method::Planes), Just(Method::PlanesFragment), Just(Method::Raymarch)];
    let spacing = prop_oneof![
        float().prop_map(|delta_t| PlaneSpacing::Uniform { delta_t }),
        Just(PlaneSpacing::FitToLight),
        float().prop_map(|strength| PlaneSpacing::ConcentrateNearLight { strength }),
    ];
    let weights = prop_oneof![Just(SlabWeights::PointSampled), Just(SlabWeights::Integrated)];
    let resolution = prop::sample::select(ScatterResolution::ALL.to_vec());
    let quality = prop_oneof![Just(Quality::Manual), float().prop_map(|error| Quality::Auto { error })];
    (
        (method, any::<(u32, u32)>(), any::<u32>(), spacing, weights, quality, any::<bool>()),
        (
            any::<(u32, u32)>(),
            any::<u32>(),
            float(),
            any::<bool>(),
            any::<u32>(),
            resolution,
            prop::option::of(float()),
        ),
    )
        .prop_map(
            |(
                (method, image_size, plane_count, plane_spacing, slab_weights, quality, refine_edges),
                (
                    quad_grid,
                    shadow_map_resolution,
                    exposure_ev,
                    bloom,
                    raymarch_steps,
                    scatter_resolution,
                    piece_angle_degrees,
                ),
            )| RenderSettings {
                method,
                image_size,
                plane_count,
                plane_spacing,
                slab_weights,
                quad_grid,
                piece_angle_degrees,
                shadow_map_resolution,
                exposure_ev,
                bloom,
                raymarch_steps,
                scatter_resolution,
                refine_edges,
                quality,
            },
        )
}

fn scene() -> impl Strategy<Value = Scene> {
    let camera = (vec3(), aim(), float(), float(), float())
        .prop_map(|(position, aim, fov_y_degrees, near, far)| Camera { position, aim, fov_y_degrees, near, far });
    let phase = prop_oneof![
        float().prop_map(|k| PhaseSettings::Nishita { k }),
        Just(PhaseSettings::Isotropic),
        float().prop_map(|g| PhaseSettings::HenyeyGreenstein { g }),
    ];
    let volume = (text(), vec3(), vec3(), [float(), float(), float()], float()).prop_map(
        |(name, center, size, [yaw_degrees, pitch_degrees, roll_degrees], density)| FogVolumeSettings {
            name,
            center,
            size,
            yaw_degrees,
            pitch_degrees,
            roll_degrees,
            density,
        },
    );
    let medium = (float(), float(), phase, prop::collection::vec(volume, 0..3))
        .prop_map(|(extinction, scattering, phase, volumes)| MediumSettings { extinction, scattering, phase, volumes });
    let geometry = (text(), vec3(), quat(), vec3(), any::<bool>()).prop_map(
        |(path, translation, rotation, scale, import_lights)| GeometryRef {
            path,
            transform: Transform { translation, rotation, scale },
            import_lights,
        },
    );
    (text(), camera, medium, prop::collection::vec(light(), 0..4), prop::collection::vec(geometry, 0..3), render())
        .prop_map(|(description, camera, medium, lights, geometry, render)| Scene {
            version: 1,
            description,
            camera,
            medium,
            lights,
            geometry,
            render,
        })
}

/// Scenes whose values are all in range, so that they save and load through the checked path.
fn valid_scene() -> impl Strategy<Value = Scene> {
    let unit = 0.0f32..1.0;
    let light = (vec3_in(-10.0, 10.0), 1.0f32..89.0, unit.clone(), 0.0f32..1e4, any::<bool>(), text()).prop_map(
        |(position, outer, inner_fraction, intensity_candela, shadows, name)| LightSettings {
            name,
            kind: LightKind::Spot { inner_angle_degrees: outer * inner_fraction, outer_angle_degrees: outer },
            position,
            aim: Aim::Direction(Vec3::new(0.1, -1.0, 0.2)),
            intensity_candela,
            casts_volumetric_shadows: shadows,
            map: MapRef::Preset { preset: MapPreset::SmoothRadial, resolution: 64 },
            ..LightSettings::default()
        },
    );
    (0.0f32..5.0, unit, 1.0f32..179.0, prop::collection::vec(light, 0..3), 1u32..4096, 0.001f32..1.0).prop_map(
        |(sigma, albedo, fov, lights, plane_count, delta_t)| Scene {
            description: "valid".into(),
            camera: Camera { fov_y_degrees: fov, ..Camera::default() },
            medium: MediumSettings {
                extinction: sigma,
                scattering: sigma * albedo,
                phase: PhaseSettings::Isotropic,
                volumes: vec![FogVolumeSettings::default()],
            },
            lights,
            render: RenderSettings {
                plane_count,
                plane_spacing: PlaneSpacing::Uniform { delta_t },
                ..RenderSettings::default()
            },
            ..Scene::default()
        },
    )
}

fn vec3_in(lo: f32, hi: f32) -> impl Strategy<Value = Vec3> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn text_round_trip_loses_nothing(scene in scene()) {
        let text = to_ron_string(&scene).unwrap();
        let back = parse_unchecked(&text, Path::new("rt.ron"));
        prop_assert_eq!(back.as_ref().ok(), Some(&scene), "{}\n{:?}", text, back);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn save_then_read_loses_nothing(scene in valid_scene()) {
        prop_assert!(scene.problems().is_empty(), "{:?}", scene.problems());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("scene.ron");
        save(&scene, &path).unwrap();
        prop_assert_eq!(read(&path).unwrap(), scene);
    }
}

#[test]
fn the_bundled_scenes_round_trip() {
    for name in shafts_scene::embedded::scene_names() {
        let (loaded, _) = shafts_scene::embedded::load(name).unwrap();
        let text = to_ron_string(&loaded.scene).unwrap();
        assert_eq!(shafts_scene::parse(&text, Path::new(name)).unwrap(), loaded.scene, "{name}");
    }
}
