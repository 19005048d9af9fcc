//! The embedding API's costs (issue #10), default scene at 1024×1024:
//! - `embed/record_cpu`: CPU time of one [`ShadingPass::record`] into a command buffer
//!   (begin and end of the command buffer included; nothing submitted), target ≤ 50 µs;
//! - `embed/gpu_frame` vs `embed/renderer_gpu_frame`: GPU time (timestamps, binning to
//!   direct) of a frame through the embedding API and through the standalone
//!   `Renderer::shade`, over the same G-buffer; criterion reports the timestamps'
//!   sums (`iter_custom`), so its medians are GPU medians.
//!
//! `cargo bench --bench embed`. The G-buffer is the analytic one of the default scene,
//! rendered once; the targets are burnish's own images, bound as a caller's would be.

use std::time::Duration;

use ash::vk as raw;
use burnish::embed::{FrameTargets, PassDesc, ShadingPass, TargetImage};
use burnish::gbuffer::GBuffer;
use burnish::render::Renderer;
use burnish::scene::Scene;
use burnish::vk::{Context, ContextOptions, Image};
use criterion::{criterion_group, criterion_main, Criterion};

const SIZE: u32 = 1024;

fn target(img: &Image, usage: raw::ImageUsageFlags) -> TargetImage {
    TargetImage {
        usage,
        ..TargetImage::of_image(img)
    }
}

fn bench(c: &mut Criterion) {
    let ctx = Context::new(&ContextOptions {
        pipeline_cache_dir: None,
        ..ContextOptions::default()
    })
    .unwrap_or_else(|e| panic!("context: {e}"));
    let mut scene = Scene::builtin("default", None).unwrap_or_else(|e| panic!("scene: {e}"));
    scene.width = SIZE;
    scene.height = SIZE;
    let renderer = Renderer::new(&ctx).unwrap_or_else(|e| panic!("renderer: {e}"));
    let cpu = renderer
        .render(&ctx, &scene)
        .unwrap_or_else(|e| panic!("render: {e}"))
        .gbuffer;
    let gbuffer = GBuffer::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| panic!("gbuffer: {e}"));
    gbuffer
        .upload(&ctx, &cpu)
        .unwrap_or_else(|e| panic!("upload: {e}"));
    let output = Image::new_2d(&ctx, SIZE, SIZE, raw::Format::R32G32B32A32_SFLOAT, "out")
        .unwrap_or_else(|e| panic!("output: {e}"));
    // burnish's images have storage, sampled and transfer usage.
    let usage = raw::ImageUsageFlags::STORAGE
        | raw::ImageUsageFlags::SAMPLED
        | raw::ImageUsageFlags::TRANSFER_SRC
        | raw::ImageUsageFlags::TRANSFER_DST;
    let targets = FrameTargets {
        position: target(&gbuffer.position, usage),
        normal: target(&gbuffer.normal, usage),
        tangent: target(&gbuffer.tangent, usage),
        material: target(&gbuffer.material, usage),
        output: target(&output, usage),
        pixel_material: None,
    };
    let mut desc = PassDesc::new(&scene);
    desc.timestamps = true;
    desc.frames_in_flight = 1;
    let mut pass = ShadingPass::new(&ctx, &desc).unwrap_or_else(|e| panic!("pass: {e}"));

    // A command buffer of our own, recorded and reset without submitting.
    let d = ctx.device();
    // SAFETY: valid device and family; the pool is destroyed below.
    let (pool, cmd) = unsafe {
        let pool = d
            .create_command_pool(
                &raw::CommandPoolCreateInfo::default()
                    .flags(raw::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
                    .queue_family_index(ctx.queue_family()),
                None,
            )
            .unwrap_or_else(|e| panic!("pool: {e}"));
        let cmd = d
            .allocate_command_buffers(
                &raw::CommandBufferAllocateInfo::default()
                    .command_pool(pool)
                    .command_buffer_count(1),
            )
            .unwrap_or_else(|e| panic!("cmd: {e}"))[0];
        (pool, cmd)
    };
    let mut frame = 0u64;
    c.bench_function("embed/record_cpu", |b| {
        b.iter(|| {
            // SAFETY: `cmd` is never submitted, so it may be reset and re-recorded.
            unsafe {
                d.begin_command_buffer(cmd, &raw::CommandBufferBeginInfo::default())
                    .unwrap_or_else(|e| panic!("begin: {e}"));
            }
            pass.record(&ctx, cmd, frame, &targets, None)
                .unwrap_or_else(|e| panic!("record: {e}"));
            // SAFETY: as above.
            unsafe {
                d.end_command_buffer(cmd)
                    .unwrap_or_else(|e| panic!("end: {e}"));
                d.reset_command_buffer(cmd, raw::CommandBufferResetFlags::empty())
                    .unwrap_or_else(|e| panic!("reset: {e}"));
            }
            frame += 1;
        })
    });

    let mut gpu = c.benchmark_group("embed");
    gpu.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(10));
    gpu.bench_function("gpu_frame", |b| {
        b.iter_custom(|iters| {
            let mut ns = 0.0;
            for _ in 0..iters {
                ctx.one_shot("bench.embed", |cmd| {
                    pass.record(&ctx, cmd, 0, &targets, None)
                })
                .unwrap_or_else(|e| panic!("frame: {e}"));
                ns += pass
                    .stage_times(&ctx, 0)
                    .unwrap_or_else(|e| panic!("timestamps: {e}"))
                    .map_or(0.0, |t| t.total());
            }
            Duration::from_nanos(ns as u64)
        })
    });
    gpu.bench_function("renderer_gpu_frame", |b| {
        b.iter_custom(|iters| {
            let mut ns = 0.0;
            for _ in 0..iters {
                ns += renderer
                    .shade(&ctx, &scene, &cpu)
                    .unwrap_or_else(|e| panic!("shade: {e}"))
                    .shading_ns;
            }
            Duration::from_nanos(ns as u64)
        })
    });
    gpu.finish();

    // SAFETY: nothing recorded into `cmd` was submitted; the pool is ours.
    unsafe { d.destroy_command_pool(pool, None) };
    pass.destroy(&ctx);
    output.destroy(&ctx);
    gbuffer.destroy(&ctx);
    renderer.destroy(&ctx);
}

criterion_group!(benches, bench);
criterion_main!(benches);
