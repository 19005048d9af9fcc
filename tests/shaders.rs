//! The shader toolchain: committed artifacts are fresh, naga's SPIR-V is valid,
//! glslang accepts every pass, and specialization constants resolve per variant.

use std::path::Path;

use burnish::shader::{self, compile::words_to_bytes, tools, Variant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn generated_glsl_layout_is_fresh() {
    let path = root().join("shaders/include/layout.glsl");
    let on_disk = std::fs::read_to_string(&path).unwrap();
    assert!(
        on_disk == burnish::gpu::glsl_layout(),
        "{} is stale: run `cargo run --release -- dev generate`",
        path.display()
    );
}

#[test]
fn committed_spirv_is_fresh_and_valid() {
    let mut stale = Vec::new();
    for pass in shader::PASSES {
        let words = shader::compile(pass, &Variant::default()).unwrap();
        let path = root().join(shader::committed_spirv_path(pass));
        let committed = std::fs::read(&path).unwrap_or_default();
        if committed != words_to_bytes(&words) {
            stale.push(path.display().to_string());
            continue;
        }
        tools::spirv_val(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
    assert!(
        stale.is_empty(),
        "stale SPIR-V (run `cargo run --release -- dev generate`): {stale:?}"
    );
}

#[test]
fn every_entry_file_is_a_pass_with_committed_spirv() {
    let entries: Vec<&str> = shader::sources::SHADERS
        .iter()
        .map(|(p, _)| *p)
        .filter(|p| p.ends_with(".comp") || p.ends_with(".vert") || p.ends_with(".frag"))
        .collect();
    let missing: Vec<&&str> = entries
        .iter()
        .filter(|e| !shader::PASSES.contains(e))
        .collect();
    assert!(missing.is_empty(), "not in shader::PASSES: {missing:?}");
    assert_eq!(entries.len(), shader::PASSES.len(), "{:?}", shader::PASSES);
    // Every committed file belongs to a pass (no stale leftovers either).
    let mut committed: Vec<String> = std::fs::read_dir(root().join("spirv"))
        .unwrap()
        .map(|e| format!("spirv/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    committed.sort();
    let mut want: Vec<String> = shader::PASSES
        .iter()
        .map(|p| shader::committed_spirv_path(p))
        .collect();
    want.sort();
    assert_eq!(committed, want);
}

#[test]
fn glslang_compiles_every_pass_and_its_output_validates() {
    let dir = tempfile::tempdir().unwrap();
    for pass in shader::PASSES {
        let words =
            tools::glslang_compile(pass, dir.path()).unwrap_or_else(|e| panic!("{pass}: {e}"));
        let path = dir.path().join("check.spv");
        std::fs::write(&path, words_to_bytes(&words)).unwrap();
        tools::spirv_val(&path).unwrap_or_else(|e| panic!("{pass} (glslang): {e}"));
    }
}

#[test]
fn every_brdf_variant_compiles_and_validates() {
    let dir = tempfile::tempdir().unwrap();
    for kind in burnish::brdf::BrdfKind::ALL {
        let variant = Variant::default().with(burnish::shader::BRDF_CONSTANT_ID, kind as u32);
        let words = shader::compile("pass/direct.comp", &variant).unwrap();
        let default = shader::compile("pass/direct.comp", &Variant::default()).unwrap();
        assert_ne!(
            words,
            default,
            "{}: the variant must differ from the uber shader",
            kind.name()
        );
        let path = dir.path().join(format!("{}.spv", kind.name()));
        std::fs::write(&path, words_to_bytes(&words)).unwrap();
        tools::spirv_val(&path).unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
    }
}

#[test]
fn shader_errors_name_the_file() {
    let err = shader::compile("pass/no_such.comp", &Variant::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no_such.comp"), "{err}");
}
