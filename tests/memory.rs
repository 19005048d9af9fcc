//! Running out of memory: a typed [`Error::OutOfMemory`], nothing leaked, and the
//! context still usable for the next frame. The device's own limit is out of reach on
//! lavapipe (its heap is the host's memory), so the context's memory budget provokes
//! the failure at every allocation of a frame in turn, and a request larger than any
//! heap is refused before Vulkan sees it.

mod common;

use burnish::embed::{PassDesc, ShadingPass};
use burnish::error::MemoryKind;
use burnish::render::Renderer;
use burnish::scene::Scene;
use burnish::vk::{raw, Buffer, MemoryLocation};
use burnish::Error;
use common::Gpu;

fn scene(width: u32, height: u32) -> Scene {
    let mut scene = Scene::builtin("default", None).unwrap();
    (scene.width, scene.height) = (width, height);
    scene
}

/// The message of a device out-of-memory error; panics on anything else.
fn out_of_device_memory<T>(r: burnish::Result<T>) -> String {
    match r {
        Err(Error::OutOfMemory {
            memory: MemoryKind::Device,
            what,
        }) => what,
        Err(e) => panic!("expected an out-of-memory error, got: {e}"),
        Ok(_) => panic!("expected an out-of-memory error, got a result"),
    }
}

#[test]
fn a_frame_beyond_the_memory_budget_fails_typed_leaks_nothing_and_the_next_frame_renders() {
    let gpu = Gpu::new();
    let renderer = Renderer::new(&gpu).unwrap();
    let small = scene(64, 32);
    let first = renderer.render(&gpu, &small).unwrap().frame;
    // The renderer keeps a frame's G-buffer and output for the next frame of that size
    // (a frame of the same size allocates no more of them), and frees them on request.
    let kept = (gpu.live_resources(), gpu.memory_in_use());
    renderer.render(&gpu, &small).unwrap();
    assert_eq!((gpu.live_resources(), gpu.memory_in_use()), kept);
    renderer.release_images(&gpu);
    let (live, held) = (gpu.live_resources(), gpu.memory_in_use());
    assert!(
        live < kept.0 && held < kept.1,
        "release_images freed nothing"
    );
    // What one 256x128 frame allocates on top of what the renderer holds without them.
    let big = scene(256, 128);
    renderer.render(&gpu, &big).unwrap();
    renderer.release_images(&gpu);
    assert_eq!((gpu.live_resources(), gpu.memory_in_use()), (live, held));
    // Budgets from nothing up to 4 MiB more than the renderer holds, geometric then
    // linear: each fails at a later
    // allocation of the frame, until one fits it.
    let mut need = 0u64;
    let mut failures = std::collections::BTreeSet::new();
    // The G-buffer comes first, then the output, so budgets just above them fail in
    // the tables after them.
    let gbuffer = burnish::gbuffer::GBuffer::new(&gpu, big.width, big.height).unwrap();
    let gbuffer_bytes = gpu.memory_in_use() - held;
    let output = burnish::vk::Image::new_2d(
        &gpu,
        big.width,
        big.height,
        raw::Format::R32G32B32A32_SFLOAT,
        "output",
    )
    .unwrap();
    let images_bytes = gpu.memory_in_use() - held;
    output.destroy(&gpu);
    gbuffer.destroy(&gpu);
    let budgets = std::iter::once(0)
        .chain((8..22).map(|k| 1u64 << k))
        .chain((0..16).map(|k| gbuffer_bytes + (1u64 << k)))
        .chain((0..16).map(|k| images_bytes + (1u64 << k)))
        .chain((1..=16).map(|k| (1u64 << 22) * k / 16));
    for extra in budgets {
        gpu.set_memory_budget(Some(held + extra));
        match renderer.render(&gpu, &big) {
            Ok(_) => need = need.max(extra),
            Err(e) => {
                let what = out_of_device_memory(Err::<(), _>(e));
                assert!(what.contains("memory budget"), "{what}");
                // The resource it failed on: the name between the first quotes.
                failures.insert(what.split('\'').nth(1).unwrap_or("").to_string());
            }
        }
        // Whatever the frame kept is the renderer's; everything else must be gone.
        renderer.release_images(&gpu);
        assert_eq!(
            (gpu.live_resources(), gpu.memory_in_use()),
            (live, held),
            "budget {held} + {extra}: a failed frame left resources behind"
        );
        assert!(gpu.validation_messages().is_empty());
    }
    println!("failed on {failures:?}; a 256x128 frame fit within {need} extra bytes");
    assert!(
        failures.len() >= 5,
        "the budgets should fail at several allocations, failed only on {failures:?}"
    );
    assert!(need > 0, "the largest budget should fit the frame");
    for name in ["frame.tiles", "gbuffer.position", "frame.radiance"] {
        assert!(
            failures.contains(name),
            "no budget failed on '{name}': {failures:?}"
        );
    }
    // The context is still usable, and under the budget too.
    gpu.set_memory_budget(Some(held + (1 << 20)));
    let again = renderer.render(&gpu, &small).unwrap().frame;
    gpu.set_memory_budget(None);
    assert_eq!(
        first.pixels, again.pixels,
        "the frame after a failure is the same frame"
    );
    renderer.destroy(&gpu);
}

#[test]
fn a_pass_beyond_the_memory_budget_fails_typed_and_leaks_nothing() {
    let gpu = Gpu::new();
    let scene = scene(64, 32);
    let (live, held) = (gpu.live_resources(), gpu.memory_in_use());
    let pass = ShadingPass::new(&gpu, &PassDesc::new(&scene)).unwrap();
    let need = gpu.memory_in_use() - held;
    pass.destroy(&gpu);
    assert!(need > 0);
    for extra in [0, need / 4, need / 2, need - 1] {
        gpu.set_memory_budget(Some(held + extra));
        let what = out_of_device_memory(ShadingPass::new(&gpu, &PassDesc::new(&scene)));
        assert!(what.contains("memory budget"), "{what}");
        assert_eq!((gpu.live_resources(), gpu.memory_in_use()), (live, held));
    }
    gpu.set_memory_budget(None);
    let pass = ShadingPass::new(&gpu, &PassDesc::new(&scene)).unwrap();
    pass.destroy(&gpu);
    assert_eq!((gpu.live_resources(), gpu.memory_in_use()), (live, held));
}

#[test]
fn a_request_larger_than_every_heap_is_refused_before_vulkan() {
    let gpu = Gpu::new();
    let live = gpu.live_resources();
    let what = out_of_device_memory(Buffer::new(
        &gpu,
        1 << 50,
        raw::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuOnly,
        "huge",
    ));
    assert!(
        what.contains("'huge'") && what.contains("larger than every memory heap"),
        "{what}"
    );
    assert_eq!(gpu.live_resources(), live);
    assert_eq!(gpu.memory_in_use(), 0);
    // The next request succeeds.
    let b = Buffer::new(
        &gpu,
        1 << 20,
        raw::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuOnly,
        "after",
    )
    .unwrap();
    assert!(gpu.memory_in_use() >= 1 << 20);
    b.destroy(&gpu);
    assert_eq!(gpu.memory_in_use(), 0);
}
