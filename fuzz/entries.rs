//! The fuzz targets' bodies, shared by the cargo-fuzz binaries (`fuzz_targets/`) and
//! the stable replay of the committed corpus (`tests/fuzz_corpus.rs`). Each feeds the
//! bytes to a parser burnish runs on user files and checks what a success promises;
//! an error is a fine outcome, a panic, hang or unbounded allocation is not.
#![allow(dead_code)]

use std::path::Path;

use burnish::env::EnvMap;

/// A target's body: it gets libFuzzer's bytes.
pub type Entry = fn(&[u8]);

/// The targets, by name (the corpus folder of each is `fuzz/corpus/<name>/`).
pub const TARGETS: &[(&str, Entry)] = &[
    ("env_hdr", env_hdr),
    ("env_exr", env_exr),
    ("brdf_eval_csv", brdf_eval_csv),
    ("bench_suite_toml", bench_suite_toml),
    ("gltf", gltf),
];

/// Radiance `.hdr` files, as `burnish render --env` loads them.
pub fn env_hdr(data: &[u8]) {
    env_map(data, "fuzz.hdr");
}

/// OpenEXR files, as `burnish render --env` loads them.
pub fn env_exr(data: &[u8]) {
    env_map(data, "fuzz.exr");
}

/// Most texels a fuzzed map may declare: the inputs are a few KiB, and a larger image
/// is legal (up to `MAX_ENV_TEXELS`) but slow enough to read as a hang.
pub const FUZZ_MAX_TEXELS: u64 = 1 << 20;

fn env_map(data: &[u8], name: &str) {
    if let Ok((map, _report)) = EnvMap::from_bytes_within(data, Path::new(name), FUZZ_MAX_TEXELS) {
        assert!(u64::from(map.width()) * u64::from(map.height()) <= FUZZ_MAX_TEXELS);
        assert!(map.width() > 0 && map.height() > 0);
        assert_eq!(
            map.texels().len() as u64,
            u64::from(map.width()) * u64::from(map.height())
        );
        // Non-finite and negative texels are zeroed (and counted) on load.
        assert!(map
            .texels()
            .iter()
            .flatten()
            .all(|v| v.is_finite() && *v >= 0.0));
    }
}

/// The direction-pair CSV of `burnish brdf eval --input`.
pub fn brdf_eval_csv(data: &[u8]) {
    if let Ok(pairs) = burnish::cli::parse_pairs(data, Path::new("fuzz.csv")) {
        for q in pairs {
            for d in [q.wi, q.wo] {
                let len = d.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>().sqrt();
                assert!((len - 1.0).abs() < 1e-5, "{d:?} is not unit");
            }
        }
    }
}

/// Benchmark suite TOML (`burnish bench --suite FILE`).
pub fn bench_suite_toml(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = burnish::bench::suite::Suite::parse(text, "fuzz.toml", None);
    }
}

/// glTF 2.0 scenes, `.gltf` JSON or `.glb` (`burnish render FILE.gltf|FILE.glb`), read
/// from memory: only embedded buffers and images can be resolved, so the fuzzer never
/// touches the file system.
pub fn gltf(data: &[u8]) {
    use burnish::scene::gltf::{load_bytes, LoadOptions};
    let opts = LoadOptions {
        camera: None,
        size: Some((64, 64)),
    };
    let Ok(loaded) = load_bytes(data, Path::new("fuzz.glb"), None, &opts) else {
        return;
    };
    // What a loaded scene promises the raster pass and the shading passes.
    loaded
        .mesh
        .validate()
        .expect("mesh indices and draws in range");
    loaded.scene.validate().expect("scene renderable");
    let materials = loaded.scene.materials.len() as u32;
    for d in &loaded.mesh.draws {
        assert!(
            d.material < materials,
            "draw material {} of {materials}",
            d.material
        );
        assert!(d.rotation.is_finite());
    }
    for v in &loaded.mesh.vertices {
        assert!(v.position.iter().all(|c| c.is_finite()), "{v:?}");
        assert!(v.normal.iter().all(|c| c.is_finite()), "{v:?}");
        assert!(v.tangent.iter().all(|c| c.is_finite()), "{v:?}");
        assert!(v.uv.iter().all(|c| c.is_finite()), "{v:?}");
    }
    for m in &loaded.scene.materials {
        let p = &m.params;
        let colours = [p.kd, p.ks, p.rd, p.rs, p.f0];
        let scalars = [p.n, p.alpha_x, p.alpha_y, p.nu, p.nv];
        assert!(
            colours.iter().all(|c| c.is_finite()) && scalars.iter().all(|v| v.is_finite()),
            "{m:?}"
        );
    }
}
