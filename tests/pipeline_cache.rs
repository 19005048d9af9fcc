//! The on-disk pipeline cache: saved when the context goes, read back by the next
//! one, and ignored (never an error) when the file is not this device's.

mod common;

use burnish::plan::PlanMode;
use burnish::render::Renderer;
use burnish::vk::{Context, ContextOptions};

fn options(dir: &std::path::Path) -> ContextOptions {
    ContextOptions {
        pipeline_cache_dir: Some(dir.to_path_buf()),
        ..common::test_options()
    }
}

/// Creates the uber pipelines on a fresh context; returns its cache file.
fn build_pipelines(dir: &std::path::Path) -> (std::path::PathBuf, usize) {
    let Ok(ctx) = Context::new(&options(dir)) else {
        panic!("no Vulkan device: install mesa-vulkan-drivers (scripts/deps.sh)");
    };
    let loaded = ctx.pipeline_cache_loaded_bytes();
    let r = Renderer::with_mode(&ctx, PlanMode::Uber).unwrap();
    r.destroy(&ctx);
    let file = ctx.pipeline_cache_file().unwrap().to_path_buf();
    assert!(
        ctx.validation_messages().is_empty(),
        "{:?}",
        ctx.validation_messages()
    );
    drop(ctx);
    (file, loaded)
}

#[test]
fn the_cache_is_saved_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let (file, loaded) = build_pipelines(dir.path());
    assert_eq!(loaded, 0, "a new directory is a cold cache");
    let data = std::fs::read(&file).expect("the context saved its cache on drop");
    assert!(
        data.len() >= 32,
        "at least the Vulkan header: {} bytes",
        data.len()
    );
    assert!(file.starts_with(dir.path()));
    let (_, loaded) = build_pipelines(dir.path());
    assert_eq!(
        loaded,
        data.len(),
        "the second context starts from the saved data"
    );
}

#[test]
fn a_foreign_or_damaged_file_starts_a_cold_cache() {
    let dir = tempfile::tempdir().unwrap();
    let (file, _) = build_pipelines(dir.path());
    let good = std::fs::read(&file).unwrap();
    for (what, bytes) in [
        (
            "garbage",
            b"not a pipeline cache at all, just text".to_vec(),
        ),
        ("truncated", good[..16].to_vec()),
        ("another device's", {
            let mut d = good.clone();
            d[20] ^= 0xff; // a byte of pipelineCacheUUID
            d
        }),
    ] {
        std::fs::write(&file, &bytes).unwrap();
        let (_, loaded) = build_pipelines(dir.path());
        assert_eq!(loaded, 0, "{what} data is not handed to the driver");
    }
}
