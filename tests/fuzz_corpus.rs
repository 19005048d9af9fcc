//! Replays the committed fuzz corpus (`fuzz/corpus/<target>/`) through the same entry
//! functions the cargo-fuzz targets run (`fuzz/entries.rs`), so stable CI catches a
//! regression on every input the fuzzer kept, without nightly or libFuzzer.

#[path = "../fuzz/entries.rs"]
mod entries;

use std::path::Path;

fn replay(target: &str) {
    let (_, run) = entries::TARGETS
        .iter()
        .find(|(name, _)| *name == target)
        .unwrap_or_else(|| panic!("no fuzz target {target}"));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    // A corpus of a few dozen inputs, or the replay would test nothing.
    assert!(
        files.len() >= 10,
        "{}: {} inputs",
        dir.display(),
        files.len()
    );
    for path in &files {
        let data = std::fs::read(path).unwrap();
        let outcome = std::panic::catch_unwind(|| run(&data));
        assert!(outcome.is_ok(), "{target} panics on {}", path.display());
    }
    println!("{target}: {} inputs replayed", files.len());
}

#[test]
fn every_target_has_a_corpus_replayed_here() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut targets: Vec<&str> = entries::TARGETS.iter().map(|(n, _)| *n).collect();
    targets.sort();
    assert_eq!(on_disk, targets);
}

#[test]
fn env_hdr_corpus() {
    replay("env_hdr");
}

#[test]
fn env_exr_corpus() {
    replay("env_exr");
}

#[test]
fn brdf_eval_csv_corpus() {
    replay("brdf_eval_csv");
}

#[test]
fn bench_suite_toml_corpus() {
    replay("bench_suite_toml");
}

#[test]
fn gltf_corpus() {
    replay("gltf");
}

/// The glTF corpus's bad files fail for the reason their names give, with the JSON
/// path in the message, so the replay above also pins what the loader says.
#[test]
fn gltf_corpus_bad_files_name_their_problem() {
    use burnish::scene::gltf::{load_bytes, LoadOptions};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/gltf");
    let cases = [
        ("bad_cycle.gltf", "nodes[0]"),
        ("bad_shared_children.gltf", "reached twice"),
        ("bad_required_ext.gltf", "extensionsRequired[0]"),
        ("bad_missing_buffer.gltf", "buffers[0]"),
        ("bad_no_bin.glb", "buffers[0]"),
        ("bad_index.glb", "meshes[0].primitives[0]"),
        ("bad_count.gltf", "accessors[0]"),
        ("bad_aniso.gltf", "anisotropyStrength"),
        ("bad_base_colour.gltf", "baseColorFactor"),
        ("bad_json.gltf", "(file)"),
        // Found by the fuzzer: TEXCOORD_0 as unsigned ints made the gltf crate's reader
        // panic (it assumes a validated component type).
        ("crash_texcoord_type.gltf", "attributes.TEXCOORD_0"),
        // Found by the fuzzer: a POSITION accessor index into a file with no accessors
        // made gltf-json's own validator index out of bounds.
        (
            "crash_position_accessor_missing.gltf",
            "attributes.POSITION",
        ),
        // Found by the fuzzer after 225,366 runs: a TANGENT holding NaN reached the
        // G-buffer. Every attribute read is now checked for non-finite values.
        ("crash_nan_tangent.glb", "attributes.TANGENT"),
        // Found by the fuzzer after 397,578 runs: an image with neither `uri` nor
        // `bufferView` made the gltf crate's `Image::source` unwrap a `None`.
        ("crash_image_without_uri.gltf", "images[0]"),
        ("bad_image_source.gltf", "neither a uri nor a bufferView"),
        // The same crate's `Camera::projection` unwraps the member `type` names.
        ("bad_camera_type.gltf", "no 'orthographic' member"),
    ];
    let opts = LoadOptions::default();
    for (file, expected) in cases {
        let data = std::fs::read(dir.join(file)).unwrap();
        match load_bytes(&data, Path::new(file), None, &opts) {
            Ok(_) => panic!("{file} loaded"),
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains(file), "{file}: {msg}");
                assert!(
                    msg.contains(expected),
                    "{file}: expected '{expected}' in: {msg}"
                );
            }
        }
    }
    // The good files load, with their one draw (the lines-only file has none).
    for file in [
        "quad.glb",
        "quad_datauri.gltf",
        "no_tangent.gltf",
        "mode_strip.gltf",
    ] {
        let data = std::fs::read(dir.join(file)).unwrap();
        let s = load_bytes(&data, Path::new(file), None, &opts)
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(s.mesh.draws.len(), 1, "{file}");
    }
}

/// Found by the fuzzer after 864,795 runs: a quad whose positions are ~1e-34 apart
/// in one axis, without TANGENT, made MikkTSpace report success with NaN tangents.
/// Such tangents take the zero fallback (the raster pass picks one in the tangent
/// plane), so every vertex is finite.
#[test]
fn mikktspace_nan_tangents_on_a_near_degenerate_quad_are_replaced() {
    use burnish::scene::gltf::{load_bytes, LoadOptions};
    let file = "crash_mikktspace_nan.gltf";
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus/gltf")
        .join(file);
    let data = std::fs::read(&path).unwrap();
    let s = load_bytes(&data, Path::new(file), None, &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{file}: {e}"));
    assert!(!s.mesh.vertices.is_empty());
    for v in &s.mesh.vertices {
        assert!(v.tangent.iter().all(|t| t.is_finite()), "{v:?}");
    }
}

/// Found by the fuzzer: 1,865 bytes of EXR whose display window is 458,753×16 decoded
/// into a 117 MB image (over 10 s under the sanitizer). Such a map is refused from
/// its header, before decoding, naming its size.
#[test]
fn an_exr_declaring_a_map_too_wide_is_refused_before_decoding() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus/env_exr/timeout_huge_display_window.exr");
    let data = std::fs::read(&path).unwrap();
    let err = burnish::env::EnvMap::from_bytes(&data, &path)
        .unwrap_err()
        .to_string();
    assert!(err.contains("458753x16"), "{err}");
    assert!(err.contains("timeout_huge_display_window.exr"), "{err}");
}
