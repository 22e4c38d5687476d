//! The generator of the sample assets: simple meshes, a small glTF writer, and the files in `assets/`.
//!
//! `cargo run -p shafts-scene --example generate_assets` writes [`generated_assets`] into `assets/`; a test checks
//! that the committed files match. The scene `.ron` files in `assets/scenes` are written by hand.

use crate::schema::MapPreset;
use crate::source::base64_encode;
use glam::{Quat, Vec2, Vec3};
use serde::Serialize;
use std::collections::BTreeMap;

/// An indexed triangle mesh under construction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Positions, metres.
    pub positions: Vec<Vec3>,
    /// Unit normals.
    pub normals: Vec<Vec3>,
    /// Texture coordinates.
    pub uvs: Vec<Vec2>,
    /// Three per triangle, counter-clockwise seen from the front.
    pub indices: Vec<u32>,
}

impl MeshData {
    fn vertex(&mut self, p: Vec3, n: Vec3, uv: Vec2) -> u32 {
        self.positions.push(p);
        self.normals.push(n);
        self.uvs.push(uv);
        (self.positions.len() - 1) as u32
    }

    /// A triangle, flipped if needed so that its front faces `outward`; degenerate triangles are dropped.
    fn triangle(&mut self, a: u32, b: u32, c: u32, outward: Vec3) {
        let [pa, pb, pc] = [a, b, c].map(|i| self.positions[i as usize]);
        let n = (pb - pa).cross(pc - pa);
        if n.length_squared() < 1e-14 {
            return;
        }
        if n.dot(outward) >= 0.0 { self.indices.extend([a, b, c]) } else { self.indices.extend([a, c, b]) }
    }

    /// A flat quad with corners in order around it.
    fn quad(&mut self, corners: [Vec3; 4], normal: Vec3, uvs: [Vec2; 4]) {
        let v: Vec<u32> = corners.iter().zip(uvs).map(|(p, uv)| self.vertex(*p, normal, uv)).collect();
        self.triangle(v[0], v[1], v[2], normal);
        self.triangle(v[0], v[2], v[3], normal);
    }

    /// A horizontal plane at y = 0, `size_x` × `size_z`, centred on the origin, facing +Y, with texture
    /// coordinates repeating `uv_repeat` times across.
    pub fn plane(size_x: f32, size_z: f32, uv_repeat: f32) -> Self {
        let (x, z) = (0.5 * size_x, 0.5 * size_z);
        let mut m = Self::default();
        m.quad(
            [Vec3::new(-x, 0.0, -z), Vec3::new(x, 0.0, -z), Vec3::new(x, 0.0, z), Vec3::new(-x, 0.0, z)],
            Vec3::Y,
            [Vec2::ZERO, Vec2::new(uv_repeat, 0.0), Vec2::splat(uv_repeat), Vec2::new(0.0, uv_repeat)],
        );
        m
    }

    /// An axis-aligned box centred on `centre` with half-extents `half`.
    pub fn cuboid(centre: Vec3, half: Vec3) -> Self {
        let mut m = Self::default();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let (u, v) = (Vec3::AXES[(axis + 1) % 3], Vec3::AXES[(axis + 2) % 3]);
                let c = centre + n * half;
                let (du, dv) = (u * half, v * half);
                m.quad(
                    [c - du - dv, c + du - dv, c + du + dv, c - du + dv],
                    n,
                    [Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::ZERO],
                );
            }
        }
        m
    }

    /// A UV sphere of `radius` about `centre`, smooth-shaded.
    pub fn sphere(centre: Vec3, radius: f32, segments: u32, rings: u32) -> Self {
        let (segments, rings) = (segments.max(3), rings.max(2));
        let mut m = Self::default();
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let phi = std::f32::consts::TAU * s as f32 / segments as f32;
                let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
                m.vertex(centre + radius * n, n, Vec2::new(s as f32 / segments as f32, r as f32 / rings as f32));
            }
        }
        let row = segments + 1;
        for r in 0..rings {
            for s in 0..segments {
                let (a, b, c, d) = (r * row + s, r * row + s + 1, (r + 1) * row + s + 1, (r + 1) * row + s);
                let outward = m.positions[a as usize] + m.positions[c as usize] - 2.0 * centre;
                m.triangle(a, b, c, outward);
                m.triangle(a, c, d, outward);
            }
        }
        m
    }

    /// A vertical cylinder standing on `base`, with caps; flat caps, smooth sides.
    pub fn cylinder(base: Vec3, radius: f32, height: f32, segments: u32) -> Self {
        let segments = segments.max(3);
        let mut m = Self::default();
        for s in 0..segments {
            let a0 = std::f32::consts::TAU * s as f32 / segments as f32;
            let a1 = std::f32::consts::TAU * (s + 1) as f32 / segments as f32;
            let (n0, n1) = (Vec3::new(a0.cos(), 0.0, a0.sin()), Vec3::new(a1.cos(), 0.0, a1.sin()));
            let (u0, u1) = (s as f32 / segments as f32, (s + 1) as f32 / segments as f32);
            let up = Vec3::Y * height;
            let i = [
                m.vertex(base + radius * n0, n0, Vec2::new(u0, 1.0)),
                m.vertex(base + radius * n1, n1, Vec2::new(u1, 1.0)),
                m.vertex(base + radius * n1 + up, n1, Vec2::new(u1, 0.0)),
                m.vertex(base + radius * n0 + up, n0, Vec2::new(u0, 0.0)),
            ];
            let outward = n0 + n1;
            m.triangle(i[0], i[1], i[2], outward);
            m.triangle(i[0], i[2], i[3], outward);
            for (y, n) in [(0.0, Vec3::NEG_Y), (height, Vec3::Y)] {
                let c = m.vertex(base + Vec3::Y * y, n, Vec2::splat(0.5));
                let p0 = m.vertex(
                    base + radius * n0 + Vec3::Y * y,
                    n,
                    Vec2::new(0.5 + 0.5 * a0.cos(), 0.5 + 0.5 * a0.sin()),
                );
                let p1 = m.vertex(
                    base + radius * n1 + Vec3::Y * y,
                    n,
                    Vec2::new(0.5 + 0.5 * a1.cos(), 0.5 + 0.5 * a1.sin()),
                );
                m.triangle(c, p0, p1, n);
            }
        }
        m
    }
}

/// A node to write: a mesh, camera or light placed by a transform.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeSpec {
    /// The node's name.
    pub name: String,
    /// Index of a mesh added with [`GltfBuilder::mesh`].
    pub mesh: Option<usize>,
    /// Index of a camera added with [`GltfBuilder::camera`].
    pub camera: Option<usize>,
    /// Index of a light added with [`GltfBuilder::spot_light`] or [`GltfBuilder::point_light`].
    pub light: Option<usize>,
    /// Translation.
    pub translation: Vec3,
    /// Rotation.
    pub rotation: Quat,
}

/// Writes small glTF files: meshes with base-colour materials (optionally a PNG texture), cameras and
/// `KHR_lights_punctual` lights, in one scene, with one buffer.
#[derive(Debug, Default)]
pub struct GltfBuilder {
    buffer: Vec<u8>,
    views: Vec<ViewJ>,
    accessors: Vec<AccessorJ>,
    meshes: Vec<MeshJ>,
    materials: Vec<MaterialJ>,
    textures: Vec<TextureJ>,
    images: Vec<ImageJ>,
    nodes: Vec<NodeJ>,
    cameras: Vec<CameraJ>,
    lights: Vec<LightJ>,
}

impl GltfBuilder {
    /// An empty file.
    pub fn new() -> Self {
        Self::default()
    }

    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.buffer.len().is_multiple_of(4) {
            self.buffer.push(0);
        }
        self.views.push(ViewJ { buffer: 0, byte_offset: self.buffer.len(), byte_length: bytes.len(), target });
        self.buffer.extend_from_slice(bytes);
        self.views.len() - 1
    }

    fn float_accessor<const N: usize>(&mut self, data: &[[f32; N]], ty: &'static str, bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34962));
        let (min, max) = if bounds {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for v in data {
                for k in 0..N {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            (Some(lo.to_vec()), Some(hi.to_vec()))
        } else {
            (None, None)
        };
        self.accessors.push(AccessorJ { buffer_view: view, component_type: 5126, count: data.len(), ty, min, max });
        self.accessors.len() - 1
    }

    /// Adds a material; `texture_png` is embedded in the buffer as the base-colour texture.
    pub fn material(&mut self, name: &str, base_color: [f32; 4], texture_png: Option<&[u8]>) -> usize {
        let base_color_texture = texture_png.map(|png| {
            let view = self.view(png, None);
            self.images.push(ImageJ { name: format!("{name} texture"), buffer_view: view, mime_type: "image/png" });
            self.textures.push(TextureJ { source: self.images.len() - 1 });
            TextureInfoJ { index: self.textures.len() - 1 }
        });
        self.materials.push(MaterialJ {
            name: name.to_string(),
            pbr_metallic_roughness: PbrJ {
                base_color_factor: base_color,
                base_color_texture,
                metallic_factor: 0.0,
                roughness_factor: 1.0,
            },
            emissive_factor: [0.0; 3],
            emissive_texture: None,
        });
        self.materials.len() - 1
    }

    /// Embeds `png` as a material's emissive texture (on the base colour's texture coordinates); an index past
    /// the materials is ignored.
    pub fn set_emissive_texture(&mut self, material: usize, png: &[u8]) {
        if material >= self.materials.len() {
            return;
        }
        let view = self.view(png, None);
        self.images.push(ImageJ { name: format!("emissive {material}"), buffer_view: view, mime_type: "image/png" });
        self.textures.push(TextureJ { source: self.images.len() - 1 });
        self.materials[material].emissive_texture = Some(TextureInfoJ { index: self.textures.len() - 1 });
    }

    /// Sets a material's metallic and roughness factors (by default a rough dielectric: 0 and 1) and its emissive
    /// factor (by default black). An index past the materials is ignored.
    pub fn set_surface(&mut self, material: usize, metallic: f32, roughness: f32, emissive: [f32; 3]) {
        if let Some(m) = self.materials.get_mut(material) {
            m.pbr_metallic_roughness.metallic_factor = metallic;
            m.pbr_metallic_roughness.roughness_factor = roughness;
            m.emissive_factor = emissive;
        }
    }

    /// Adds a mesh with one triangle primitive.
    pub fn mesh(&mut self, name: &str, data: &MeshData, material: usize) -> usize {
        let positions: Vec<[f32; 3]> = data.positions.iter().map(|p| p.to_array()).collect();
        let normals: Vec<[f32; 3]> = data.normals.iter().map(|p| p.to_array()).collect();
        let uvs: Vec<[f32; 2]> = data.uvs.iter().map(|p| p.to_array()).collect();
        let mut attributes = BTreeMap::new();
        attributes.insert("POSITION", self.float_accessor(&positions, "VEC3", true));
        attributes.insert("NORMAL", self.float_accessor(&normals, "VEC3", false));
        attributes.insert("TEXCOORD_0", self.float_accessor(&uvs, "VEC2", false));
        let (bytes, component_type): (Vec<u8>, u32) = if data.positions.len() <= usize::from(u16::MAX) {
            (data.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), 5123)
        } else {
            (data.indices.iter().flat_map(|i| i.to_le_bytes()).collect(), 5125)
        };
        let view = self.view(&bytes, Some(34963));
        self.accessors.push(AccessorJ {
            buffer_view: view,
            component_type,
            count: data.indices.len(),
            ty: "SCALAR",
            min: None,
            max: None,
        });
        let indices = self.accessors.len() - 1;
        self.meshes
            .push(MeshJ { name: name.to_string(), primitives: vec![PrimitiveJ { attributes, indices, material }] });
        self.meshes.len() - 1
    }

    /// Adds a perspective camera.
    pub fn camera(&mut self, name: &str, yfov_radians: f32, znear: f32, zfar: f32) -> usize {
        self.cameras.push(CameraJ {
            name: name.to_string(),
            ty: "perspective",
            perspective: PerspectiveJ { yfov: yfov_radians, znear, zfar },
        });
        self.cameras.len() - 1
    }

    /// Adds a spot light (candela, half-angles in radians).
    pub fn spot_light(&mut self, name: &str, intensity: f32, color: [f32; 3], inner: f32, outer: f32) -> usize {
        self.lights.push(LightJ {
            name: name.to_string(),
            ty: "spot",
            intensity,
            color,
            spot: Some(SpotJ { inner_cone_angle: inner, outer_cone_angle: outer }),
        });
        self.lights.len() - 1
    }

    /// Adds a point light (candela).
    pub fn point_light(&mut self, name: &str, intensity: f32, color: [f32; 3]) -> usize {
        self.lights.push(LightJ { name: name.to_string(), ty: "point", intensity, color, spot: None });
        self.lights.len() - 1
    }

    /// Adds a directional light (lux), shining down its node's −Z.
    pub fn directional_light(&mut self, name: &str, illuminance: f32, color: [f32; 3]) -> usize {
        self.lights.push(LightJ {
            name: name.to_string(),
            ty: "directional",
            intensity: illuminance,
            color,
            spot: None,
        });
        self.lights.len() - 1
    }

    /// Adds a node at the scene's root.
    pub fn node(&mut self, spec: NodeSpec) -> usize {
        let rotation = (spec.rotation != Quat::IDENTITY).then(|| spec.rotation.normalize().to_array());
        let translation = (spec.translation != Vec3::ZERO).then(|| spec.translation.to_array());
        self.nodes.push(NodeJ {
            name: spec.name,
            mesh: spec.mesh,
            camera: spec.camera,
            translation,
            rotation,
            extensions: spec.light.map(|light| NodeExtJ { khr_lights_punctual: NodeLightJ { light } }),
        });
        self.nodes.len() - 1
    }

    fn root(&self, uri: Option<String>) -> RootJ<'_> {
        RootJ {
            asset: AssetJ { version: "2.0", generator: "shafts-scene generate" },
            extensions_used: if self.lights.is_empty() { vec![] } else { vec!["KHR_lights_punctual"] },
            scene: 0,
            scenes: vec![SceneJ { nodes: (0..self.nodes.len()).collect() }],
            nodes: &self.nodes,
            meshes: &self.meshes,
            materials: &self.materials,
            textures: &self.textures,
            images: &self.images,
            cameras: &self.cameras,
            accessors: &self.accessors,
            buffer_views: &self.views,
            buffers: vec![BufferJ { byte_length: self.buffer.len(), uri }],
            extensions: (!self.lights.is_empty())
                .then_some(RootExtJ { khr_lights_punctual: RootLightsJ { lights: &self.lights } }),
        }
    }

    /// The file as `.gltf` JSON with the buffer embedded as a base64 data URI.
    pub fn to_gltf(&self) -> String {
        let uri = format!("data:application/octet-stream;base64,{}", base64_encode(&self.buffer));
        // Serialising these plain structs cannot fail.
        let mut json = ::gltf::json::serialize::to_string_pretty(&self.root(Some(uri))).unwrap_or_default();
        json.push('\n');
        json
    }

    /// The file as binary `.glb`.
    pub fn to_glb(&self) -> Vec<u8> {
        let mut json = ::gltf::json::serialize::to_vec(&self.root(None)).unwrap_or_default();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = self.buffer.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct RootJ<'a> {
    asset: AssetJ,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    extensions_used: Vec<&'static str>,
    scene: usize,
    scenes: Vec<SceneJ>,
    nodes: &'a [NodeJ],
    meshes: &'a [MeshJ],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    materials: &'a [MaterialJ],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    textures: &'a [TextureJ],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    images: &'a [ImageJ],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    cameras: &'a [CameraJ],
    accessors: &'a [AccessorJ],
    buffer_views: &'a [ViewJ],
    buffers: Vec<BufferJ>,
    #[serde(skip_serializing_if = "Option::is_none")]
    extensions: Option<RootExtJ<'a>>,
}

#[derive(Serialize)]
struct AssetJ {
    version: &'static str,
    generator: &'static str,
}

#[derive(Serialize)]
struct SceneJ {
    nodes: Vec<usize>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct NodeJ {
    name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    mesh: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    camera: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    translation: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotation: Option<[f32; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    extensions: Option<NodeExtJ>,
}

#[derive(Debug, Serialize)]
struct NodeExtJ {
    #[serde(rename = "KHR_lights_punctual")]
    khr_lights_punctual: NodeLightJ,
}

#[derive(Debug, Serialize)]
struct NodeLightJ {
    light: usize,
}

#[derive(Serialize)]
struct RootExtJ<'a> {
    #[serde(rename = "KHR_lights_punctual")]
    khr_lights_punctual: RootLightsJ<'a>,
}

#[derive(Serialize)]
struct RootLightsJ<'a> {
    lights: &'a [LightJ],
}

#[derive(Debug, Serialize)]
struct LightJ {
    name: String,
    #[serde(rename = "type")]
    ty: &'static str,
    intensity: f32,
    color: [f32; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    spot: Option<SpotJ>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct SpotJ {
    inner_cone_angle: f32,
    outer_cone_angle: f32,
}

#[derive(Debug, Serialize)]
struct CameraJ {
    name: String,
    #[serde(rename = "type")]
    ty: &'static str,
    perspective: PerspectiveJ,
}

#[derive(Debug, Serialize)]
struct PerspectiveJ {
    yfov: f32,
    znear: f32,
    zfar: f32,
}

#[derive(Debug, Serialize)]
struct MeshJ {
    name: String,
    primitives: Vec<PrimitiveJ>,
}

#[derive(Debug, Serialize)]
struct PrimitiveJ {
    attributes: BTreeMap<&'static str, usize>,
    indices: usize,
    material: usize,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct MaterialJ {
    name: String,
    pbr_metallic_roughness: PbrJ,
    #[serde(skip_serializing_if = "is_black")]
    emissive_factor: [f32; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    emissive_texture: Option<TextureInfoJ>,
}

fn is_black(c: &[f32; 3]) -> bool {
    *c == [0.0; 3]
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct PbrJ {
    base_color_factor: [f32; 4],
    #[serde(skip_serializing_if = "Option::is_none")]
    base_color_texture: Option<TextureInfoJ>,
    metallic_factor: f32,
    roughness_factor: f32,
}

#[derive(Debug, Serialize)]
struct TextureInfoJ {
    index: usize,
}

#[derive(Debug, Serialize)]
struct TextureJ {
    source: usize,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct ImageJ {
    name: String,
    buffer_view: usize,
    mime_type: &'static str,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct AccessorJ {
    buffer_view: usize,
    component_type: u32,
    count: usize,
    #[serde(rename = "type")]
    ty: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    min: Option<Vec<f32>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max: Option<Vec<f32>>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct ViewJ {
    buffer: usize,
    byte_offset: usize,
    byte_length: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    target: Option<u32>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct BufferJ {
    byte_length: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    uri: Option<String>,
}

/// A grey checkerboard PNG, `cells` × `cells` squares of `cell` texels.
pub fn checker_png(cells: u32, cell: u32) -> Vec<u8> {
    let n = cells * cell;
    let mut data = Vec::with_capacity((n * n * 3) as usize);
    for y in 0..n {
        for x in 0..n {
            let v = if ((x / cell) + (y / cell)).is_multiple_of(2) { 214 } else { 150 };
            data.extend([v, v, v]);
        }
    }
    // Encoding an in-memory RGB8 image of the stated size cannot fail.
    crate::image_file::encode_png(&data, n, n, image::ExtendedColorType::Rgb8).unwrap_or_default()
}

/// Where the stage's key light is, and its cone: the occluder sits in this beam.
pub const STAGE_LIGHT_POSITION: Vec3 = Vec3::new(0.0, 5.0, 0.0);

/// The stage: a 12 m × 12 m checkered floor, a back wall, four pillars, and a statue (pedestal, body, arms and
/// head) under a spot light at (0, 5, 0) pointing down with a 30° outer half-angle, plus a dim point light and a
/// camera at (0, 1.6, 7) looking at (0, 2, 0).
pub fn stage() -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let floor_mat = b.material("floor", [0.8, 0.8, 0.8, 1.0], Some(&checker_png(8, 8)));
    let wall_mat = b.material("wall", [0.55, 0.5, 0.45, 1.0], None);
    let stone_mat = b.material("stone", [0.7, 0.68, 0.62, 1.0], None);
    let statue_mat = b.material("statue", [0.85, 0.82, 0.75, 1.0], None);
    let place = |b: &mut GltfBuilder, name: &str, data: MeshData, material: usize| {
        let mesh = b.mesh(name, &data, material);
        b.node(NodeSpec { name: name.to_string(), mesh: Some(mesh), ..NodeSpec::default() })
    };
    place(&mut b, "floor", MeshData::plane(12.0, 12.0, 6.0), floor_mat);
    place(&mut b, "back wall", MeshData::cuboid(Vec3::new(0.0, 3.0, -4.1), Vec3::new(6.0, 3.0, 0.1)), wall_mat);
    for (i, (x, z)) in [(-3.0, -2.5), (3.0, -2.5), (-3.0, 1.5), (3.0, 1.5)].into_iter().enumerate() {
        let pillar = MeshData::cylinder(Vec3::new(x, 0.0, z), 0.25, 4.5, 24);
        place(&mut b, &format!("pillar {}", i + 1), pillar, stone_mat);
    }
    place(&mut b, "statue pedestal", MeshData::cuboid(Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.4, 0.5, 0.4)), stone_mat);
    place(&mut b, "statue body", MeshData::cylinder(Vec3::new(0.0, 1.0, 0.0), 0.22, 1.0, 24), statue_mat);
    place(&mut b, "statue arms", MeshData::cuboid(Vec3::new(0.0, 1.75, 0.0), Vec3::new(0.55, 0.07, 0.07)), statue_mat);
    place(&mut b, "statue head", MeshData::sphere(Vec3::new(0.0, 2.3, 0.0), 0.3, 24, 12), statue_mat);

    let key = b.spot_light("key", 100.0, [1.0, 0.95, 0.85], 24f32.to_radians(), 30f32.to_radians());
    b.node(NodeSpec {
        name: "key light".into(),
        light: Some(key),
        translation: STAGE_LIGHT_POSITION,
        rotation: Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        ..NodeSpec::default()
    });
    let fill = b.point_light("fill", 5.0, [0.6, 0.7, 1.0]);
    b.node(NodeSpec {
        name: "fill light".into(),
        light: Some(fill),
        translation: Vec3::new(-3.5, 3.0, 3.0),
        ..NodeSpec::default()
    });
    let camera = b.camera("view", 45f32.to_radians(), 0.05, 100.0);
    let eye = Vec3::new(0.0, 1.6, 7.0);
    b.node(NodeSpec {
        name: "camera".into(),
        camera: Some(camera),
        translation: eye,
        rotation: shafts_model::light::orientation_towards(Vec3::new(0.0, 2.0, 0.0) - eye),
        ..NodeSpec::default()
    });
    b
}

/// The room of the sun-through-windows scene: inside x, z ∈ [−4, 4], y ∈ [0, 3], with a floor, a ceiling, walls
/// 0.2 m thick on the west (x = −4), north (z = −4) and east (x = 4) sides, the south side open, two window
/// openings 1 m wide and 1.2 m high (sills at 1 m) in the west wall at z ∈ [−2.5, −1.5] and [0.5, 1.5], and a
/// table in the room.
pub fn room() -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let floor_mat = b.material("floor", [0.7, 0.65, 0.6, 1.0], Some(&checker_png(8, 8)));
    let wall_mat = b.material("plaster", [0.8, 0.78, 0.74, 1.0], None);
    let wood_mat = b.material("wood", [0.5, 0.35, 0.2, 1.0], None);
    let place = |b: &mut GltfBuilder, name: &str, data: MeshData, material: usize| {
        let mesh = b.mesh(name, &data, material);
        b.node(NodeSpec { name: name.to_string(), mesh: Some(mesh), ..NodeSpec::default() })
    };
    // A box from its corners.
    let block = |lo: Vec3, hi: Vec3| MeshData::cuboid(0.5 * (lo + hi), 0.5 * (hi - lo));
    place(&mut b, "floor", MeshData::plane(8.4, 8.4, 4.0), floor_mat);
    place(&mut b, "ceiling", block(Vec3::new(-4.2, 3.0, -4.2), Vec3::new(4.2, 3.2, 4.0)), wall_mat);
    place(&mut b, "north wall", block(Vec3::new(-4.2, 0.0, -4.2), Vec3::new(4.2, 3.0, -4.0)), wall_mat);
    place(&mut b, "east wall", block(Vec3::new(4.0, 0.0, -4.0), Vec3::new(4.2, 3.0, 4.0)), wall_mat);
    // The west wall around its two openings.
    let (x0, x1) = (-4.2, -4.0);
    place(&mut b, "west wall below", block(Vec3::new(x0, 0.0, -4.0), Vec3::new(x1, 1.0, 4.0)), wall_mat);
    place(&mut b, "west wall above", block(Vec3::new(x0, 2.2, -4.0), Vec3::new(x1, 3.0, 4.0)), wall_mat);
    for (i, (z0, z1)) in [(-4.0, -2.5), (-1.5, 0.5), (1.5, 4.0)].into_iter().enumerate() {
        let pier = block(Vec3::new(x0, 1.0, z0), Vec3::new(x1, 2.2, z1));
        place(&mut b, &format!("west wall pier {}", i + 1), pier, wall_mat);
    }
    place(&mut b, "table top", block(Vec3::new(0.0, 0.75, -1.0), Vec3::new(1.6, 0.82, 0.2)), wood_mat);
    for (i, (x, z)) in [(0.1, -0.9), (1.5, -0.9), (0.1, 0.1), (1.5, 0.1)].into_iter().enumerate() {
        place(
            &mut b,
            &format!("table leg {}", i + 1),
            MeshData::cylinder(Vec3::new(x, 0.0, z), 0.04, 0.75, 12),
            wood_mat,
        );
    }
    b
}

/// A plain 10 m × 10 m floor at y = 0.
pub fn floor() -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let mat = b.material("floor", [0.8, 0.8, 0.8, 1.0], None);
    let mesh = b.mesh("floor", &MeshData::plane(10.0, 10.0, 1.0), mat);
    b.node(NodeSpec { name: "floor".into(), mesh: Some(mesh), ..NodeSpec::default() });
    b
}

/// A sphere of radius 0.5 at the origin (the benchmark's occluder, placed by its scene's transform).
pub fn sphere() -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let mat = b.material("sphere", [0.9, 0.9, 0.9, 1.0], None);
    let mesh = b.mesh("sphere", &MeshData::sphere(Vec3::ZERO, 0.5, 32, 16), mat);
    b.node(NodeSpec { name: "sphere".into(), mesh: Some(mesh), ..NodeSpec::default() });
    b
}

/// The three illumination maps of the paper's Figure 4, as presets: smooth (good), a window gobo (reasonable) and a
/// fine checkerboard (bad: it aliases). Names are the files' stems in `assets/maps`.
pub fn figure4_maps() -> [(&'static str, MapPreset); 3] {
    [
        ("smooth", MapPreset::SmoothRadial),
        ("medium", MapPreset::Window { panes_x: 3, panes_y: 3, bar_width: 0.06, softness: 0.01 }),
        ("high-frequency", MapPreset::HighFrequency { cells: 32 }),
    ]
}

/// The resolution of the generated map files.
pub const MAP_RESOLUTION: u32 = 256;

/// A made-up narrow downlight in LM-63-2002 form: I(γ) = 1500 cos⁸γ cd, rotationally symmetric, to γ = 90°.
pub fn downlight_ies() -> String {
    let angles: Vec<f64> = (0..=36).map(|i| 2.5 * f64::from(i)).collect();
    let candela: Vec<String> = angles.iter().map(|g| format!("{:.2}", 1500.0 * g.to_radians().cos().powi(8))).collect();
    let angle_text: Vec<String> = angles.iter().map(|g| format!("{g}")).collect();
    format!(
        "IESNA:LM-63-2002\n[TEST] shafts-scene generated profile\n[MANUFAC] shafts\n[LUMINAIRE] narrow downlight, \
         1500 cos^8 cd\n[ISSUEDATE] 2025-01-01\nTILT=NONE\n1 -1 1.0 {} 1 1 2 0.1 0.1 0.0\n1.0 1.0 20\n{}\n0\n{}\n",
        angles.len(),
        angle_text.join(" "),
        candela.join(" ")
    )
}

/// Every generated asset: its path under `assets/` and its bytes.
pub fn generated_assets() -> Vec<(String, Vec<u8>)> {
    let mut out = vec![
        ("gltf/stage.gltf".to_string(), stage().to_gltf().into_bytes()),
        ("gltf/floor.gltf".to_string(), floor().to_gltf().into_bytes()),
        ("gltf/sphere.gltf".to_string(), sphere().to_gltf().into_bytes()),
        ("gltf/room.gltf".to_string(), room().to_gltf().into_bytes()),
        ("ies/downlight.ies".to_string(), downlight_ies().into_bytes()),
    ];
    for (name, preset) in figure4_maps() {
        let map = crate::maps::preset(&preset, MAP_RESOLUTION);
        // Encoding a valid in-memory map as PNG cannot fail.
        let png = crate::maps::encode_png(&map).unwrap_or_default();
        out.push((format!("maps/{name}.png"), png));
    }
    out
}
