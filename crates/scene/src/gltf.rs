//! glTF 2.0 import (`.gltf` with external or embedded buffers, and `.glb`), with the `gltf` crate.
//!
//! # What is imported
//!
//! - **Meshes**: each triangle primitive becomes a [`Mesh`] in its local space, with positions, normals, the
//!   texture coordinates its base-colour texture uses, and `u32` indices. Strips and fans are converted to lists;
//!   missing indices are generated; missing normals are replaced by flat normals (the vertices are unwelded so each
//!   triangle has its own). Any accessor component type is accepted and converted to f32 (with `normalized`
//!   honoured), and sparse accessors are applied.
//! - **Node transforms**: the default scene (else the first; else every root node) is walked from its roots, and
//!   each placement of a mesh is a [`MeshInstance`] with its world matrix.
//! - **Materials**: the base-colour factor (linear RGBA) and texture, the metallic and roughness factors, the
//!   emissive factor (times `KHR_materials_emissive_strength`) and texture, and `doubleSided`.
//! - **Textures**: the images base-colour and emissive textures use, decoded to RGBA8. The colour channels stay **sRGB-encoded**
//!   as glTF stores them (upload as `Rgba8UnormSrgb`; [`Texture::linear_rgba`] decodes one texel); alpha is linear.
//! - **Cameras**: perspective cameras, as scene [`Camera`]s in world space (the node's rotation; scale is dropped).
//! - **Lights**: `KHR_lights_punctual` spot and point lights, as scene [`LightSettings`] in world space, with
//!   candela and cone half-angles carried over (converted to the scene file's degrees).
//!
//! # What is not (each gives a [`Warning`], never an error)
//!
//! Animations (the rest pose is used); skins (drawn unskinned); morph targets (the base shape); points and lines
//! (skipped); orthographic cameras (skipped);
//! scenes other than the default; vertex colours; metallic-roughness, normal and occlusion textures (the factors
//! and the vertex normals are used); alpha modes other than opaque (drawn opaque); texture samplers other than
//! linear filtering with repeat; every extension but `KHR_lights_punctual` and `KHR_materials_emissive_strength` (a
//! required one is
//! still reported as a warning, and the import goes on without it). Light cones of 90° or wider are narrowed to just
//! under 90°, the model's limit, with a warning.
//!
//! # Errors
//!
//! Missing files, malformed JSON (with its line:column), glTF validation failures (with the JSON path of the field),
//! truncated buffers, accessors that reach outside their buffers, out-of-range indices, non-finite transforms and
//! positions, and undecodable texture images are all errors; none panics.

use crate::LoadOptions;
use crate::error::{AssetKind, Location, Position, SceneError, Warning, WarningKind};
use crate::schema::{Aim, Camera, LightKind, LightSettings};
use crate::source::{AssetSource, FileSystem, base64_decode, percent_decode, resolve};
use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::Mode;
use ::gltf::{Accessor, Document, Semantic};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use std::path::{Path, PathBuf};

/// The most elements one accessor may hold (16 Mi), so that a small file cannot demand a huge allocation.
pub const MAX_ACCESSOR_ELEMENTS: usize = 1 << 24;

/// A triangle mesh in its local space.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The glTF mesh's name and primitive index, e.g. `pillar#0`.
    pub name: String,
    /// Vertex positions, metres.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<Vec3>,
    /// Texture coordinates for the base-colour and emissive textures, one per position; empty when the material has
    /// neither.
    pub tex_coords: Vec<Vec2>,
    /// Three indices per triangle, counter-clockwise front faces.
    pub indices: Vec<u32>,
    /// Index into the materials; `None` for glTF's default material (white, single-sided).
    pub material: Option<usize>,
}

impl Mesh {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

/// One placement of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshInstance {
    /// Index into the meshes.
    pub mesh: usize,
    /// Local to world space (column vectors).
    pub world_from_local: Mat4,
    /// The glTF node's name, or `node N`.
    pub node: String,
}

impl MeshInstance {
    /// The matrix that takes local normals to world space: the inverse transpose of the upper 3×3.
    pub fn normal_matrix(&self) -> Mat3 {
        Mat3::from_mat4(self.world_from_local).inverse().transpose()
    }
}

/// A material: glTF's metallic-roughness model (as [`shafts_model::surface`] shades it) with emission.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The glTF name, or `material N`.
    pub name: String,
    /// Linear RGBA factor.
    pub base_color_factor: Vec4,
    /// Index into the textures, multiplied with the factor.
    pub base_color_texture: Option<usize>,
    /// Metallic factor, in [0, 1].
    pub metallic: f32,
    /// Perceptual roughness factor, in [0, 1].
    pub roughness: f32,
    /// Emitted radiance, linear RGB: `emissiveFactor` × `KHR_materials_emissive_strength`, in cd/m² as the
    /// lights' candela imply.
    pub emissive_factor: Vec3,
    /// Index into the textures, multiplied with the emissive factor; it uses the base colour's texture
    /// coordinates.
    pub emissive_texture: Option<usize>,
    /// Whether back faces are drawn too.
    pub double_sided: bool,
}

impl Material {
    /// The material as [`shafts_model::surface`] shades it (the base colour's alpha is dropped: surfaces are opaque).
    pub fn surface(&self) -> shafts_model::SurfaceMaterial {
        let c = self.base_color_factor;
        shafts_model::SurfaceMaterial {
            base_color: [c.x, c.y, c.z],
            metallic: self.metallic,
            roughness: self.roughness,
            emissive: self.emissive_factor.to_array(),
        }
    }
}

/// A decoded texture image.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// The glTF image's name, or `image N`.
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// RGBA8 texels row by row from the top-left: sRGB-encoded colour, linear alpha.
    pub rgba8: Vec<u8>,
}

impl Texture {
    /// The texel at (x, y), colour decoded to linear (alpha as stored, over 255); `None` outside the image.
    pub fn linear_rgba(&self, x: u32, y: u32) -> Option<Vec4> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        let p = self.rgba8.get(i..i + 4)?;
        let c = |v: u8| crate::maps::srgb_to_linear(f32::from(v) / 255.0);
        Some(Vec4::new(c(p[0]), c(p[1]), c(p[2]), f32::from(p[3]) / 255.0))
    }
}

/// A glTF camera.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCamera {
    /// The camera's name, or its node's.
    pub name: String,
    /// As a scene camera, in the file's world space.
    pub camera: Camera,
    /// The aspect ratio the file asks for, if any.
    pub aspect_ratio: Option<f32>,
}

/// A glTF `KHR_lights_punctual` light.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfLight {
    /// The light as scene settings, in the file's world space (default volumetric settings).
    pub settings: LightSettings,
    /// The index of the light in the file's `KHR_lights_punctual` list.
    pub index: usize,
}

/// Everything imported from one glTF file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImportedGltf {
    /// Triangle meshes, one per glTF triangle primitive that some node places.
    pub meshes: Vec<Mesh>,
    /// Where the meshes are.
    pub instances: Vec<MeshInstance>,
    /// Materials, indexed by [`Mesh::material`].
    pub materials: Vec<Material>,
    /// Base-colour and emissive textures, indexed by [`Material::base_color_texture`] and
    /// [`Material::emissive_texture`].
    pub textures: Vec<Texture>,
    /// Perspective cameras.
    pub cameras: Vec<GltfCamera>,
    /// Spot and point lights.
    pub lights: Vec<GltfLight>,
}

/// Reads a `.gltf` or `.glb` file from disk, with default limits.
pub fn read(path: &Path) -> Result<(ImportedGltf, Vec<Warning>), SceneError> {
    read_with(path, &FileSystem, &LoadOptions::default())
}

/// Reads a `.gltf` or `.glb` file through `source`.
pub fn read_with(
    path: &Path,
    source: &dyn AssetSource,
    options: &LoadOptions,
) -> Result<(ImportedGltf, Vec<Warning>), SceneError> {
    let bytes = source.read(path, options.max_file_bytes).map_err(|e| SceneError::read(path, e))?;
    import(&bytes, path, source, options)
}

/// Imports a glTF file's bytes (JSON or binary). External buffers and images are read through `source`, relative
/// to `path`, which also names the file in errors and warnings.
pub fn import(
    bytes: &[u8],
    path: &Path,
    source: &dyn AssetSource,
    options: &LoadOptions,
) -> Result<(ImportedGltf, Vec<Warning>), SceneError> {
    let gltf = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| parse_error(path, e))?;
    let blob = gltf.blob;
    let json = gltf.document.into_json();
    precheck(&json, path)?;
    let document = Document::from_json(json).map_err(|e| parse_error(path, e))?;
    let mut cx = Importer {
        path,
        source,
        options,
        doc: &document,
        buffers: Vec::new(),
        warnings: Vec::new(),
        out: ImportedGltf::default(),
        mesh_of_primitive: Vec::new(),
        texture_of_image: Vec::new(),
    };
    cx.load_buffers(blob.as_deref())?;
    cx.check_features();
    cx.load_materials()?;
    cx.walk_nodes()?;
    Ok((cx.out, cx.warnings))
}

/// Checks what gltf-json's own validation indexes without checking (found by fuzzing: a POSITION attribute that
/// names a missing accessor panics inside `gltf_json::mesh`), before that validation runs.
fn precheck(json: &::gltf::json::Root, path: &Path) -> Result<(), SceneError> {
    use ::gltf::json::validation::Checked;
    let positions = Checked::Valid(::gltf::json::mesh::Semantic::Positions);
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(index) = primitive.attributes.get(&positions)
                && index.value() >= json.accessors.len()
            {
                let field = format!("meshes[{m}].primitives[{p}].attributes.POSITION");
                let message = format!("invalid glTF: {field}: Index out of bounds");
                return Err(SceneError::asset(AssetKind::Gltf, Location::file(path).field(field), message));
            }
        }
    }
    Ok(())
}

fn parse_error(path: &Path, e: ::gltf::Error) -> SceneError {
    let mut location = Location::file(path);
    let message = match e {
        ::gltf::Error::Deserialize(json) => {
            if json.line() > 0 {
                location = location.at(Position { line: json.line(), column: json.column().max(1) });
            }
            format!("malformed glTF JSON: {json}")
        }
        ::gltf::Error::Validation(errors) => {
            if let Some((p, _)) = errors.first() {
                location = location.field(p.to_string());
            }
            let list: Vec<String> = errors.iter().take(8).map(|(p, e)| format!("{p}: {e}")).collect();
            format!("invalid glTF: {}", list.join("; "))
        }
        ::gltf::Error::Binary(b) => format!("malformed GLB container: {b:?}"),
        other => other.to_string(),
    };
    SceneError::asset(AssetKind::Gltf, location, message)
}

struct Importer<'a> {
    path: &'a Path,
    source: &'a dyn AssetSource,
    options: &'a LoadOptions,
    doc: &'a Document,
    buffers: Vec<Vec<u8>>,
    warnings: Vec<Warning>,
    out: ImportedGltf,
    /// For each glTF mesh, for each primitive, the imported mesh (None: not yet imported, Some(None): skipped).
    mesh_of_primitive: Vec<Vec<Option<Option<usize>>>>,
    texture_of_image: Vec<Option<usize>>,
}

impl Importer<'_> {
    fn error(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::asset(AssetKind::Gltf, Location::file(self.path).field(field), message)
    }

    /// Records an unsupported feature once per file.
    fn unsupported(&mut self, field: Option<String>, feature: impl Into<String>, consequence: impl Into<String>) {
        let feature = feature.into();
        let seen = self
            .warnings
            .iter()
            .any(|w| matches!(&w.kind, WarningKind::UnsupportedGltfFeature { feature: f, .. } if *f == feature));
        if !seen {
            let mut location = Location::file(self.path);
            location.field = field;
            let kind = WarningKind::UnsupportedGltfFeature { feature, consequence: consequence.into() };
            self.warnings.push(Warning { location, kind });
        }
    }

    /// Reads a URI: a `data:` URI, or a path relative to the glTF file.
    fn read_uri(&self, uri: &str, field: &str) -> Result<(Vec<u8>, Option<PathBuf>), SceneError> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (header, data) = rest.split_once(',').ok_or_else(|| self.error(field, "malformed data URI"))?;
            let bytes = if header.ends_with(";base64") {
                base64_decode(data).ok_or_else(|| self.error(field, "data URI holds invalid base64"))?
            } else {
                percent_decode(data).ok_or_else(|| self.error(field, "malformed data URI"))?.into_bytes()
            };
            return Ok((bytes, None));
        }
        let scheme = uri.split_once(':').map(|(s, _)| s).filter(|s| {
            s.len() > 1 && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'+' || b == b'-' || b == b'.')
        });
        if let Some(scheme) = scheme {
            return Err(self.error(field, format!("URI scheme `{scheme}:` is not supported: use a relative path")));
        }
        let relative = percent_decode(uri).ok_or_else(|| self.error(field, format!("malformed URI `{uri}`")))?;
        let full = resolve(self.path, &relative);
        let bytes = self
            .source
            .read(&full, self.options.max_file_bytes)
            .map_err(|e| SceneError::read(&full, e).referenced_from(Some(&Location::file(self.path).field(field))))?;
        Ok((bytes.into_owned(), Some(full)))
    }

    fn load_buffers(&mut self, blob: Option<&[u8]>) -> Result<(), SceneError> {
        let mut blob_used = false;
        for buffer in self.doc.buffers() {
            let field = format!("buffers[{}]", buffer.index());
            let data = match buffer.source() {
                ::gltf::buffer::Source::Bin if !blob_used => {
                    blob_used = true;
                    blob.ok_or_else(|| self.error(&field, "refers to the GLB binary chunk, which is missing"))?.to_vec()
                }
                ::gltf::buffer::Source::Bin => {
                    return Err(self.error(&field, "only the first buffer may use the GLB binary chunk"));
                }
                ::gltf::buffer::Source::Uri(uri) => self.read_uri(uri, &format!("{field}.uri"))?.0,
            };
            if data.len() < buffer.length() {
                return Err(self.error(
                    &field,
                    format!("the buffer holds {} bytes but its byteLength is {}", data.len(), buffer.length()),
                ));
            }
            self.buffers.push(data);
        }
        Ok(())
    }

    fn check_features(&mut self) {
        const SUPPORTED: &[&str] = &["KHR_lights_punctual", "KHR_materials_emissive_strength"];
        let required: Vec<String> = self.doc.extensions_required().map(str::to_string).collect();
        let used: Vec<String> = self.doc.extensions_used().map(str::to_string).collect();
        for ext in used.iter().chain(&required) {
            if !SUPPORTED.contains(&ext.as_str()) {
                let consequence = if required.contains(ext) {
                    "the file requires it; it is ignored and the result may differ from what the file intends"
                } else {
                    "ignored"
                };
                self.unsupported(Some("extensionsUsed".into()), format!("extension {ext}"), consequence);
            }
        }
        if self.doc.animations().len() > 0 {
            self.unsupported(Some("animations".into()), "animations", "the rest pose is used");
        }
        if self.doc.skins().len() > 0 {
            self.unsupported(Some("skins".into()), "skins", "meshes are drawn unskinned");
        }
        if self.doc.scenes().len() > 1 {
            self.unsupported(Some("scenes".into()), "several scenes", "only the default scene is imported");
        }
    }

    fn load_materials(&mut self) -> Result<(), SceneError> {
        self.texture_of_image = vec![None; self.doc.images().len()];
        let materials: Vec<::gltf::Material<'_>> = self.doc.materials().collect();
        for m in materials {
            let index = m.index().unwrap_or(0);
            let field = format!("materials[{index}]");
            let pbr = m.pbr_metallic_roughness();
            let f = pbr.base_color_factor();
            let base_color_factor = Vec4::from(f);
            if !base_color_factor.is_finite() {
                return Err(self.error(&field, "non-finite baseColorFactor"));
            }
            let base_color_texture = match pbr.base_color_texture() {
                Some(info) => Some(self.material_texture(info.texture())?),
                None => None,
            };
            let emissive_factor = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
            if !emissive_factor.is_finite() || emissive_factor.min_element() < 0.0 {
                return Err(self.error(&field, "emissiveFactor × emissiveStrength is not finite and ≥ 0"));
            }
            let emissive_texture = match m.emissive_texture() {
                Some(info) => {
                    let base_set = pbr.base_color_texture().map_or(info.tex_coord(), |b| b.tex_coord());
                    if info.tex_coord() != base_set {
                        self.unsupported(
                            Some(format!("{field}.emissiveTexture.texCoord")),
                            "an emissive texture on other texture coordinates than the base colour's",
                            "it is read with the base colour's",
                        );
                    }
                    Some(self.material_texture(info.texture())?)
                }
                None => None,
            };
            let (metallic, roughness) = (pbr.metallic_factor(), pbr.roughness_factor());
            if !(0.0..=1.0).contains(&metallic) || !(0.0..=1.0).contains(&roughness) {
                return Err(self.error(&field, "metallicFactor and roughnessFactor must lie in [0, 1]"));
            }
            let mut ignored = Vec::new();
            if m.normal_texture().is_some() {
                ignored.push(("normalTexture", "ignored: the interpolated vertex normals are used"));
            }
            if m.occlusion_texture().is_some() {
                ignored.push(("occlusionTexture", "ignored"));
            }
            if pbr.metallic_roughness_texture().is_some() {
                ignored.push(("metallicRoughnessTexture", "ignored: the metallic and roughness factors are used"));
            }
            for (what, consequence) in ignored {
                self.unsupported(Some(field.clone()), format!("material property {what}"), consequence);
            }
            if m.alpha_mode() != ::gltf::material::AlphaMode::Opaque {
                self.unsupported(
                    Some(format!("{field}.alphaMode")),
                    format!("alpha mode {:?}", m.alpha_mode()),
                    "drawn opaque",
                );
            }
            self.out.materials.push(Material {
                name: m.name().map_or_else(|| format!("material {index}"), str::to_string),
                base_color_factor,
                base_color_texture,
                metallic,
                roughness,
                emissive_factor,
                emissive_texture,
                double_sided: m.double_sided(),
            });
        }
        Ok(())
    }

    /// A material's texture, warning about sampler settings the renderer does not follow.
    fn material_texture(&mut self, texture: ::gltf::Texture<'_>) -> Result<usize, SceneError> {
        let sampler = texture.sampler();
        let repeat = ::gltf::texture::WrappingMode::Repeat;
        if sampler.wrap_s() != repeat
            || sampler.wrap_t() != repeat
            || sampler.mag_filter() == Some(::gltf::texture::MagFilter::Nearest)
        {
            self.unsupported(
                Some(format!("samplers[{}]", sampler.index().unwrap_or(0))),
                "texture sampler settings",
                "textures are sampled with linear filtering and repeat",
            );
        }
        self.texture(texture.source())
    }

    /// Decodes an image once, returning its texture index.
    fn texture(&mut self, image: ::gltf::Image<'_>) -> Result<usize, SceneError> {
        let index = image.index();
        if let Some(Some(t)) = self.texture_of_image.get(index) {
            return Ok(*t);
        }
        let field = format!("images[{index}]");
        let (bytes, file) = match image.source() {
            ::gltf::image::Source::View { view, .. } => {
                let slice = self
                    .view_slice(&view)
                    .ok_or_else(|| self.error(&field, "the image's buffer view reaches outside its buffer"))?;
                (slice.to_vec(), None)
            }
            ::gltf::image::Source::Uri { uri, .. } => self.read_uri(uri, &format!("{field}.uri"))?,
        };
        let name_path = file.unwrap_or_else(|| {
            let mut p = self.path.as_os_str().to_owned();
            p.push(format!("#{field}"));
            PathBuf::from(p)
        });
        let (decoded, _) = crate::maps::decode_image(&bytes, &name_path, self.options.max_texture_size, "texture")
            .map_err(|e| e.referenced_from(Some(&Location::file(self.path).field(field.clone()))))?;
        let rgba = decoded.to_rgba8();
        let texture = Texture {
            name: image.name().map_or_else(|| format!("image {index}"), str::to_string),
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        };
        self.out.textures.push(texture);
        let t = self.out.textures.len() - 1;
        if let Some(slot) = self.texture_of_image.get_mut(index) {
            *slot = Some(t);
        }
        Ok(t)
    }

    fn view_slice(&self, view: &::gltf::buffer::View<'_>) -> Option<&[u8]> {
        let data = self.buffers.get(view.buffer().index())?;
        let end = view.offset().checked_add(view.length())?;
        data.get(view.offset()..end)
    }

    fn walk_nodes(&mut self) -> Result<(), SceneError> {
        let doc = self.doc;
        self.mesh_of_primitive = doc.meshes().map(|m| vec![None; m.primitives().len()]).collect();
        let scene = doc.default_scene().or_else(|| doc.scenes().next());
        let mut roots: Vec<::gltf::Node<'_>> = match &scene {
            Some(s) => s.nodes().collect(),
            None => {
                let mut is_child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        is_child[c.index()] = true;
                    }
                }
                doc.nodes().filter(|n| !is_child[n.index()]).collect()
            }
        };
        roots.reverse();
        let mut stack: Vec<(::gltf::Node<'_>, Mat4)> = roots.into_iter().map(|n| (n, Mat4::IDENTITY)).collect();
        let mut visited = vec![false; doc.nodes().len()];
        while let Some((node, parent)) = stack.pop() {
            let i = node.index();
            let field = format!("nodes[{i}]");
            if std::mem::replace(&mut visited[i], true) {
                self.unsupported(
                    Some(field),
                    "a node graph that is not a tree",
                    "each node is placed once, under the first parent found",
                );
                continue;
            }
            let local = Mat4::from_cols_array_2d(&node.transform().matrix());
            if !local.is_finite() {
                return Err(self.error(field, "the node's transform is not finite"));
            }
            let world = parent * local;
            let name = node.name().map_or_else(|| format!("node {i}"), str::to_string);
            if let Some(mesh) = node.mesh() {
                for primitive in mesh.primitives() {
                    if let Some(m) = self.mesh(&mesh, &primitive)? {
                        self.out.instances.push(MeshInstance { mesh: m, world_from_local: world, node: name.clone() });
                    }
                }
            }
            if let Some(camera) = node.camera() {
                self.camera(&camera, world, &name);
            }
            if let Some(light) = node.light() {
                self.light(&light, world, &name);
            }
            let children: Vec<_> = node.children().collect();
            for child in children.into_iter().rev() {
                stack.push((child, world));
            }
        }
        Ok(())
    }

    fn mesh(
        &mut self,
        mesh: &::gltf::Mesh<'_>,
        primitive: &::gltf::Primitive<'_>,
    ) -> Result<Option<usize>, SceneError> {
        let (mi, pi) = (mesh.index(), primitive.index());
        if let Some(done) = self.mesh_of_primitive.get(mi).and_then(|m| m.get(pi)).copied().flatten() {
            return Ok(done);
        }
        let imported = self.import_primitive(mesh, primitive)?;
        let index = imported.map(|m| {
            self.out.meshes.push(m);
            self.out.meshes.len() - 1
        });
        if let Some(slot) = self.mesh_of_primitive.get_mut(mi).and_then(|m| m.get_mut(pi)) {
            *slot = Some(index);
        }
        Ok(index)
    }

    fn import_primitive(
        &mut self,
        mesh: &::gltf::Mesh<'_>,
        primitive: &::gltf::Primitive<'_>,
    ) -> Result<Option<Mesh>, SceneError> {
        let field = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
        let mode = primitive.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            self.unsupported(Some(field), format!("primitive mode {mode:?}"), "skipped: only triangles are drawn");
            return Ok(None);
        }
        if primitive.morph_targets().len() > 0 {
            self.unsupported(Some(field.clone()), "morph targets", "the base shape is used");
        }
        if primitive.get(&Semantic::Colors(0)).is_some() {
            self.unsupported(Some(field.clone()), "vertex colours", "ignored");
        }
        let Some(position_accessor) = primitive.get(&Semantic::Positions) else {
            self.unsupported(Some(field), "a primitive without POSITION", "skipped");
            return Ok(None);
        };
        let err = |what: &str, message: String| self.error(format!("{field}.{what}"), message);
        let positions: Vec<Vec3> = self
            .floats::<3>(&position_accessor)
            .map_err(|m| err("attributes.POSITION", m))?
            .into_iter()
            .map(Vec3::from)
            .collect();
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(err("attributes.POSITION", "non-finite vertex position".into()));
        }
        let n = positions.len();
        let normals = match primitive.get(&Semantic::Normals) {
            Some(a) => {
                let normals = self.floats::<3>(&a).map_err(|m| err("attributes.NORMAL", m))?;
                if normals.len() != n {
                    return Err(err("attributes.NORMAL", format!("{} normals for {n} positions", normals.len())));
                }
                Some(normals.into_iter().map(|v| Vec3::from(v).try_normalize().unwrap_or(Vec3::Y)).collect())
            }
            None => None,
        };
        let material = primitive.material();
        let tex_set = material
            .pbr_metallic_roughness()
            .base_color_texture()
            .map(|info| info.tex_coord())
            .or_else(|| material.emissive_texture().map(|info| info.tex_coord()));
        let tex_coords: Vec<Vec2> = match tex_set {
            Some(set) => match primitive.get(&Semantic::TexCoords(set)) {
                Some(a) => {
                    let what = format!("attributes.TEXCOORD_{set}");
                    let uv = self.floats::<2>(&a).map_err(|m| err(&what, m))?;
                    if uv.len() != n {
                        return Err(err(&what, format!("{} texture coordinates for {n} positions", uv.len())));
                    }
                    uv.into_iter().map(Vec2::from).collect()
                }
                None => Vec::new(),
            },
            None => Vec::new(),
        };
        let mut indices: Vec<u32> = match primitive.indices() {
            Some(a) => self.indices(&a).map_err(|m| err("indices", m))?,
            None => {
                (0..u32::try_from(n).map_err(|_| err("attributes.POSITION", "too many vertices".into()))?).collect()
            }
        };
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
            return Err(err("indices", format!("index {bad} is out of range for {n} vertices")));
        }
        indices = match mode {
            Mode::TriangleStrip => strip_to_list(&indices),
            Mode::TriangleFan => fan_to_list(&indices),
            _ => {
                if !indices.len().is_multiple_of(3) {
                    return Err(err(
                        "indices",
                        format!("{} indices is not a whole number of triangles", indices.len()),
                    ));
                }
                indices
            }
        };
        let (positions, normals, tex_coords, indices) = match normals {
            Some(normals) => (positions, normals, tex_coords, indices),
            None => flat_shaded(&positions, &tex_coords, &indices),
        };
        Ok(Some(Mesh {
            name: format!(
                "{}#{}",
                mesh.name().map_or_else(|| format!("mesh {}", mesh.index()), str::to_string),
                primitive.index()
            ),
            positions,
            normals,
            tex_coords,
            indices,
            material: material.index(),
        }))
    }

    fn camera(&mut self, camera: &::gltf::Camera<'_>, world: Mat4, node: &str) {
        let field = format!("cameras[{}]", camera.index());
        let ::gltf::camera::Projection::Perspective(p) = camera.projection() else {
            self.unsupported(Some(field), "orthographic cameras", "skipped");
            return;
        };
        let (_, rotation, position) = world.to_scale_rotation_translation();
        let fov = p.yfov().to_degrees();
        let near = p.znear();
        let far = p.zfar().unwrap_or(near.max(1e-3) * 1e5);
        if !(fov > 0.0 && fov < 180.0 && near > 0.0 && far > near && rotation.is_finite() && position.is_finite()) {
            self.unsupported(Some(field), "a camera with an unusable projection", "skipped");
            return;
        }
        self.out.cameras.push(GltfCamera {
            name: camera.name().unwrap_or(node).to_string(),
            camera: Camera { position, aim: Aim::Orientation(rotation.normalize()), fov_y_degrees: fov, near, far },
            aspect_ratio: p.aspect_ratio(),
        });
    }

    fn light(&mut self, light: &::gltf::khr_lights_punctual::Light<'_>, world: Mat4, node: &str) {
        use ::gltf::khr_lights_punctual::Kind;
        let field = format!("extensions.KHR_lights_punctual.lights[{}]", light.index());
        let name = light.name().unwrap_or(node).to_string();
        let (_, rotation, position) = world.to_scale_rotation_translation();
        let kind = match light.kind() {
            Kind::Directional => LightKind::Directional { illuminance_lux: light.intensity() },
            Kind::Point => LightKind::Point,
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                const WIDEST: f32 = 89.9;
                let mut outer = outer_cone_angle.to_degrees();
                let mut inner = inner_cone_angle.to_degrees();
                if outer >= 90.0 {
                    self.unsupported(
                        Some(field.clone()),
                        "spot cones of 90° or more",
                        format!("narrowed to {WIDEST}°"),
                    );
                    outer = WIDEST;
                }
                inner = inner.clamp(0.0, outer);
                if outer.is_nan() || outer <= 0.0 {
                    self.unsupported(Some(field), "a spot light with no cone", "skipped");
                    return;
                }
                LightKind::Spot { inner_angle_degrees: inner, outer_angle_degrees: outer }
            }
        };
        let color = Vec3::from(light.color());
        let intensity = light.intensity();
        let range = light.range().filter(|r| *r > 0.0 && r.is_finite());
        let usable = intensity.is_finite()
            && intensity >= 0.0
            && color.is_finite()
            && color.min_element() >= 0.0
            && position.is_finite()
            && rotation.is_finite();
        if !usable {
            self.unsupported(Some(field), "a light with negative or non-finite values", "skipped");
            return;
        }
        self.out.lights.push(GltfLight {
            settings: LightSettings {
                name,
                kind,
                position,
                aim: Aim::Orientation(rotation.normalize()),
                intensity_candela: intensity,
                color,
                range,
                ..LightSettings::default()
            },
            index: light.index(),
        });
    }

    /// The raw bytes of an accessor's elements, packed, with sparse substitution applied.
    ///
    /// This is written here rather than taken from `gltf`'s `Reader` because that one trusts the file: gltf 1.4's
    /// `accessor::util::Iter::new` computes `stride * (count - 1)` unchecked, asserts the element size only in debug
    /// builds, and its sparse iterator unwraps when the values run short, so a fuzzed file panics or reads the
    /// wrong bytes. Every size here is checked, and the file's limits apply ([`MAX_ACCESSOR_ELEMENTS`]).
    fn elements(&self, a: &Accessor<'_>, element_size: usize) -> Result<Vec<u8>, String> {
        let count = a.count();
        if count == 0 {
            return Ok(Vec::new());
        }
        if count > MAX_ACCESSOR_ELEMENTS {
            return Err(format!("{count} elements is over the limit of {MAX_ACCESSOR_ELEMENTS}"));
        }
        let total = count * element_size;
        let mut out = vec![0u8; total];
        if let Some(view) = a.view() {
            let data = self.view_slice(&view).ok_or("the buffer view reaches outside its buffer")?;
            let stride = view.stride().unwrap_or(element_size);
            if stride < element_size {
                return Err(format!("byteStride {stride} is smaller than the element size {element_size}"));
            }
            let last = a
                .offset()
                .checked_add(stride.checked_mul(count - 1).ok_or("accessor size overflows")?)
                .and_then(|s| s.checked_add(element_size))
                .ok_or("accessor size overflows")?;
            if last > data.len() {
                return Err(format!("the accessor needs {last} bytes but its buffer view has {}", data.len()));
            }
            for (i, chunk) in out.chunks_exact_mut(element_size).enumerate() {
                let start = a.offset() + i * stride;
                chunk.copy_from_slice(&data[start..start + element_size]);
            }
        }
        if let Some(sparse) = a.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(format!("{n} sparse values for {count} elements"));
            }
            let indices = sparse.indices();
            let index_size = match indices.index_type() {
                ::gltf::accessor::sparse::IndexType::U8 => 1,
                ::gltf::accessor::sparse::IndexType::U16 => 2,
                ::gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let index_data = self.view_slice(&indices.view()).ok_or("sparse indices reach outside their buffer")?;
            let index_bytes = index_data
                .get(indices.offset()..)
                .and_then(|d| d.get(..n.checked_mul(index_size)?))
                .ok_or("sparse indices reach outside their buffer view")?;
            let values = sparse.values();
            let value_data = self.view_slice(&values.view()).ok_or("sparse values reach outside their buffer")?;
            let value_bytes = value_data
                .get(values.offset()..)
                .and_then(|d| d.get(..n.checked_mul(element_size)?))
                .ok_or("sparse values reach outside their buffer view")?;
            for (k, ib) in index_bytes.chunks_exact(index_size).enumerate() {
                let i = match index_size {
                    1 => usize::from(ib[0]),
                    2 => usize::from(u16::from_le_bytes([ib[0], ib[1]])),
                    _ => u32::from_le_bytes([ib[0], ib[1], ib[2], ib[3]]) as usize,
                };
                let dst = out
                    .get_mut(i * element_size..(i + 1) * element_size)
                    .ok_or_else(|| format!("sparse index {i} is out of range for {count} elements"))?;
                dst.copy_from_slice(&value_bytes[k * element_size..(k + 1) * element_size]);
            }
        }
        Ok(out)
    }

    /// An accessor of `N`-component vectors as f32.
    fn floats<const N: usize>(&self, a: &Accessor<'_>) -> Result<Vec<[f32; N]>, String> {
        let expected = match N {
            2 => Dimensions::Vec2,
            3 => Dimensions::Vec3,
            _ => Dimensions::Vec4,
        };
        if a.dimensions() != expected {
            return Err(format!("expected a {expected:?} accessor, found {:?}", a.dimensions()));
        }
        let ty = a.data_type();
        let size = ty.size();
        let normalized = a.normalized();
        let bytes = self.elements(a, size * N)?;
        let component = |c: &[u8]| -> f32 {
            match ty {
                DataType::F32 => f32::from_le_bytes([c[0], c[1], c[2], c[3]]),
                DataType::U8 if normalized => f32::from(c[0]) / 255.0,
                DataType::U8 => f32::from(c[0]),
                DataType::I8 if normalized => (f32::from(c[0] as i8) / 127.0).max(-1.0),
                DataType::I8 => f32::from(c[0] as i8),
                DataType::U16 if normalized => f32::from(u16::from_le_bytes([c[0], c[1]])) / 65535.0,
                DataType::U16 => f32::from(u16::from_le_bytes([c[0], c[1]])),
                DataType::I16 if normalized => (f32::from(i16::from_le_bytes([c[0], c[1]])) / 32767.0).max(-1.0),
                DataType::I16 => f32::from(i16::from_le_bytes([c[0], c[1]])),
                DataType::U32 => u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f32,
            }
        };
        Ok(bytes
            .chunks_exact(size * N)
            .map(|e| std::array::from_fn(|k| component(&e[k * size..(k + 1) * size])))
            .collect())
    }

    /// An index accessor as u32.
    fn indices(&self, a: &Accessor<'_>) -> Result<Vec<u32>, String> {
        if a.dimensions() != Dimensions::Scalar {
            return Err(format!("expected a scalar index accessor, found {:?}", a.dimensions()));
        }
        let ty = a.data_type();
        let size = ty.size();
        let bytes = self.elements(a, size)?;
        match ty {
            DataType::U8 => Ok(bytes.into_iter().map(u32::from).collect()),
            DataType::U16 => Ok(bytes.chunks_exact(2).map(|c| u32::from(u16::from_le_bytes([c[0], c[1]]))).collect()),
            DataType::U32 => Ok(bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()),
            other => Err(format!("indices must be unsigned bytes, shorts or ints, found {other:?}")),
        }
    }
}

/// Triangle-strip indices as a list, keeping the winding of every triangle.
fn strip_to_list(strip: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(strip.len().saturating_sub(2) * 3);
    for i in 2..strip.len() {
        let (a, b, c) = (strip[i - 2], strip[i - 1], strip[i]);
        if i % 2 == 0 { out.extend([a, b, c]) } else { out.extend([b, a, c]) }
    }
    out
}

/// Triangle-fan indices as a list.
fn fan_to_list(fan: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(fan.len().saturating_sub(2) * 3);
    for i in 2..fan.len() {
        out.extend([fan[0], fan[i - 1], fan[i]]);
    }
    out
}

/// Unwelds the vertices so that each triangle has its own, with the face normal.
fn flat_shaded(positions: &[Vec3], uv: &[Vec2], indices: &[u32]) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>, Vec<u32>) {
    let mut p = Vec::with_capacity(indices.len());
    let mut n = Vec::with_capacity(indices.len());
    let mut t = Vec::with_capacity(if uv.is_empty() { 0 } else { indices.len() });
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| positions[i as usize]);
        let normal = (b - a).cross(c - a).try_normalize().unwrap_or(Vec3::Y);
        for &i in tri {
            p.push(positions[i as usize]);
            n.push(normal);
            if !uv.is_empty() {
                t.push(uv[i as usize]);
            }
        }
    }
    let count = p.len() as u32;
    (p, n, t, (0..count).collect())
}

impl ImportedGltf {
    /// The world-space positions of every instance's triangles, three per triangle: for tests and for CPU work
    /// such as bounds.
    pub fn world_triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.instances.iter().flat_map(move |inst| {
            let mesh = &self.meshes[inst.mesh];
            mesh.indices
                .chunks_exact(3)
                .map(move |t| t.iter().map(|&i| inst.world_from_local.transform_point3(mesh.positions[i as usize])))
                .map(|mut it| {
                    let a = it.next().unwrap_or_default();
                    let b = it.next().unwrap_or_default();
                    let c = it.next().unwrap_or_default();
                    [a, b, c]
                })
        })
    }

    /// The axis-aligned bounds of every instance, world space; `None` when there are no triangles.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.world_triangles().flatten().fold(None, |acc, p| match acc {
            None => Some((p, p)),
            Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
        })
    }

    /// Applies `transform` to everything placed in the file: instances, cameras and lights.
    pub fn transform(&mut self, transform: Mat4) {
        let (_, rotation, _) = transform.to_scale_rotation_translation();
        for inst in &mut self.instances {
            inst.world_from_local = transform * inst.world_from_local;
        }
        let place = |position: &mut Vec3, aim: &mut Aim| {
            *position = transform.transform_point3(*position);
            if let Aim::Orientation(q) = aim {
                *q = (rotation * *q).normalize();
            }
        };
        for c in &mut self.cameras {
            place(&mut c.camera.position, &mut c.camera.aim);
        }
        for l in &mut self.lights {
            place(&mut l.settings.position, &mut l.settings.aim);
        }
    }
}
