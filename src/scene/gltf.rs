//! glTF 2.0 scenes (`.gltf` with external or embedded buffers, `.glb`), through the
//! [`gltf`] crate, for the raster G-buffer pass ([`crate::gbuffer::raster`]).
//!
//! # What is read
//! - **Geometry:** the default scene (else scene 0, else every root node), its node
//!   hierarchy with each node's transform, every mesh primitive of mode TRIANGLES,
//!   TRIANGLE_STRIP or TRIANGLE_FAN (strips and fans become lists; points and lines are
//!   skipped with a warning), indexed or not. A primitive without NORMAL gets flat
//!   normals. Vertices are transformed to world space on the host; a node whose matrix
//!   mirrors (negative determinant) has its triangles' winding and its tangents' w
//!   flipped, so front faces and bitangents stay right.
//! - **Tangents:** TANGENT is used as given, its w the bitangent sign (bitangent =
//!   w·cross(n, t)). Without it, a primitive with TEXCOORD_0 gets MikkTSpace tangents (w negated: glTF's v runs down the image)
//!   from the [`mikktspace`] crate (the algorithm the glTF specification names); one
//!   without UVs gets none, and the raster pass picks any tangent in the tangent plane
//!   (isotropic materials do not notice; an anisotropic one gets a warning).
//! - **Cameras:** `cameras[N]` (`--camera N`), placed by the first node that uses it:
//!   perspective (`yfov`; the image's own aspect ratio is used, and the default image
//!   size follows `aspectRatio` when given) or orthographic (`xmag`, `ymag` are the
//!   half-extents). `znear`/`zfar` are not used: depth runs over the scene's bounds.
//!   **Default camera** (the file has none and none is asked for): a pinhole with a 45°
//!   vertical field of view, looking down −Z (glTF's "front" is +Z) at the centre of
//!   the scene's bounding box, from the distance at which the box's bounding sphere
//!   just fits the vertical field of view; up +Y; 512×512.
//! - **Lights** (KHR_lights_punctual), converted to burnish's radiometric convention
//!   ([`super::Light`]): glTF's photometric values are read as radiometric numbers
//!   unchanged, **1 cd ↦ 1 W/sr** for point lights and **1 lx ↦ 1 W/m²** for
//!   directional lights, times the light's linear `color` per channel (the scaling the
//!   Khronos glTF Sample Viewer uses: no 683 lm/W factor, equivalently an exposure of
//!   683). Point lights sit at their node's world origin; directional lights shine
//!   along their node's −Z. `range` is ignored (no cut-off). Spot lights (candela on
//!   their axis, the node's −Z) keep their cone: the extension's falloff
//!   clamp((cos θ − cos outer) / max(0.001, cos inner − cos outer), 0, 1)², see
//!   [`Light::Spot`].
//! - **Materials** (metallic-roughness, one burnish material each; primitives without
//!   a material get glTF's default material) map to `ggx_aniso`, as
//!   KHR_materials_anisotropy defines it: α = roughness² (at least [`MIN_ALPHA`]),
//!   αt = mix(α, 1, strength²) along the anisotropy direction (`alpha_x`), αb = α
//!   (`alpha_y`), the direction the tangent rotated by `anisotropyRotation` towards the
//!   bitangent (applied per draw by the raster pass); f0 = mix(0.04, base colour,
//!   metallic), diffuse kd = base colour·(1 − metallic). A material without the
//!   extension has strength 0 (isotropic).
//! - **Another BRDF** through the material's `extras`:
//!   `{"burnish": {"brdf": "ward", "params": {"kd": [0.1, 0.2, 0.3], "alpha_x": 0.05}}}`
//!   replaces the mapping above with that BRDF (any of `burnish brdf` names) and its
//!   parameters (numbers, or `[r, g, b]` for colour parameters; those not given keep
//!   burnish's defaults), checked like `--param`.
//!
//! # Textures
//! Applied by the raster pass, per pixel, with the texture's `texCoord` (0 or 1) and
//! KHR_texture_transform: `normalTexture` (with its `scale`, in the tangent frame of
//! the vertex tangent and its w) and the anisotropy texture's direction (RG). Images
//! (external files, buffer views, base64 `data:` URIs) are decoded to RGBA8 here; a
//! malformed `data:` URI is an error naming `images[N].uri`. baseColorTexture (sRGB),
//! metallicRoughnessTexture, occlusionTexture (with its `strength`) and the anisotropy
//! texture's strength (B) are decoded too and, with the material's factors, written by
//! the raster pass into the optional per-pixel G-buffer images
//! ([`crate::gbuffer::PixelMaterial`]), which the shading passes' per-pixel variant
//! reads (`PER_PIXEL_MATERIAL = 1`, [`crate::plan`]; occlusion scales environment
//! light only). Emissive is not read (one warning per file that has an emissive
//! texture). A missing or undecodable image gets one
//! warning naming it (the Barn Lamp's missing base colour image included) and is not
//! applied: the material's factors stand in for it.
//!
//! # Errors
//! A malformed file, an unsupported required extension, a missing buffer, an accessor
//! outside its buffer, an out-of-range index or a bad KHR_materials_anisotropy or
//! `extras` value is an [`Error::Gltf`] naming the file and the JSON path.

use std::path::{Path, PathBuf};

use glam::{DVec3, Mat3, Mat4, Vec3, Vec4};
use gltf::mesh::Mode;

use super::{Camera, Light, Scene};
use crate::brdf::{BrdfKind, Material, ParamName};
use crate::gbuffer::raster::{Draw, Mesh, PixelFactors, Texture, TextureRef, Vertex};
use crate::{Error, Result};

/// Smallest α = roughness² used: roughness 0 (a mirror) would make GGX a delta
/// distribution, which no finite sample count or point light can shade.
pub const MIN_ALPHA: f64 = 1e-3;

/// Extensions a file may list in `extensionsRequired`.
pub const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_anisotropy",
    "KHR_texture_transform",
];

/// How to load a file.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `cameras[N]` to render through (default: the first camera, else the default
    /// framing).
    pub camera: Option<usize>,
    /// Image size (default: 512 high, the camera's aspect ratio, else 512×512).
    pub size: Option<(u32, u32)>,
}

/// A loaded glTF scene.
#[derive(Clone, Debug)]
pub struct GltfScene {
    /// Camera, materials, lights and image size (no analytic primitives).
    pub scene: Scene,
    /// World-space triangles for the raster pass.
    pub mesh: Mesh,
    /// Material names, in material-id order.
    pub material_names: Vec<String>,
    /// Non-fatal problems (missing textures, skipped primitives, …), one line each.
    pub warnings: Vec<String>,
    /// Which camera was used, in words.
    pub camera_note: String,
}

struct Ctx<'a> {
    path: &'a Path,
    /// `textures.len()`, for index checks in extension JSON.
    textures: usize,
}

impl Ctx<'_> {
    fn err(&self, json_path: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Gltf {
            path: self.path.to_path_buf(),
            json_path: json_path.into(),
            message: message.into(),
        }
    }
}

/// Loads `path` (see the module documentation).
pub fn load(path: &Path, opts: &LoadOptions) -> Result<GltfScene> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_bytes(&bytes, path, path.parent(), opts)
}

/// Loads a `.gltf` or `.glb` held in memory. `path` names the file in messages;
/// external buffers and images are resolved against `base`, and with `base` `None`
/// only embedded (`data:` URI or GLB chunk) ones can be read.
pub fn load_bytes(
    bytes: &[u8],
    path: &Path,
    base: Option<&Path>,
    opts: &LoadOptions,
) -> Result<GltfScene> {
    let mut cx = Ctx { path, textures: 0 };
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| cx.err("(file)", format!("not a valid glTF 2.0 file: {e}")))?;
    let root = gltf.document.as_json();
    for (i, ext) in root.extensions_required.iter().enumerate() {
        if !SUPPORTED_REQUIRED.contains(&ext.as_str()) {
            return Err(cx.err(
                format!("extensionsRequired[{i}]"),
                format!(
                    "the file requires extension '{ext}', which burnish does not support (it supports {})",
                    SUPPORTED_REQUIRED.join(", ")
                ),
            ));
        }
    }
    validate(&cx, root)?;
    cx.textures = root.textures.len();
    let cx = cx;
    let base = base.map(Path::to_path_buf);
    let doc = &gltf.document;
    let mut blob = gltf.blob.clone();
    let mut buffers = Vec::new();
    for b in doc.buffers() {
        let where_ = format!("buffers[{}]", b.index());
        let data = gltf::buffer::Data::from_source_and_blob(b.source(), base.as_deref(), &mut blob)
            .map_err(|e| {
                let what = match b.source() {
                    gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => {
                        format!("buffer '{uri}' cannot be read: {e}")
                    }
                    gltf::buffer::Source::Uri(_) => {
                        format!("embedded buffer cannot be decoded: {e}")
                    }
                    gltf::buffer::Source::Bin => format!("the GLB has no binary chunk: {e}"),
                };
                cx.err(format!("{where_}.uri"), what)
            })?;
        if (data.0.len() as u64) < b.length() as u64 {
            return Err(cx.err(
                format!("{where_}.byteLength"),
                format!(
                    "buffer is {} bytes but byteLength says {}",
                    data.0.len(),
                    b.length()
                ),
            ));
        }
        buffers.push(data);
    }
    // Images in data: URIs are decoded from base64 up front: a malformed one is an
    // error (the file itself is broken), an undecodable image inside it a warning.
    let mut embedded = Vec::with_capacity(doc.images().len());
    for img in doc.images() {
        embedded.push(match img.source() {
            gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => Some(
                data_uri_bytes(uri)
                    .map_err(|e| cx.err(format!("images[{}].uri", img.index()), e))?,
            ),
            _ => None,
        });
    }
    let images = Images {
        base: base.as_deref(),
        buffers: &buffers,
        embedded: &embedded,
    };
    let mut warnings = Vec::new();
    check_textures(&cx, doc, &images, &mut warnings);

    let mut mesh = Mesh::default();
    // Per image, decoded as linear data (2·image) and as sRGB colour (2·image + 1).
    let mut decoded: Vec<Option<Option<u32>>> = vec![None; 2 * doc.images().len()];
    let mut material_maps = Vec::new();
    for m in doc.materials() {
        let idx = m.index().unwrap_or(0);
        material_maps.push(material_textures(
            &cx,
            doc,
            idx,
            &images,
            &mut mesh.textures,
            &mut decoded,
            &mut warnings,
        )?);
    }

    let mut materials = Vec::new();
    let mut names = Vec::new();
    for m in doc.materials() {
        let idx = m.index().unwrap_or(0);
        materials.push(material(&cx, &m, &format!("materials[{idx}]"))?);
        names.push(m.name().unwrap_or("").to_string());
    }
    let default_material = materials.len() as u32;
    let mut used_default = false;

    // Walk the scene graph.
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    child[c.index()] = true;
                }
            }
            doc.nodes().filter(|n| !child[n.index()]).collect()
        }
    };
    let mut lights = Vec::new();
    let mut camera_nodes: Vec<Option<Mat4>> = vec![None; doc.cameras().len()];
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY, 0))
        .collect();
    let mut skipped_modes = Vec::new();
    let mut untangented_aniso = false;
    // glTF nodes form disjoint strict trees; a node reached twice (shared child, or a
    // cycle) is refused, which also bounds the walk by the node count.
    let mut reached = vec![false; doc.nodes().len()];
    while let Some((node, parent, depth)) = stack.pop() {
        if std::mem::replace(&mut reached[node.index()], true) {
            return Err(cx.err(
                format!("nodes[{}]", node.index()),
                "node is reached twice in the scene (nodes must form strict trees)",
            ));
        }
        if depth > 1024 {
            return Err(cx.err(
                format!("nodes[{}]", node.index()),
                "node hierarchy deeper than 1024 (a cycle?)",
            ));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(cx.err(
                format!("nodes[{}]", node.index()),
                "transform is not finite",
            ));
        }
        if let Some(c) = node.camera() {
            let slot = &mut camera_nodes[c.index()];
            if slot.is_none() {
                *slot = Some(world);
            }
        }
        if let Some(l) = node.light() {
            lights.push(light(&l, &world));
        }
        if let Some(m) = node.mesh() {
            for p in m.primitives() {
                let where_ = format!("meshes[{}].primitives[{}]", m.index(), p.index());
                let mode = p.mode();
                if !matches!(
                    mode,
                    Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
                ) {
                    skipped_modes.push(format!("{where_} ({mode:?})"));
                    continue;
                }
                let mat = match p.material().index() {
                    Some(i) => i as u32,
                    None => {
                        used_default = true;
                        default_material
                    }
                };
                let kind_aniso = materials
                    .get(mat as usize)
                    .is_some_and(|m: &Material| !m.is_isotropic());
                let rotation = match p.material().index() {
                    Some(_) => anisotropy(&cx, &p.material(), "")?.1 as f32,
                    None => 0.0,
                };
                let maps = p
                    .material()
                    .index()
                    .and_then(|i| material_maps.get(i))
                    .copied()
                    .unwrap_or_default();
                let no_tangent = add_primitive(&cx, &p, &where_, &buffers, &world, &mut mesh)?;
                untangented_aniso |= no_tangent && kind_aniso;
                let first = mesh
                    .draws
                    .last()
                    .map_or(0, |d: &Draw| d.first_index + d.index_count);
                mesh.draws.push(Draw {
                    first_index: first,
                    index_count: mesh.indices.len() as u32 - first,
                    material: mat,
                    rotation,
                    double_sided: p.material().double_sided(),
                    normal: maps.normal,
                    normal_scale: maps.normal_scale,
                    anisotropy: maps.anisotropy,
                    base_color: maps.base_color,
                    metallic_roughness: maps.metallic_roughness,
                    occlusion: maps.occlusion,
                    factors: maps.factors,
                });
            }
        }
        for c in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((c, world, depth + 1));
        }
    }
    if used_default {
        materials.push(metallic_roughness(DVec3::ONE, 1.0, 1.0, 0.0));
        names.push("(glTF default material)".into());
    }
    if materials.is_empty() {
        // Nothing drawn: one material keeps the material table non-empty.
        materials.push(Material::new(BrdfKind::Lambert));
        names.push("(none)".into());
    }
    if !skipped_modes.is_empty() {
        warnings.push(format!(
            "{}: {} primitive(s) of points or lines skipped: {}",
            path.display(),
            skipped_modes.len(),
            skipped_modes.join(", ")
        ));
    }
    if untangented_aniso {
        warnings.push(format!(
            "{}: an anisotropic material is on a primitive with neither TANGENT nor TEXCOORD_0; \
             its anisotropy direction is arbitrary",
            path.display()
        ));
    }

    let bounds = mesh.bounds();
    let (camera, aspect, camera_note) = pick_camera(&cx, doc, &camera_nodes, opts.camera, bounds)?;
    let (width, height) = opts.size.unwrap_or_else(|| match aspect {
        Some(a) if a.is_finite() && a > 0.0 => (((512.0 * a).round() as u32).clamp(1, 16384), 512),
        _ => (512, 512),
    });
    let scene = Scene {
        primitives: Vec::new(),
        camera,
        materials,
        lights,
        width,
        height,
    };
    Ok(GltfScene {
        scene,
        mesh,
        material_names: names,
        warnings,
        camera_note,
    })
}

/// The gltf crate's own validation (indices of objects in range, required fields),
/// except for `extensionsRequired`, checked above against what burnish supports.
fn validate(cx: &Ctx, root: &gltf::json::Root) -> Result<()> {
    use gltf::json::validation::{Checked, Validate};
    // gltf-json 1.4's validator indexes a primitive's POSITION accessor before it
    // checks the index, and panics on one out of range (found by the fuzzer).
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, prim) in mesh.primitives.iter().enumerate() {
            let position = prim
                .attributes
                .get(&Checked::Valid(gltf::Semantic::Positions));
            if let Some(i) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(cx.err(
                    format!("meshes[{m}].primitives[{k}].attributes.POSITION"),
                    format!(
                        "accessor {} does not exist (the file has {})",
                        i.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    // The gltf crate's `Image::source` unwraps a missing `uri`, a missing `mimeType`
    // beside `bufferView` and a view out of range (the first found by the fuzzer);
    // its validator checks none of them.
    for (i, img) in root.images.iter().enumerate() {
        let problem = match (&img.buffer_view, &img.uri, &img.mime_type) {
            (Some(v), _, _) if v.value() >= root.buffer_views.len() => Some(format!(
                "bufferView {} does not exist (the file has {})",
                v.value(),
                root.buffer_views.len()
            )),
            (Some(_), _, None) => Some("has a bufferView but no mimeType".to_string()),
            (None, None, _) => Some("has neither a uri nor a bufferView".to_string()),
            _ => None,
        };
        if let Some(problem) = problem {
            return Err(cx.err(format!("images[{i}]"), problem));
        }
    }
    // `Camera::projection` unwraps the member its `type` names; the validator only
    // asks for one of the two.
    for (i, cam) in root.cameras.iter().enumerate() {
        use gltf::json::camera::Type;
        let missing = match cam.type_ {
            Checked::Valid(Type::Perspective) if cam.perspective.is_none() => "perspective",
            Checked::Valid(Type::Orthographic) if cam.orthographic.is_none() => "orthographic",
            _ => continue,
        };
        return Err(cx.err(
            format!("cameras[{i}]"),
            format!("its type is {missing} but it has no '{missing}' member"),
        ));
    }
    let mut errors: Vec<(String, String)> = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, err| {
        let p = path().to_string();
        if !p.starts_with("extensionsRequired") {
            errors.push((p, err.to_string()));
        }
    });
    match errors.first() {
        None => Ok(()),
        Some((p, e)) => {
            let more = if errors.len() > 1 {
                format!(" (and {} more problem(s))", errors.len() - 1)
            } else {
                String::new()
            };
            Err(cx.err(p.clone(), format!("{e}{more}")))
        }
    }
}

/// Opens every image a material uses (header only) and warns about the ones that
/// are missing or undecodable; normal and anisotropy textures are decoded separately (see the module docs).
fn check_textures(cx: &Ctx, doc: &gltf::Document, images: &Images, warnings: &mut Vec<String>) {
    let file = cx.path.display();
    let mut used = Vec::new();
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let idx = m.index().unwrap_or(0);
        let mut add = |t: Option<gltf::Texture>, what: &str| {
            if let Some(t) = t {
                used.push((t.source().index(), format!("materials[{idx}].{what}")));
            }
        };
        add(
            pbr.base_color_texture().map(|i| i.texture()),
            "pbrMetallicRoughness.baseColorTexture",
        );
        add(
            pbr.metallic_roughness_texture().map(|i| i.texture()),
            "pbrMetallicRoughness.metallicRoughnessTexture",
        );
        add(m.normal_texture().map(|i| i.texture()), "normalTexture");
        add(
            m.occlusion_texture().map(|i| i.texture()),
            "occlusionTexture",
        );
        add(m.emissive_texture().map(|i| i.texture()), "emissiveTexture");
    }
    if used.is_empty() {
        return;
    }
    if doc.materials().any(|m| m.emissive_texture().is_some()) {
        warnings.push(format!(
            "{file}: emissive textures are not read (burnish shades reflected light only)"
        ));
    }
    let mut seen = vec![false; doc.images().len()];
    for (image, user) in used {
        if std::mem::replace(&mut seen[image], true) {
            continue;
        }
        let Some(img) = doc.images().nth(image) else {
            continue;
        };
        let problem = match images.encoded(&img) {
            Encoded::External(uri) => {
                let decoded = urlencoding_decode(uri);
                match images.base {
                    None => Some(format!(
                        "'{uri}' is external and the file was read from memory"
                    )),
                    Some(b) => image::ImageReader::open(b.join(&decoded))
                        .map_err(|e| format!("'{uri}' cannot be opened ({e})"))
                        .and_then(|r| {
                            r.with_guessed_format()
                                .map_err(|e| format!("'{uri}': {e}"))?
                                .into_dimensions()
                                .map(|_| ())
                                .map_err(|e| format!("'{uri}' cannot be decoded ({e})"))
                        })
                        .err(),
                }
            }
            Encoded::Bytes(Err(e)) => Some(e),
            Encoded::Bytes(Ok(d)) => image::ImageReader::new(std::io::Cursor::new(d))
                .with_guessed_format()
                .map_err(|e| e.to_string())
                .and_then(|r| r.into_dimensions().map_err(|e| e.to_string()))
                .err()
                .map(|e| format!("embedded image cannot be decoded ({e})")),
        };
        if let Some(p) = problem {
            warnings.push(format!(
                "{file}: images[{image}] (used by {user}): {p}; falling back to the material's factors"
            ));
        }
    }
}

/// The textures the raster pass applies for one material.
#[derive(Clone, Copy, Debug, Default)]
struct MaterialMaps {
    normal: Option<TextureRef>,
    normal_scale: f32,
    anisotropy: Option<TextureRef>,
    base_color: Option<TextureRef>,
    metallic_roughness: Option<TextureRef>,
    occlusion: Option<TextureRef>,
    factors: PixelFactors,
}

/// The textures of `materials[idx]` (normal, anisotropy, base colour,
/// metallic-roughness, occlusion) and its per-pixel factors, the images decoded into
/// `textures` once each per colour space (`decoded[2·image + srgb]`: `Some(None)` for an
/// image that failed, with a warning; the material then goes without that texture).
#[allow(clippy::too_many_arguments)]
fn material_textures(
    cx: &Ctx,
    doc: &gltf::Document,
    idx: usize,
    images: &Images,
    textures: &mut Vec<Texture>,
    decoded: &mut [Option<Option<u32>>],
    warnings: &mut Vec<String>,
) -> Result<MaterialMaps> {
    let root = doc.as_json();
    let Some(m) = root.materials.get(idx) else {
        return Ok(MaterialMaps::default());
    };
    let at = format!("materials[{idx}]");
    let mut maps = MaterialMaps {
        normal_scale: 1.0,
        ..MaterialMaps::default()
    };
    // An `extras.burnish` material keeps its table entry (not marked metallic-roughness).
    let burnish_extras = m
        .extras
        .as_ref()
        .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
        .is_some_and(|v| v.get("burnish").is_some());
    let pbr = &m.pbr_metallic_roughness;
    let [r, g, b, _] = pbr.base_color_factor.0;
    let strength = doc
        .materials()
        .nth(idx)
        .and_then(|m| m.extension_value("KHR_materials_anisotropy").cloned())
        .and_then(|e| e.get("anisotropyStrength").and_then(|v| v.as_f64()))
        .unwrap_or(0.0);
    maps.factors = PixelFactors {
        base_color: [r, g, b],
        metallic: pbr.metallic_factor.0,
        roughness: pbr.roughness_factor.0,
        anisotropy_strength: strength as f32,
        occlusion_strength: m.occlusion_texture.as_ref().map_or(1.0, |o| o.strength.0),
        metallic_roughness: !burnish_extras,
    };
    let base_color = pbr
        .base_color_texture
        .as_ref()
        .and_then(|t| serde_json::to_value(t).ok());
    let metallic_roughness = pbr
        .metallic_roughness_texture
        .as_ref()
        .and_then(|t| serde_json::to_value(t).ok());
    let occlusion = m
        .occlusion_texture
        .as_ref()
        .and_then(|t| serde_json::to_value(t).ok());
    let normal = m
        .normal_texture
        .as_ref()
        .and_then(|t| serde_json::to_value(t).ok());
    let aniso = doc
        .materials()
        .nth(idx)
        .and_then(|m| m.extension_value("KHR_materials_anisotropy").cloned())
        .and_then(|e| e.get("anisotropyTexture").cloned());
    for (value, what) in [
        (normal, format!("{at}.normalTexture")),
        (
            aniso,
            format!("{at}.extensions.KHR_materials_anisotropy.anisotropyTexture"),
        ),
        (
            base_color,
            format!("{at}.pbrMetallicRoughness.baseColorTexture"),
        ),
        (
            metallic_roughness,
            format!("{at}.pbrMetallicRoughness.metallicRoughnessTexture"),
        ),
        (occlusion, format!("{at}.occlusionTexture")),
    ] {
        let srgb = what.ends_with("baseColorTexture");
        let Some(v) = value else { continue };
        let Some((texture, mut r, scale)) = texture_ref(cx, &v, &what)? else {
            warnings.push(format!(
                "{}: {what}: burnish reads TEXCOORD_0 and TEXCOORD_1 only; the texture is not applied",
                cx.path.display()
            ));
            continue;
        };
        let Some(image) = doc.textures().nth(texture).map(|t| t.source()) else {
            return Err(cx.err(format!("{what}.index"), "names no texture"));
        };
        let key = 2 * image.index() + usize::from(srgb);
        let slot = match decoded.get(key).copied().flatten() {
            Some(slot) => slot,
            None => {
                let slot = match decode_image(&image, images, srgb) {
                    Ok(t) => {
                        textures.push(t);
                        Some(textures.len() as u32 - 1)
                    }
                    Err(e) => {
                        // One warning per image: check_textures may have named it already.
                        let tag = format!("images[{}] (", image.index());
                        if !warnings.iter().any(|w| w.contains(&tag)) {
                            warnings.push(format!(
                                "{}: images[{}] (used by {what}): {e}; the texture is not applied",
                                cx.path.display(),
                                image.index()
                            ));
                        }
                        None
                    }
                };
                if let Some(d) = decoded.get_mut(key) {
                    *d = Some(slot);
                }
                slot
            }
        };
        let Some(slot) = slot else { continue };
        r.texture = slot;
        if what.ends_with("normalTexture") {
            maps.normal = Some(r);
            maps.normal_scale = scale;
        } else if what.ends_with("anisotropyTexture") {
            maps.anisotropy = Some(r);
        } else if srgb {
            maps.base_color = Some(r);
        } else if what.ends_with("metallicRoughnessTexture") {
            maps.metallic_roughness = Some(r);
        } else {
            maps.occlusion = Some(r);
        }
    }
    Ok(maps)
}

/// A textureInfo object's texture index, its [`TextureRef`] (texture field left 0 for
/// the caller) and `scale` (1 when absent), with KHR_texture_transform applied; `None`
/// for a UV set other than 0 or 1.
fn texture_ref(
    cx: &Ctx,
    v: &serde_json::Value,
    at: &str,
) -> Result<Option<(usize, TextureRef, f32)>> {
    let number = |obj: &serde_json::Value, key: &str, path: &str| -> Result<Option<f64>> {
        match obj.get(key) {
            None => Ok(None),
            Some(x) => x
                .as_f64()
                .filter(|x| x.is_finite())
                .map(Some)
                .ok_or_else(|| {
                    cx.err(
                        format!("{path}.{key}"),
                        format!("must be a number, got {x}"),
                    )
                }),
        }
    };
    let pair =
        |obj: &serde_json::Value, key: &str, path: &str, default: [f32; 2]| -> Result<[f32; 2]> {
            match obj.get(key) {
                None => Ok(default),
                Some(x) => match x
                    .as_array()
                    .map(|a| a.iter().map(|e| e.as_f64()).collect::<Vec<_>>())
                {
                    Some(a) if a.len() == 2 && a.iter().all(|e| e.is_some_and(f64::is_finite)) => {
                        Ok([a[0].unwrap_or(0.0) as f32, a[1].unwrap_or(0.0) as f32])
                    }
                    _ => Err(cx.err(
                        format!("{path}.{key}"),
                        format!("must be an array of two numbers, got {x}"),
                    )),
                },
            }
        };
    let index = v
        .get("index")
        .and_then(|i| i.as_u64())
        .ok_or_else(|| cx.err(format!("{at}.index"), "must be a texture index"))?
        as usize;
    if index >= cx.textures {
        return Err(cx.err(
            format!("{at}.index"),
            format!(
                "texture {index} does not exist (the file has {})",
                cx.textures
            ),
        ));
    }
    let mut tex_coord = number(v, "texCoord", at)?.unwrap_or(0.0);
    let scale = number(v, "scale", at)?.unwrap_or(1.0) as f32;
    let mut r = TextureRef::new(0, 0, [0.0; 2], 0.0, [1.0; 2]);
    let tt_at = format!("{at}.extensions.KHR_texture_transform");
    if let Some(tt) = v
        .get("extensions")
        .and_then(|e| e.get("KHR_texture_transform"))
    {
        let offset = pair(tt, "offset", &tt_at, [0.0; 2])?;
        let scale = pair(tt, "scale", &tt_at, [1.0; 2])?;
        let rotation = number(tt, "rotation", &tt_at)?.unwrap_or(0.0) as f32;
        if let Some(t) = number(tt, "texCoord", &tt_at)? {
            tex_coord = t;
        }
        r = TextureRef::new(0, 0, offset, rotation, scale);
    }
    if tex_coord != 0.0 && tex_coord != 1.0 {
        return Ok(None);
    }
    r.tex_coord = tex_coord as u32;
    Ok(Some((index, r, scale)))
}

/// Where a material's images come from: the base folder of external ones, the
/// buffers for buffer views, and the bytes of `data:` URIs (`embedded[image]`).
struct Images<'a> {
    base: Option<&'a Path>,
    buffers: &'a [gltf::buffer::Data],
    embedded: &'a [Option<Vec<u8>>],
}

/// An image's encoded form: a file to open, or bytes held in memory.
enum Encoded<'a> {
    External(&'a str),
    Bytes(std::result::Result<&'a [u8], String>),
}

impl<'a> Images<'a> {
    fn encoded(&self, image: &gltf::Image<'a>) -> Encoded<'a> {
        match image.source() {
            gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                Encoded::External(uri)
            }
            gltf::image::Source::Uri { .. } => Encoded::Bytes(
                self.embedded
                    .get(image.index())
                    .and_then(|d| d.as_deref())
                    .ok_or_else(|| "its data: URI was not decoded".to_string()),
            ),
            gltf::image::Source::View { view, .. } => Encoded::Bytes(
                self.buffers
                    .get(view.buffer().index())
                    .and_then(|b| {
                        b.0.get(view.offset()..view.offset().checked_add(view.length())?)
                    })
                    .ok_or_else(|| "its bufferView lies outside its buffer".to_string()),
            ),
        }
    }
}

/// The bytes of a `data:[<media type>];base64,<data>` URI (RFC 2397), the only kind
/// of data URI glTF 2.0 allows. The media type is not trusted: the image's format is
/// guessed from its bytes when decoded.
fn data_uri_bytes(uri: &str) -> std::result::Result<Vec<u8>, String> {
    let rest = uri.strip_prefix("data:").unwrap_or(uri);
    let Some((media, data)) = rest.split_once(',') else {
        return Err("data: URI has no ',' before its data".into());
    };
    if !media.ends_with(";base64") {
        return Err(format!(
            "data: URI '{media}' is not base64-encoded (glTF requires ';base64')"
        ));
    }
    base64::decode(data.trim()).map_err(|e| format!("data: URI is not valid base64 ({e})"))
}

/// Decodes a glTF image (an external file, a buffer view or a `data:` URI; PNG, JPEG
/// or any format the `image` features enable) to RGBA8, marked sRGB (colour) or not.
fn decode_image(
    image: &gltf::Image,
    images: &Images,
    srgb: bool,
) -> std::result::Result<Texture, String> {
    let decoded = match images.encoded(image) {
        Encoded::External(uri) => {
            let decoded = urlencoding_decode(uri);
            let p: PathBuf = images
                .base
                .map_or_else(|| PathBuf::from(&decoded), |b| b.join(&decoded));
            image::ImageReader::open(&p)
                .map_err(|e| format!("'{uri}' cannot be opened ({e})"))?
                .with_guessed_format()
                .map_err(|e| format!("'{uri}': {e}"))?
                .decode()
                .map_err(|e| format!("'{uri}' cannot be decoded ({e})"))?
        }
        Encoded::Bytes(data) => image::ImageReader::new(std::io::Cursor::new(data?))
            .with_guessed_format()
            .map_err(|e| e.to_string())?
            .decode()
            .map_err(|e| format!("embedded image cannot be decoded ({e})"))?,
    };
    let rgba = decoded.to_rgba8();
    Ok(Texture {
        width: rgba.width(),
        height: rgba.height(),
        rgba: rgba.into_raw(),
        srgb,
    })
}

/// Percent-decoding of a relative URI (glTF URIs are RFC 3986).
fn urlencoding_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The metallic-roughness mapping to ggx_aniso (isotropic: strength 0).
fn metallic_roughness(base: DVec3, metallic: f64, roughness: f64, strength: f64) -> Material {
    let alpha = (roughness * roughness).max(MIN_ALPHA);
    let mut m = Material::new(BrdfKind::GgxAniso);
    let p = &mut m.params;
    p.alpha_x = alpha + (1.0 - alpha) * strength * strength;
    p.alpha_y = alpha;
    p.f0 = DVec3::splat(0.04).lerp(base, metallic);
    p.kd = base * (1.0 - metallic);
    m
}

/// (strength, rotation) of KHR_materials_anisotropy on `m`, validated.
fn anisotropy(cx: &Ctx, m: &gltf::Material, where_: &str) -> Result<(f64, f64)> {
    let Some(ext) = m.extension_value("KHR_materials_anisotropy") else {
        return Ok((0.0, 0.0));
    };
    let at = format!("{where_}.extensions.KHR_materials_anisotropy");
    let obj = ext
        .as_object()
        .ok_or_else(|| cx.err(at.clone(), "must be a JSON object"))?;
    let num = |key: &str, default: f64| -> Result<f64> {
        match obj.get(key) {
            None => Ok(default),
            Some(v) => v
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| cx.err(format!("{at}.{key}"), format!("must be a number, got {v}"))),
        }
    };
    let strength = num("anisotropyStrength", 0.0)?;
    if !(0.0..=1.0).contains(&strength) {
        return Err(cx.err(
            format!("{at}.anisotropyStrength"),
            format!("{strength} is outside [0, 1]"),
        ));
    }
    let rotation = num("anisotropyRotation", 0.0)?;
    if let Some(t) = obj.get("anisotropyTexture") {
        let index = t.get("index").and_then(|i| i.as_u64());
        match index {
            Some(i) if (i as usize) < cx.textures => {}
            _ => {
                return Err(cx.err(
                    format!("{at}.anisotropyTexture.index"),
                    format!("must be the index of one of the file's textures, got {t}"),
                ))
            }
        }
    }
    Ok((strength, rotation))
}

fn material(cx: &Ctx, m: &gltf::Material, where_: &str) -> Result<Material> {
    if let Some(raw) = m.extras() {
        let v: serde_json::Value = serde_json::from_str(raw.get())
            .map_err(|e| cx.err(format!("{where_}.extras"), e.to_string()))?;
        if let Some(b) = v.get("burnish") {
            return extras_material(cx, b, &format!("{where_}.extras.burnish"));
        }
    }
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, _] = pbr.base_color_factor();
    let base = DVec3::new(r as f64, g as f64, b as f64);
    let metallic = pbr.metallic_factor() as f64;
    let roughness = pbr.roughness_factor() as f64;
    for (v, key) in [(metallic, "metallicFactor"), (roughness, "roughnessFactor")] {
        if !(0.0..=1.0).contains(&v) {
            return Err(cx.err(
                format!("{where_}.pbrMetallicRoughness.{key}"),
                format!("{v} is outside [0, 1]"),
            ));
        }
    }
    if !base.is_finite() || base.min_element() < 0.0 || base.max_element() > 1.0 {
        return Err(cx.err(
            format!("{where_}.pbrMetallicRoughness.baseColorFactor"),
            format!("{base} is outside [0, 1]"),
        ));
    }
    let (strength, _) = anisotropy(cx, m, where_)?;
    Ok(metallic_roughness(base, metallic, roughness, strength))
}

/// `extras.burnish = {"brdf": NAME, "params": {KEY: number | [r, g, b]}}`.
fn extras_material(cx: &Ctx, v: &serde_json::Value, at: &str) -> Result<Material> {
    let name = v
        .get("brdf")
        .and_then(|n| n.as_str())
        .ok_or_else(|| cx.err(format!("{at}.brdf"), "must be a BRDF name (a string)"))?;
    let kind =
        BrdfKind::from_name(name).map_err(|e| cx.err(format!("{at}.brdf"), e.to_string()))?;
    let mut m = Material::new(kind);
    let Some(params) = v.get("params") else {
        return Ok(m);
    };
    let params = params
        .as_object()
        .ok_or_else(|| cx.err(format!("{at}.params"), "must be a JSON object"))?;
    for (key, value) in params {
        let here = format!("{at}.params.{key}");
        let pn = ParamName::from_name(key)
            .filter(|p| kind.params().contains(p))
            .ok_or_else(|| {
                let takes: Vec<&str> = kind.params().iter().map(|p| p.name()).collect();
                cx.err(
                    here.clone(),
                    format!(
                        "BRDF {name} has no parameter '{key}'; it takes: {}",
                        takes.join(", ")
                    ),
                )
            })?;
        let set = |m: &mut Material, x: f64| {
            m.params
                .set(pn, x)
                .map_err(|e| cx.err(here.clone(), e.to_string()))
        };
        if let Some(x) = value.as_f64() {
            set(&mut m, x)?;
        } else if let Some(arr) = value.as_array().filter(|a| a.len() == 3) {
            let mut c = [0.0; 3];
            for (i, x) in arr.iter().enumerate() {
                let x = x
                    .as_f64()
                    .ok_or_else(|| cx.err(here.clone(), format!("{value} is not three numbers")))?;
                pn.check(x)
                    .map_err(|e| cx.err(here.clone(), e.to_string()))?;
                c[i] = x;
            }
            let c = DVec3::from(c);
            let p = &mut m.params;
            match pn {
                ParamName::Kd => p.kd = c,
                ParamName::Ks => p.ks = c,
                ParamName::Rd => p.rd = c,
                ParamName::Rs => p.rs = c,
                ParamName::F0 => p.f0 = c,
                _ => return Err(cx.err(here, "is a scalar parameter: give one number")),
            }
        } else {
            return Err(cx.err(here, format!("{value} is neither a number nor [r, g, b]")));
        }
    }
    Ok(m)
}

fn light(l: &gltf::khr_lights_punctual::Light, world: &Mat4) -> Light {
    use gltf::khr_lights_punctual::Kind;
    let [r, g, b] = l.color();
    let power = DVec3::new(r as f64, g as f64, b as f64) * l.intensity() as f64;
    let position = world.transform_point3(Vec3::ZERO).as_dvec3();
    match l.kind() {
        Kind::Directional => {
            let along = world
                .transform_vector3(Vec3::NEG_Z)
                .normalize_or(Vec3::NEG_Z);
            Light::Directional {
                direction: (-along).as_dvec3(),
                irradiance: power,
            }
        }
        Kind::Point => Light::Point {
            position,
            intensity: power,
        },
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let along = world
                .transform_vector3(Vec3::NEG_Z)
                .normalize_or(Vec3::NEG_Z);
            Light::Spot {
                position,
                direction: along.as_dvec3(),
                intensity: power,
                inner_cone: inner_cone_angle as f64,
                outer_cone: outer_cone_angle as f64,
            }
        }
    }
}

/// Reads one primitive into `mesh` (world space). Returns whether it has no tangents
/// (neither TANGENT nor TEXCOORD_0).
fn add_primitive(
    cx: &Ctx,
    p: &gltf::Primitive,
    where_: &str,
    buffers: &[gltf::buffer::Data],
    world: &Mat4,
    mesh: &mut Mesh,
) -> Result<bool> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::Semantic;
    let accessor_ok = |sem: Option<gltf::Accessor>, what: &str, format: Format| -> Result<()> {
        if let Some(a) = sem {
            check_accessor(cx, &a, &format!("{where_}.{what}"), buffers, format)?;
        }
        Ok(())
    };
    let pos_acc = p
        .get(&Semantic::Positions)
        .ok_or_else(|| cx.err(format!("{where_}.attributes"), "has no POSITION attribute"))?;
    // The formats the glTF 2.0 specification allows (section 3.7.2.1, "Meshes").
    let vec3 = (D::Vec3, &[T::F32][..]);
    accessor_ok(Some(pos_acc.clone()), "attributes.POSITION", vec3)?;
    accessor_ok(p.get(&Semantic::Normals), "attributes.NORMAL", vec3)?;
    accessor_ok(
        p.get(&Semantic::Tangents),
        "attributes.TANGENT",
        (D::Vec4, &[T::F32]),
    )?;
    accessor_ok(
        p.get(&Semantic::TexCoords(0)),
        "attributes.TEXCOORD_0",
        (D::Vec2, &[T::F32, T::U8, T::U16]),
    )?;
    accessor_ok(
        p.get(&Semantic::TexCoords(1)),
        "attributes.TEXCOORD_1",
        (D::Vec2, &[T::F32, T::U8, T::U16]),
    )?;
    accessor_ok(
        p.indices(),
        "indices",
        (D::Scalar, &[T::U8, T::U16, T::U32]),
    )?;
    let reader = p.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let unreadable = |what: &str| {
        cx.err(
            format!("{where_}.{what}"),
            "accessor data cannot be read from its buffer",
        )
    };
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| unreadable("attributes.POSITION"))?
        .collect();
    let n = positions.len();
    let attr = |v: Option<Vec<[f32; 3]>>, what: &str| -> Result<Option<Vec<[f32; 3]>>> {
        match v {
            Some(v) if v.len() != n => Err(cx.err(
                format!("{where_}.attributes.{what}"),
                format!("has {} elements but POSITION has {n}", v.len()),
            )),
            v => Ok(v),
        }
    };
    let normals = match p.get(&Semantic::Normals) {
        Some(_) => attr(
            Some(
                reader
                    .read_normals()
                    .ok_or_else(|| unreadable("attributes.NORMAL"))?
                    .collect(),
            ),
            "NORMAL",
        )?,
        None => None,
    };
    let tangents: Option<Vec<[f32; 4]>> = match p.get(&Semantic::Tangents) {
        Some(_) => {
            let t: Vec<[f32; 4]> = reader
                .read_tangents()
                .ok_or_else(|| unreadable("attributes.TANGENT"))?
                .collect();
            if t.len() != n {
                return Err(cx.err(
                    format!("{where_}.attributes.TANGENT"),
                    format!("has {} elements but POSITION has {n}", t.len()),
                ));
            }
            Some(t)
        }
        None => None,
    };
    let read_uvs = |set: u32| -> Result<Option<Vec<[f32; 2]>>> {
        if p.get(&Semantic::TexCoords(set)).is_none() {
            return Ok(None);
        }
        let t: Vec<[f32; 2]> = reader
            .read_tex_coords(set)
            .ok_or_else(|| unreadable(&format!("attributes.TEXCOORD_{set}")))?
            .into_f32()
            .collect();
        Ok((t.len() == n).then_some(t))
    };
    let uvs = read_uvs(0)?;
    let uvs1 = read_uvs(1)?;
    // TEXCOORD_0 in xy, TEXCOORD_1 in zw.
    let uv_of = |i: usize| -> Vec4 {
        let a = uvs.as_ref().map_or([0.0; 2], |u| u[i]);
        let b = uvs1.as_ref().map_or([0.0; 2], |u| u[i]);
        Vec4::new(a[0], a[1], b[0], b[1])
    };
    let mut indices: Vec<u32> = match p.indices() {
        Some(_) => reader
            .read_indices()
            .ok_or_else(|| unreadable("indices"))?
            .into_u32()
            .collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(k) = indices.iter().position(|&i| i as usize >= n) {
        return Err(cx.err(
            format!("{where_}.indices"),
            format!(
                "index {} (element {k}) is out of range: the primitive has {n} vertices",
                indices[k]
            ),
        ));
    }
    indices = match p.mode() {
        Mode::TriangleStrip => (2..indices.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [indices[i - 2], indices[i - 1], indices[i]]
                } else {
                    [indices[i - 1], indices[i - 2], indices[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .flat_map(|i| [indices[i - 1], indices[i], indices[0]])
            .collect(),
        _ => {
            let whole = indices.len() / 3 * 3;
            indices.truncate(whole);
            indices
        }
    };
    let finite = |name: &str, all_finite: bool| {
        if all_finite {
            Ok(())
        } else {
            Err(cx.err(
                format!("{where_}.attributes.{name}"),
                "has a non-finite value",
            ))
        }
    };
    finite(
        "POSITION",
        positions.iter().flatten().all(|x| x.is_finite()),
    )?;
    if let Some(v) = &normals {
        finite("NORMAL", v.iter().flatten().all(|x| x.is_finite()))?;
    }
    if let Some(v) = &tangents {
        finite("TANGENT", v.iter().flatten().all(|x| x.is_finite()))?;
    }
    for (set, v) in [(0, &uvs), (1, &uvs1)] {
        if let Some(v) = v {
            finite(
                &format!("TEXCOORD_{set}"),
                v.iter().flatten().all(|x| x.is_finite()),
            )?;
        }
    }

    // Local-space corners: de-indexed when normals or tangents must be made per face.
    let deindex = normals.is_none() || (tangents.is_none() && uvs.is_some());
    let (pos, nrm, tan, uv): (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>, Vec<Vec4>);
    let tri_indices: Vec<u32>;
    if deindex {
        let corners: Vec<usize> = indices.iter().map(|&i| i as usize).collect();
        pos = corners.iter().map(|&i| Vec3::from(positions[i])).collect();
        nrm = match &normals {
            Some(nv) => corners.iter().map(|&i| Vec3::from(nv[i])).collect(),
            None => pos
                .chunks_exact(3)
                .flat_map(|t| {
                    let f = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
                    [f, f, f]
                })
                .collect(),
        };
        tan = match (&tangents, &uvs) {
            (Some(tv), _) => corners.iter().map(|&i| Vec4::from(tv[i])).collect(),
            (None, Some(uv)) => {
                let uv: Vec<[f32; 2]> = corners.iter().map(|&i| uv[i]).collect();
                mikk_tangents(&pos, &nrm, &uv)
            }
            (None, None) => vec![Vec4::ZERO; pos.len()],
        };
        uv = corners.iter().map(|&i| uv_of(i)).collect();
        tri_indices = (0..pos.len() as u32).collect();
    } else {
        pos = positions.iter().map(|&p| Vec3::from(p)).collect();
        nrm = normals
            .as_ref()
            .map(|nv| nv.iter().map(|&v| Vec3::from(v)).collect())
            .unwrap_or_default();
        tan = match &tangents {
            Some(tv) => tv.iter().map(|&v| Vec4::from(v)).collect(),
            None => vec![Vec4::ZERO; pos.len()],
        };
        uv = (0..pos.len()).map(uv_of).collect();
        tri_indices = indices;
    }
    let no_tangent = tangents.is_none() && uvs.is_none();

    let normal_matrix = Mat3::from_mat4(*world).inverse().transpose();
    let linear = Mat3::from_mat4(*world);
    let mirrored = linear.determinant() < 0.0;
    let base = mesh.vertices.len() as u32;
    for (((p, n), t), uv) in pos.iter().zip(&nrm).zip(&tan).zip(&uv) {
        let wp = world.transform_point3(*p);
        if !wp.is_finite() {
            return Err(cx.err(
                where_.to_string(),
                "the node transforms take a vertex to a non-finite position",
            ));
        }
        let wn = (normal_matrix * *n).normalize_or_zero();
        // A tangent the transform overflows takes the zero fallback, like a missing one.
        let wt = Some(linear * t.truncate())
            .filter(|t| t.is_finite())
            .unwrap_or(Vec3::ZERO);
        let w = if t.w < 0.0 { -1.0 } else { 1.0 } * if mirrored { -1.0 } else { 1.0 };
        mesh.vertices.push(Vertex {
            position: wp.to_array(),
            normal: wn.to_array(),
            tangent: [wt.x, wt.y, wt.z, w],
            uv: uv.to_array(),
        });
    }
    for tri in tri_indices.chunks_exact(3) {
        if mirrored {
            mesh.indices
                .extend([base + tri[0], base + tri[2], base + tri[1]]);
        } else {
            mesh.indices
                .extend([base + tri[0], base + tri[1], base + tri[2]]);
        }
    }
    Ok(no_tangent)
}

/// An attribute's allowed element type and component types.
type Format = (
    gltf::accessor::Dimensions,
    &'static [gltf::accessor::DataType],
);

/// Checks that an accessor has a format its attribute allows, lies inside its buffer
/// view, and the view inside its buffer (the gltf crate's reader assumes a validated
/// format and panics on another; on a short view it returns nothing or fewer items).
fn check_accessor(
    cx: &Ctx,
    a: &gltf::Accessor,
    where_: &str,
    buffers: &[gltf::buffer::Data],
    (dims, types): Format,
) -> Result<()> {
    let at = format!("{where_} (accessors[{}])", a.index());
    if a.dimensions() != dims || !types.contains(&a.data_type()) {
        return Err(cx.err(
            at,
            format!(
                "accessor is {:?} of {:?}, but this attribute must be {dims:?} of {}",
                a.dimensions(),
                a.data_type(),
                types
                    .iter()
                    .map(|t| format!("{t:?}"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        ));
    }
    if a.count() == 0 {
        return Err(cx.err(at, "accessor count is 0"));
    }
    if a.sparse().is_some() {
        return Err(cx.err(at, "sparse accessors are not supported"));
    }
    let Some(view) = a.view() else {
        return Err(cx.err(at, "accessor has no bufferView"));
    };
    let buf_len = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
    let view_end = view.offset() as u64 + view.length() as u64;
    if view_end > buf_len as u64 {
        return Err(cx.err(
            format!("bufferViews[{}]", view.index()),
            format!(
                "bytes {}..{view_end} lie outside buffers[{}] ({buf_len} bytes)",
                view.offset(),
                view.buffer().index()
            ),
        ));
    }
    let elem = a.size() as u64;
    let stride = view.stride().map_or(elem, |s| s as u64);
    let end = a.offset() as u64 + stride * (a.count() as u64 - 1) + elem;
    if end > view.length() as u64 {
        return Err(cx.err(
            at,
            format!(
                "{} elements from byte {} need {end} bytes, but bufferViews[{}] has {}",
                a.count(),
                a.offset(),
                view.index(),
                view.length()
            ),
        ));
    }
    Ok(())
}

struct MikkInput<'a> {
    pos: &'a [Vec3],
    nrm: &'a [Vec3],
    uv: &'a [[f32; 2]],
    out: Vec<Vec4>,
}

impl mikktspace::Geometry for MikkInput<'_> {
    fn num_faces(&self) -> usize {
        self.pos.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.pos[face * 3 + vert].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.nrm[face * 3 + vert].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uv[face * 3 + vert]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        // MikkTSpace's sign makes the bitangent follow +∂p/∂v; glTF's v runs down the
        // image while a normal texture's green (the bitangent) points up it, so glTF's
        // w is the negated sign (three.js' computeMikkTSpaceTangents negates it too).
        let [x, y, z, w] = tangent;
        self.out[face * 3 + vert] = Vec4::new(x, y, z, -w);
    }
}

/// MikkTSpace tangents of de-indexed triangles (w = bitangent sign, glTF's convention).
fn mikk_tangents(pos: &[Vec3], nrm: &[Vec3], uv: &[[f32; 2]]) -> Vec<Vec4> {
    // Unit normals: a zero or non-finite one becomes its face's normal (then +z).
    let nrm: Vec<Vec3> = nrm
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let t = &pos[i - i % 3..];
            let face = || (t[1] - t[0]).cross(t[2] - t[0]).normalize_or(Vec3::Z);
            n.try_normalize().unwrap_or_else(face)
        })
        .collect();
    let mut g = MikkInput {
        pos,
        nrm: &nrm,
        uv,
        out: vec![Vec4::ZERO; pos.len()],
    };
    // On failure (degenerate input) the tangents stay zero: the raster pass falls back
    // to an arbitrary tangent in the tangent plane. The mikktspace crate (0.3) can also
    // panic on degenerate input (an index out of bounds in its vertex welding, found
    // by the fuzzer), which is caught and treated the same way.
    let generated = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        mikktspace::generate_tangents(&mut g)
    }));
    match generated {
        // On near-degenerate triangles (positions ~1e-34 apart, found by the fuzzer)
        // it reports success with NaN tangents; those get the zero fallback too.
        Ok(true) => g
            .out
            .into_iter()
            .map(|t| if t.is_finite() { t } else { Vec4::ZERO })
            .collect(),
        _ => vec![Vec4::ZERO; pos.len()],
    }
}

type CameraChoice = (Camera, Option<f32>, String);

fn pick_camera(
    cx: &Ctx,
    doc: &gltf::Document,
    nodes: &[Option<Mat4>],
    wanted: Option<usize>,
    bounds: Option<(Vec3, Vec3)>,
) -> Result<CameraChoice> {
    let count = doc.cameras().len();
    let index = match wanted {
        Some(i) if i >= count => {
            return Err(cx.err(
                "cameras",
                format!("--camera {i}: the file has {count} camera(s)"),
            ))
        }
        Some(i) => Some(i),
        None => (count > 0).then_some(0),
    };
    let Some(i) = index else {
        let (lo, hi) = bounds.unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let c = (lo + hi) * 0.5;
        let r = ((hi - lo).length() * 0.5).max(1e-6);
        let fov = 45.0f32;
        let d = r / (fov.to_radians() * 0.5).sin();
        return Ok((
            Camera::Pinhole {
                eye: c + Vec3::new(0.0, 0.0, d),
                target: c,
                up: Vec3::Y,
                fov_y_deg: fov,
            },
            None,
            "the default camera (no camera in the file): 45° pinhole from +Z framing the bounds"
                .into(),
        ));
    };
    let Some(world) = nodes[i] else {
        return Err(cx.err(
            format!("cameras[{i}]"),
            "no node of the scene uses this camera, so it has no position",
        ));
    };
    let cam = doc
        .cameras()
        .nth(i)
        .ok_or_else(|| cx.err(format!("cameras[{i}]"), "missing"))?;
    let eye = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
    if forward == Vec3::ZERO || up == Vec3::ZERO || forward.cross(up).length() < 1e-6 {
        return Err(cx.err(
            format!("cameras[{i}]"),
            "its node's transform is degenerate",
        ));
    }
    Ok(match cam.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let fov = p.yfov().to_degrees();
            if !(fov > 0.0 && fov < 180.0) {
                return Err(cx.err(
                    format!("cameras[{i}].perspective.yfov"),
                    format!("{} is not in (0, π)", p.yfov()),
                ));
            }
            (
                Camera::Pinhole {
                    eye,
                    target: eye + forward,
                    up,
                    fov_y_deg: fov,
                },
                p.aspect_ratio(),
                format!("cameras[{i}] (perspective)"),
            )
        }
        gltf::camera::Projection::Orthographic(o) => {
            let (xm, ym) = (o.xmag().abs(), o.ymag().abs());
            if !(xm > 0.0 && ym > 0.0 && xm.is_finite() && ym.is_finite()) {
                return Err(cx.err(
                    format!("cameras[{i}].orthographic"),
                    "xmag and ymag must be non-zero",
                ));
            }
            (
                Camera::Orthographic {
                    center: eye,
                    forward,
                    up,
                    half_width: xm,
                    half_height: ym,
                },
                Some(xm / ym),
                format!("cameras[{i}] (orthographic)"),
            )
        }
    })
}
