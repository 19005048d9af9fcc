//! The layering rule of the developers' guide for `src/brdf/`: it is a pure f64 library
//! at the bottom, so none of its files may name a module of a higher layer (the FNV
//! hasher `brdf/merl.rs` names its tables with lives in `src/hash.rs` for this reason).

use std::path::Path;

/// Modules above `brdf/` (those of GPU code, caches, rendering and the application).
const HIGHER: [&str; 14] = [
    "cache", "pass", "plan", "render", "embed", "vk", "gpu", "env", "gbuffer", "bench", "cli",
    "scene", "shader", "output",
];

#[test]
fn brdf_names_no_higher_layer() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/brdf");
    let mut found = Vec::new();
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        files += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        for (n, line) in text.lines().enumerate() {
            for m in HIGHER {
                if line.contains(&format!("crate::{m}::")) || line.contains(&format!("crate::{m};"))
                {
                    found.push(format!("{}:{}: crate::{m}", path.display(), n + 1));
                }
            }
        }
    }
    assert!(files > 5, "only {files} files read from {}", dir.display());
    assert!(
        found.is_empty(),
        "brdf/ names higher layers:\n{}",
        found.join("\n")
    );
}
