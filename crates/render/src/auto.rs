//! Quality chosen by an error target: [`shafts_scene::Quality::Auto`].
//!
//! [`plan`] predicts the relative RMSE of I_s that each candidate setting gives on a scene, a camera and an image
//! size, and picks the cheapest one that it predicts meets the target. A candidate is a scattering resolution for
//! the frame, at half or quarter resolution whether to refine its edges, and, per light, a method and its knob:
//! the ray march with 8 to 256 steps, or the sampling planes (the scene's weights and spacing) with 8 to 128
//! planes, and, for a light whose slab fragments integrate their stretches under a spot's epipolar table (of its
//! map, or of its falloff), one plane whose fragments cut their stretch into pieces of 0.03 to 0.12 rad
//! ([`PIECE_ANGLES`]).
//!
//! # The prediction
//!
//! A pilot, on the CPU, at a few hundred pixels: a 12×12 grid of cells with one pixel each, refined to 4×4 pixels
//! in the cells around a light's projection and to every pixel within 8 of it, where I_s peaks. At each pilot pixel
//! it evaluates
//!
//! - the ground truth, eq. (1) by [`shafts_model::reference::in_scattering`] up to the first surface (a ray cast
//!   against the scene's triangles);
//! - each candidate as the GPU computes it: the plane sum of [`shafts_planes::PlaneMesh::radiance`] (the CPU twin of
//!   the scattering pass) and the ray march's midpoint sum (the twin of `raymarch.wgsl`) over the same clipped
//!   interval; at half and quarter resolution at the reduced texels around the pixel, each ending at the reduced
//!   depth (`downsample.wgsl`), combined by the nearest-depth upsample's rule (bilinear among the texels whose depth
//!   agrees within 10%, else the nearest).
//!
//! The truth takes exact visibility along each ray: shadow rays to the light at 48 points of the clipped interval
//! and at the middle of each lit or shadowed run that the light's shadow map shows along it, each change located
//! by bisection. The candidates take H from the shadow map as the GPU draws and reads it, drawn on the CPU
//! ([`shafts_shadow::CpuShadowMap`], at the options' resolution), so that both the shadow volumes' edges and the
//! map's resolution count.
//!
//! The error is √(Σ w |C − T|²) / √(Σ w |T|²) over the pilot pixels, w the share of the image each stands for: the
//! bench's relative RMSE, estimated. A sparse pilot samples the few pixels of silhouettes and shadow edges poorly:
//! the part of each candidate's error beyond the map's own (a fine march with the map's H against the same march
//! with exact H) is scaled by [`ERROR_MARGIN`], and at reduced resolution by [`REDUCED_MARGIN`] as well; the
//! predicted error it reports includes them. `shafts bench` checks
//! the plans on the sample scenes against `shafts reference` (`docs/benchmarks.md`).
//!
//! Each light gets a share of the squared error in proportion to its own Σ w |T|², and the cheapest setting within
//! its share; of the three resolutions the cheapest whose combined error (the sum over lights, per pixel) meets
//! the target wins. When none does, the most accurate one is returned, with its predicted error.
//!
//! # The cost
//!
//! A model of the scattering passes' GPU time on lavapipe, from `shafts render benchmark --timings`: per pixel of
//! the target a fixed cost for each ray-marched light, per covered pixel a cost per step or per plane (more under
//! a table) and per piece (the mean turn of the covered pixels' rays seen from the light over the piece angle),
//! per quad a set-up cost, plus the planes' generation on the CPU, the down- and upsampling of a reduced
//! resolution, and for a refined frame its mask and, per reduced light, [`REFINE_COST_FACTOR`] times its
//! full-resolution cost times the share of the image the pilot marks.
//!
//! # Refinement
//!
//! A refined frame marches again at full resolution the pixels whose four reduced texels disagree
//! ([`shafts_composite::refine::needs_refinement`]), and only where every light drawn reduced is ray-marched. The
//! pilot applies that rule to the four reduced texels around each of its pixels, with each reduced light's finest
//! march standing for the reduced image; a marked pixel takes its full-resolution error, the others their reduced
//! error with [`REFINED_MARGIN`] in place of [`REDUCED_MARGIN`].

use crate::options::{FrameOptions, LightQuality, Method, ScatterResolution};
use glam::{DVec3, Mat4, Vec2, Vec3};
use shafts_composite::raymarch::{EDGE_BISECTIONS, STRETCH_TAPS};
use shafts_composite::refine::{REFINE_ABSOLUTE_SPREAD, REFINE_RELATIVE_SPREAD};
use shafts_gpu::MeshBounds;
use shafts_model::reference::in_scattering;
use shafts_model::reference::{LitMedium, ReferenceSettings};
use shafts_model::terms::MIN_DISTANCE_SQUARED;
use shafts_model::{EpipolarTable, IlluminationMap, Light, Ray, Unoccluded, Visibility, sample_weight};
use shafts_planes::{Camera, PlaneMesh};
use shafts_scene::{LoadedScene, Quality};
use shafts_shadow::{CasterBounds, CpuShadowMap};

/// The part of a candidate's error beyond the shadow map's own is scaled by this, for the pilot's sparse sampling.
pub const ERROR_MARGIN: f64 = 1.5;

/// At half and quarter resolution it is scaled by this as well: the upsample's error sits at silhouettes
/// and shadow edges, a few pixels that a sparse pilot samples poorly.
pub const REDUCED_MARGIN: f64 = 2.0;

/// In a frame that refines its edges, the pixels it does not refine take this in place of [`REDUCED_MARGIN`]:
/// the refinement marches again the pixels where the upsample errs most, at silhouettes and shadow edges, but a
/// sparse pilot's mask is not the frame's.
pub const REFINED_MARGIN: f64 = std::f64::consts::SQRT_2;

/// Ray-march step counts tried.
pub const MARCH_STEPS: [u32; 10] = [8, 12, 16, 24, 32, 48, 64, 96, 128, 256];

/// Plane counts tried.
pub const PLANE_COUNTS: [u32; 7] = [8, 16, 24, 32, 48, 64, 128];

/// Piece angles tried, radians, for one plane under a spot's epipolar table
/// ([`shafts_planes::PlaneSettings::piece_angle`]): there the pieces, not the planes, follow H.
pub const PIECE_ANGLES: [f32; 6] = [0.12, 0.09, 0.07, 0.055, 0.04, 0.03];

/// Pilot cells across and down.
const GRID: u32 = 12;
/// Pilot pixels across and down a refined cell.
const REFINE: u32 = 4;
/// Half-width, in pixels, of the block of pilot pixels around a light's projection.
const PATCH: u32 = 8;
/// Shadow rays along each pilot ray's clipped interval, and bisections per change of visibility found.
const SHADOW_SAMPLES: u32 = 48;
const BISECTIONS: u32 = 10;
/// Steps of the march that measures the shadow map's own error.
const FLOOR_STEPS: u32 = 256;
/// Shadow-map taps along each pilot ray that point the shadow rays at thin runs of light or shadow.
const MAP_HINT_SAMPLES: u32 = 512;
/// The nearest-depth upsample's relative depth tolerance (`nearest_depth.wgsl`).
const DEPTH_TOLERANCE: f32 = 0.1;

/// Cost model, nanoseconds on lavapipe (2 cores): per target pixel and ray-marched light.
const MARCH_PIXEL_NS: f64 = 60.0;
/// Per covered pixel and ray-marched light.
const MARCH_COVERED_NS: f64 = 120.0;
/// Per covered pixel and step.
const MARCH_STEP_NS: f64 = 15.0;
/// Per covered pixel and plane.
const PLANE_FRAGMENT_NS: f64 = 75.0;
/// Per covered pixel and plane under a spot's epipolar table, beyond [`PLANE_FRAGMENT_NS`]: the fragment
/// finds its line of the table and clips its stretch to the cone and the surface.
const PLANE_TABLE_FRAGMENT_NS: f64 = 200.0;
/// Per covered pixel and piece of a stretch under a spot's epipolar table, beyond the first of each plane.
const PLANE_PIECE_NS: f64 = 22.0;
/// Per quad drawn.
const PLANE_QUAD_NS: f64 = 1700.0;
/// Per plane generated, on the CPU.
const PLANE_GENERATION_NS: f64 = 90_000.0;
/// Per full-resolution pixel, for the down- and upsampling of a reduced resolution.
const REDUCED_PIXEL_NS: f64 = 10.0;
/// Per full-resolution pixel, for the refine mask.
const REFINE_MASK_PIXEL_NS: f64 = 10.0;
/// A refined light's extra cost over its reduced one, as a multiple of its full-resolution cost times the share
/// of the image refined: the early depth test skips work only in whole blocks of pixels, so the refinement
/// costs more than the pixels it refines.
pub const REFINE_COST_FACTOR: f64 = 1.5;
/// The candidate whose values stand for a light in the refine mask: the finest march.
const MASK_CANDIDATE: usize = MARCH_STEPS.len() - 1;

/// What [`plan`] chose and what it predicts.
#[derive(Clone, Debug, PartialEq)]
pub struct QualityPlan {
    /// The options to render with: the caller's, with the scattering resolution and the per-light qualities set.
    pub options: FrameOptions,
    /// The target relative RMSE of I_s.
    pub target: f64,
    /// The predicted relative RMSE of I_s, all lights together, the margins included.
    pub predicted_error: f64,
    /// The predicted GPU time of the scattering, milliseconds on lavapipe.
    pub predicted_cost_ms: f64,
    /// Per light, in the scene's order.
    pub lights: Vec<LightPlan>,
    /// Pixels the pilot evaluated.
    pub pilot_pixels: usize,
    /// Whether the predicted error meets the target (with the margin).
    pub met: bool,
}

/// One light's part of a [`QualityPlan`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightPlan {
    /// How it is drawn.
    pub quality: LightQuality,
    /// Its predicted relative RMSE, against its own I_s; 0 where it adds nothing to the image.
    pub predicted_error: f64,
}

impl QualityPlan {
    /// A one-line summary: the predicted error, the resolution and each light's method, e.g.
    /// `predicted 0.62% (target 1.00%), quarter resolution refined: raymarch 32 steps, planes 64 at full`.
    pub fn summary(&self) -> String {
        let lights: Vec<String> = self.lights.iter().map(|l| quality_name(&l.quality)).collect();
        let refined = self.options.refine_edges && self.options.scatter_resolution != ScatterResolution::Full;
        format!(
            "predicted {:.2}% (target {:.2}%{}), {} resolution{}: {}",
            self.predicted_error * 100.0,
            self.target * 100.0,
            if self.met { "" } else { ", not met" },
            self.options.scatter_resolution.name(),
            if refined { " refined" } else { "" },
            if lights.is_empty() { "no lights".to_string() } else { lights.join(", ") }
        )
    }
}

/// `raymarch 32 steps` or `planes 64`, with ` at full` for a light drawn at full resolution in a reduced frame.
pub fn quality_name(quality: &LightQuality) -> String {
    let at_full = if quality.full_resolution { " at full" } else { "" };
    match quality.method {
        Method::Raymarch => format!("raymarch {} steps{at_full}", quality.raymarch_steps),
        m => match quality.piece_angle {
            Some(a) => format!("{} {} pieces {:.1}°{at_full}", m.name(), quality.plane_count, a.to_degrees()),
            None => format!("{} {}{at_full}", m.name(), quality.plane_count),
        },
    }
}

/// Chooses the cheapest setting predicted to reach a relative RMSE of I_s of `target` on `scene` seen by `camera`
/// at `width`×`height` (see the module docs). `base` gives everything else (exposure, shadows, plane spacing).
pub fn plan(
    scene: &LoadedScene,
    camera: &Camera,
    width: u32,
    height: u32,
    base: &FrameOptions,
    target: f64,
) -> QualityPlan {
    let (width, height) = (width.max(1), height.max(1));
    let target = if target.is_finite() && target > 0.0 { target } else { 0.01 };
    let hits = SceneHits::new(scene);
    let pilot = Pilot::new(scene, camera, width, height, &hits);
    let candidates = candidates();
    let lights = evaluate_lights(scene, camera, base, &pilot, &hits, |_| candidates.clone(), MASK_CANDIDATE);
    let signal: f64 = pilot.weighted_norm2(|p| lights.iter().fold(DVec3::ZERO, |s, l| s + l.truth[p]));
    let per_light_signal: Vec<f64> = lights.iter().map(|l| pilot.weighted_norm2(|p| l.truth[p])).collect();
    let signal_sum: f64 = per_light_signal.iter().sum();
    let mut best: Option<Choice> = None;
    let variants = [
        (ScatterResolution::Full, false),
        (ScatterResolution::Half, false),
        (ScatterResolution::Half, true),
        (ScatterResolution::Quarter, false),
        (ScatterResolution::Quarter, true),
    ];
    for (resolution, refined) in variants {
        let reduced = resolution.divisor() > 1;
        let r = resolution_index(resolution);
        let in_view: Vec<bool> = (0..lights.len())
            .map(|l| {
                // A refined frame's reduced lights are all ray-marched (below), so it refines.
                scene
                    .lights
                    .get(l)
                    .is_some_and(|s| base.kept_at_full(&s.light, camera, [width, height], resolution, refined))
            })
            .collect();
        // The refine mask, from the lights that may be drawn reduced, each by its most accurate march.
        let mask = refined.then(|| {
            pilot.refine_mask(r, |t| {
                let sum = lights
                    .iter()
                    .zip(&in_view)
                    .filter(|(_, v)| !**v)
                    .fold(DVec3::ZERO, |s, (l, _)| s + l.mask_values[t]);
                sum * f64::from(base.exposure)
            })
        });
        let mask = mask.as_deref();
        let refined_share: f64 =
            mask.map_or(0.0, |m| pilot.pixels.iter().zip(m).filter(|(_, m)| **m).map(|(p, _)| p.weight).sum());
        // Each light at the frame's resolution or, when that is reduced, at full resolution (a light in view only
        // there): (resolution, margin).
        let (candidates, pilot) = (&candidates, &pilot);
        let mut chosen: Vec<Pick> = Vec::with_capacity(lights.len());
        for (l, light) in lights.iter().enumerate() {
            let levels: &[(ScatterResolution, f64)] = if reduced && !in_view[l] {
                &[(resolution, ERROR_MARGIN * REDUCED_MARGIN), (ScatterResolution::Full, ERROR_MARGIN)]
            } else {
                &[(ScatterResolution::Full, ERROR_MARGIN)]
            };
            let budget =
                target * target * signal * if signal_sum > 0.0 { per_light_signal[l] / signal_sum } else { 0.0 };
            let options: Vec<Pick> = levels
                .iter()
                .flat_map(|&(level, margin)| {
                    let i = resolution_index(level);
                    (0..candidates.len())
                        // A refined frame's reduced lights are all ray-marched.
                        .filter(move |&c| !(refined && i > 0 && candidates[c].method != Method::Raymarch))
                        .filter(move |&c| light.offers(&candidates[c]))
                        .map(move |c| {
                            let mut cost = light.cost_ms(&candidates[c], c, level, width, height);
                            if refined && i > 0 {
                                cost += REFINE_COST_FACTOR
                                    * refined_share
                                    * light.cost_ms(&candidates[c], c, ScatterResolution::Full, width, height);
                            }
                            Pick {
                                candidate: c,
                                resolution: level,
                                margin,
                                cost,
                                error: pilot.weighted_norm2(|p| light.refined_error(i, c, p, margin, mask)),
                            }
                        })
                })
                .collect();
            let cheapest = options
                .iter()
                .filter(|o| o.error <= budget)
                .min_by(|a, b| a.cost.total_cmp(&b.cost))
                .or_else(|| options.iter().min_by(|a, b| a.error.total_cmp(&b.error)));
            if let Some(pick) = cheapest {
                chosen.push(*pick);
            }
        }
        let any_reduced = chosen.iter().any(|p| p.resolution != ScatterResolution::Full);
        // With every light at full resolution the frame is a full-resolution one, found as such.
        if reduced && !any_reduced {
            continue;
        }
        let pixels = f64::from(width * height) * 1e-6;
        let cost = chosen.iter().map(|p| p.cost).sum::<f64>()
            + if any_reduced { REDUCED_PIXEL_NS * pixels } else { 0.0 }
            + if any_reduced && refined { REFINE_MASK_PIXEL_NS * pixels } else { 0.0 };
        let combined = pilot.weighted_norm2(|p| {
            lights.iter().zip(&chosen).fold(DVec3::ZERO, |s, (light, pick)| {
                s + light.refined_error(resolution_index(pick.resolution), pick.candidate, p, pick.margin, mask)
            })
        });
        let error = if signal > 0.0 { (combined / signal).sqrt() } else { 0.0 };
        let lights_error: Vec<(usize, bool, f64)> = chosen
            .iter()
            .zip(&per_light_signal)
            .map(|(pick, own)| {
                let e = if *own > 0.0 { (pick.error / own).sqrt() } else { 0.0 };
                (pick.candidate, reduced && pick.resolution == ScatterResolution::Full, e)
            })
            .collect();
        let met = error <= target;
        let better = match &best {
            None => true,
            Some(b) => match (met, b.met) {
                (true, false) => true,
                (false, true) => false,
                (true, true) => cost < b.cost,
                (false, false) => error < b.error,
            },
        };
        if better {
            best = Some(Choice { met, error, cost, resolution, refined, lights: lights_error });
        }
    }
    let Choice { met, error: predicted_error, cost: predicted_cost_ms, resolution, refined, lights: chosen } = best
        .unwrap_or(Choice {
            met: true,
            error: 0.0,
            cost: 0.0,
            resolution: ScatterResolution::Full,
            refined: false,
            lights: Vec::new(),
        });
    let lights: Vec<LightPlan> = chosen
        .iter()
        .map(|&(c, full_resolution, e)| LightPlan {
            quality: LightQuality { full_resolution, ..candidates[c] },
            predicted_error: e,
        })
        .collect();
    let mut options = base.clone();
    options.scatter_resolution = resolution;
    options.refine_edges = refined;
    options.lights = lights.iter().map(|l| l.quality).collect();
    if let Some(first) = lights.first() {
        options.method = first.quality.method;
    }
    QualityPlan { options, target, predicted_error, predicted_cost_ms, lights, pilot_pixels: pilot.pixels.len(), met }
}

/// The options `scene` asks for at this camera and size: its settings as they are, or, with
/// [`Quality::Auto`], those of a [`plan`] for its error target, which is returned too.
pub fn scene_options(
    scene: &LoadedScene,
    camera: &Camera,
    width: u32,
    height: u32,
) -> (FrameOptions, Option<QualityPlan>) {
    let options = FrameOptions::from_settings(&scene.render);
    match scene.render.quality {
        Quality::Manual => (options, None),
        Quality::Auto { error } => {
            let plan = plan(scene, camera, width, height, &options, f64::from(error));
            (plan.options.clone(), Some(plan))
        }
    }
}

/// One resolution's best setting: whether it meets the target, its predicted error (margins included) and cost,
/// and per light the candidate's index, whether it is drawn at full resolution in a reduced frame and its own
/// predicted error.
struct Choice {
    met: bool,
    error: f64,
    cost: f64,
    resolution: ScatterResolution,
    /// Whether the frame refines its unsure pixels at full resolution.
    refined: bool,
    lights: Vec<(usize, bool, f64)>,
}

/// One light's candidate at one resolution: its cost and its predicted Σ w |C − T|², the margin included.
#[derive(Clone, Copy)]
struct Pick {
    candidate: usize,
    resolution: ScatterResolution,
    margin: f64,
    cost: f64,
    error: f64,
}

/// The relative RMSE of I_s that `options` are predicted to give on `scene` seen by `camera` at `width`×`height`:
/// the pilot of [`plan`] for that one setting, each light by [`FrameOptions::light_quality`] at the options'
/// scattering resolution, the margins included.
pub fn predict(scene: &LoadedScene, camera: &Camera, width: u32, height: u32, options: &FrameOptions) -> f64 {
    let (width, height) = (width.max(1), height.max(1));
    let hits = SceneHits::new(scene);
    let pilot = Pilot::new(scene, camera, width, height, &hits);
    // The finest march beside each light's own setting, for the refine mask, as the plan makes it.
    let finest = candidates()[MASK_CANDIDATE];
    let lights = evaluate_lights(scene, camera, options, &pilot, &hits, |i| vec![options.light_quality(i), finest], 1);
    let reduced = options.scatter_resolution.divisor() > 1;
    let scene_lights: Vec<&Light> = scene.lights.iter().map(|l| &l.light).collect();
    let at_full = options.lights_at_full_resolution(&scene_lights, camera, [width, height]);
    let level = |i: usize| {
        if reduced && !at_full.get(i).copied().unwrap_or(true) {
            (resolution_index(options.scatter_resolution), ERROR_MARGIN * REDUCED_MARGIN)
        } else {
            (0, ERROR_MARGIN)
        }
    };
    // The renderer refines only where every light drawn reduced is ray-marched.
    let refines = reduced
        && options.refine_edges
        && (0..lights.len())
            .all(|i| at_full.get(i).is_none_or(|f| *f) || options.light_quality(i).method == Method::Raymarch);
    let mask = refines.then(|| {
        pilot.refine_mask(resolution_index(options.scatter_resolution), |t| {
            let sum =
                lights.iter().zip(&at_full).filter(|(_, f)| !**f).fold(DVec3::ZERO, |s, (l, _)| s + l.mask_values[t]);
            sum * f64::from(options.exposure)
        })
    });
    let signal: f64 = pilot.weighted_norm2(|p| lights.iter().fold(DVec3::ZERO, |s, l| s + l.truth[p]));
    let error = pilot.weighted_norm2(|p| {
        lights.iter().enumerate().fold(DVec3::ZERO, |s, (i, l)| {
            let (r, margin) = level(i);
            s + l.refined_error(r, 0, p, margin, mask.as_deref())
        })
    });
    if signal > 0.0 { (error / signal).sqrt() } else { 0.0 }
}

/// Each light's pilot over the candidates `candidates(light index)`.
fn evaluate_lights(
    scene: &LoadedScene,
    camera: &Camera,
    base: &FrameOptions,
    pilot: &Pilot,
    hits: &SceneHits,
    candidates: impl Fn(usize) -> Vec<LightQuality>,
    mask_candidate: usize,
) -> Vec<LightPilot> {
    let scatters = scene.medium.scatters();
    let focus = if scene.lights.iter().any(|l| l.light.is_directional()) {
        crate::directional_focus(&scene.medium, &hits.casters, camera.view_projection())
    } else {
        Vec::new()
    };
    scene
        .lights
        .iter()
        .enumerate()
        .map(|(i, loaded)| {
            let lit =
                LitMedium { light: &loaded.light, map: loaded.map.as_ref(), medium: scene.medium, phase: scene.phase };
            let emits = scatters && loaded.light.emission().max_element() > 0.0 && loaded.volumetric_multiplier > 0.0;
            let candidates = candidates(i);
            if emits {
                let shadows = loaded.casts_volumetric_shadows && !hits.instances.is_empty();
                let map = shadows.then(|| hits.shadow_map(&loaded.light, &focus, base.shadow_resolution)).flatten();
                LightPilot::evaluate(
                    pilot,
                    hits,
                    &lit,
                    loaded.volumetric_multiplier,
                    shadows.then_some(map.as_ref()),
                    camera,
                    base,
                    &candidates,
                    mask_candidate,
                )
            } else {
                LightPilot::dark(pilot, candidates.len())
            }
        })
        .collect()
}

fn candidates() -> Vec<LightQuality> {
    let marches = MARCH_STEPS.iter().map(|&s| LightQuality {
        method: Method::Raymarch,
        plane_count: 0,
        raymarch_steps: s,
        piece_angle: None,
        full_resolution: false,
    });
    let planes = PLANE_COUNTS.iter().map(|&n| LightQuality {
        method: Method::Planes,
        plane_count: n,
        raymarch_steps: 0,
        piece_angle: None,
        full_resolution: false,
    });
    let pieces = PIECE_ANGLES.iter().map(|&a| LightQuality {
        method: Method::Planes,
        plane_count: 1,
        raymarch_steps: 0,
        piece_angle: Some(a),
        full_resolution: false,
    });
    marches.chain(planes).chain(pieces).collect()
}

fn resolution_index(resolution: ScatterResolution) -> usize {
    match resolution {
        ScatterResolution::Full => 0,
        ScatterResolution::Half => 1,
        ScatterResolution::Quarter => 2,
    }
}

/// The scene's triangles in world space, grouped by instance with their bounds, for the pilot's ray casts and its
/// shadow maps.
struct SceneHits {
    instances: Vec<(Vec3, Vec3, Vec<[Vec3; 3]>)>,
    /// Each instance's bounds as the shadow pass fits a map to them.
    casters: Vec<CasterBounds>,
}

impl SceneHits {
    fn new(scene: &LoadedScene) -> Self {
        let instances: Vec<_> = scene
            .instances
            .iter()
            .filter_map(|instance| {
                let mesh = scene.meshes.get(instance.mesh)?;
                let m: Mat4 = instance.world_from_local;
                let world: Vec<Vec3> = mesh.positions.iter().map(|p| m.transform_point3(*p)).collect();
                let triangles: Vec<[Vec3; 3]> = mesh
                    .indices
                    .chunks_exact(3)
                    .filter_map(|t| {
                        Some([*world.get(t[0] as usize)?, *world.get(t[1] as usize)?, *world.get(t[2] as usize)?])
                    })
                    .collect();
                let lo = world.iter().copied().fold(Vec3::splat(f32::INFINITY), Vec3::min);
                let hi = world.iter().copied().fold(Vec3::splat(f32::NEG_INFINITY), Vec3::max);
                let bounds = CasterBounds::new(&MeshBounds::from_positions(mesh.positions.iter().copied()), &m);
                (!triangles.is_empty() && lo.is_finite() && hi.is_finite()).then_some(((lo, hi, triangles), bounds))
            })
            .collect();
        let (instances, casters) = instances.into_iter().unzip();
        Self { instances, casters }
    }

    /// `light`'s shadow map as the shadow pass draws it at `resolution` (`focus`: where a directional light's is
    /// read), on the CPU; `None` where no caster meets the light, so that there is no map.
    fn shadow_map(&self, light: &Light, focus: &[Vec3], resolution: u32) -> Option<CpuShadowMap> {
        let projection = shafts_shadow::map_projection(light, &self.casters, focus, resolution)?;
        let triangles: Vec<[Vec3; 3]> = self
            .instances
            .iter()
            .zip(&self.casters)
            .filter(|(_, bounds)| shafts_shadow::bounds_meet_light(bounds, light))
            .flat_map(|((_, _, triangles), _)| triangles.iter().copied())
            .collect();
        Some(CpuShadowMap::new(light, projection, &triangles, resolution))
    }

    /// Whether a triangle lies on the segment from `origin` along the unit `dir` up to `limit`.
    fn occluded(&self, origin: Vec3, dir: Vec3, limit: f32) -> bool {
        self.nearest(origin, dir, limit, true) < limit
    }

    /// The distance along the unit `dir` from `origin` to the nearest triangle (either side), up to `limit`.
    fn cast(&self, origin: Vec3, dir: Vec3, limit: f32) -> f32 {
        self.nearest(origin, dir, limit, false)
    }

    fn nearest(&self, origin: Vec3, dir: Vec3, limit: f32, any: bool) -> f32 {
        let mut nearest = limit;
        let inv = dir.recip();
        for (lo, hi, triangles) in &self.instances {
            let (a, b) = ((*lo - origin) * inv, (*hi - origin) * inv);
            let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
            if !(far >= near.max(0.0) && near < nearest) {
                continue;
            }
            for [p0, p1, p2] in triangles {
                let (e1, e2) = (*p1 - *p0, *p2 - *p0);
                let pv = dir.cross(e2);
                let det = e1.dot(pv);
                if det.abs() < 1e-12 {
                    continue;
                }
                let tv = origin - *p0;
                let u = tv.dot(pv) / det;
                if !(0.0..=1.0).contains(&u) {
                    continue;
                }
                let qv = tv.cross(e1);
                let v = dir.dot(qv) / det;
                if v < 0.0 || u + v > 1.0 {
                    continue;
                }
                let t = e2.dot(qv) / det;
                if t > 1e-4 && t < nearest {
                    nearest = t;
                    if any {
                        return nearest;
                    }
                }
            }
        }
        nearest
    }
}

/// Where the pilot evaluates: a view ray through a pixel centre or a reduced texel centre.
#[derive(Clone, Copy, Debug)]
struct Position {
    ndc: Vec2,
    /// Unit direction.
    dir: Vec3,
    /// Distance to the first surface (or the far plane) along `dir`.
    length: f32,
    /// View depth of that surface.
    depth: f32,
}

/// A pilot pixel: its share of the image and, per resolution, the positions it reads with their weights.
struct PilotPixel {
    weight: f64,
    taps: [Vec<(usize, f64)>; 3],
    /// At half and quarter resolution, the four reduced texels around the pixel, as the refine mask reads them.
    quads: [[usize; 4]; 2],
}

struct Pilot {
    camera: Camera,
    positions: Vec<Position>,
    pixels: Vec<PilotPixel>,
}

impl Pilot {
    fn new(scene: &LoadedScene, camera: &Camera, width: u32, height: u32, hits: &SceneHits) -> Self {
        let size = glam::UVec2::new(width, height);
        let forward = camera.forward();
        let mut positions: Vec<Position> = Vec::new();
        let mut index: std::collections::HashMap<(u32, u32, u32), usize> = std::collections::HashMap::new();
        let mut position_at = |divisor: u32, x: u32, y: u32, positions: &mut Vec<Position>| -> usize {
            *index.entry((divisor, x, y)).or_insert_with(|| {
                let reduced = glam::UVec2::new(width.div_ceil(divisor), height.div_ceil(divisor));
                let ndc = Camera::pixel_ndc(Vec2::new(x as f32, y as f32), reduced);
                let ray = camera.ndc_direction(ndc);
                let dir = ray.normalize_or(forward);
                // The view depth the pass sees: the surface at a full-resolution pixel; at a reduced texel the
                // nearest or (on a checkerboard) the farthest of its footprint's corner pixels, as
                // `downsample.wgsl` reduces the depth.
                let depth_at = |pixel: Vec2| {
                    let ray = camera.ndc_direction(Camera::pixel_ndc(pixel, size));
                    let dir = ray.normalize_or(forward);
                    hits.cast(camera.position, dir, camera.far * ray.length()) * dir.dot(forward)
                };
                let depth = if divisor == 1 {
                    depth_at(Vec2::new(x as f32, y as f32))
                } else {
                    let start = |t: u32, full: u32, reduced: u32| ((t * full) / reduced).min(full);
                    let (x0, x1) = (
                        start(x, width, reduced.x),
                        start(x + 1, width, reduced.x).max(start(x, width, reduced.x) + 1),
                    );
                    let (y0, y1) = (
                        start(y, height, reduced.y),
                        start(y + 1, height, reduced.y).max(start(y, height, reduced.y) + 1),
                    );
                    let corners = [(x0, y0), (x1 - 1, y0), (x0, y1 - 1), (x1 - 1, y1 - 1)]
                        .map(|(cx, cy)| depth_at(Vec2::new(cx.min(width - 1) as f32, cy.min(height - 1) as f32)));
                    if (x + y) & 1 != 0 {
                        corners.into_iter().fold(0.0, f32::max)
                    } else {
                        corners.into_iter().fold(f32::INFINITY, f32::min)
                    }
                };
                let length = depth / dir.dot(forward).max(1e-6);
                positions.push(Position { ndc, dir, length, depth });
                positions.len() - 1
            })
        };
        let samples = pilot_samples(scene, camera, width, height);
        let mut pixels = Vec::with_capacity(samples.len());
        for (px, py, weight) in samples {
            let own = position_at(1, px, py, &mut positions);
            let z = positions[own].depth;
            let mut taps: [Vec<(usize, f64)>; 3] = [vec![(own, 1.0)], Vec::new(), Vec::new()];
            let mut quads = [[own; 4]; 2];
            for (r, divisor) in [(1usize, 2u32), (2, 4)] {
                let reduced = glam::UVec2::new(width.div_ceil(divisor), height.div_ceil(divisor));
                let scale = reduced.as_vec2() / size.as_vec2();
                let q = (Vec2::new(px as f32, py as f32) + 0.5) * scale - 0.5;
                let q0 = q.floor();
                let f = q - q0;
                let bilinear = [(1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y), (1.0 - f.x) * f.y, f.x * f.y];
                let mut matched = Vec::new();
                let mut nearest = (f32::INFINITY, 0usize);
                for (k, w) in bilinear.iter().enumerate() {
                    let tx = (q0.x as i64 + (k & 1) as i64).clamp(0, i64::from(reduced.x) - 1) as u32;
                    let ty = (q0.y as i64 + (k >> 1) as i64).clamp(0, i64::from(reduced.y) - 1) as u32;
                    let t = position_at(divisor, tx, ty, &mut positions);
                    quads[r - 1][k] = t;
                    let gap = (positions[t].depth - z).abs();
                    if gap <= DEPTH_TOLERANCE * z {
                        matched.push((t, f64::from(*w)));
                    }
                    if gap < nearest.0 {
                        nearest = (gap, t);
                    }
                }
                let total: f64 = matched.iter().map(|(_, w)| w).sum();
                taps[r] = if total > 0.0 {
                    matched.into_iter().map(|(t, w)| (t, w / total)).collect()
                } else {
                    vec![(nearest.1, 1.0)]
                };
            }
            pixels.push(PilotPixel { weight, taps, quads });
        }
        Self { camera: *camera, positions, pixels }
    }

    /// Σ w |v(p)|² over the pilot pixels.
    fn weighted_norm2(&self, v: impl Fn(usize) -> DVec3) -> f64 {
        self.pixels.iter().enumerate().map(|(p, pixel)| pixel.weight * v(p).length_squared()).sum()
    }

    /// Which pilot pixels a frame at reduced resolution `r` (1 half, 2 quarter) refines: the rule of
    /// [`shafts_composite::refine::needs_refinement`] on `exposed(position)`, the exposed reduced in-scattering.
    fn refine_mask(&self, r: usize, exposed: impl Fn(usize) -> DVec3) -> Vec<bool> {
        self.pixels
            .iter()
            .map(|pixel| {
                let (mut high, mut low) = (0.0f32, f32::MAX);
                for &t in &pixel.quads[r - 1] {
                    let v = exposed(t).max_element() as f32;
                    high = high.max(v);
                    low = low.min(v);
                }
                let spread = high - low;
                spread > REFINE_RELATIVE_SPREAD * high && spread > REFINE_ABSOLUTE_SPREAD
            })
            .collect()
    }
}

/// The pilot's pixels and the share of the image each stands for: one per cell of a [`GRID`]² grid, [`REFINE`]²
/// per cell in the cells around a light's projection, and every pixel within [`PATCH`] pixels of it (where I_s
/// peaks). The strata do not overlap: a cell's samples stand for its pixels outside the patches.
fn pilot_samples(scene: &LoadedScene, camera: &Camera, width: u32, height: u32) -> Vec<(u32, u32, f64)> {
    let (w, h) = (i64::from(width), i64::from(height));
    let total = (w * h) as f64;
    let margin = i64::from(PATCH);
    let light_pixels: Vec<(i64, i64)> = scene
        .lights
        .iter()
        .filter_map(|l| l.light.position().and_then(|p| camera.project(p)))
        .map(|ndc| {
            (((ndc.x + 1.0) * 0.5 * width as f32).floor() as i64, ((1.0 - ndc.y) * 0.5 * height as f32).floor() as i64)
        })
        .filter(|&(x, y)| x >= -margin && x < w + margin && y >= -margin && y < h + margin)
        .collect();
    let in_patch =
        |x: i64, y: i64| light_pixels.iter().any(|&(lx, ly)| (x - lx).abs() <= margin && (y - ly).abs() <= margin);
    let mut out = Vec::new();
    for (k, &(lx, ly)) in light_pixels.iter().enumerate() {
        for y in (ly - margin).max(0)..(ly + margin + 1).min(h) {
            for x in (lx - margin).max(0)..(lx + margin + 1).min(w) {
                let earlier =
                    light_pixels[..k].iter().any(|&(ex, ey)| (x - ex).abs() <= margin && (y - ey).abs() <= margin);
                if !earlier {
                    out.push((x as u32, y as u32, 1.0 / total));
                }
            }
        }
    }
    let edge = |i: i64, n: i64, size: i64| i * size / n;
    let g = i64::from(GRID);
    for cy in 0..g {
        for cx in 0..g {
            let (x0, x1, y0, y1) = (edge(cx, g, w), edge(cx + 1, g, w), edge(cy, g, h), edge(cy + 1, g, h));
            let refined = light_pixels.iter().any(|&(lx, ly)| {
                lx >= x0 - (x1 - x0) && lx < x1 + (x1 - x0) && ly >= y0 - (y1 - y0) && ly < y1 + (y1 - y0)
            });
            let n = if refined { i64::from(REFINE) } else { 1 };
            for sy in 0..n {
                for sx in 0..n {
                    let (a0, a1) = (x0 + edge(sx, n, x1 - x0), x0 + edge(sx + 1, n, x1 - x0));
                    let (b0, b1) = (y0 + edge(sy, n, y1 - y0), y0 + edge(sy + 1, n, y1 - y0));
                    let (mx, my) = ((a0 + a1) / 2, (b0 + b1) / 2);
                    let touches = light_pixels.iter().any(|&(lx, ly)| {
                        lx + margin >= a0 && lx - margin < a1 && ly + margin >= b0 && ly - margin < b1
                    });
                    if !touches {
                        if a1 > a0 && b1 > b0 {
                            out.push((mx as u32, my as u32, ((a1 - a0) * (b1 - b0)) as f64 / total));
                        }
                        continue;
                    }
                    let mut outside = 0i64;
                    let mut pick = None;
                    for y in b0..b1 {
                        for x in a0..a1 {
                            if !in_patch(x, y) {
                                outside += 1;
                                let d = (x - mx).abs() + (y - my).abs();
                                if pick.is_none_or(|(_, _, best)| d < best) {
                                    pick = Some((x, y, d));
                                }
                            }
                        }
                    }
                    if let Some((x, y, _)) = pick {
                        out.push((x as u32, y as u32, outside as f64 / total));
                    }
                }
            }
        }
    }
    out
}

/// One light's pilot: the truth per pilot pixel, the error of every candidate at every resolution, coverage and
/// the planes' quad counts.
struct LightPilot {
    truth: Vec<DVec3>,
    /// `error[resolution][candidate][pixel]`.
    error: [Vec<Vec<DVec3>>; 3],
    /// Per position, the value of the candidate that stands for the light in the refine mask (multiplier
    /// included, exposure not).
    mask_values: Vec<DVec3>,
    /// Per pixel, a [`FLOOR_STEPS`]-step march with the shadow map's H less the same march with exact H: what the
    /// map's resolution costs whatever the setting. Zero without a map.
    floor: Vec<DVec3>,
    /// Share of the image where the light's clipped volume is in front of the surface.
    coverage: f64,
    /// Quads of each candidate's planes (0 for the ray march).
    quads: Vec<u32>,
    /// Whether the planes' fragments integrate their stretches under a spot's epipolar table (of its map, or of
    /// its falloff).
    tabled: bool,
    /// The mean angle, radians seen from the light, through which a covered pixel's clipped view ray turns.
    turn: f64,
}

impl LightPilot {
    fn dark(pilot: &Pilot, candidates: usize) -> Self {
        let zero = vec![vec![DVec3::ZERO; pilot.pixels.len()]; candidates];
        Self {
            truth: vec![DVec3::ZERO; pilot.pixels.len()],
            floor: vec![DVec3::ZERO; pilot.pixels.len()],
            mask_values: vec![DVec3::ZERO; pilot.positions.len()],
            error: [zero.clone(), zero.clone(), zero],
            coverage: 0.0,
            quads: vec![0; candidates],
            tabled: false,
            turn: 0.0,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        pilot: &Pilot,
        hits: &SceneHits,
        lit: &LitMedium<'_>,
        multiplier: f32,
        shadow_map: Option<Option<&CpuShadowMap>>,
        camera: &Camera,
        base: &FrameOptions,
        candidates: &[LightQuality],
        mask_candidate: usize,
    ) -> Self {
        let bound = shafts_planes::influence_radius(lit, base.planes.intensity_cutoff);
        let table = march_table(lit, pilot.camera.position);
        let table = table.as_ref();
        let meshes: Vec<Option<PlaneMesh>> = candidates
            .iter()
            .map(|q| {
                (q.method != Method::Raymarch)
                    .then(|| shafts_planes::generate(camera, lit, &base.plane_settings_for(q)).unwrap_or_default())
            })
            .collect();
        let quads = meshes.iter().map(|m| m.as_ref().map_or(0, |m| m.stats().quads)).collect();
        let tabled = meshes.iter().flatten().any(|m| m.epipolar().is_some());
        // Every candidate at every position with the shadow map's visibility (`shadow_map`: `None` without shadows,
        // `Some(None)` where no caster meets the light, so that there is no map and every point is lit), and the
        // truth and coverage at the pixels' own positions with exact visibility.
        let origin = pilot.camera.position;
        let casts = shadow_map.is_some();
        let profile = |position: &Position| -> Option<ShadowProfile> {
            let interval = clipped(lit, origin, position, bound)?;
            casts.then(|| {
                ShadowProfile::new(
                    hits,
                    lit.light,
                    origin,
                    position.dir,
                    interval,
                    SHADOW_SAMPLES,
                    shadow_map.flatten(),
                )
            })
        };
        let mapped = shadow_map.flatten().map(MapVisibility);
        let evaluate_position = |position: &Position| -> Vec<DVec3> {
            let shadow = if mapped.is_some() { None } else { profile(position) };
            let h: &dyn Visibility = match &mapped {
                Some(map) => map,
                None => visibility(&shadow),
            };
            candidates
                .iter()
                .zip(&meshes)
                .map(|(q, mesh)| {
                    let v = match mesh {
                        Some(mesh) => mesh.radiance(lit, position.ndc, position.depth, h),
                        None => march(lit, table, origin, position, bound, q.raymarch_steps, h),
                    };
                    v.as_dvec3() * f64::from(multiplier)
                })
                .collect()
        };
        let values = parallel_map(&pilot.positions, evaluate_position);
        let own: Vec<usize> = pilot.pixels.iter().map(|p| p.taps[0][0].0).collect();
        let settings = ReferenceSettings { rel_tol: 1e-4, ..ReferenceSettings::default() };
        let truth_and_cover = parallel_map(&own, |&i| {
            let position = &pilot.positions[i];
            let ray = Ray {
                origin: origin.as_dvec3(),
                direction: position.dir.as_dvec3(),
                length: f64::from(position.length),
            };
            let shadow = profile(position);
            let truth = in_scattering(&ray, lit, visibility(&shadow), &settings)
                .map(|e| e.value * f64::from(multiplier))
                .ok()
                .filter(|v| v.is_finite());
            // What the map alone costs: one fine march with the map's H against the same march with exact H.
            let floor = match (&mapped, truth) {
                (Some(map), Some(_)) => {
                    let with_map = march(lit, table, origin, position, bound, FLOOR_STEPS, map);
                    let exact = march(lit, table, origin, position, bound, FLOOR_STEPS, visibility(&shadow));
                    (with_map - exact).as_dvec3() * f64::from(multiplier)
                }
                _ => DVec3::ZERO,
            };
            let turn = clipped(lit, origin, position, bound).map(|[t0, t1]| match lit.light.position() {
                Some(light) => {
                    let to_light = light - origin;
                    let b = to_light.dot(position.dir);
                    let h = to_light.cross(position.dir).length().max(1e-6);
                    f64::from((((t1 - b) / h).atan() - ((t0 - b) / h).atan()).abs())
                }
                None => 0.0,
            });
            (truth, turn, floor)
        });
        let mut coverage = 0.0;
        let mut turned = 0.0;
        let mut truth = Vec::with_capacity(pilot.pixels.len());
        let mut skipped = Vec::with_capacity(pilot.pixels.len());
        let mut floor = Vec::with_capacity(pilot.pixels.len());
        for (pixel, (t, turn, f)) in pilot.pixels.iter().zip(&truth_and_cover) {
            coverage += if turn.is_some() { pixel.weight } else { 0.0 };
            turned += turn.unwrap_or(0.0) * pixel.weight;
            truth.push(t.unwrap_or(DVec3::ZERO));
            skipped.push(t.is_none());
            floor.push(*f);
        }
        let error = std::array::from_fn(|r| {
            (0..candidates.len())
                .map(|c| {
                    pilot
                        .pixels
                        .iter()
                        .enumerate()
                        .map(|(p, pixel)| {
                            if skipped[p] {
                                return DVec3::ZERO;
                            }
                            let value = pixel.taps[r].iter().fold(DVec3::ZERO, |s, (i, w)| s + values[*i][c] * *w);
                            value - truth[p]
                        })
                        .collect()
                })
                .collect()
        });
        let mask_values = values.iter().map(|v| v.get(mask_candidate).copied().unwrap_or(DVec3::ZERO)).collect();
        let turn = if coverage > 0.0 { turned / coverage } else { 0.0 };
        Self { truth, error, floor, mask_values, coverage, quads, tabled, turn }
    }

    /// Whether candidate `quality` is one for this light: a piece angle only under a spot's epipolar table (of its
    /// map, or of its falloff), where it applies.
    fn offers(&self, quality: &LightQuality) -> bool {
        quality.piece_angle.is_none() || self.tabled
    }

    /// [`Self::scaled_error`], in a frame at reduced resolution `r` that refines the pixels `mask` holds: those
    /// take the full-resolution error and its margin, the others their reduced error with [`REFINED_MARGIN`] in
    /// place of [`REDUCED_MARGIN`].
    fn refined_error(&self, r: usize, c: usize, p: usize, margin: f64, mask: Option<&[bool]>) -> DVec3 {
        match mask {
            Some(m) if r > 0 && m[p] => self.scaled_error(0, c, p, ERROR_MARGIN),
            Some(_) if r > 0 => self.scaled_error(r, c, p, ERROR_MARGIN * REFINED_MARGIN),
            _ => self.scaled_error(r, c, p, margin),
        }
    }

    /// Candidate `c`'s error at pixel `p` and resolution `r`, the part beyond the shadow map's own error scaled by
    /// `margin`: the pilot measures the map's error directly, and samples the rest sparsely.
    fn scaled_error(&self, r: usize, c: usize, p: usize, margin: f64) -> DVec3 {
        let floor = self.floor[p];
        floor + (self.error[r][c][p] - floor) * margin
    }

    /// The predicted GPU (and plane-generation) time of candidate `c`, milliseconds.
    fn cost_ms(&self, quality: &LightQuality, c: usize, resolution: ScatterResolution, width: u32, height: u32) -> f64 {
        if self.coverage <= 0.0 {
            return 0.0;
        }
        let d = f64::from(resolution.divisor());
        let pixels = f64::from(width) * f64::from(height) / (d * d);
        let covered = pixels * self.coverage;
        let ns = match quality.method {
            Method::Raymarch => {
                pixels * MARCH_PIXEL_NS
                    + covered * (MARCH_COVERED_NS + MARCH_STEP_NS * f64::from(quality.raymarch_steps))
            }
            _ => {
                let n = f64::from(quality.plane_count);
                // Under the table each plane's fragments cut their stretch into pieces: the turn over the widest
                // piece in all, at least one a plane.
                let (fragment_ns, pieces) = if self.tabled {
                    let angle = quality
                        .piece_angle
                        .unwrap_or_else(|| shafts_planes::eval::stretch_piece_angle(quality.plane_count));
                    (PLANE_FRAGMENT_NS + PLANE_TABLE_FRAGMENT_NS, (self.turn / f64::from(angle) - n).max(0.0))
                } else {
                    (PLANE_FRAGMENT_NS, 0.0)
                };
                n * (covered * fragment_ns + PLANE_GENERATION_NS)
                    + covered * pieces * PLANE_PIECE_NS
                    + f64::from(self.quads[c]) * PLANE_QUAD_NS
            }
        };
        ns * 1e-6
    }
}

/// The profile as a visibility, H = 1 without one.
fn visibility(profile: &Option<ShadowProfile>) -> &dyn Visibility {
    match profile {
        Some(p) => p,
        None => &Unoccluded,
    }
}

/// H as the volume passes read it from a light's shadow map: lit where the filtered tap is at least ½.
struct MapVisibility<'a>(&'a CpuShadowMap);

impl Visibility for MapVisibility<'_> {
    fn is_lit(&self, point: DVec3) -> bool {
        self.0.tap(point.as_vec3()) >= 0.5
    }
}

/// Visibility from the light along one pilot ray: shadow rays at the midpoints of `samples` equal stretches of the
/// clipped interval, and each change between two of them located by bisection. The truth and every candidate share
/// it, so that the pilot sees the shadow volumes' edges as the sums on the GPU do (shadows thinner than a stretch
/// are missed).
struct ShadowProfile {
    origin: Vec3,
    dir: Vec3,
    /// H before the first edge.
    lit_first: bool,
    /// Ray parameters where H changes, increasing.
    edges: Vec<f32>,
}

impl ShadowProfile {
    fn new(
        hits: &SceneHits,
        light: &Light,
        origin: Vec3,
        dir: Vec3,
        [t0, t1]: [f32; 2],
        samples: u32,
        map: Option<&CpuShadowMap>,
    ) -> Self {
        let lit_at = |t: f32| {
            let point = origin + dir * t;
            match light.position() {
                Some(position) => {
                    let to_light = position - point;
                    let distance = to_light.length();
                    distance <= 0.0 || !hits.occluded(point, to_light / distance, distance * (1.0 - 1e-4))
                }
                None => !hits.occluded(point, -light.axis(), f32::MAX),
            }
        };
        let dt = (t1 - t0) / samples as f32;
        let mut ts: Vec<f32> = (0..samples).map(|k| t0 + (k as f32 + 0.5) * dt).collect();
        // Where the shadow map finds lit or shadowed runs, the middle of each run too: a lit gap thinner than the
        // shadow rays' spacing (a window's sill seen edge on) is then found wherever the map sees it.
        if let Some(map) = map {
            let fine = MAP_HINT_SAMPLES;
            let step = (t1 - t0) / fine as f32;
            let lit_in_map = |k: u32| map.tap(origin + dir * (t0 + (k as f32 + 0.5) * step)) >= 0.5;
            let mut start = 0;
            let mut state = lit_in_map(0);
            for k in 1..=fine {
                let next = k < fine && lit_in_map(k);
                if k == fine || next != state {
                    ts.push(t0 + (0.5 * (start + k) as f32) * step);
                    start = k;
                    state = next;
                }
            }
            ts.sort_by(f32::total_cmp);
        }
        let lit: Vec<bool> = ts.iter().map(|&t| lit_at(t)).collect();
        let mut edges = Vec::new();
        for k in 1..ts.len() {
            if lit[k] != lit[k - 1] {
                let (mut lo, mut hi) = (ts[k - 1], ts[k]);
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if lit_at(mid) == lit[k - 1] {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                edges.push(0.5 * (lo + hi));
            }
        }
        Self { origin, dir, lit_first: lit.first().copied().unwrap_or(true), edges }
    }
}

impl Visibility for ShadowProfile {
    fn is_lit(&self, point: DVec3) -> bool {
        let t = (point - self.origin.as_dvec3()).dot(self.dir.as_dvec3());
        let flips = self.edges.partition_point(|&e| f64::from(e) <= t);
        self.lit_first ^ (flips % 2 == 1)
    }

    fn transitions(&self, _ray: &Ray, t0: f64, t1: f64, out: &mut Vec<f64>) -> bool {
        // The profile's ray is the pilot ray (same origin and direction), so its parameter is the ray's.
        out.extend(self.edges.iter().map(|&e| f64::from(e)).filter(|&t| t > t0 && t < t1));
        true
    }
}

/// The part of `position`'s ray the ray march covers: in front of the surface, inside the fog volumes (when there
/// are any), and inside the light's bounding sphere and, for a spot, its cone (`raymarch.wgsl`).
fn clipped(lit: &LitMedium<'_>, camera: Vec3, position: &Position, bound: f64) -> Option<[f32; 2]> {
    let dir = position.dir;
    let [t0, t1] = lit.medium.volumes.span(camera.as_dvec3(), dir.as_dvec3(), 0.0, f64::from(position.length))?;
    let (mut t0, mut t1) = (t0 as f32, t1 as f32);
    let Some(light_position) = lit.light.position() else {
        return (t1 > t0).then_some([t0, t1]);
    };
    if bound.is_finite() && bound > 0.0 {
        let oc = camera - light_position;
        let b = oc.dot(dir);
        let c = oc.length_squared() - (bound as f32).powi(2);
        let disc = b * b - c;
        if disc <= 0.0 {
            return None;
        }
        let s = disc.sqrt();
        t0 = t0.max(-b - s);
        t1 = t1.min(-b + s);
    }
    shafts_planes::clip_to_cone(lit.light, camera, dir, t0, t1, 0.01)
}

/// The most lookups of [`step_intensity`] (raymarch.wgsl's `STEP_MAX_TAPS`).
const STEP_MAX_TAPS: f32 = 64.0;

/// I of `light` with `map` over one step's stretch from world point `a` to `b`, its point in the direction
/// `towards` from the light (`raymarch.wgsl`'s `step_intensity`): I towards it where the stretch spans at most one
/// texel of the map ([`shafts_planes::eval::footprint_texels`]); otherwise the mean of K = min(⌈texels⌉,
/// [`STEP_MAX_TAPS`]) lookups evenly spaced over the stretch, each at lod log₂(texels / K).
fn step_intensity(light: &Light, map: &IlluminationMap, towards: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    let texels = shafts_planes::eval::footprint_texels(light, map, a, b);
    if texels.is_nan() || texels <= 1.0 {
        return light.intensity_towards(towards, Some(map));
    }
    let taps = texels.ceil().min(STEP_MAX_TAPS);
    let lod = (texels / taps).log2();
    let apex = light.position().unwrap_or(Vec3::ZERO);
    let mut sum = Vec3::ZERO;
    for k in 0..taps as u32 {
        let p = a.lerp(b, (k as f32 + 0.5) / taps);
        sum += light.intensity_towards_lod(p - apex, Some(map), lod);
    }
    sum / taps
}

/// The ray march's midpoint sum of `steps` samples (the CPU twin of `raymarch.wgsl`, with `h` for its shadow map
/// and `table` for a spot map's epipolar table, used as the renderer uses it: [`marches_over_table`]).
#[allow(clippy::too_many_arguments)]
fn march(
    lit: &LitMedium<'_>,
    table: Option<&EpipolarTable>,
    camera: Vec3,
    position: &Position,
    bound: f64,
    steps: u32,
    h: &dyn Visibility,
) -> Vec3 {
    let table = table.filter(|_| marches_over_table(lit.map, steps));
    ray_march(lit, table, camera, position.dir, position.length, bound, steps, h)
}

/// The epipolar table the renderer gives a ray-marched light seen from `camera`: a spot's, for a map that is not
/// uniform (a uniform one is folded into the light's colour).
pub fn march_table(lit: &LitMedium<'_>, camera: Vec3) -> Option<EpipolarTable> {
    lit.map.filter(|m| !m.is_constant()).and_then(|m| EpipolarTable::new(lit.light, m, camera))
}

/// Whether the renderer marches `steps` unjittered steps of a light with `map` over its epipolar table: while they
/// are fewer than the map's larger side.
pub fn marches_over_table(map: Option<&IlluminationMap>, steps: u32) -> bool {
    map.is_some_and(|m| steps < m.width().max(m.height()))
}

/// The ray march's sum for the view ray from `camera` along the unit `dir` that ends at `length` (the surface or
/// the far plane), clipped to the light's bounding sphere of radius `bound` (when finite) and its cone:
/// `raymarch.wgsl` for one light, `steps` midpoints unjittered, `visibility` in place of its shadow map. For a
/// directional light, as its march does, each change of visibility between two steps is placed by
/// [`EDGE_BISECTIONS`] bisections, and each stretch between steps that agree (and the half-steps at the ends)
/// where the visibility reports a transition, or cannot tell, is measured by [`STRETCH_TAPS`] taps. A spot's map
/// is integrated over each step from its `table`; a point light's latitude–longitude map is averaged over each
/// step's stretch (`raymarch.wgsl`'s `step_intensity`).
#[allow(clippy::too_many_arguments)]
pub fn ray_march(
    lit: &LitMedium<'_>,
    table: Option<&EpipolarTable>,
    camera: Vec3,
    dir: Vec3,
    length: f32,
    bound: f64,
    steps: u32,
    visibility: &dyn Visibility,
) -> Vec3 {
    let h = visibility;
    let position = &Position { ndc: Vec2::ZERO, dir, length, depth: 0.0 };
    let Some([t0, t1]) = clipped(lit, camera, position, bound) else {
        return Vec3::ZERO;
    };
    let steps = steps.max(1);
    let dt = (t1 - t0) / steps as f32;
    let light: &Light = lit.light;
    let lit_at = |t: f32| h.is_lit((camera + dir * t).as_dvec3());
    // A directional light's march (raymarch.wgsl, march_directional) refines its shadow edges: it reads the map's
    // depth range pyramid to learn whether H may change on a stretch between two steps that agree; here the
    // visibility's own transitions say so (unknown: it may). Spot and point lights keep the plain midpoint rule.
    let refined = light.is_directional();
    let ray = Ray { origin: camera.as_dvec3(), direction: dir.as_dvec3(), length: f64::from(length) };
    let mut found = Vec::new();
    let mut may_change = |ta: f32, tb: f32| {
        found.clear();
        refined && (!h.transitions(&ray, f64::from(ta), f64::from(tb), &mut found) || !found.is_empty())
    };
    let fraction_lit = |ta: f32, tb: f32| {
        let taps = STRETCH_TAPS as f32;
        (0..STRETCH_TAPS).filter(|&k| lit_at(ta + (k as f32 + 0.5) / taps * (tb - ta))).count() as f32 / taps
    };
    let value = |lit: bool| if lit { 1.0 } else { 0.0 };
    // stretch_correction: [ta, tb] split at `boundary` into shares of H = ha and hb, lit by `fraction` of it.
    let stretch = |fraction: f32, ta: f32, tb: f32, boundary: f32, ha: f32, hb: f32| {
        (fraction * (tb - ta) - ha * (boundary - ta) - hb * (tb - boundary)) / dt
    };
    // A spot's map with its table: each step takes the exact integral of I over its stretch
    // [t0 + i dt, t0 + (i + 1) dt] in the angle a = atan2(t + b, h) from the light, ΔT along the ray's one line of
    // the table, times the step's density per unit angle, density r² / h; within twice the light's radius of its
    // centre, the density times the mean ΔT / Δa.
    let on_table = match (table, light) {
        (Some(table), Light::Spot(spot)) => {
            let to_local = spot.orientation.inverse();
            let w = camera - spot.position;
            let uv = move |t: f32| light.map_uv(to_local * (w + dir * t)).unwrap_or(Vec2::splat(0.5));
            let (b, h_ray) = (w.dot(dir), w.cross(dir).length());
            table.line(uv(0.5 * (t0 + t1))).map(|line| (table, line, uv, b, h_ray))
        }
        _ => None,
    };
    let table_at = |t: f32| {
        on_table.as_ref().map(|(table, line, uv, b, h_ray)| (table.cumulative_on(line, uv(t)), (t + b).atan2(*h_ray)))
    };
    let mut step_start = table_at(t0);
    let (b_ray, h_ray) =
        light.position().map_or((0.0, 0.0), |p| ((camera - p).dot(dir), (camera - p).cross(dir).length()));
    let by_angle = h_ray * h_ray > 4.0 * (light.radius() * light.radius()).max(MIN_DISTANCE_SQUARED);
    let mut sum = Vec3::ZERO;
    let mut first: Option<(f32, bool, Vec3)> = None;
    let mut previous: Option<(f32, bool, Vec3)> = None;
    for i in 0..steps {
        let t = t0 + (i as f32 + 0.5) * dt;
        let point = camera + dir * t;
        let weight = sample_weight(camera, point, light, &lit.medium, &lit.phase, dt);
        let intensity = match (step_start, table_at(t0 + (i + 1) as f32 * dt)) {
            (Some((start, a0)), Some((end, a1))) => {
                step_start = Some((end, a1));
                let integral = (end.truncate() - start.truncate()).abs();
                let along = t + b_ray;
                let per_step =
                    if by_angle { (along * along + h_ray * h_ray) / (h_ray * dt) } else { 1.0 / (a1 - a0).max(1e-12) };
                light.emission() * integral * per_step
            }
            _ => {
                let towards = light.towards_f64(point.as_dvec3()).0.as_vec3();
                match (light, lit.map) {
                    // A point light's latitude–longitude map over the step's stretch (raymarch.wgsl, FOOTPRINT_MEAN).
                    (Light::Point(_), Some(map)) => {
                        let (a, b) = (camera + dir * (t0 + i as f32 * dt), camera + dir * (t0 + (i + 1) as f32 * dt));
                        step_intensity(light, map, towards, a, b)
                    }
                    _ => light.intensity_towards(towards, lit.map),
                }
            }
        };
        let c = intensity * weight;
        let is_lit = lit_at(t);
        if is_lit {
            sum += c;
        }
        let boundary = t0 + i as f32 * dt;
        if let Some((ta, lit_a, ca)) = previous
            && refined
        {
            if lit_a != is_lit {
                // march_edge_or_stretch and edge_correction: the edge between two steps that disagree, by bisection.
                let (mut lo, mut hi) = (ta, t);
                for _ in 0..EDGE_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if lit_at(mid) == lit_a {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let edge = 0.5 * (lo + hi);
                sum += 0.5 * (ca + c) * ((value(lit_a) - value(is_lit)) * (edge - boundary) / dt);
            } else if may_change(ta, t) {
                let fraction = fraction_lit(ta, t);
                sum += 0.5 * (ca + c) * stretch(fraction, ta, t, boundary, value(lit_a), value(is_lit));
            }
        }
        first = first.or(Some((t, is_lit, c)));
        previous = Some((t, is_lit, c));
    }
    // The half-steps before the first step and after the last.
    if let (Some((tf, lit_f, cf)), Some((tl, lit_l, cl)), true) = (first, previous, refined) {
        if may_change(t0, tf) {
            sum += cf * stretch(fraction_lit(t0, tf), t0, tf, t0, 0.0, value(lit_f));
        }
        if may_change(tl, t1) {
            sum += cl * stretch(fraction_lit(tl, t1), tl, t1, t1, value(lit_l), 0.0);
        }
    }
    sum
}

/// `f` over `items` on the machine's cores, in order.
fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8);
    if threads == 1 || items.len() < 16 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> =
            items.chunks(chunk).map(|part| scope.spawn(|| part.iter().map(&f).collect::<Vec<R>>())).collect();
        handles.into_iter().flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
    })
}
