//! Generating the planes: the lattice of depths, the quad grids, culling and the per-vertex weights.

use crate::cull::{FogCull, FootprintScratch, Span, View, Volume, influence_radius};
use crate::eval::{FragmentStage, geometry_factor};
use crate::slab::SlabRule;
use crate::{Camera, DepthRange, MAX_PLANES, PlaneSettings, PlanesError, Spacing, WeightMode};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};
use shafts_model::reference::LitMedium;
use shafts_model::terms::MIN_DISTANCE_SQUARED;
use shafts_model::{EpipolarTable, Light, Phase};

/// One vertex of a sampling plane, as uploaded to the GPU: 32 bytes, `#[repr(C)]`, no implicit padding.
///
/// | offset | field      | WGSL / wgpu format | meaning |
/// |-------:|------------|--------------------|---------|
/// | 0      | `position` | `vec3<f32>`, `Float32x3` | world-space position, metres |
/// | 12     | `weight`   | `f32`, `Float32`   | the vertex weight of [`WeightMode`]: ξ·Δt, the slab integral, or 0 |
/// | 16     | `slab`     | `vec2<f32>`, `Float32x2` | the plane's slab, view depths [z⁻, z⁺], metres |
/// | 24     | `plane`    | `u32`, `Uint32`    | the plane's index in [`PlaneMesh::planes`] (constant over a plane) |
/// | 28     | `pad`      | —                  | zero |
///
/// `weight` is interpolated across each triangle (Gouraud; perspective-correct interpolation equals linear here,
/// since every plane is parallel to the image plane), `slab` and `plane` are the same at every vertex of a plane
/// and may be `@interpolate(flat)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PlaneVertex {
    /// World-space position, metres.
    pub position: [f32; 3],
    /// The weight the fragment shader multiplies by I(θ,Φ) and H: ξ(t_k)·Δt ([`WeightMode::Point`]), the slab
    /// integral ([`WeightMode::Slab`]) or 0 ([`WeightMode::Fragment`]).
    pub weight: f32,
    /// The view depths [z⁻, z⁺] of the plane's slab, metres.
    pub slab: [f32; 2],
    /// The plane's index in [`PlaneMesh::planes`].
    pub plane: u32,
    /// Padding to 32 bytes; always zero.
    pub pad: u32,
}

/// One attribute of [`PlaneVertex`], for building a GPU vertex-buffer layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexAttribute {
    /// The field's name.
    pub name: &'static str,
    /// The shader location the crate's shaders use.
    pub location: u32,
    /// Byte offset in the vertex.
    pub offset: u64,
    /// The wgpu `VertexFormat` variant name.
    pub format: &'static str,
}

impl PlaneVertex {
    /// The stride of the vertex buffer, bytes.
    pub const SIZE: u64 = std::mem::size_of::<Self>() as u64;

    /// The attributes, in shader-location order.
    pub const ATTRIBUTES: [VertexAttribute; 4] = [
        VertexAttribute {
            name: "position",
            location: 0,
            offset: std::mem::offset_of!(PlaneVertex, position) as u64,
            format: "Float32x3",
        },
        VertexAttribute {
            name: "weight",
            location: 1,
            offset: std::mem::offset_of!(PlaneVertex, weight) as u64,
            format: "Float32",
        },
        VertexAttribute {
            name: "slab",
            location: 2,
            offset: std::mem::offset_of!(PlaneVertex, slab) as u64,
            format: "Float32x2",
        },
        VertexAttribute {
            name: "plane",
            location: 3,
            offset: std::mem::offset_of!(PlaneVertex, plane) as u64,
            format: "Uint32",
        },
    ];
}

/// One plane of the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneInfo {
    /// Its index in the lattice the [`Spacing`] produced (counting skipped planes).
    pub lattice_index: u32,
    /// Its view depth z_k, metres.
    pub depth: f32,
    /// The view depths [z⁻, z⁺] of its slab, metres.
    pub slab: [f32; 2],
    /// Its first vertex in [`PlaneMesh::vertices`].
    pub first_vertex: u32,
    /// How many vertices it has.
    pub vertex_count: u32,
    /// Its first index in [`PlaneMesh::indices`] (a multiple of 6).
    pub first_index: u32,
    /// How many indices it has (6 per quad).
    pub index_count: u32,
    /// Its first row in the mesh's row table.
    first_row: u32,
}

/// Counts from one generation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlaneStats {
    /// Planes the spacing put in the depth range.
    pub lattice_planes: u32,
    /// Planes made: those with at least one quad.
    pub planes: u32,
    /// Planes skipped whole by culling: `lattice_planes − planes`.
    pub planes_skipped: u32,
    /// Quads emitted.
    pub quads: u32,
    /// Quads culled, counting those of skipped planes: lattice planes × quads per plane − quads.
    pub quads_culled: u32,
    /// Vertices emitted.
    pub vertices: u32,
    /// Indices emitted, 6 per quad.
    pub indices: u32,
    /// The view depths [z₀, z₁] the lattice covers, or `None` when there is nothing to cover.
    pub depth_range: Option<[f32; 2]>,
    /// The light's influence radius used for culling and [`DepthRange::Light`], metres (infinite for none).
    pub influence_radius: f32,
}

/// A row of a plane's emitted quads: cells `start..end` of grid row `j`, whose first quad has index `first_quad`
/// (its indices start at `6 · first_quad`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct RowSpan {
    pub first_quad: u32,
    pub start: u32,
    pub end: u32,
}

/// Reusable working memory.
#[derive(Clone, Debug, Default)]
struct Scratch {
    lattice: Vec<[f64; 3]>,
    xs64: Vec<f64>,
    ys64: Vec<f64>,
    spans: Vec<Span>,
    footprint: FootprintScratch,
    /// Per vertex row: (first vertex index, first column), or `None` for a row with no vertices.
    vertex_rows: Vec<Option<(u32, u32)>>,
    /// Per grid column: x·tx·right, and its squared length; per grid row: y·ty·up and its squared length.
    columns: Columns,
    rows: Vec<(Vec3, f32)>,
    weights: Vec<f32>,
    /// Per vertex: whether its ray's stretch ends are inside the spot's inner cone ([`PlaneMesh::cone_split`]).
    inside: Vec<bool>,
}

/// The sampling planes for one frame: vertex and index buffers ready to upload, with what the CPU evaluator needs.
///
/// # Layout
///
/// - Planes are stored nearest first; each plane's vertices and indices are contiguous ([`PlaneInfo`]).
/// - Every plane's grid has the same NDC lines ([`PlaneMesh::grid_lines`]): cell (i, j) spans
///   [xᵢ, xᵢ₊₁] × [yⱼ, yⱼ₊₁], j counted upwards. Its corners are v₀₀ = (xᵢ, yⱼ), v₁₀ = (xᵢ₊₁, yⱼ),
///   v₁₁ = (xᵢ₊₁, yⱼ₊₁) and v₀₁ = (xᵢ, yⱼ₊₁).
/// - Each quad is 6 `u32` indices, two triangles split along the v₀₀–v₁₁ diagonal: `[v₀₀, v₁₀, v₁₁, v₀₀, v₁₁, v₀₁]`.
///   Both are counter-clockwise seen from the camera (front faces for wgpu's default `FrontFace::Ccw`).
/// - Quads go row by row (j increasing), left to right within a row.
///
/// Draw all indices in one call, additively blended, depth-tested against the scene (no depth writes).
#[derive(Clone, Debug, Default)]
pub struct PlaneMesh {
    vertices: Vec<PlaneVertex>,
    indices: Vec<u32>,
    planes: Vec<PlaneInfo>,
    rows: Vec<RowSpan>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    stats: PlaneStats,
    camera: Option<Camera>,
    stage: Option<FragmentStage>,
    /// [`PlaneMesh::cone_split`]: the indices again, the quads inside the inner cone first ...
    cone_split_indices: Vec<u32>,
    /// ... and how many indices those are; `None` when every quad takes the plain path.
    cone_split_inner: Option<usize>,
    /// [`PlaneMesh::epipolar`].
    epipolar: Option<EpipolarTable>,
    /// [`PlaneMesh::epipolar_rebuilt`].
    epipolar_rebuilt: bool,
    scratch: Scratch,
}

/// Generates the sampling planes of `camera` for `lit`.
///
/// # Errors
///
/// [`PlanesError::InvalidSettings`], or [`PlanesError::Model`] for the camera, light, medium or phase, when an
/// input is out of its documented range; [`PlanesError::TooLarge`] when the mesh could not be indexed with `u32`. Degenerate
/// but valid inputs (no planes, a light out of view) give an empty mesh.
pub fn generate(camera: &Camera, lit: &LitMedium<'_>, settings: &PlaneSettings) -> Result<PlaneMesh, PlanesError> {
    let mut mesh = PlaneMesh::default();
    mesh.regenerate(camera, lit, settings)?;
    Ok(mesh)
}

/// The widest outer half-angle, radians (80°), of a spot without a map whose falloff the planes tabulate
/// ([`shafts_model::EpipolarTable::falloff_map`]). The table is linear in the tangent of the angle from the axis, so
/// a wider cone squeezes its inner part into a few of the table's samples: at 89.9° one plane measured 73% I_s
/// (`shafts stress --quick`, `cone=89.9deg`), at 80° 0.32%. Wider spots keep the cone-edge integration.
pub const MAX_FALLOFF_TABLE_ANGLE: f32 = 80.0 * std::f32::consts::PI / 180.0;

/// Whether slab planes (with the inverse square restored per fragment) tabulate the falloff of `light`, which has
/// no map, in `medium`: a spot of at most [`MAX_FALLOFF_TABLE_ANGLE`] in a medium that fills space.
pub fn tabulates_falloff(light: &Light, medium: &shafts_model::Medium) -> bool {
    light.as_spot().is_some_and(|s| s.outer_angle <= MAX_FALLOFF_TABLE_ANGLE) && !medium.volumes.is_bounded()
}

/// The most quads per axis of a mesh whose fragments clip their stretch to the surface
/// ([`PlaneMesh::clips_to_surface`]): each fragment integrates its whole stretch, so the vertices carry no weight
/// and the quads only cover the planes' part of the image, which fewer, larger quads cover at less cost (on
/// lavapipe a quad's edges cost the fragment batches they cut; `docs/benchmarks.md`).
pub const COVERAGE_GRID: u32 = 4;

impl PlaneMesh {
    /// The vertex buffer.
    pub fn vertices(&self) -> &[PlaneVertex] {
        &self.vertices
    }

    /// The index buffer: a triangle list, 6 indices per quad.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// The planes, nearest first.
    pub fn planes(&self) -> &[PlaneInfo] {
        &self.planes
    }

    /// Counts from the generation.
    pub fn stats(&self) -> &PlaneStats {
        &self.stats
    }

    /// The camera the mesh was made for, if any.
    pub fn camera(&self) -> Option<&Camera> {
        self.camera.as_ref()
    }

    /// The weight mode the mesh was made with, if any.
    pub fn weight_mode(&self) -> Option<WeightMode> {
        self.stage.map(|s| s.weights)
    }

    /// The light's map integrated along the lines through the camera's image, for the fragments' prefiltered
    /// lookups ([`crate::eval::stretch_intensity`]): made for a spot light with a map under slab or point weights
    /// restored per fragment; `None` otherwise.
    pub fn epipolar(&self) -> Option<&EpipolarTable> {
        self.epipolar.as_ref()
    }

    /// Whether the fragments clip their stretch of ray to the scene's surface ([`crate::Fragment::scene_depth`]), and so
    /// have their planes at their slabs' near ends: slab weights restored per fragment under a spot map's
    /// [`Self::epipolar`] table, where every fragment integrates over its own stretch.
    pub fn clips_to_surface(&self) -> bool {
        self.epipolar.is_some()
            && self.stage.is_some_and(|s| s.weights == WeightMode::Slab && s.inverse_square_per_fragment)
    }

    /// Whether the last [`Self::regenerate`] built [`Self::epipolar`] anew: false when it kept the previous table,
    /// made for the same spot geometry, map and camera position.
    pub fn epipolar_rebuilt(&self) -> bool {
        self.epipolar_rebuilt
    }

    /// What the fragment shader needs to know about the mesh's weights, if it has been generated.
    pub fn fragment_stage(&self) -> Option<FragmentStage> {
        self.stage
    }

    /// The quads of [`Self::indices`] in two parts, for a fragment shader that takes `fragment_sample`'s plain
    /// path without testing for it: first the quads whose every fragment's stretch of view ray lies inside the
    /// spot's inner cone, then the others, which may need its cone-edge integration. Only slab weights with the
    /// inverse square per fragment under a spot have such fragments; for every other mesh the first part is every
    /// quad and the second is empty.
    ///
    /// A quad is in the first part when the stretch ends of the rays through its four corners are all inside the
    /// inner cone, with a margin: the stretches of the rays through the quad then lie in the convex hull of those
    /// eight points, and the cone is convex.
    pub fn cone_split(&self) -> (&[u32], &[u32]) {
        match self.cone_split_inner {
            None => (&self.indices, &[]),
            Some(inner) => self.cone_split_indices.split_at(inner),
        }
    }

    /// The grid's NDC lines (x from −1 to 1, then y from −1 to 1), shared by every plane.
    pub fn grid_lines(&self) -> (&[f32], &[f32]) {
        (&self.xs, &self.ys)
    }

    pub(crate) fn rows(&self, plane: &PlaneInfo) -> &[RowSpan] {
        let start = plane.first_row as usize;
        &self.rows[start..start + self.ys.len().saturating_sub(1)]
    }

    /// Whether the mesh has no planes.
    pub fn is_empty(&self) -> bool {
        self.planes.is_empty()
    }

    /// [`generate`], reusing this mesh's memory: after the first frame, no allocation.
    ///
    /// # Errors
    ///
    /// As [`generate`]; the mesh is left empty.
    pub fn regenerate(
        &mut self,
        camera: &Camera,
        lit: &LitMedium<'_>,
        settings: &PlaneSettings,
    ) -> Result<(), PlanesError> {
        self.vertices.clear();
        self.indices.clear();
        self.planes.clear();
        self.rows.clear();
        self.xs.clear();
        self.ys.clear();
        self.stats = PlaneStats::default();
        self.camera = None;
        self.stage = None;
        let previous = self.epipolar.take();
        self.epipolar_rebuilt = false;
        self.cone_split_inner = None;
        camera.validate()?;
        settings.validate()?;
        lit.light.validate()?;
        lit.medium.validate()?;
        lit.phase.validate()?;
        let camera = &Camera { orientation: camera.orientation.normalize(), ..*camera };
        self.camera = Some(*camera);
        self.stage = Some(FragmentStage {
            weights: settings.weights,
            inverse_square_per_fragment: settings.inverse_square_per_fragment
                && settings.weights != WeightMode::Fragment,
            min_ray_distance: settings.slab.min_ray_distance,
            phase: (settings.weights == WeightMode::Slab && settings.inverse_square_per_fragment).then_some(lit.phase),
            volumes: lit.medium.volumes,
            directional: lit.light.is_directional(),
            piece_angle: crate::eval::stretch_piece_angle(1),
        });
        // A spot's map is tabulated under any weights that restore the inverse square per fragment; a spot without
        // one, up to MAX_FALLOFF_TABLE_ANGLE, has its falloff tabulated under slab weights in a medium that fills
        // space, so that every slab fragment integrates its stretch exactly across the cone's edge and near the
        // apex.
        let table_map = match (lit.map, self.stage) {
            (Some(map), Some(stage)) if stage.inverse_square_per_fragment => Some(map),
            (None, Some(stage))
                if stage.inverse_square_per_fragment
                    && stage.weights == WeightMode::Slab
                    && tabulates_falloff(lit.light, &lit.medium) =>
            {
                Some(EpipolarTable::falloff_map())
            }
            _ => None,
        };
        self.epipolar = table_map.and_then(|map| match previous {
            Some(table) if table.is_for(lit.light, map, camera.position) => Some(table),
            _ => {
                self.epipolar_rebuilt = true;
                EpipolarTable::new(lit.light, map, camera.position)
            }
        });

        let view = View::new(camera);
        let light_pos = crate::apex(lit.light).as_dvec3();
        let directional = lit.light.is_directional();
        let mut grid_settings =
            PlaneSettings { vertex_at_light: settings.vertex_at_light && !directional, ..*settings };
        if self.clips_to_surface() {
            grid_settings.grid = settings.grid.map(|n| n.min(COVERAGE_GRID));
        }
        self.grid(&view, light_pos, &grid_settings);
        let (nx, ny) = (self.xs.len() - 1, self.ys.len() - 1);
        let radius = influence_radius(lit, settings.intensity_cutoff)
            .min(settings.occlusion_radius.map_or(f64::INFINITY, f64::from));
        self.stats.influence_radius = radius as f32;
        let volume = Volume::new(lit, radius, view.eye);
        let fog = FogCull::new(&view, &lit.medium.volumes);

        let (near, far) = (f64::from(camera.near), f64::from(camera.far));
        let (z0, z1) = match settings.depth_range {
            DepthRange::Frustum => (near, far),
            DepthRange::Explicit { near: a, far: b } => (f64::from(a).max(near), f64::from(b).min(far)),
            DepthRange::Light => {
                let (lo, hi) = volume.depth_extent(&view, volume.radius, true);
                // Inside the fog volumes, when there are any.
                let (lo, hi) = fog.map_or((lo, hi), |f| (lo.max(f.depths.0), hi.min(f.depths.1)));
                let (lo, hi) = (lo.max(near), hi.min(far));
                if lo < hi { self.refine(&volume, &view, lo, hi) } else { (lo, hi) }
            }
        };
        if !(z1 > z0) {
            return Ok(());
        }
        // A directional light has no depth: near-light spacing concentrates on the middle of the range.
        let light_depth = if directional { 0.5 * (z0 + z1) } else { (light_pos - view.eye).dot(view.forward) };
        let mut lattice = std::mem::take(&mut self.scratch.lattice);
        let built = build_lattice(&settings.spacing, z0, z1, near, light_depth, &mut lattice);
        // The medium between the camera and the near plane is in front of every plane: when the light's volume
        // reaches the near plane, the first slab starts at the camera (its plane stays where it was).
        if z0 <= near
            && let Some(first) = lattice.first_mut()
        {
            first[0] = 0.0;
        }
        if let Some(stage) = self.stage.as_mut() {
            stage.piece_angle =
                settings.piece_angle.unwrap_or_else(|| crate::eval::stretch_piece_angle(lattice.len() as u32));
        }
        let result = built.and_then(|()| {
            self.stats.depth_range = Some([z0 as f32, z1 as f32]);
            self.stats.lattice_planes = lattice.len() as u32;
            let cells = nx as u64 * ny as u64;
            let most_vertices = lattice.len() as u64 * (nx as u64 + 1) * (ny as u64 + 1);
            if most_vertices > u64::from(u32::MAX) || lattice.len() as u64 * cells * 6 > u64::from(u32::MAX) {
                return Err(PlanesError::TooLarge { vertices: most_vertices });
            }
            self.emit_planes(&view, lit, settings, (&volume, fog.as_ref()), &lattice);
            Ok(())
        });
        self.scratch.lattice = lattice;
        if let Err(e) = result {
            self.vertices.clear();
            self.indices.clear();
            self.planes.clear();
            self.rows.clear();
            self.stats = PlaneStats::default();
            return Err(e);
        }
        let cells = (nx * ny) as u64;
        self.stats.planes = self.planes.len() as u32;
        self.stats.planes_skipped = self.stats.lattice_planes - self.stats.planes;
        self.stats.quads = (self.indices.len() / 6) as u32;
        self.stats.quads_culled = (u64::from(self.stats.lattice_planes) * cells - u64::from(self.stats.quads)) as u32;
        self.stats.vertices = self.vertices.len() as u32;
        self.stats.indices = self.indices.len() as u32;
        self.split_at_inner_cone(camera, lit.light);
        Ok(())
    }

    /// Fills [`Self::cone_split`] for a spot under slab weights with the inverse square per fragment.
    fn split_at_inner_cone(&mut self, camera: &Camera, light: &Light) {
        let (Some(stage), Light::Spot(spot)) = (self.stage, light) else {
            return;
        };
        if !(stage.weights == WeightMode::Slab && stage.inverse_square_per_fragment) {
            return;
        }
        let mut indices = std::mem::take(&mut self.cone_split_indices);
        indices.clear();
        let mut inside = std::mem::take(&mut self.scratch.inside);
        inside.clear();
        if spot.inner_angle > 0.0 {
            let apex = spot.position.as_dvec3();
            let axis = (spot.orientation * Vec3::NEG_Z).as_dvec3().normalize();
            let one_minus_cos = 2.0 * (0.5 * f64::from(spot.inner_angle)).sin().powi(2);
            // sin² of the half-angle, less a margin for the f32 of the fragments' own test (`in_forward_cone`).
            let sin2 = one_minus_cos * (2.0 - one_minus_cos) * (1.0 - 1e-3);
            let eye = camera.position.as_dvec3();
            let forward = camera.forward().as_dvec3();
            // Points this close to the apex along the axis are left to the fragments' own test.
            let min_along = 1e-3 * (1.0 + (eye - apex).length());
            let in_cone = |q: DVec3| {
                let v = q - apex;
                let along = v.dot(axis);
                along > min_along && v.cross(axis).length_squared() <= sin2 * v.length_squared()
            };
            inside.extend(self.vertices.iter().map(|v| {
                let p = DVec3::from(v.position.map(f64::from));
                let z = (p - eye).dot(forward);
                z > 0.0 && v.slab.iter().all(|&s| in_cone(eye + (p - eye) * (f64::from(s) / z)))
            }));
        } else {
            inside.resize(self.vertices.len(), false);
        }
        let quad_inside = |q: &[u32]| [q[0], q[1], q[2], q[5]].iter().all(|&i| inside[i as usize]);
        indices.extend(self.indices.chunks_exact(6).filter(|q| quad_inside(q)).flatten());
        let inner = indices.len();
        indices.extend(self.indices.chunks_exact(6).filter(|q| !quad_inside(q)).flatten());
        self.scratch.inside = inside;
        self.cone_split_indices = indices;
        self.cone_split_inner = Some(inner);
    }

    /// The NDC grid lines, with the light's projection inserted when asked for and in view.
    fn grid(&mut self, view: &View, light_pos: DVec3, settings: &PlaneSettings) {
        let [nx, ny] = settings.grid;
        let mut xs64 = std::mem::take(&mut self.scratch.xs64);
        let mut ys64 = std::mem::take(&mut self.scratch.ys64);
        let uniform = |n: u32, out: &mut Vec<f64>| {
            out.clear();
            out.extend((0..=n).map(|i| -1.0 + 2.0 * f64::from(i) / f64::from(n)));
        };
        uniform(nx, &mut xs64);
        uniform(ny, &mut ys64);
        if settings.vertex_at_light {
            let v = light_pos - view.eye;
            let z = v.dot(view.forward);
            if z > 0.0 {
                insert_line(&mut xs64, v.dot(view.right) / (z * view.tx), nx);
                insert_line(&mut ys64, v.dot(view.up) / (z * view.ty), ny);
            }
        }
        self.xs.extend(xs64.iter().map(|&x| x as f32));
        self.ys.extend(ys64.iter().map(|&y| y as f32));
        // Cull against the f32 lines the vertices use.
        xs64.clear();
        xs64.extend(self.xs.iter().map(|&x| f64::from(x)));
        ys64.clear();
        ys64.extend(self.ys.iter().map(|&y| f64::from(y)));
        self.scratch.xs64 = xs64;
        self.scratch.ys64 = ys64;
    }

    /// Narrows [lo, hi] to the depths whose cross-sections meet the volume, testing 17 evenly spaced depths on a
    /// coarse grid and keeping the hull of the hits widened by one step (the cross-sections of a convex volume
    /// meet the frustum over an interval of depths). Fewer than two hits leave the range as it is.
    fn refine(&mut self, volume: &Volume, view: &View, lo: f64, hi: f64) -> (f64, f64) {
        const SAMPLES: usize = 17;
        const COARSE: [f64; 9] = [-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0];
        let mut spans = [Span::default(); 8];
        let depth = |s: usize| lo + (hi - lo) * s as f64 / (SAMPLES - 1) as f64;
        let (mut first, mut last, mut hits) = (SAMPLES, 0, 0);
        for s in 0..SAMPLES {
            if volume.footprint(
                view,
                depth(s),
                volume.radius,
                (&COARSE, &COARSE),
                &mut spans,
                &mut self.scratch.footprint,
            ) {
                first = first.min(s);
                last = s;
                hits += 1;
            }
        }
        if hits < 2 {
            return (lo, hi);
        }
        (depth(first.saturating_sub(1)), depth((last + 1).min(SAMPLES - 1)))
    }

    fn emit_planes(
        &mut self,
        view: &View,
        lit: &LitMedium<'_>,
        settings: &PlaneSettings,
        (volume, fog): (&Volume, Option<&FogCull>),
        lattice: &[[f64; 3]],
    ) {
        let (nx, ny) = (self.xs.len() - 1, self.ys.len() - 1);
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.spans.clear();
        scratch.spans.resize(ny, Span::default());
        scratch.vertex_rows.clear();
        scratch.vertex_rows.resize(ny + 1, None);
        let (right, up) = (view.right.as_vec3(), view.up.as_vec3());
        let (tx, ty) = (view.tx as f32, view.ty as f32);
        scratch.columns.set(&self.xs, tx * right);
        scratch.rows.clear();
        scratch.rows.extend(self.ys.iter().map(|&y| (y * ty * up, (y * ty) * (y * ty))));
        if !settings.cull {
            let estimate = lattice.len() * (nx + 1) * (ny + 1);
            self.vertices.reserve(estimate);
            self.indices.reserve(lattice.len() * nx * ny * 6);
        }
        let stretch = view.max_ray_stretch();
        let kernel = Kernel::new(view, lit, settings);
        // The cells the fog volumes' projection can cover.
        let fog_cells = fog.and_then(|f| f.rect).map(|[x0, y0, x1, y1]| {
            let cells = |lines: &[f64], a: f64, b: f64| {
                let first = lines[1..].partition_point(|&l| l < a);
                let last = lines[..lines.len() - 1].partition_point(|&l| l <= b);
                (first as u32, last as u32)
            };
            (cells(&scratch.xs64, x0, x1), cells(&scratch.ys64, y0, y1))
        });
        for (k, &[lo, mid, hi]) in lattice.iter().enumerate() {
            if settings.cull
                && let Some(f) = fog
                && (hi < f.depths.0 || lo > f.depths.1)
            {
                continue;
            }
            if settings.cull {
                let pad = if settings.weights == WeightMode::Slab { (mid - lo).max(hi - mid) * stretch } else { 0.0 };
                // Fragments of slab weights restored per fragment sample the cone anywhere in their slab
                // (`fragment_sample`), so their plane's footprint is that of the grown cone.
                let grown;
                let plane_volume = if settings.weights == WeightMode::Slab && settings.inverse_square_per_fragment {
                    grown = volume.grown(pad);
                    &grown
                } else {
                    volume
                };
                let radius = plane_volume.radius + pad;
                let grid = (scratch.xs64.as_slice(), scratch.ys64.as_slice());
                if !plane_volume.footprint(view, mid, radius, grid, &mut scratch.spans, &mut scratch.footprint) {
                    continue;
                }
            } else {
                scratch.spans.fill(Span { start: 0, end: nx as u32 });
            }
            if settings.cull
                && let Some(((cx0, cx1), (cy0, cy1))) = fog_cells
            {
                for (j, span) in scratch.spans.iter_mut().enumerate() {
                    let j = j as u32;
                    if j < cy0 || j >= cy1 {
                        *span = Span::default();
                    } else {
                        span.start = span.start.max(cx0);
                        span.end = span.end.min(cx1);
                    }
                }
                if scratch.spans.iter().all(|s| s.len() == 0) {
                    continue;
                }
            }
            self.emit_plane(k as u32, [lo, mid, hi], &mut scratch, &kernel, view, lit.light);
        }
        self.scratch = scratch;
    }

    /// Emits one plane's vertices, indices, rows and info, for the cells in `scratch.spans`.
    #[allow(clippy::too_many_arguments)]
    fn emit_plane(
        &mut self,
        lattice_index: u32,
        [lo, mid, hi]: [f64; 3],
        scratch: &mut Scratch,
        kernel: &Kernel,
        view: &View,
        light: &Light,
    ) {
        let ny = self.ys.len() - 1;
        let plane_index = self.planes.len() as u32;
        let first_vertex = self.vertices.len() as u32;
        let first_index = self.indices.len() as u32;
        let first_row = self.rows.len() as u32;
        let camera = self.camera.expect("generated");
        // Fragments that clip their stretch to the scene's surface have their plane at the slab's near end (just
        // beyond the camera's near plane), so that the depth test keeps every slab that starts in front of it.
        let z = if self.clips_to_surface() { lo.max(f64::from(camera.near) * 1.001).min(mid) } else { mid } as f32;
        let slab = [lo as f32, hi as f32];
        let plane = PlaneConstants { lo, hi, dz: (hi - lo) as f32 };
        let eye = view.eye.as_vec3();
        let forward = view.forward.as_vec3();
        let stage = self.stage.expect("generated");
        let divide = stage.inverse_square_per_fragment.then_some((&camera, light, stage));

        for j in 0..=ny {
            let below = if j > 0 { scratch.spans[j - 1] } else { Span::default() };
            let above = if j < ny { scratch.spans[j] } else { Span::default() };
            let (start, end) = match (below.len() > 0, above.len() > 0) {
                (false, false) => {
                    scratch.vertex_rows[j] = None;
                    continue;
                }
                (true, false) => (below.start, below.end),
                (false, true) => (above.start, above.end),
                (true, true) => (below.start.min(above.start), below.end.max(above.end)),
            };
            scratch.vertex_rows[j] = Some((self.vertices.len() as u32, start));
            let (ay, ly2) = scratch.rows[j];
            let (first, count) = (start as usize, (end - start + 1) as usize);
            let base = forward + ay;
            let weights = &mut scratch.weights;
            weights.clear();
            weights.resize(count, 0.0);
            let columns = scratch.columns.slice(first, count);
            match kernel {
                Kernel::Zero => {}
                Kernel::Point(point) => point.row(&columns, base, ly2, z, plane.dz, weights),
                Kernel::PointInVolumes(light, medium, phase) => {
                    let y = f64::from(self.ys[j]);
                    for (k, w) in weights.iter_mut().enumerate() {
                        let x = f64::from(self.xs[first + k]);
                        let d = view.forward + x * view.tx * view.right + y * view.ty * view.up;
                        let point = view.eye + d * f64::from(z);
                        let dt = (plane.hi - plane.lo) * d.length();
                        *w = shafts_model::sample_weight_f64(view.eye, point, light, medium, phase, dt) as f32;
                    }
                }
                Kernel::Slab(rule) => {
                    let y = f64::from(self.ys[j]);
                    for (k, w) in weights.iter_mut().enumerate() {
                        let x = f64::from(self.xs[first + k]);
                        let d = view.forward + x * view.tx * view.right + y * view.ty * view.up;
                        let stretch = d.length();
                        *w = rule.weight_in_volumes(view.eye, d / stretch, plane.lo * stretch, plane.hi * stretch)
                            as f32;
                    }
                }
            }
            // The vertices of the row, written in place.
            let origin = eye + z * base;
            let at = self.vertices.len();
            self.vertices.resize(at + count, PlaneVertex::default());
            let out = &mut self.vertices[at..];
            let (cx, cy, cz, w) = (&columns.x[..count], &columns.y[..count], &columns.z[..count], &weights[..count]);
            for (k, v) in out.iter_mut().enumerate() {
                *v = PlaneVertex {
                    position: [origin.x + z * cx[k], origin.y + z * cy[k], origin.z + z * cz[k]],
                    weight: w[k],
                    slab,
                    plane: plane_index,
                    pad: 0,
                };
            }
            if let Some((camera, light, stage)) = &divide {
                let bounded = stage.volumes.is_bounded();
                for v in out.iter_mut() {
                    let g = geometry_factor(camera, light, stage, Vec3::from(v.position), slab);
                    let ratio = v.weight / g;
                    v.weight = if ratio.is_finite() {
                        ratio
                    } else if bounded && g == 0.0 {
                        // The vertex's stretch misses every volume: W / G there is the limit of the weight's
                        // other factors, so that quads reaching into a volume interpolate towards the right value.
                        fog_ratio_limit(camera, light, kernel_medium(kernel), Vec3::from(v.position))
                    } else {
                        // G is 0 where the weight is (a phase of K = 0): the fragment's own G is then 0 too.
                        0.0
                    };
                }
            }
        }
        let mut quad = first_index / 6;
        for j in 0..ny {
            let span = scratch.spans[j];
            self.rows.push(RowSpan { first_quad: quad, start: span.start, end: span.end });
            if span.len() == 0 {
                continue;
            }
            let (Some((b0, c0)), Some((b1, c1))) = (scratch.vertex_rows[j], scratch.vertex_rows[j + 1]) else {
                unreachable!("a row of quads has vertex rows on both sides");
            };
            let (v00, v01) = (b0 + (span.start - c0), b1 + (span.start - c1));
            let at = self.indices.len();
            self.indices.resize(at + 6 * span.len() as usize, 0);
            for (q, chunk) in (0u32..).zip(self.indices[at..].chunks_exact_mut(6)) {
                let (v00, v01) = (v00 + q, v01 + q);
                chunk.copy_from_slice(&[v00, v00 + 1, v01 + 1, v00, v01 + 1, v01]);
            }
            quad += span.len();
        }
        self.planes.push(PlaneInfo {
            lattice_index,
            depth: z,
            slab,
            first_vertex,
            vertex_count: self.vertices.len() as u32 - first_vertex,
            first_index,
            index_count: self.indices.len() as u32 - first_index,
            first_row,
        });
    }
}

/// The medium a kernel was made for, where it keeps one.
fn kernel_medium(kernel: &Kernel) -> Option<shafts_model::Medium> {
    match kernel {
        Kernel::PointInVolumes(_, medium, _) => Some(*medium),
        Kernel::Slab(rule) => Some(rule.medium()),
        Kernel::Zero | Kernel::Point(_) => None,
    }
}

/// W / G at a vertex whose stretch lies outside every fog volume: σ_s e^{−σ(τ_view + τ_light)} w(r), the factors of
/// the weight that G leaves out, continued outside the volumes.
fn fog_ratio_limit(camera: &Camera, light: &Light, medium: Option<shafts_model::Medium>, position: Vec3) -> f32 {
    let Some(medium) = medium else { return 0.0 };
    let p = position.as_dvec3();
    let view = medium.transmittance_between(camera.position.as_dvec3(), p);
    let (to_light, window) = match light.position() {
        Some(at) => {
            let r = (p - at.as_dvec3()).length();
            (medium.transmittance_between(at.as_dvec3(), p), light.range_window(r))
        }
        None => (medium.transmittance_from_infinity(p, light.axis().as_dvec3()), 1.0),
    };
    (f64::from(medium.scattering) * view * to_light * window) as f32
}

/// Inserts `x` into the sorted `lines` unless it lies outside (−1, 1) or within a thousandth of a cell of a line.
fn insert_line(lines: &mut Vec<f64>, x: f64, n: u32) {
    if !(x > -1.0 && x < 1.0) {
        return;
    }
    let at = lines.partition_point(|&l| l < x);
    let tol = 1e-3 * 2.0 / f64::from(n);
    if (lines[at] - x).abs() <= tol || (at > 0 && (x - lines[at - 1]).abs() <= tol) {
        return;
    }
    lines.insert(at, x);
}

/// The planes' slabs `[z⁻, z_k, z⁺]` over [z0, z1].
fn build_lattice(
    spacing: &Spacing,
    z0: f64,
    z1: f64,
    near: f64,
    light_depth: f64,
    out: &mut Vec<[f64; 3]>,
) -> Result<(), PlanesError> {
    out.clear();
    match *spacing {
        Spacing::Uniform { count } => {
            let n = f64::from(count);
            let at = |k: f64| z0 + (z1 - z0) * (k / n);
            out.extend((0..count).map(|k| {
                let k = f64::from(k);
                [at(k), at(k + 0.5), if k + 1.0 == n { z1 } else { at(k + 1.0) }]
            }));
        }
        Spacing::Fixed { spacing } => {
            let dz = f64::from(spacing);
            let m0 = ((z0 - near) / dz).floor();
            let m1 = ((z1 - near) / dz).ceil();
            let count = m1 - m0;
            if !(count <= f64::from(MAX_PLANES)) {
                return Err(PlanesError::TooManyPlanes { planes: count });
            }
            let at = |m: f64| near + m * dz;
            out.extend((0..count as u32).map(|i| {
                let m = m0 + f64::from(i);
                [at(m), at(m + 0.5), at(m + 1.0)]
            }));
        }
        Spacing::NearLight { count, core } => {
            let w = f64::from(core);
            let (v0, v1) = (((z0 - light_depth) / w).asinh(), ((z1 - light_depth) / w).asinh());
            let n = f64::from(count);
            let at = |k: f64| light_depth + w * (v0 + (v1 - v0) * (k / n)).sinh();
            out.extend((0..count).map(|k| {
                let k = f64::from(k);
                let lo = if k == 0.0 { z0 } else { at(k) };
                let hi = if k + 1.0 == n { z1 } else { at(k + 1.0) };
                [lo, at(k + 0.5).clamp(lo, hi), hi]
            }));
        }
    }
    Ok(())
}

/// One plane's constants for the weight kernels.
struct PlaneConstants {
    lo: f64,
    hi: f64,
    dz: f32,
}

/// Computes vertex weights. One is made per generation, so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Kernel {
    Zero,
    Point(PointKernel),
    /// Point weights by `shafts_model::sample_weight_f64`, for a directional light or a bounded medium.
    PointInVolumes(Light, shafts_model::Medium, Phase),
    Slab(SlabRule),
}

impl Kernel {
    fn new(view: &View, lit: &LitMedium<'_>, settings: &PlaneSettings) -> Self {
        match settings.weights {
            WeightMode::Fragment => Kernel::Zero,
            // The vectorised kernel is for a positional light in a medium that fills space.
            WeightMode::Point if lit.light.is_directional() || lit.medium.volumes.is_bounded() => {
                Kernel::PointInVolumes(*lit.light, lit.medium, lit.phase)
            }
            WeightMode::Point => Kernel::Point(PointKernel::new(view, lit)),
            WeightMode::Slab => Kernel::Slab(SlabRule::new(lit, &settings.slab)),
        }
    }
}

/// ξ·Δt (eq. 7) at a vertex, hoisted per frame. The same quantity as `shafts_model::sample_weight` with
/// `dt = Δz·t/z`, computed relative to the camera.
struct PointKernel {
    /// camera − light.
    to_camera: Vec3,
    extinction: f32,
    scattering: f32,
    radius2: f32,
    range: Option<f32>,
    phase: Phase,
}

impl PointKernel {
    fn new(view: &View, lit: &LitMedium<'_>) -> Self {
        Self {
            to_camera: (view.eye - crate::apex(lit.light).as_dvec3()).as_vec3(),
            extinction: lit.medium.extinction,
            scattering: lit.medium.scattering,
            radius2: lit.light.radius() * lit.light.radius(),
            range: lit.light.range(),
            phase: lit.phase,
        }
    }

    /// ξ·Δt for one row of vertices: column offsets `columns`, the row's `base` (forward + y·ty·up) and `ly2`
    /// (its squared length), at view depth `z` for a slab `dz` deep. One monomorphic loop per phase function.
    // `max(..).min(..)` rather than `clamp`: it maps NaN to a bound instead of passing it on.
    #[allow(clippy::manual_clamp)]
    fn row(&self, columns: &ColumnSlice<'_>, base: Vec3, ly2: f32, z: f32, dz: f32, out: &mut [f32]) {
        match self.phase {
            Phase::Nishita { k } => self.row_with(
                |c: f32| {
                    let x = ((1.0 + c.max(-1.0).min(1.0)) * 0.5).max(0.0);
                    let x2 = x * x;
                    let x4 = x2 * x2;
                    k * (1.0 + 9.0 * (x4 * x4))
                },
                columns,
                (base, ly2, z, dz),
                out,
            ),
            Phase::Isotropic => {
                let f = (1.0 / (4.0 * std::f64::consts::PI)) as f32;
                self.row_with(|_| f, columns, (base, ly2, z, dz), out)
            }
            Phase::HenyeyGreenstein { g } => {
                let (g2, four_pi) = (g * g, (4.0 * std::f64::consts::PI) as f32);
                self.row_with(
                    |c: f32| {
                        let denom = (1.0 + g2 - 2.0 * g * c.max(-1.0).min(1.0)).max(f32::EPSILON);
                        (1.0 - g2) / (four_pi * denom * denom.sqrt())
                    },
                    columns,
                    (base, ly2, z, dz),
                    out,
                )
            }
        }
    }

    /// The loop of [`PointKernel::row`], branch-free so that it vectorises: `dir` = base + column offset is the
    /// vertex's ray direction with unit forward component, `len` its length, and
    /// ξ·Δt = σ_s F(α) e^{−σ(t + r)} w(r) / max(r² + ε², 10⁻¹²) · Δz·len with t = z·len.
    #[inline(always)]
    #[allow(clippy::manual_clamp)]
    fn row_with(
        &self,
        phase: impl Fn(f32) -> f32,
        columns: &ColumnSlice<'_>,
        (base, ly2, z, dz): (Vec3, f32, f32, f32),
        out: &mut [f32],
    ) {
        let n = out.len();
        let (cx, cy, cz, cl) = (&columns.x[..n], &columns.y[..n], &columns.z[..n], &columns.l2[..n]);
        let c = self.to_camera;
        let range = self.range.unwrap_or(f32::INFINITY);
        for k in 0..n {
            let dir = Vec3::new(base.x + cx[k], base.y + cy[k], base.z + cz[k]);
            let len = (1.0 + cl[k] + ly2).sqrt();
            // light → point = (camera − light) + z dir.
            let v = c + z * dir;
            let r2 = v.length_squared();
            let r = r2.sqrt();
            let t = z * len;
            // cos α between light → point and point → camera (−dir).
            let cos_alpha = if r > 0.0 { -v.dot(dir) / (r * len) } else { 1.0 };
            let x = r / range;
            let x2 = x * x;
            let w = (1.0 - x2 * x2).max(0.0).min(1.0);
            out[k] = self.scattering * phase(cos_alpha) * exp_neg(-self.extinction * (t + r)) * (w * w)
                / (r2 + self.radius2).max(MIN_DISTANCE_SQUARED)
                * (dz * len);
        }
    }
}

/// The grid's column offsets x·tx·right and their squared lengths, as separate arrays so that row loops vectorise.
#[derive(Clone, Debug, Default)]
struct Columns {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    l2: Vec<f32>,
}

/// A run of [`Columns`].
struct ColumnSlice<'a> {
    x: &'a [f32],
    y: &'a [f32],
    z: &'a [f32],
    l2: &'a [f32],
}

impl Columns {
    fn set(&mut self, xs: &[f32], right: Vec3) {
        let tx = right.length();
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.l2] {
            v.clear();
        }
        for &x in xs {
            let offset = x * right;
            self.x.push(offset.x);
            self.y.push(offset.y);
            self.z.push(offset.z);
            self.l2.push((x * tx) * (x * tx));
        }
    }

    fn slice(&self, first: usize, count: usize) -> ColumnSlice<'_> {
        let r = first..first + count;
        ColumnSlice { x: &self.x[r.clone()], y: &self.y[r.clone()], z: &self.z[r.clone()], l2: &self.l2[r] }
    }
}

/// e^x in f32 to about 1 ulp, without branches or calls so that loops over it vectorise (Cephes' `expf`: a
/// degree-5 polynomial after reduction by ln 2, scaled by 2ᵏ through the exponent bits). Inputs are clamped to
/// [−87.3, 88]; below −87.3 (where e^x < 1.2·10⁻³⁸) it returns 0.
#[inline(always)]
#[allow(clippy::manual_clamp)]
pub(crate) fn exp_neg(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5·2²³: adding it rounds to an integer held in the low mantissa bits.
    let xc = x.max(-87.3).min(88.0);
    let t = xc * std::f32::consts::LOG2_E + MAGIC;
    let k = t - MAGIC;
    let r = xc - k * 0.693_359_4 - k * -2.121_944_4e-4;
    let mut p = 1.987_569_1e-4f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 0.166_666_65;
    p = p * r + 0.5;
    let e = p * r * r + r + 1.0;
    let scale = f32::from_bits((t.to_bits().wrapping_sub(MAGIC.to_bits()).wrapping_add(127)) << 23);
    if x < -87.3 { 0.0 } else { e * scale }
}

#[cfg(test)]
mod tests {
    use super::exp_neg;

    #[test]
    fn exp_neg_matches_the_standard_exp() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -87.0 + 87.0 * 1.02 * i as f32 / 200_000.0;
            let x = x.min(1.5);
            let exact = f64::from(x).exp();
            worst = worst.max((f64::from(exp_neg(x)) / exact - 1.0).abs());
        }
        assert!(worst < 3e-7, "relative error {worst}");
        assert_eq!(exp_neg(-90.0), 0.0);
        assert_eq!(exp_neg(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp_neg(0.0), 1.0);
    }
}
