//! glTF scenes through the raster G-buffer pass: a tessellated sphere against the
//! analytic one, MikkTSpace tangents, the photometric light mapping, the Khronos sample
//! models against committed golden images, and bad files.

mod common;

use std::path::{Path, PathBuf};

use burnish::brdf::{BrdfKind, Material, ParamName};
use burnish::gbuffer::raster::RasterGBufferPass;
use burnish::pass::environment::{EnvSettings, Strategy};
use burnish::render::{Environment, Frame, Renderer};
use burnish::scene::gltf::{load, GltfScene, LoadOptions};
use burnish::scene::{default_lights, showcase_material, Scene};
use common::{write_artifact, Gpu};
use glam::{DVec3, Vec3};
use serde_json::{json, Value};

// ---------------------------------------------------------------- file writers

/// Little-endian bytes of f32s / u32s.
fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn u32_bytes(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Geometry of one primitive, host side.
struct Geometry {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    tangents: Option<Vec<[f32; 4]>>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u32>,
}

/// The buffer, views, accessors and mesh JSON of `g` (one primitive of material 0).
fn mesh_json(g: &Geometry) -> (Vec<u8>, Value) {
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut add = |bytes: Vec<u8>, count: usize, kind: &str, component: u32, extra: Value| {
        let offset = bin.len();
        bin.extend_from_slice(&bytes);
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}));
        let mut a = json!({"bufferView": views.len() - 1, "componentType": component,
                           "count": count, "type": kind});
        if let (Some(a), Some(e)) = (a.as_object_mut(), extra.as_object()) {
            a.extend(e.clone());
        }
        accessors.push(a);
        accessors.len() - 1
    };
    let flat3: Vec<f32> = g.positions.iter().flatten().copied().collect();
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in &g.positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let n = g.positions.len();
    let pos = add(
        f32_bytes(&flat3),
        n,
        "VEC3",
        5126,
        json!({"min": lo, "max": hi}),
    );
    let nrm_flat: Vec<f32> = g.normals.iter().flatten().copied().collect();
    let nrm = add(f32_bytes(&nrm_flat), n, "VEC3", 5126, json!({}));
    let uv_flat: Vec<f32> = g.uvs.iter().flatten().copied().collect();
    let uv = add(f32_bytes(&uv_flat), n, "VEC2", 5126, json!({}));
    let mut attributes = json!({"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv});
    if let Some(t) = &g.tangents {
        let flat: Vec<f32> = t.iter().flatten().copied().collect();
        attributes["TANGENT"] = json!(add(f32_bytes(&flat), n, "VEC4", 5126, json!({})));
    }
    let idx = add(
        u32_bytes(&g.indices),
        g.indices.len(),
        "SCALAR",
        5125,
        json!({}),
    );
    let doc = json!({
        "bufferViews": views,
        "accessors": accessors,
        "meshes": [{"primitives": [{"attributes": attributes, "indices": idx, "material": 0}]}],
    });
    (bin, doc)
}

/// Writes `doc` (a whole glTF document without `buffers`) and `bin` as NAME.gltf +
/// NAME.bin in `dir`.
fn write_gltf(dir: &Path, name: &str, mut doc: Value, bin: &[u8]) -> PathBuf {
    std::fs::write(dir.join(format!("{name}.bin")), bin).unwrap();
    doc["buffers"] = json!([{"uri": format!("{name}.bin"), "byteLength": bin.len()}]);
    doc["asset"] = json!({"version": "2.0"});
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

/// Writes `doc` and `bin` as one NAME.glb in `dir`.
fn write_glb(dir: &Path, name: &str, mut doc: Value, bin: &[u8]) -> PathBuf {
    doc["buffers"] = json!([{"byteLength": bin.len()}]);
    doc["asset"] = json!({"version": "2.0"});
    let mut js = serde_json::to_vec(&doc).unwrap();
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + js.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    let path = dir.join(format!("{name}.glb"));
    std::fs::write(&path, out).unwrap();
    path
}

/// A UV sphere of radius 1 at the origin, parametrized like the analytic sphere:
/// p = (sinθ sinφ, cosθ, sinθ cosφ), tangent ∝ ∂p/∂φ ∝ (z, 0, −x) (latitude circles
/// around +Y), handedness +1, outward CCW triangles.
fn uv_sphere(n_lon: usize, n_lat: usize) -> Geometry {
    let mut g = Geometry {
        positions: Vec::new(),
        normals: Vec::new(),
        tangents: Some(Vec::new()),
        uvs: Vec::new(),
        indices: Vec::new(),
    };
    for i in 0..=n_lat {
        let theta = std::f64::consts::PI * i as f64 / n_lat as f64;
        for j in 0..=n_lon {
            let phi = std::f64::consts::TAU * j as f64 / n_lon as f64;
            let p = DVec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            );
            let t = DVec3::new(phi.cos(), 0.0, -phi.sin());
            g.positions.push(p.as_vec3().to_array());
            g.normals.push(p.as_vec3().to_array());
            g.tangents
                .as_mut()
                .unwrap()
                .push([t.x as f32, t.y as f32, t.z as f32, 1.0]);
            g.uvs
                .push([j as f32 / n_lon as f32, i as f32 / n_lat as f32]);
        }
    }
    let at = |i: usize, j: usize| (i * (n_lon + 1) + j) as u32;
    for i in 0..n_lat {
        for j in 0..n_lon {
            for tri in [
                [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
            ] {
                let p = |k: u32| Vec3::from(g.positions[k as usize]);
                let (a, b, c) = (p(tri[0]), p(tri[1]), p(tri[2]));
                let face = (b - a).cross(c - a);
                if face.length() < 1e-12 {
                    continue; // collapsed at a pole
                }
                if face.dot(a + b + c) > 0.0 {
                    g.indices.extend(tri);
                } else {
                    g.indices.extend([tri[0], tri[2], tri[1]]);
                }
            }
        }
    }
    g
}

/// The `extras` of a material selecting `m` (see burnish::scene::gltf).
fn extras(m: &Material) -> Value {
    let p = &m.params;
    let mut params = serde_json::Map::new();
    for &name in m.kind.params() {
        let v = match name {
            ParamName::Kd => json!(p.kd.to_array()),
            ParamName::Ks => json!(p.ks.to_array()),
            ParamName::Rd => json!(p.rd.to_array()),
            ParamName::Rs => json!(p.rs.to_array()),
            ParamName::F0 => json!(p.f0.to_array()),
            ParamName::N => json!(p.n),
            ParamName::AlphaX => json!(p.alpha_x),
            ParamName::AlphaY => json!(p.alpha_y),
            ParamName::Nu => json!(p.nu),
            ParamName::Nv => json!(p.nv),
        };
        params.insert(name.name().to_string(), v);
    }
    json!({"burnish": {"brdf": m.kind.name(), "params": params}})
}

/// RMS over pixels covered in both frames and channels of |a − b| / max(b, floor),
/// floor 1e-3 of b's peak (as tests/frame.rs), and the fraction of b's covered pixels
/// that `a` also covers.
fn rms_relative(a: &Frame, b: &Frame) -> (f64, f64) {
    let peak = b
        .pixels
        .iter()
        .map(|p| p[0].max(p[1]).max(p[2]) as f64)
        .fold(0.0, f64::max);
    let floor = 1e-3 * peak;
    let (mut sum, mut n, mut both, mut covered) = (0.0, 0usize, 0usize, 0usize);
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        if y[3] == 0.0 {
            continue;
        }
        covered += 1;
        if x[3] == 0.0 {
            continue;
        }
        both += 1;
        for c in 0..3 {
            let rel = (x[c] as f64 - y[c] as f64).abs() / (y[c] as f64).abs().max(floor);
            sum += rel * rel;
            n += 1;
        }
    }
    (
        (sum / n.max(1) as f64).sqrt(),
        both as f64 / covered.max(1) as f64,
    )
}

fn sphere_doc(material: &Material) -> Value {
    json!({
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"mesh": 0},
            {"camera": 0, "translation": [0.0, 0.0, 10.0]}
        ],
        "cameras": [{"type": "orthographic",
                     "orthographic": {"xmag": 1.1, "ymag": 1.1, "znear": 0.01, "zfar": 100.0}}],
        "materials": [{"extras": extras(material)}],
    })
}

fn load_sized(path: &Path, size: u32) -> GltfScene {
    load(
        path,
        &LoadOptions {
            camera: None,
            size: Some((size, size)),
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

const SPHERE_SIZE: u32 = 160;
/// Relative RMSE bound of the tessellated sphere against the analytic one.
const SPHERE_RMSE: f64 = 1e-3;

#[test]
fn uv_sphere_renders_like_the_analytic_sphere_for_every_brdf() {
    let dir = tempfile::tempdir().unwrap();
    let geometry = uv_sphere(1024, 512);
    let (bin, mesh) = mesh_json(&geometry);
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let mut failures = Vec::new();
    for (k, kind) in BrdfKind::ALL.into_iter().enumerate() {
        let material = showcase_material(kind);
        let mut doc = sphere_doc(&material);
        for key in ["bufferViews", "accessors", "meshes"] {
            doc[key] = mesh[key].clone();
        }
        // Both containers: .gltf with an external buffer and .glb.
        let path = if k % 2 == 0 {
            write_gltf(dir.path(), "sphere", doc, &bin)
        } else {
            write_glb(dir.path(), "sphere", doc, &bin)
        };
        let loaded = load_sized(&path, SPHERE_SIZE);
        let mut analytic = Scene::builtin("sphere", Some(material)).unwrap();
        analytic.width = SPHERE_SIZE;
        analytic.height = SPHERE_SIZE;
        assert_eq!(
            loaded.scene.camera, analytic.camera,
            "the file's orthographic camera"
        );
        assert_eq!(
            loaded.scene.materials,
            vec![material],
            "extras → {}",
            kind.name()
        );
        let mut scene = loaded.scene.clone();
        scene.lights = default_lights();
        let mesh_frame = renderer
            .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
            .unwrap();
        let exact = renderer.render(&gpu, &analytic).unwrap();
        let (rmse, coverage) = rms_relative(&mesh_frame.rendered.frame, &exact.frame);
        println!(
            "{}: relative RMSE {rmse:.2e} over covered pixels, coverage {coverage:.4}",
            kind.name()
        );
        assert!(coverage > 0.99, "{}: coverage {coverage}", kind.name());
        if rmse > SPHERE_RMSE {
            let f = &mesh_frame.rendered.frame;
            let a = write_artifact(
                &format!("gltf_sphere_{}", kind.name()),
                f.width,
                f.height,
                &f.pixels,
            );
            failures.push(format!(
                "{}: {rmse:.2e} (actual {})",
                kind.name(),
                a.display()
            ));
        }
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
    assert!(
        failures.is_empty(),
        "relative RMSE over {SPHERE_RMSE}: {failures:?}"
    );
}

#[test]
fn mikktspace_tangents_give_the_same_image_for_isotropic_materials() {
    let dir = tempfile::tempdir().unwrap();
    let mut geometry = uv_sphere(256, 128);
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let mut frames = Vec::new();
    for with_tangents in [true, false] {
        if !with_tangents {
            geometry.tangents = None;
        }
        let (bin, mesh) = mesh_json(&geometry);
        // Isotropic GGX (strength 0) through the metallic-roughness mapping.
        let mut doc = sphere_doc(&Material::new(BrdfKind::Lambert));
        doc["materials"] = json!([{"pbrMetallicRoughness": {
            "baseColorFactor": [0.8, 0.5, 0.3, 1.0], "metallicFactor": 0.5, "roughnessFactor": 0.4}}]);
        for key in ["bufferViews", "accessors", "meshes"] {
            doc[key] = mesh[key].clone();
        }
        let path = write_gltf(dir.path(), "sphere", doc, &bin);
        let loaded = load_sized(&path, 96);
        assert!(loaded.scene.materials[0].is_isotropic());
        if !with_tangents {
            // MikkTSpace ran: with u = φ/2π its tangents follow ∂p/∂u ∝ (z, 0, −x), the
            // tangents the file had. Checked on the loaded vertices: a failed generation
            // leaves zeros there (the raster pass's fallback, cross(+Y, n), would hide it
            // in the image, being the same vector on this sphere).
            let mut checked = 0;
            for v in &loaded.mesh.vertices {
                let (p, t) = (Vec3::from(v.position), Vec3::from_slice(&v.tangent[..3]));
                let along = Vec3::new(p.z, 0.0, -p.x);
                if along.length() < 0.2 {
                    continue; // near the poles
                }
                assert!(t.length() > 0.5, "MikkTSpace tangent {t} at {p}");
                let cos = t.normalize().dot(along.normalize());
                assert!(
                    cos > 0.99,
                    "MikkTSpace tangent {t} at {p}: cos {cos} to (z, 0, -x)"
                );
                checked += 1;
            }
            assert!(checked > 1000, "{checked} vertices checked");
        }
        let mut scene = loaded.scene.clone();
        scene.lights = default_lights();
        let f = renderer
            .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
            .unwrap();
        frames.push(f.rendered.frame);
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
    let covered = frames[1].pixels.iter().filter(|p| p[3] != 0.0).count();
    assert!(covered > 1000, "{covered} pixels covered");
    let (rmse, coverage) = rms_relative(&frames[1], &frames[0]);
    println!("MikkTSpace vs supplied tangents: relative RMSE {rmse:.2e}, coverage {coverage}");
    assert_eq!(coverage, 1.0);
    assert!(rmse < 1e-5, "relative RMSE {rmse}");
}

/// A 4×4 square at y = 0 facing +Y, seen from above by an orthographic camera.
fn plane_doc(lights: Value, light_node: Value) -> (Vec<u8>, Value) {
    let g = Geometry {
        positions: vec![
            [-2.0, 0.0, -2.0],
            [2.0, 0.0, -2.0],
            [2.0, 0.0, 2.0],
            [-2.0, 0.0, 2.0],
        ],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        tangents: Some(vec![[1.0, 0.0, 0.0, 1.0]; 4]),
        uvs: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        indices: vec![0, 2, 1, 0, 3, 2],
    };
    let (bin, mesh) = mesh_json(&g);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let mut doc = json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": lights}},
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"mesh": 0},
            // Looking down −Y: −Z rotated by −90° about X.
            {"camera": 0, "translation": [0.0, 5.0, 0.0], "rotation": [-s, 0.0, 0.0, s]},
            light_node
        ],
        "cameras": [{"type": "orthographic",
                     "orthographic": {"xmag": 2.0, "ymag": 2.0, "znear": 0.01, "zfar": 100.0}}],
        "materials": [{"extras": {"burnish": {"brdf": "lambert", "params": {"kd": 0.5}}}}],
    });
    for key in ["bufferViews", "accessors", "meshes"] {
        doc[key] = mesh[key].clone();
    }
    (bin, doc)
}

#[test]
fn photometric_lights_follow_the_documented_mapping() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let kd = 0.5 / std::f64::consts::PI;
    // (light, its node, expected radiance at a point p of the plane by the mapping
    // 1 cd ↦ 1 W/sr, 1 lx ↦ 1 W/m²).
    let tilt = -60f64.to_radians() / 2.0;
    type Expect = Box<dyn Fn(DVec3) -> f64>;
    let cases: Vec<(&str, Value, Value, Expect)> = vec![
        (
            "point 1 cd",
            json!([{"type": "point", "intensity": 1.0}]),
            json!({"translation": [0.3, 1.0, -0.2],
                   "extensions": {"KHR_lights_punctual": {"light": 0}}}),
            Box::new(move |p: DVec3| {
                let l = DVec3::new(0.3, 1.0, -0.2) - p;
                kd * 1.0 * (l.y / l.length()) / l.length_squared()
            }),
        ),
        (
            "directional 1 lx",
            json!([{"type": "directional", "intensity": 1.0, "color": [1.0, 0.5, 0.25]}]),
            // Shines along −Z rotated by −60° about X: (0, −sin 60°, −cos 60°).
            json!({"rotation": [tilt.sin(), 0.0, 0.0, tilt.cos()],
                   "extensions": {"KHR_lights_punctual": {"light": 0}}}),
            Box::new(move |_p: DVec3| kd * 60f64.to_radians().sin()),
        ),
        (
            "spot 1 cd",
            // Inner 0.3 rad, outer 0.6 rad, pointing down: −Z rotated by −90° about X.
            json!([{"type": "spot", "intensity": 1.0,
                    "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.6}}]),
            json!({"translation": [0.3, 1.5, -0.2],
                   "rotation": [-(0.5f64.sqrt()), 0.0, 0.0, 0.5f64.sqrt()],
                   "extensions": {"KHR_lights_punctual": {"light": 0}}}),
            Box::new(move |p: DVec3| {
                // KHR_lights_punctual: angularAttenuation = saturate(cd · scale + offset)²,
                // scale = 1 / max(0.001, cos inner − cos outer), offset = −cos outer · scale,
                // cd = dot(spot direction, light → point).
                let l = DVec3::new(0.3, 1.5, -0.2) - p;
                let cd = (-l.normalize()).dot(DVec3::NEG_Y);
                let scale = 1.0 / (0.3f64.cos() - 0.6f64.cos()).max(0.001);
                let a = (cd * scale - 0.6f64.cos() * scale).clamp(0.0, 1.0);
                kd * a * a * (l.y / l.length()) / l.length_squared()
            }),
        ),
    ];
    for (name, lights, node, expect) in cases {
        let (bin, doc) = plane_doc(lights, node);
        let path = write_glb(dir.path(), "plane", doc, &bin);
        let loaded = load_sized(&path, 64);
        assert_eq!(loaded.scene.lights.len(), 1, "{name}");
        let f = renderer
            .render_mesh(&gpu, &raster, &loaded.scene, &loaded.mesh, None)
            .unwrap();
        let (frame, gb) = (&f.rendered.frame, &f.rendered.gbuffer);
        let color = if name.starts_with("directional") {
            [1.0, 0.5, 0.25]
        } else {
            [1.0; 3]
        };
        let mut worst = 0.0f64;
        let mut n = 0;
        // Spot: pixels outside the cone, in its falloff and inside the inner cone.
        let mut regions = [0usize; 3];
        for (px, pos) in frame.pixels.iter().zip(&gb.position) {
            if px[3] == 0.0 {
                continue;
            }
            n += 1;
            let p = DVec3::new(pos[0] as f64, pos[1] as f64, pos[2] as f64);
            let want = expect(p);
            if name.starts_with("spot") {
                let l = (DVec3::new(0.3, 1.5, -0.2) - p).normalize();
                let angle = (-l).dot(DVec3::NEG_Y).clamp(-1.0, 1.0).acos();
                regions[if angle >= 0.6 {
                    0
                } else if angle > 0.3 {
                    1
                } else {
                    2
                }] += 1;
            }
            for c in 0..3 {
                let w = want * color[c];
                // Outside a spot's cone the radiance is 0: the error there is absolute,
                // against 1e-3 of kd/π.
                worst = worst.max((px[c] as f64 - w).abs() / w.max(1e-3 * kd));
            }
        }
        // burnish's own f64 reference of the direct pass agrees with the formula too.
        let mut view = loaded.scene.view();
        (view.width, view.height) = (frame.width, frame.height);
        let reference = burnish::pass::direct::reference(
            &loaded.scene.materials,
            &loaded.scene.lights,
            &view,
            gb,
        );
        let mut worst_ref = 0.0f64;
        for (r, pos) in reference.iter().zip(&gb.position) {
            let want = expect(DVec3::new(pos[0] as f64, pos[1] as f64, pos[2] as f64));
            worst_ref =
                worst_ref.max((r.x - want * color[0]).abs() / (want * color[0]).max(1e-3 * kd));
        }
        println!(
            "{name}: {n} pixels, worst relative error {worst:.2e} (f64 reference {worst_ref:.2e}), spot regions {regions:?}"
        );
        assert!(worst_ref < 1e-4, "{name}: f64 reference off by {worst_ref}");
        if name.starts_with("spot") {
            assert!(
                regions.iter().all(|&r| r > 100),
                "{name}: the frame sees outside, falloff and inner cone: {regions:?}"
            );
        }
        assert_eq!(n, 64 * 64, "{name}: the plane fills the frame");
        assert!(worst < 1e-4, "{name}: worst relative error {worst}");
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
}

// ---------------------------------------------------------------- sample models

/// A file under the shared data directory (`../shared/data/gltf/`), or `None` after
/// SKIPPED (a panic under CI), through tests/common's finder.
fn sample(name: &str) -> Option<PathBuf> {
    common::data_file(&format!("../gltf/{name}"))
}

const SAMPLES: [&str; 5] = [
    "AnisotropyBarnLamp/AnisotropyBarnLamp.gltf",
    "AnisotropyRotationTest/AnisotropyRotationTest.glb",
    "AnisotropyStrengthTest/AnisotropyStrengthTest.glb",
    "NormalTangentTest/NormalTangentTest.glb",
    "NormalTangentMirrorTest/NormalTangentMirrorTest.glb",
];

const GOLDEN_SIZE: u32 = 128;
/// Mean and largest |difference| of the tone-mapped 8-bit images, in 1/255 steps.
const GOLDEN_MEAN: f64 = 0.5;
const GOLDEN_MAX: u8 = 24;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/gltf")
}

/// Compares `frame` (tone-mapped) with the committed golden PNG; writes it instead when
/// BURNISH_UPDATE_GOLDEN=1. On a mismatch writes the actual and difference images
/// under the test's target directory and returns the problem.
fn check_golden(name: &str, frame: &Frame) -> Option<String> {
    let golden = golden_dir().join(format!("{name}.png"));
    let artifacts = Path::new(env!("CARGO_TARGET_TMPDIR")).join("artifacts");
    std::fs::create_dir_all(&artifacts).unwrap();
    let actual_path = artifacts.join(format!("{name}.actual.png"));
    burnish::output::write_png(&actual_path, frame, 1.0).unwrap();
    if std::env::var("BURNISH_UPDATE_GOLDEN").as_deref() == Ok("1") {
        std::fs::create_dir_all(golden_dir()).unwrap();
        std::fs::copy(&actual_path, &golden).unwrap();
        return None;
    }
    let actual = image::open(&actual_path).unwrap().to_rgba8();
    let want = match image::open(&golden) {
        Ok(i) => i.to_rgba8(),
        Err(e) => {
            return Some(format!(
                "{}: {e} (BURNISH_UPDATE_GOLDEN=1 writes it)",
                golden.display()
            ))
        }
    };
    if actual.dimensions() != want.dimensions() {
        return Some(format!(
            "{name}: size {:?} vs golden {:?}",
            actual.dimensions(),
            want.dimensions()
        ));
    }
    let mut diff = image::RgbaImage::new(actual.width(), actual.height());
    let (mut sum, mut max) = (0u64, 0u8);
    for ((a, b), d) in actual.pixels().zip(want.pixels()).zip(diff.pixels_mut()) {
        for c in 0..4 {
            let x = a[c].abs_diff(b[c]);
            sum += x as u64;
            max = max.max(x);
            d[c] = if c == 3 { 255 } else { x.saturating_mul(8) };
        }
    }
    let mean = sum as f64 / (actual.len() as f64);
    println!("{name}: mean |Δ| {mean:.3}/255, max {max}/255 against the golden image");
    if mean > GOLDEN_MEAN || max > GOLDEN_MAX {
        let diff_path = artifacts.join(format!("{name}.diff.png"));
        diff.save(&diff_path).unwrap();
        return Some(format!(
            "{name}: mean |Δ| {mean:.3}, max {max} (bounds {GOLDEN_MEAN}, {GOLDEN_MAX}); actual {}, diff {}",
            actual_path.display(),
            diff_path.display()
        ));
    }
    None
}

#[test]
fn sample_models_render_validation_clean_and_match_their_golden_images() {
    let Some(first) = sample(SAMPLES[0]) else {
        return;
    };
    let Some(map_path) = common::data_file("studio_small_05_1k.hdr") else {
        return;
    };
    let _ = first;
    let (map, _) = burnish::env::EnvMap::load(&map_path).unwrap();
    let gpu = Gpu::new();
    let gpu_map = burnish::env::GpuEnvironment::upload(&gpu, &map).unwrap();
    let lit = Renderer::new(&gpu).unwrap();
    let env_renderer = Renderer::with_environment(&gpu, Strategy::Fis).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let mut problems = Vec::new();
    for name in SAMPLES {
        let path = sample(name).unwrap();
        let loaded = load_sized(&path, GOLDEN_SIZE);
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
        // Base colour, metallic-roughness, occlusion and anisotropy-strength textures
        // are shaded now: no warning says they are ignored (the Barn Lamp and
        // AnisotropyStrengthTest have them).
        assert!(
            loaded.warnings.iter().all(|w| !w.contains("ignored")),
            "{name}: {:?}",
            loaded.warnings
        );
        if name.starts_with("AnisotropyBarnLamp") || name.starts_with("AnisotropyStrengthTest") {
            assert!(
                loaded.mesh.needs_pixel_material(),
                "{name}: its textures vary its parameters"
            );
        }
        if name.starts_with("AnisotropyBarnLamp") {
            assert!(
                loaded
                    .warnings
                    .iter()
                    .any(|w| w.contains("AnisotropyBarnLamp_basecolor.png")),
                "the missing base-colour image is named: {:?}",
                loaded.warnings
            );
        }
        assert!(!loaded.mesh.draws.is_empty(), "{name}: nothing to draw");
        let stem = Path::new(name)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        // Without an environment: burnish's three point lights (the files have none).
        let mut scene = loaded.scene.clone();
        scene.lights = default_lights();
        let f = lit
            .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
            .unwrap();
        let covered = f
            .rendered
            .frame
            .pixels
            .iter()
            .filter(|p| p[3] != 0.0)
            .count();
        assert!(covered > 500, "{name}: {covered} pixels covered");
        problems.extend(check_golden(&format!("{stem}_lights"), &f.rendered.frame));
        // With the environment alone (the file's lights: none).
        let env = Environment {
            map: &gpu_map,
            settings: EnvSettings::new(Strategy::Fis, 16),
        };
        let f = env_renderer
            .render_mesh(&gpu, &raster, &loaded.scene, &loaded.mesh, Some(env))
            .unwrap();
        let bright = f
            .rendered
            .frame
            .pixels
            .iter()
            .filter(|p| p[3] != 0.0 && p[0] + p[1] + p[2] > 1e-3)
            .count();
        assert!(
            bright > 500,
            "{name}: {bright} lit pixels under the environment"
        );
        problems.extend(check_golden(&format!("{stem}_env"), &f.rendered.frame));
    }
    raster.destroy(&gpu);
    env_renderer.destroy(&gpu);
    lit.destroy(&gpu);
    gpu_map.destroy(&gpu);
    assert!(problems.is_empty(), "{problems:#?}");
}

// ---------------------------------------------------------------- bad files

fn triangle_doc() -> (Vec<u8>, Value) {
    let g = Geometry {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 3],
        tangents: None,
        uvs: vec![[0.0, 0.0]; 3],
        indices: vec![0, 1, 2],
    };
    let (bin, mesh) = mesh_json(&g);
    let mut doc = json!({"scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                         "materials": [{}]});
    for key in ["bufferViews", "accessors", "meshes"] {
        doc[key] = mesh[key].clone();
    }
    (bin, doc)
}

fn load_err(path: &Path) -> String {
    match load(path, &LoadOptions::default()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_files_get_errors_naming_the_file_and_json_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The well-formed file loads, so each failure below is the one change made.
    let (bin, doc) = triangle_doc();
    let ok = write_gltf(d, "ok", doc.clone(), &bin);
    let loaded = load(&ok, &LoadOptions::default()).unwrap();
    assert_eq!(loaded.mesh.indices.len(), 3);

    let check = |path: &Path, want: &[&str]| {
        let e = load_err(path);
        println!("{e}");
        assert!(
            e.contains(&path.display().to_string()),
            "names the file: {e}"
        );
        for w in want {
            assert!(e.contains(w), "'{w}' in: {e}");
        }
    };

    let malformed = d.join("malformed.gltf");
    std::fs::write(
        &malformed,
        b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [",
    )
    .unwrap();
    check(&malformed, &["(file)", "not a valid glTF"]);

    let mut bad_index = bin.clone();
    // The index buffer is the last view: its last index becomes 99 (3 vertices).
    let n = bad_index.len();
    bad_index[n - 4..].copy_from_slice(&99u32.to_le_bytes());
    let p = write_gltf(d, "bad_index", doc.clone(), &bad_index);
    check(
        &p,
        &["meshes[0].primitives[0].indices", "index 99", "3 vertices"],
    );

    let p = write_gltf(d, "missing_buffer", doc.clone(), &bin);
    std::fs::remove_file(d.join("missing_buffer.bin")).unwrap();
    check(&p, &["buffers[0].uri", "missing_buffer.bin"]);

    let mut required = doc.clone();
    required["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    let p = write_gltf(d, "required", required, &bin);
    check(
        &p,
        &[
            "extensionsRequired[0]",
            "KHR_draco_mesh_compression",
            "does not support",
        ],
    );

    let mut bad_ref = doc.clone();
    bad_ref["meshes"][0]["primitives"][0]["material"] = json!(7);
    let p = write_gltf(d, "bad_ref", bad_ref, &bin);
    check(&p, &["meshes[0].primitives[0].material"]);

    let mut short = doc.clone();
    short["accessors"][0]["count"] = json!(1000);
    let p = write_gltf(d, "short", short, &bin);
    check(
        &p,
        &["attributes.POSITION", "accessors[0]", "1000 elements"],
    );

    let mut aniso = doc.clone();
    aniso["materials"][0]["extensions"] =
        json!({"KHR_materials_anisotropy": {"anisotropyStrength": 2.0}});
    let p = write_gltf(d, "aniso", aniso, &bin);
    check(
        &p,
        &[
            "materials[0].extensions.KHR_materials_anisotropy.anisotropyStrength",
            "outside [0, 1]",
        ],
    );

    let mut brdf = doc.clone();
    brdf["materials"][0]["extras"] = json!({"burnish": {"brdf": "ward", "params": {"nu": 3}}});
    let p = write_gltf(d, "extras", brdf, &bin);
    check(
        &p,
        &[
            "materials[0].extras.burnish.params.nu",
            "ward has no parameter",
        ],
    );

    let p = write_gltf(d, "camera", doc.clone(), &bin);
    let e = match load(
        &p,
        &LoadOptions {
            camera: Some(2),
            size: None,
        },
    ) {
        Ok(_) => panic!("camera 2 of none"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("--camera 2") && e.contains("0 camera"), "{e}");

    // A missing texture is a warning naming it, and the file still loads.
    let mut tex = doc.clone();
    tex["images"] = json!([{"uri": "nowhere.png"}]);
    tex["textures"] = json!([{"source": 0}]);
    tex["materials"][0]["pbrMetallicRoughness"] = json!({"baseColorTexture": {"index": 0}});
    let p = write_gltf(d, "texture", tex, &bin);
    let loaded = load(&p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.contains("images[0]") && w.contains("nowhere.png") && w.contains("factors")),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn cli_renders_a_gltf_file_and_explains_its_raster_pass() {
    let Some(file) = sample("NormalTangentTest/NormalTangentTest.glb") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ntt");
    let run = |extra: &[&str]| {
        let mut args = vec!["render".to_string(), file.display().to_string()];
        args.extend(extra.iter().map(|s| s.to_string()));
        std::process::Command::new(env!("CARGO_BIN_EXE_burnish"))
            .args(&args)
            .output()
            .unwrap()
    };
    let o = run(&[
        "--size",
        "32x24",
        "--explain",
        "--output",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("raster G-buffer") && stdout.contains("triangles"),
        "{stdout}"
    );
    assert!(
        !stdout.contains("analytic"),
        "no analytic pass in a glTF plan: {stdout}"
    );
    // The file has no lights and no --env was given: said, not silently black.
    assert!(stderr.contains("no lights"), "{stderr}");
    let png = image::open(dir.path().join("ntt.png")).unwrap();
    assert_eq!((png.width(), png.height()), (32, 24));
    let o = run(&["--camera", "3"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("--camera 3") && stderr.contains("0 camera"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------- textures and anisotropy

/// Second moments of the radiance `weight(pixel)` over the pixels `keep` accepts, in
/// world-aligned image axes (x right, y up): (major-axis angle in radians in
/// (−π/2, π/2], elongation sqrt(λmax/λmin), weighted pixel count).
fn highlight_moments(
    frame: &Frame,
    keep: impl Fn(usize, usize) -> bool,
    threshold: f64,
) -> (f64, f64, f64) {
    let w = frame.width as usize;
    let lum = |p: &[f32; 4]| (p[0] + p[1] + p[2]) as f64 / 3.0;
    let peak = frame
        .pixels
        .iter()
        .enumerate()
        .filter(|(i, _)| keep(i % w, i / w))
        .map(|(_, p)| lum(p))
        .fold(0.0, f64::max);
    // Only the highlight: radiance above `threshold` of the peak, weighted by radiance.
    let pts: Vec<(f64, f64, f64)> = frame
        .pixels
        .iter()
        .enumerate()
        .filter(|(i, p)| keep(i % w, i / w) && lum(p) > threshold * peak)
        .map(|(i, p)| ((i % w) as f64, -((i / w) as f64), lum(p)))
        .collect();
    let total: f64 = pts.iter().map(|p| p.2).sum();
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 * p.2, b + p.1 * p.2));
    let (mx, my) = (mx / total, my / total);
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for &(x, y, l) in &pts {
        cxx += l * (x - mx) * (x - mx);
        cyy += l * (y - my) * (y - my);
        cxy += l * (x - mx) * (y - my);
    }
    let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let mean = 0.5 * (cxx + cyy);
    let d = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
    let elongation = ((mean + d) / (mean - d).max(1e-12)).sqrt();
    (angle, elongation, pts.len() as f64)
}

/// A directional light along −Z (towards +Z) of irradiance 1, so that with an
/// orthographic camera down −Z the half vector is +Z everywhere.
fn head_on_light() -> burnish::scene::Light {
    burnish::scene::Light::Directional {
        direction: DVec3::Z,
        irradiance: DVec3::ONE,
    }
}

/// The angle between two axis directions (mod π), in degrees.
fn axis_difference_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d).to_degrees()
}

/// KHR_materials_anisotropy on a UV sphere written by the test (tangents along the
/// latitude circles: +X at the sphere's front centre, bitangent +Y): the highlight of a
/// head-on light is elongated along the anisotropy direction, rotated by
/// anisotropyRotation, and more so for a larger anisotropyStrength. Measured on the
/// image by the highlight's second moments.
#[test]
fn anisotropy_rotation_and_strength_follow_the_file_on_a_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let geometry = uv_sphere(256, 128);
    let (bin, mesh) = mesh_json(&geometry);
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let render = |roughness: f64, strength: f64, rotation: f64, threshold: f64| {
        let mut doc = sphere_doc(&Material::new(BrdfKind::Lambert));
        doc["materials"] = json!([{
            "pbrMetallicRoughness": {"roughnessFactor": roughness, "metallicFactor": 1.0},
            "extensions": {"KHR_materials_anisotropy": {
                "anisotropyStrength": strength, "anisotropyRotation": rotation}}
        }]);
        doc["extensionsUsed"] = json!(["KHR_materials_anisotropy"]);
        for key in ["bufferViews", "accessors", "meshes"] {
            doc[key] = mesh[key].clone();
        }
        let path = write_gltf(dir.path(), "aniso", doc, &bin);
        let loaded = load_sized(&path, 128);
        let mut scene = loaded.scene.clone();
        scene.lights = vec![head_on_light()];
        let f = renderer
            .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
            .unwrap();
        highlight_moments(&f.rendered.frame, |_, _| true, threshold)
    };
    let mut failures = Vec::new();
    // Rotation: the major axis follows anisotropyRotation (from the tangent, +X,
    // towards the bitangent, +Y). The highlight's core (half its peak and up), kept
    // short (αt = 0.24) so that the sphere's curving tangent field does not bend it.
    for deg in [0.0f64, 30.0, 60.0, 90.0, 135.0] {
        let (angle, elongation, n) = render(0.3, 0.4, deg.to_radians(), 0.5);
        let off = axis_difference_deg(angle, deg.to_radians());
        println!(
            "rotation {deg:>5.1}°: highlight axis {:>6.1}° (off by {off:.2}°), elongation {elongation:.2}, {n} pixels",
            angle.to_degrees()
        );
        if off > 3.0 || elongation < 1.8 {
            failures.push(format!(
                "rotation {deg}°: axis {:.1}°, elongation {elongation:.2}",
                angle.to_degrees()
            ));
        }
    }
    // Strength: isotropic at 0, then longer with every step (α = 0.04; at strength 0.6
    // αt = 0.39, the highlight still well inside the sphere).
    let mut last = 0.0;
    for strength in [0.0, 0.2, 0.4, 0.6] {
        let (angle, elongation, _) = render(0.2, strength, 0.0, 0.1);
        println!(
            "strength {strength:.2}: elongation {elongation:.3}, axis {:.1}°",
            angle.to_degrees()
        );
        if strength == 0.0 && elongation > 1.1 {
            failures.push(format!(
                "strength 0: elongation {elongation:.3} (isotropic: ≈ 1)"
            ));
        }
        if strength > 0.0 && elongation < last * 1.1 {
            failures.push(format!(
                "strength {strength}: elongation {elongation:.3} does not grow from {last:.3}"
            ));
        }
        last = elongation;
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The Khronos AnisotropyStrengthTest: spheres on a grid, roughness growing with x
/// (column c: c/6) and anisotropyStrength with y (row r: r/6). Under a head-on light the
/// highlight of each sphere of a column grows longer with the row's strength, from
/// round at strength 0, up to strength 4/6; beyond, the longest highlights reach the
/// sphere's outline (radius 0.4), which caps the measure.
#[test]
fn anisotropy_strength_test_highlights_lengthen_with_strength() {
    let Some(path) = sample("AnisotropyStrengthTest/AnisotropyStrengthTest.glb") else {
        return;
    };
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let size = 448u32;
    let loaded = load_sized(&path, size);
    let mut scene = loaded.scene.clone();
    // Sphere centres at (c − 3, r) for c, r in 0..7, radius 0.4.
    let half = 3.5f32;
    scene.camera = burnish::scene::Camera::Orthographic {
        center: Vec3::new(0.0, 3.0, 10.0),
        forward: Vec3::NEG_Z,
        up: Vec3::Y,
        half_width: half,
        half_height: half,
    };
    scene.lights = vec![head_on_light()];
    let f = renderer
        .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
        .unwrap();
    let px = size as f32 / (2.0 * half);
    let mut failures = Vec::new();
    // Columns of roughness 1/3, 1/2 and 2/3: their highlights are several pixels wide
    // and smaller than the sphere (roughness 0 and 1/6 are a few pixels at most).
    for c in 2..5 {
        let mut elongations = Vec::new();
        for r in 0..7 {
            let (cx, cy) = ((c as f32 - 3.0 + half) * px, (half - (r as f32 - 3.0)) * px);
            let keep = |x: usize, y: usize| {
                let (dx, dy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
                (dx * dx + dy * dy).sqrt() < 0.4 * px
            };
            let (_, e, n) = highlight_moments(&f.rendered.frame, keep, 0.1);
            assert!(n > 4.0, "column {c} row {r}: {n} highlight pixels");
            elongations.push(e);
        }
        println!(
            "roughness {c}/6: elongation by strength 0..1 in sixths: {}",
            elongations
                .iter()
                .map(|e| format!("{e:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        if elongations[0] > 1.15 {
            failures.push(format!(
                "roughness {c}/6, strength 0: elongation {:.2}",
                elongations[0]
            ));
        }
        for r in 1..5 {
            if elongations[r] < elongations[r - 1] * 1.02 {
                failures.push(format!(
                    "roughness {c}/6: elongation falls from {:.2} to {:.2} at strength {r}/6",
                    elongations[r - 1],
                    elongations[r]
                ));
            }
        }
        if elongations[6] < 1.4 * elongations[0] {
            failures.push(format!(
                "roughness {c}/6: strength 1 elongation {:.2} vs {:.2} at 0",
                elongations[6], elongations[0]
            ));
        }
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Blobs of normal-mapped pixels (|n.xy| above a threshold, 4-connected) in a G-buffer,
/// each as its pixel list.
fn normal_map_blobs(g: &burnish::gbuffer::CpuGBuffer, min_pixels: usize) -> Vec<Vec<usize>> {
    let (w, h) = (g.width as usize, g.height as usize);
    let tilted = |i: usize| {
        let n = g.normal[i];
        g.material[i] != burnish::gbuffer::BACKGROUND_ID && n[0].hypot(n[1]) > 0.08
    };
    let mut seen = vec![false; w * h];
    let mut blobs = Vec::new();
    for start in 0..w * h {
        if seen[start] || !tilted(start) {
            continue;
        }
        let mut stack = vec![start];
        seen[start] = true;
        let mut blob = Vec::new();
        while let Some(i) = stack.pop() {
            blob.push(i);
            let (x, y) = (i % w, i / w);
            let mut push = |j: usize| {
                if !seen[j] && tilted(j) {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                push(i - 1);
            }
            if x + 1 < w {
                push(i + 1);
            }
            if y > 0 {
                push(i - w);
            }
            if y + 1 < h {
                push(i + w);
            }
        }
        if blob.len() >= min_pixels {
            blobs.push(blob);
        }
    }
    blobs
}

/// The bump signature of a blob: the regression slopes of the mapped normal's world x on
/// the pixel's x offset from the blob centre and of its world y on the y offset (image
/// y up). An outward bump has both positive, a dent both negative; a wrong bitangent
/// sign flips one of them alone.
fn bump_signature(g: &burnish::gbuffer::CpuGBuffer, blob: &[usize]) -> (f64, f64) {
    let w = g.width as usize;
    let n = blob.len() as f64;
    let (mx, my) = blob.iter().fold((0.0, 0.0), |(a, b), &i| {
        (a + (i % w) as f64 / n, b - (i / w) as f64 / n)
    });
    let (mut sx, mut sxx, mut sy, mut syy) = (0.0, 0.0, 0.0, 0.0);
    for &i in blob {
        let (dx, dy) = ((i % w) as f64 - mx, -((i / w) as f64) - my);
        let nn = g.normal[i];
        sx += nn[0] as f64 * dx;
        sxx += dx * dx;
        sy += nn[1] as f64 * dy;
        syy += dy * dy;
    }
    (sx / sxx, sy / syy)
}

/// NormalTangentTest (MikkTSpace tangents from its UVs) and NormalTangentMirrorTest
/// (supplied TANGENTs, half of its tiles with mirrored UVs, w = −1): where the two
/// files' geometry agrees (the same hemispherical bump or dent baked into each tile's
/// normal map) the mapped normals agree: in every tile of both files the normal tilts
/// along x and along y with the same sign and like magnitude, and the tiles' slopes of
/// the two files match, the mirrored tiles included.
#[test]
fn normal_tangent_and_mirror_tests_shade_their_bumps_alike() {
    let (Some(plain), Some(mirror)) = (
        sample("NormalTangentTest/NormalTangentTest.glb"),
        sample("NormalTangentMirrorTest/NormalTangentMirrorTest.glb"),
    ) else {
        return;
    };
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let mut medians = Vec::new();
    let mut failures = Vec::new();
    for (path, mirrored) in [(plain, false), (mirror, true)] {
        let loaded = load_sized(&path, 384);
        let mut scene = loaded.scene.clone();
        scene.lights = default_lights();
        // One camera for both, so that a pixel is the same world size in each.
        scene.camera = burnish::scene::Camera::Orthographic {
            center: Vec3::new(0.0, -0.1, 10.0),
            forward: Vec3::NEG_Z,
            up: Vec3::Y,
            half_width: 1.5,
            half_height: 1.5,
        };
        let f = renderer
            .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
            .unwrap();
        let g = &f.rendered.gbuffer;
        let blobs = normal_map_blobs(g, 60);
        let mut slopes = Vec::new();
        let (mut with_minus, mut with_plus) = (0, 0);
        for blob in &blobs {
            let (sx, sy) = bump_signature(g, blob);
            let minus = blob.iter().filter(|&&i| g.tangent[i][3] < 0.0).count();
            if minus * 2 > blob.len() {
                with_minus += 1;
            } else {
                with_plus += 1;
            }
            let ratio = sx / sy;
            if !(0.6..=1.0 / 0.6).contains(&ratio) {
                failures.push(format!(
                    "{}: tile at pixel {} (w {}): slopes x {sx:.4}, y {sy:.4}",
                    path.display(),
                    blob[0],
                    if minus * 2 > blob.len() { -1 } else { 1 }
                ));
            }
            slopes.push(0.5 * (sx.abs() + sy.abs()));
        }
        slopes.sort_by(f64::total_cmp);
        let median = slopes.get(slopes.len() / 2).copied().unwrap_or(0.0);
        println!(
            "{}: {} tiles ({with_minus} with w = −1), median |slope| {median:.4} per pixel",
            path.display(),
            blobs.len()
        );
        assert!(
            blobs.len() >= 20,
            "{}: {} tiles found",
            path.display(),
            blobs.len()
        );
        if mirrored {
            assert!(
                with_minus >= 10 && with_plus >= 10,
                "the mirror test has mirrored and plain tiles: {with_minus}, {with_plus}"
            );
        }
        medians.push(median);
    }
    let rel = (medians[0] - medians[1]).abs() / medians[0];
    println!("median slopes differ by {:.1}%", 100.0 * rel);
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(rel < 0.25, "median slopes {medians:?}");
}

// ---------------------------------------------------------------- data: URI images

/// A PNG of `w`×`h` texels, `texel(x)` per column, as a base64 `data:` URI.
fn png_data_uri(w: u32, h: u32, texel: impl Fn(u32) -> [u8; 4]) -> String {
    let img = image::RgbaImage::from_fn(w, h, |x, _| image::Rgba(texel(x)));
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    format!("data:image/png;base64,{}", base64::encode(&png))
}

#[test]
fn data_uri_images_are_decoded_and_applied() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    // A normal texture in a data: URI on the Lambert plane (tangent +X, bitangent
    // w·cross(N, T) = −Z): its left half flat, its right half tilted towards +Z, lit
    // by a 1 lx directional light from l = (0, sin 60°, cos 60°).
    let flat = [128u8, 128, 255, 255];
    let tilted = [128u8, 64, 221, 255];
    let uri = png_data_uri(16, 16, |x| if x < 8 { flat } else { tilted });
    let tilt = -60f64.to_radians() / 2.0;
    let (bin, mut doc) = plane_doc(
        json!([{"type": "directional", "intensity": 1.0}]),
        json!({"rotation": [tilt.sin(), 0.0, 0.0, tilt.cos()],
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    doc["images"] = json!([{"uri": uri}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["materials"][0]["normalTexture"] = json!({"index": 0});
    let path = write_glb(dir.path(), "datauri", doc.clone(), &bin);
    let loaded = load_sized(&path, 64);
    assert!(
        loaded.warnings.iter().all(|w| !w.contains("images[0]")),
        "{:?}",
        loaded.warnings
    );
    assert_eq!(
        loaded.mesh.textures.len(),
        1,
        "the data: URI image is decoded"
    );
    let f = renderer
        .render_mesh(&gpu, &raster, &loaded.scene, &loaded.mesh, None)
        .unwrap();
    let frame = &f.rendered.frame;
    // Lambert under 1 lx: kd/π·(n·l), n the texel's normal 2·v/255 − 1 in (T, B, N).
    let l = DVec3::new(0.0, 60f64.to_radians().sin(), 60f64.to_radians().cos());
    let expect = |t: [u8; 4]| {
        let c = |v: u8| 2.0 * v as f64 / 255.0 - 1.0;
        let n = (DVec3::X * c(t[0]) + DVec3::NEG_Z * c(t[1]) + DVec3::Y * c(t[2])).normalize();
        0.5 / std::f64::consts::PI * n.dot(l)
    };
    // Columns away from the halves' seam and the repeat wrap (linear filtering).
    let mean = |cols: std::ops::Range<u32>| {
        let (mut s, mut n) = (0.0, 0);
        for y in 8..56 {
            for x in cols.clone() {
                s += frame.pixels[(y * 64 + x) as usize][0] as f64;
                n += 1;
            }
        }
        s / n as f64
    };
    let (left, right) = (mean(6..26), mean(38..58));
    let (want_left, want_right) = (expect(flat), expect(tilted));
    println!(
        "data: URI normal texture: left {left:.6} (want {want_left:.6}), right {right:.6} (want {want_right:.6}), ratio {:.4}",
        right / left
    );
    assert!(
        (left / want_left - 1.0).abs() < 1e-3,
        "left half {left} vs {want_left}"
    );
    assert!(
        (right / want_right - 1.0).abs() < 1e-3,
        "right half {right} vs {want_right}"
    );
    assert!(right / left > 1.1, "the tilted half is brighter");

    // A malformed data: URI is an error naming the image; a well-formed one holding no
    // decodable image is a warning naming it, and the file still loads.
    for (uri, message) in [
        ("data:image/png;base64,@@not base64@@", "not valid base64"),
        ("data:image/png,plain", "not base64-encoded"),
    ] {
        let mut bad = doc.clone();
        bad["images"][0]["uri"] = json!(uri);
        let e = load_err(&write_glb(dir.path(), "bad_uri", bad, &bin));
        assert!(
            e.contains("bad_uri.glb") && e.contains("images[0].uri") && e.contains(message),
            "{e}"
        );
    }
    let mut junk = doc.clone();
    junk["images"][0]["uri"] = json!(format!(
        "data:image/png;base64,{}",
        base64::encode(b"not a png")
    ));
    let loaded = load_sized(&write_glb(dir.path(), "junk", junk, &bin), 16);
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.contains("images[0]") && w.contains("cannot be decoded")),
        "{:?}",
        loaded.warnings
    );
    assert!(loaded.mesh.textures.is_empty());
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
}

// ---------------------------------------------------------------- the reference

#[test]
fn reference_of_a_gltf_sphere_matches_the_analytic_spheres_reference() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let renderer = Renderer::with_environment(&gpu, Strategy::Reference).unwrap();
    // A smooth sky with a soft bright blob, small enough to build here.
    let blob = DVec3::new(0.5, 0.6, 0.62).normalize();
    let (mw, mh) = (64u32, 32u32);
    let texels = (0..mw * mh)
        .map(|i| {
            let uv = glam::DVec2::new(
                ((i % mw) as f64 + 0.5) / mw as f64,
                ((i / mw) as f64 + 0.5) / mh as f64,
            );
            let d = burnish::env::uv_to_direction(uv);
            let v = 0.3 + 0.5 * d.y.max(0.0) + 4.0 * (-(1.0 - d.dot(blob)) / 0.05).exp();
            [v as f32, (0.9 * v) as f32, (1.1 * v) as f32]
        })
        .collect();
    let (map, _) = burnish::env::EnvMap::from_texels(mw, mh, texels).unwrap();
    let gpu_map = burnish::env::GpuEnvironment::upload(&gpu, &map).unwrap();
    let material = showcase_material(BrdfKind::GgxAniso);
    let mut doc = sphere_doc(&material);
    let (bin, mesh) = mesh_json(&uv_sphere(512, 256));
    for key in ["bufferViews", "accessors", "meshes"] {
        doc[key] = mesh[key].clone();
    }
    let size = 64;
    let loaded = load_sized(&write_glb(dir.path(), "sphere", doc, &bin), size);
    assert!(loaded.scene.lights.is_empty());
    let (total, batch) = (1024, 128);
    let mut done = Vec::new();
    let (mesh_frame, stderr) = renderer
        .render_mesh_reference(
            &gpu,
            &raster,
            &loaded.scene,
            &loaded.mesh,
            &gpu_map,
            total,
            batch,
            &mut |n| done.push(n),
        )
        .unwrap();
    // The progress callback sees every batch, in order.
    assert_eq!(done, (1..=8).map(|k| k * batch).collect::<Vec<_>>());
    assert!(stderr.is_some(), "8 batches give an error estimate");
    let mut analytic = Scene::builtin("sphere", Some(material)).unwrap();
    (analytic.width, analytic.height) = (size, size);
    analytic.lights.clear();
    let exact = renderer
        .render_reference(&gpu, &analytic, &gpu_map, total, batch)
        .unwrap();
    let (rmse, coverage) = rms_relative(&mesh_frame.rendered.frame, &exact.frame);
    let lit = mesh_frame
        .rendered
        .frame
        .pixels
        .iter()
        .filter(|p| p[3] > 0.0 && p[0] > 0.0)
        .count();
    println!(
        "reference, {total} samples: glTF sphere against the analytic sphere: relative RMSE \
         {rmse:.2e} over covered pixels, coverage {coverage:.4}, {lit} lit pixels"
    );
    assert!(coverage > 0.99, "coverage {coverage}");
    assert!(lit > 2000, "the sphere is lit by the map: {lit} pixels");
    assert!(rmse < REFERENCE_RMSE, "relative RMSE {rmse}");

    // The CLI renders a glTF file's reference (no disk cache: its key has no mesh).
    if let Some(env) = common::data_file("studio_small_05_1k.hdr") {
        let out = dir.path().join("ref");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_burnish"))
            .args(["render", dir.path().join("sphere.glb").to_str().unwrap()])
            .args(["--env", env.to_str().unwrap(), "--strategy", "reference"])
            .args(["--samples", "64", "--size", "16x16", "--output"])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        let png = image::open(dir.path().join("ref.png")).unwrap();
        assert_eq!((png.width(), png.height()), (16, 16));
    }
    gpu_map.destroy(&gpu);
    renderer.destroy(&gpu);
    raster.destroy(&gpu);
}

/// Relative RMSE bound of the tessellated sphere's reference against the analytic
/// sphere's, the same per-pixel sample sequences on both (the tessellation's bound).
const REFERENCE_RMSE: f64 = SPHERE_RMSE;

// ---------------------------------------------------------------- AnisotropyRotationTest

/// On the tube's equator of AnisotropyRotationTest's tori (normal ≈ +Z, y = 0 of the
/// band), the rotated bands' TANGENT attribute is at −27.77° of the tangent-only band's
/// (read from the file's accessors: meshes 1–3 against mesh 0; −29.8° median over all
/// vertices, −27.8° to −33.3° from the equator to the tube's top), so their declared
/// +30° gives +2.23° there, not 0°.
const ROTATION_TEST_EQUATOR_DEG: f64 = -27.77 + 30.0;

/// Khronos AnisotropyRotationTest declares one anisotropy direction three ways, on
/// identical tori (x ∈ ±1, y ∈ ±0.47 about their node): band 2L by
/// `anisotropyRotation` 30°, band 4L by an anisotropy texture of 30°, band 2R by 20°
/// of rotation plus a texture of 10°, each on a mesh whose TANGENTs are turned by about
/// −30° against those of bands 1, 3 and 5 (mesh tangents alone), so that all rows
/// should look alike. Measured on the G-buffer: per pixel, the angle from band 3's
/// direction at the same point of the torus (64 rows per unit away) to the band's, in
/// the tangent–bitangent plane; and on the image, each band's highlight orientation
/// under a head-on light.
#[test]
fn anisotropy_rotation_test_declares_one_direction_three_ways() {
    let Some(path) = sample("AnisotropyRotationTest/AnisotropyRotationTest.glb") else {
        return;
    };
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    // 64 pixels per unit: a band's neighbour is exactly 64 rows away.
    let (size, half, ppu) = (384u32, 3.0f32, 64i64);
    let loaded = load_sized(&path, size);
    let mut scene = loaded.scene.clone();
    scene.camera = burnish::scene::Camera::Orthographic {
        center: Vec3::new(0.0, 0.0, 10.0),
        forward: Vec3::NEG_Z,
        up: Vec3::Y,
        half_width: half,
        half_height: half,
    };
    scene.lights = vec![head_on_light()];
    let f = renderer
        .render_mesh(&gpu, &raster, &scene, &loaded.mesh, None)
        .unwrap();
    let (frame, g) = (&f.rendered.frame, &f.rendered.gbuffer);
    let w = size as i64;
    let v3 = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let world = |x: i64, y: i64| {
        (
            -half + (x as f32 + 0.5) / ppu as f32,
            half - (y as f32 + 0.5) / ppu as f32,
        )
    };
    let band_keep = |material: u32, (bx, by): (f32, f32)| {
        move |x: usize, y: usize| {
            let (wx, wy) = world(x as i64, y as i64);
            g.material[y * size as usize + x] == material
                && (wx - bx).abs() < 1.0
                && (wy - by).abs() < 0.47
        }
    };
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (_, _, n3) = highlight_moments(frame, band_keep(0, (-1.5, 0.0)), 0.5);
    let (axis3, elong3, _) = highlight_moments(frame, band_keep(0, (1.5, 0.0)), 0.5);
    println!(
        "band 3 (tangents alone): highlight axis {:.2}°, elongation {elong3:.1} ({n3} pixels)",
        axis3.to_degrees()
    );
    let mut failures = Vec::new();
    let mut axes = Vec::new();
    let mut equators = Vec::new();
    // (band, material, its node's (x, y)).
    for (name, material, (bx, by)) in [
        ("2L rotation 30°", 1u32, (-1.5f32, -1.0f32)),
        ("4L texture 30°", 2, (-1.5, 1.0)),
        ("2R rotation 20° + texture 10°", 3, (1.5, -1.0)),
    ] {
        // Band 3 of the same side (y = 0) is `by` units up: `by` × 64 rows.
        let shift = (by as i64) * ppu;
        let (mut all, mut equator) = (Vec::new(), Vec::new());
        for y in 0..w {
            for x in 0..w {
                let (i, ry) = ((y * w + x) as usize, y + shift);
                let (wx, wy) = world(x, y);
                if g.material[i] != material || (wx - bx).abs() > 1.0 || !(0..w).contains(&ry) {
                    continue;
                }
                let j = (ry * w + x) as usize;
                let (n, nr) = (v3(g.normal[i]).normalize(), v3(g.normal[j]).normalize());
                let (t, tr) = (v3(g.tangent[i]), v3(g.tangent[j]));
                if g.material[j] != 0
                    || n.dot(nr) < 0.9999
                    || t.length() < 1e-6
                    || tr.length() < 1e-6
                {
                    continue;
                }
                let tr = (tr - nr * nr.dot(tr)).normalize();
                let br = g.tangent[j][3].signum() as f64 * nr.cross(tr);
                let a = t.dot(br).atan2(t.dot(tr)).to_degrees();
                all.push(a);
                if (wy - by).abs() < 0.04 && n.z > 0.95 {
                    equator.push(a);
                }
            }
        }
        let count = all.len();
        let (m_all, m_eq) = (median(&mut all), median(&mut equator));
        let (axis, elongation, n) = highlight_moments(frame, band_keep(material, (bx, by)), 0.5);
        println!(
            "{name}: direction − band 3's over {count} pixels: median {m_all:.2}°; on the \
             equator ({} pixels) {m_eq:.2}° (the file: {ROTATION_TEST_EQUATOR_DEG:.2}°); \
             highlight axis {:.2}°, elongation {elongation:.1} ({n} pixels)",
            equator.len(),
            axis.to_degrees()
        );
        if count < 5000 || equator.len() < 50 {
            failures.push(format!(
                "{name}: {count} pixels, {} on the equator",
                equator.len()
            ));
        }
        if (m_eq - ROTATION_TEST_EQUATOR_DEG).abs() > 0.5 || m_all.abs() > 2.0 {
            failures.push(format!("{name}: equator {m_eq:.2}°, all {m_all:.2}°"));
        }
        axes.push(axis.to_degrees());
        equators.push(m_eq);
    }
    // The three encodings agree with each other, and their highlights turn as their
    // equator directions do, against band 3's (0° by symmetry).
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    if spread(&equators) > 0.5 || spread(&axes) > 0.5 {
        failures.push(format!(
            "equator directions {equators:?}, highlight axes {axes:?}"
        ));
    }
    if axis3.to_degrees().abs() > 0.2 || axes.iter().any(|a| !(1.0..5.0).contains(a)) {
        failures.push(format!(
            "band 3 axis {:.2}°, rotated bands {axes:?}",
            axis3.to_degrees()
        ));
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
    assert!(failures.is_empty(), "{failures:#?}");
}

// ---------------------------------------------------------------- burnish bench gltf

#[test]
fn bench_gltf_times_the_raster_pass_and_each_strategy() {
    let Some(map) = common::data_file("studio_small_05_1k.hdr") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (bin, doc) = plane_doc(json!([]), json!({}));
    let file = write_glb(dir.path(), "plane", doc, &bin);
    let out = dir.path().join("bench");
    let bench = |strategies: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_burnish"))
            .args(["bench", "gltf", file.to_str().unwrap(), "--map"])
            .arg(&map)
            .args([
                "--size",
                "32",
                "--runs",
                "2",
                "--samples",
                "4",
                "--strategies",
            ])
            .arg(strategies)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    let o = bench("mc,fis");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("gltf.json")).unwrap()).unwrap();
    assert_eq!(
        (report["triangles"].as_u64(), report["draws"].as_u64()),
        (Some(2), Some(1))
    );
    let cases = report["cases"].as_array().unwrap();
    assert_eq!(
        cases.len(),
        4,
        "per-material and per-pixel for each strategy"
    );
    let rows = [
        ("mc", "per-material"),
        ("mc", "per-pixel"),
        ("fis", "per-material"),
        ("fis", "per-pixel"),
    ];
    for (case, (name, parameters)) in cases.iter().zip(rows) {
        assert_eq!(case["strategy"], name);
        assert_eq!(case["parameters"], parameters);
        for stage in ["raster", "shading", "frame"] {
            let runs = case[stage]["runs"].as_array().unwrap();
            assert_eq!(
                runs.len(),
                2,
                "{name} {stage}: the warm-up frame is not kept"
            );
            assert!(
                runs.iter()
                    .all(|t| t.as_f64().is_some_and(|t| t > 0.0 && t < 60_000.0)),
                "{name} {stage}: {runs:?}"
            );
        }
        // The printed table has the strategy's row with its raster median.
        let row = format!(
            "| {name} | {parameters} | {:.1} (",
            case["raster"]["median"].as_f64().unwrap()
        );
        assert!(stdout.contains(&row), "{row} in {stdout}");
    }
    // And the ratios of the medians, per strategy.
    for pair in cases.chunks_exact(2) {
        let m = |c: &Value, stage: &str| c[stage]["median"].as_f64().unwrap();
        let row = format!(
            "| {} | {:.3} | {:.3} |",
            pair[0]["strategy"].as_str().unwrap(),
            m(&pair[1], "raster") / m(&pair[0], "raster"),
            m(&pair[1], "shading") / m(&pair[0], "shading")
        );
        assert!(stdout.contains(&row), "{row} in {stdout}");
    }
    let o = bench("split");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("'split' is not one"));
}

// ---------------------------------------------------------------- per-pixel parameters

/// The raster pass's per-pixel material images of `loaded` (base, mra), row-major.
fn raster_pixel_material(
    gpu: &Gpu,
    raster: &RasterGBufferPass,
    loaded: &GltfScene,
    size: u32,
) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    use burnish::gbuffer::raster::{RasterGeometry, RasterTargets};
    use burnish::gbuffer::{GBuffer, PixelMaterial};
    let geometry = RasterGeometry::new(gpu, &loaded.mesh).unwrap();
    let targets = RasterTargets::new(gpu, raster, size, size).unwrap();
    let gbuffer = GBuffer::new(gpu, size, size).unwrap();
    let pixel = PixelMaterial::new(gpu, size, size).unwrap();
    gpu.one_shot("raster", |cmd| {
        raster.record_with_material(
            gpu,
            cmd,
            &geometry,
            &loaded.scene.camera,
            &targets,
            &gbuffer,
            Some(&pixel),
        )
    })
    .unwrap();
    let out = pixel.download(gpu).unwrap();
    pixel.destroy(gpu);
    gbuffer.destroy(gpu);
    targets.destroy(gpu);
    geometry.destroy(gpu);
    out
}

/// sRGB → linear (IEC 61966-2-1), f64.
fn srgb_linear(v: u8) -> f64 {
    let c = v as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn raster_pass_writes_per_pixel_material_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    // Left and right halves of each texture differ (u grows with the image's x, as in
    // the data: URI test); 16 texels over 64 pixels, so columns 8..24 and 40..56 see one
    // texel each under linear filtering.
    let (base_l, base_r) = ([200u8, 100, 50, 255], [50u8, 150, 250, 255]);
    let (mr_l, mr_r) = ([0u8, 64, 0, 255], [0u8, 192, 255, 255]);
    let (occ_l, occ_r) = ([255u8, 0, 0, 255], [64u8, 0, 0, 255]);
    let (an_l, an_r) = ([255u8, 128, 255, 255], [255u8, 128, 51, 255]);
    let half = |l: [u8; 4], r: [u8; 4]| png_data_uri(16, 16, move |x| if x < 8 { l } else { r });
    let (bin, mut doc) = plane_doc(
        json!([{"type": "directional", "intensity": 1.0}]),
        json!({"extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    doc["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_materials_anisotropy"]);
    doc["images"] = json!([
        {"uri": half(base_l, base_r)},
        {"uri": half(mr_l, mr_r)},
        {"uri": half(occ_l, occ_r)},
        {"uri": half(an_l, an_r)}
    ]);
    doc["textures"] = json!([{"source": 0}, {"source": 1}, {"source": 2}, {"source": 3}]);
    let (factor, metallic, roughness, strength, occ_strength) =
        ([0.8, 0.5, 1.0], 0.9, 0.6, 0.7, 0.5);
    doc["materials"] = json!([{
        "pbrMetallicRoughness": {
            "baseColorFactor": [factor[0], factor[1], factor[2], 1.0],
            "baseColorTexture": {"index": 0},
            "metallicFactor": metallic,
            "roughnessFactor": roughness,
            "metallicRoughnessTexture": {"index": 1}
        },
        "occlusionTexture": {"index": 2, "strength": occ_strength},
        "extensions": {"KHR_materials_anisotropy": {
            "anisotropyStrength": strength, "anisotropyTexture": {"index": 3}}}
    }]);
    let size = 64u32;
    let loaded = load_sized(&write_glb(dir.path(), "pixel", doc.clone(), &bin), size);
    let d = loaded.mesh.draws[0];
    assert!(d.base_color.is_some() && d.metallic_roughness.is_some() && d.occlusion.is_some());
    assert!(d.factors.metallic_roughness);
    assert_eq!(
        loaded.mesh.textures.iter().filter(|t| t.srgb).count(),
        1,
        "only the base colour texture is sRGB"
    );
    let (base, mra) = raster_pixel_material(&gpu, &raster, &loaded, size);
    let mean = |img: &[[f32; 4]], c: usize, cols: std::ops::Range<u32>| {
        let (mut s, mut n) = (0.0, 0);
        for y in 8..56 {
            for x in cols.clone() {
                s += img[(y * size + x) as usize][c] as f64;
                n += 1;
            }
        }
        s / n as f64
    };
    let lin = |v: u8| v as f64 / 255.0;
    for (cols, b, mr, occ, an) in [
        (8..24, base_l, mr_l, occ_l, an_l),
        (40..56, base_r, mr_r, occ_r, an_r),
    ] {
        // glTF 2.0 §3.9.2/§3.9.4 and KHR_materials_anisotropy, computed from the texels.
        let want = [
            (&base, 0, factor[0] * srgb_linear(b[0]), "base r"),
            (&base, 1, factor[1] * srgb_linear(b[1]), "base g"),
            (&base, 2, factor[2] * srgb_linear(b[2]), "base b"),
            (
                &base,
                3,
                1.0 + occ_strength * (lin(occ[0]) - 1.0),
                "occlusion",
            ),
            (&mra, 0, metallic * lin(mr[2]), "metallic"),
            (&mra, 1, roughness * lin(mr[1]), "roughness"),
            (&mra, 2, strength * lin(an[2]), "anisotropy strength"),
            (&mra, 3, 1.0, "metallic-roughness flag"),
        ];
        for (img, c, want, what) in want {
            let got = mean(img, c, cols.clone());
            println!("{what} columns {cols:?}: {got:.5} (want {want:.5})");
            // Half floats: 2^-11 relative.
            assert!(
                (got - want).abs() <= 1e-3 * want.max(0.05),
                "{what}, columns {cols:?}: {got} vs {want}"
            );
        }
    }
    // The base colour halves' ratio is the linearized texels' ratio.
    let ratio = mean(&base, 0, 8..24) / mean(&base, 0, 40..56);
    let want = srgb_linear(base_l[0]) / srgb_linear(base_r[0]);
    assert!((ratio / want - 1.0).abs() < 1e-3, "{ratio} vs {want}");

    // An extras.burnish material keeps its table entry: a = 0 everywhere.
    let mut extras = doc;
    extras["materials"][0]["extras"] = json!({"burnish": {"brdf": "lambert"}});
    let loaded = load_sized(&write_glb(dir.path(), "extras", extras, &bin), size);
    assert!(!loaded.mesh.draws[0].factors.metallic_roughness);
    let (_, mra) = raster_pixel_material(&gpu, &raster, &loaded, size);
    assert!(
        mra.iter().all(|p| p[3] == 0.0),
        "extras material marked per-pixel"
    );
    raster.destroy(&gpu);
}

/// A metallic-roughness plane (plane_doc's geometry and camera) whose base colour and
/// metallic-roughness textures are `base` and `mr` (left and right texels), lit by
/// `lights` from `light_node`.
fn textured_plane(
    dir: &Path,
    name: &str,
    base: ([u8; 4], [u8; 4]),
    mr: ([u8; 4], [u8; 4]),
    lights: Value,
    light_node: Value,
) -> PathBuf {
    let half = |l: [u8; 4], r: [u8; 4]| png_data_uri(16, 16, move |x| if x < 8 { l } else { r });
    let (bin, mut doc) = plane_doc(lights, light_node);
    doc["images"] = json!([{"uri": half(base.0, base.1)}, {"uri": half(mr.0, mr.1)}]);
    doc["textures"] = json!([{"source": 0}, {"source": 1}]);
    doc["materials"] = json!([{
        "pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0},
            "metallicFactor": 1.0,
            "roughnessFactor": 1.0,
            "metallicRoughnessTexture": {"index": 1}
        }
    }]);
    write_glb(dir, name, doc, &bin)
}

/// The f64 ggx_aniso material the glTF mapping gives a texel pair (glTF 2.0 appendix B,
/// KHR_materials_anisotropy with strength 0): kd = base (1 − metallic), f0 =
/// mix(0.04, base, metallic), α = roughness², from the linearized base colour and the
/// metallic-roughness texel's B (metallic) and G (roughness).
fn gltf_material(base: [u8; 4], mr: [u8; 4]) -> Material {
    let b = DVec3::new(
        srgb_linear(base[0]),
        srgb_linear(base[1]),
        srgb_linear(base[2]),
    );
    let (metallic, roughness) = (mr[2] as f64 / 255.0, mr[1] as f64 / 255.0);
    let mut m = Material::new(BrdfKind::GgxAniso);
    let alpha = (roughness * roughness).max(1e-3);
    m.params.alpha_x = alpha;
    m.params.alpha_y = alpha;
    m.params.kd = b * (1.0 - metallic);
    m.params.f0 = DVec3::splat(0.04).lerp(b, metallic);
    m
}

#[test]
fn base_colour_and_roughness_textures_shade_per_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let size = 64u32;
    // Base colour: two colours, dielectric (B = 0), roughness 0.5 on both halves,
    // under a white 1 lx directional light from l = (0, sin 60°, cos 60°) (as in the
    // data: URI test); the camera looks straight down, wo = +Y.
    let (base_l, base_r) = ([230u8, 120, 40, 255], [60u8, 180, 250, 255]);
    let mr = [0u8, 128, 0, 255];
    let tilt = -60f64.to_radians() / 2.0;
    let path = textured_plane(
        dir.path(),
        "base",
        (base_l, base_r),
        (mr, mr),
        json!([{"type": "directional", "intensity": 1.0}]),
        json!({"rotation": [tilt.sin(), 0.0, 0.0, tilt.cos()],
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    let loaded = load_sized(&path, size);
    assert!(loaded.mesh.needs_pixel_material());
    assert!(
        loaded.warnings.iter().all(|w| !w.contains("ignored")),
        "{:?}",
        loaded.warnings
    );
    let plan = renderer
        .plan(&loaded.scene, None)
        .with_pixel_material(true)
        .to_string();
    assert!(
        plan.contains("per-pixel material parameters (PER_PIXEL_MATERIAL = 1)"),
        "{plan}"
    );
    let f = renderer
        .render_mesh(&gpu, &raster, &loaded.scene, &loaded.mesh, None)
        .unwrap();
    let frame = &f.rendered.frame;
    let mean = |c: usize, cols: std::ops::Range<u32>| {
        let (mut s, mut n) = (0.0, 0);
        for y in 8..56 {
            for x in cols.clone() {
                s += frame.pixels[(y * size + x) as usize][c] as f64;
                n += 1;
            }
        }
        s / n as f64
    };
    // Local frame: T = +X, B = w·cross(N, T) = −Z, N = +Y.
    let wi = DVec3::new(0.0, -60f64.to_radians().cos(), 60f64.to_radians().sin());
    let wo = DVec3::Z;
    let mut specular_only = gltf_material(base_l, mr);
    specular_only.params.kd = DVec3::ZERO;
    let spec = specular_only.eval(wi, wo) * wi.z;
    let mut diffuse = [[0.0; 3]; 2];
    for (k, (cols, texel)) in [(8..24, base_l), (40..56, base_r)].into_iter().enumerate() {
        let want = gltf_material(texel, mr).eval(wi, wo) * wi.z;
        for c in 0..3 {
            let got = mean(c, cols.clone());
            println!(
                "base colour half {k} channel {c}: {got:.6} (f64 BRDF {:.6})",
                want[c]
            );
            assert!(
                (got / want[c] - 1.0).abs() < 1e-3,
                "half {k} channel {c}: {got} vs {}",
                want[c]
            );
            diffuse[k][c] = got - spec[c];
        }
    }
    // The diffuse parts (the specular one, the same f0 = 0.04 and α on both halves,
    // taken off) are in the linearized texels' ratio.
    for c in 0..3 {
        let ratio = diffuse[0][c] / diffuse[1][c];
        let want = srgb_linear(base_l[c]) / srgb_linear(base_r[c]);
        println!("diffuse ratio channel {c}: {ratio:.5} (texels {want:.5})");
        assert!(
            (ratio / want - 1.0).abs() < 1e-3,
            "channel {c}: {ratio} vs {want}"
        );
    }

    // Roughness: a white metal (f0 = 1), roughness 0.25 on the left half and 0.6 on
    // the right, under a 1 cd point light 1 above the seam: along the row under the
    // light each half traces its own lobe.
    let white = [255u8; 4];
    let (smooth, rough) = ([0u8, 64, 255, 255], [0u8, 153, 255, 255]);
    let path = textured_plane(
        dir.path(),
        "rough",
        (white, white),
        (smooth, rough),
        json!([{"type": "point", "intensity": 1.0}]),
        json!({"translation": [0.0, 1.0, 0.0],
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    let loaded = load_sized(&path, size);
    let f = renderer
        .render_mesh(&gpu, &raster, &loaded.scene, &loaded.mesh, None)
        .unwrap();
    let (frame, g) = (&f.rendered.frame, &f.rendered.gbuffer);
    let light = DVec3::new(0.0, 1.0, 0.0);
    let row = size / 2;
    // Radiance and the f64 BRDF's at pixel x of the row (texel boundary at x = 32).
    let at = |x: u32| {
        let i = (row * size + x) as usize;
        let p = g.position[i];
        let p = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
        let d = light - p;
        let w = d.normalize();
        let wi = DVec3::new(w.x, -w.z, w.y);
        let texel = if x < size / 2 { smooth } else { rough };
        let want = gltf_material(white, texel).eval(wi, DVec3::Z) * wi.z / d.length_squared();
        (frame.pixels[i][0] as f64, want.x)
    };
    let mut worst: f64 = 0.0;
    for x in (4..24).chain(40..60) {
        let (got, want) = at(x);
        worst = worst.max((got / want - 1.0).abs());
    }
    println!("roughness texture: worst relative error against the f64 BRDF {worst:.2e}");
    assert!(worst < 5e-3, "worst relative error {worst}");
    // The lobe's width: radiance 0.75 from the light's foot (20 pixels) over the
    // radiance 0.25 from it (4 pixels off the seam's pixel), per half.
    let spread = |near: u32, far: u32| at(far).0 / at(near).0;
    let (smooth_spread, rough_spread) = (spread(27, 11), spread(36, 52));
    let (smooth_want, rough_want) = (at(11).1 / at(27).1, at(52).1 / at(36).1);
    println!(
        "lobe spread (L at 0.75 / L at 0.25 from the light's foot): smooth {smooth_spread:.4} \
         (f64 {smooth_want:.4}), rough {rough_spread:.4} (f64 {rough_want:.4})"
    );
    assert!(
        rough_spread > 2.0 * smooth_spread,
        "the rougher half's lobe is wider: {rough_spread} vs {smooth_spread}"
    );
    for (got, want) in [(smooth_spread, smooth_want), (rough_spread, rough_want)] {
        assert!((got / want - 1.0).abs() < 1e-2, "{got} vs {want}");
    }
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
}

#[test]
fn embedded_pass_with_pixel_material_matches_the_renderer() {
    use burnish::embed::{FrameTargets, PassDesc, ShadingPass};
    use burnish::gbuffer::raster::{RasterGeometry, RasterTargets};
    use burnish::gbuffer::{GBuffer, PixelMaterial};
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let raster = RasterGBufferPass::new(&gpu).unwrap();
    let size = 48u32;
    let tilt = -60f64.to_radians() / 2.0;
    let path = textured_plane(
        dir.path(),
        "embed",
        ([230u8, 120, 40, 255], [60u8, 180, 250, 255]),
        ([0u8, 64, 255, 255], [0u8, 200, 0, 255]),
        json!([{"type": "directional", "intensity": 1.0}, {"type": "point", "intensity": 2.0}]),
        json!({"rotation": [tilt.sin(), 0.0, 0.0, tilt.cos()],
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    let mut loaded = load_sized(&path, size);
    loaded.scene.lights.push(burnish::scene::Light::Point {
        position: DVec3::new(0.5, 1.0, 0.3),
        intensity: DVec3::splat(2.0),
    });
    let want = renderer
        .render_mesh(&gpu, &raster, &loaded.scene, &loaded.mesh, None)
        .unwrap();
    // The host's G-buffer with the per-pixel images, drawn by the raster pass, shaded
    // through the embedding API.
    let geometry = RasterGeometry::new(&gpu, &loaded.mesh).unwrap();
    let targets = RasterTargets::new(&gpu, &raster, size, size).unwrap();
    let mut gbuffer = GBuffer::new(&gpu, size, size).unwrap();
    gbuffer
        .set_pixel_material(Some(PixelMaterial::new(&gpu, size, size).unwrap()))
        .unwrap();
    let output = burnish::vk::Image::new_2d(
        &gpu,
        size,
        size,
        burnish::embed::OUTPUT_FORMAT,
        "test.output",
    )
    .unwrap();
    let mut pass = ShadingPass::new(&gpu, &PassDesc::new(&loaded.scene)).unwrap();
    let frame_targets = FrameTargets::of_images(&gbuffer, &output);
    assert!(frame_targets.pixel_material.is_some());
    // A per-pixel image of the wrong format is an error naming it.
    let bad = FrameTargets {
        pixel_material: Some((frame_targets.output, frame_targets.output)),
        ..frame_targets
    };
    let e = bad.check(size, size).unwrap_err().to_string();
    assert!(
        e.contains("caller.pixel_base") && e.contains("R16G16B16A16_SFLOAT"),
        "{e}"
    );
    gpu.one_shot("embed", |cmd| {
        raster.record_with_material(
            &gpu,
            cmd,
            &geometry,
            &loaded.scene.camera,
            &targets,
            &gbuffer,
            gbuffer.pixel_material(),
        )?;
        pass.record(&gpu, cmd, 0, &frame_targets, None)
    })
    .unwrap();
    assert!(pass.plan().pixel_material, "the plan follows the targets");
    let got: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&output.download(&gpu).unwrap());
    let differing = got
        .iter()
        .zip(&want.rendered.frame.pixels)
        .filter(|(a, b)| a != b)
        .count();
    println!("embedded pass with pixel_material: {differing} pixels differ from the Renderer's");
    assert_eq!(differing, 0);
    // Without the images the same pass replans to the table's parameters.
    let plain = FrameTargets {
        pixel_material: None,
        ..frame_targets
    };
    gpu.one_shot("embed.plain", |cmd| pass.record(&gpu, cmd, 1, &plain, None))
        .unwrap();
    assert!(!pass.plan().pixel_material);
    pass.destroy(&gpu);
    output.destroy(&gpu);
    gbuffer.destroy(&gpu);
    targets.destroy(&gpu);
    geometry.destroy(&gpu);
    raster.destroy(&gpu);
    renderer.destroy(&gpu);
}
