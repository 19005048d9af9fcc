//! The Vulkan core: device setup, buffers, images, samplers, compute pipelines and GPU
//! timers.
//!
//! # Lifetime rule
//!
//! Every resource ([`Buffer`], [`Image`], [`Sampler`], [`ComputePipeline`],
//! [`GpuTimer`]) owns its Vulkan handles and memory and is released explicitly with `destroy(self, &Context)`,
//! the way ash, gpu-allocator and wgpu-hal work: resources hold no reference to the
//! [`Context`] (so no lifetimes or reference counts leak into the rest of burnish), and
//! dropping one without `destroy` leaks it rather than freeing it at an arbitrary time.
//! Resources must be destroyed before the context that created them and only once the
//! GPU is done with them, which is always the case after [`Context::one_shot`] returns.
//!
//! The [`Context`] counts live resources ([`Context::live_resources`]), so tests can
//! assert that nothing leaked. Its `Drop` waits for the device to be idle, warns on
//! stderr if resources are still alive, and destroys its own objects in reverse creation
//! order: command pool, allocator, device, debug messenger, instance. A context on the
//! caller's device ([`Context::from_external`]) destroys only what it created (command
//! pool, pipeline cache, its allocator if it made one, its debug messenger) and does not
//! wait: the caller makes sure burnish's work is done. A caller's image wrapped with
//! [`Image::borrowed`] is never destroyed by burnish.
//!
//! # Canaries
//!
//! With validation on, every WARNING or ERROR message from the layers is recorded
//! ([`Context::validation_messages`]); tests assert the log is empty.

mod buffer;
mod context;
mod graphics;
mod image;
mod pipeline;
mod pipeline_cache;
mod sampler;
mod timing;

pub use ash::vk as raw;
pub use buffer::Buffer;
pub use context::{
    check_device_support, on_ci, required_device_extensions, Context, ContextOptions,
    ExternalDevice, Validation, VALIDATION_ECHO,
};
pub use gpu_allocator::MemoryLocation;
pub use graphics::{Attachment, Framebuffer, GraphicsDesc, GraphicsPipeline, VertexAttribute};
pub use image::{Image, TargetImage};
pub(crate) use pipeline::Counts;
pub use pipeline::{Binding, BindingKind, ComputePipeline};
pub use sampler::{AddressMode, Sampler};
pub use timing::GpuTimer;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;
    use ash::vk;

    /// A context for tests, or `None` (with a note) when this machine has no Vulkan at
    /// all and we are not on CI, where missing Vulkan must fail.
    fn context() -> Option<Context> {
        let opts = ContextOptions::for_tests();
        match Context::new(&opts) {
            Ok(ctx) => Some(ctx),
            Err(e @ (Error::NoVulkanLoader(_) | Error::NoDevice(_))) if !on_ci() => {
                eprintln!("skipping Vulkan test: {e}");
                None
            }
            Err(e) => panic!("creating the Vulkan context failed: {e}"),
        }
    }

    /// Asserts the canaries: nothing leaked, nothing reported by validation.
    fn finish(ctx: Context) {
        assert_eq!(ctx.live_resources(), 0, "leaked Vulkan resources");
        let messages = ctx.take_validation_messages();
        assert!(
            messages.is_empty(),
            "validation messages:\n{}",
            messages.join("\n")
        );
        drop(ctx);
    }

    #[test]
    fn resources_are_send_and_sync() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<Context>();
        assert_send_sync::<Buffer>();
        assert_send_sync::<Image>();
        assert_send_sync::<Sampler>();
        assert_send_sync::<ComputePipeline>();
        assert_send_sync::<GpuTimer>();
    }

    #[test]
    fn context_reports_device() {
        let Some(ctx) = context() else { return };
        assert!(!ctx.device_name().is_empty());
        assert!(!ctx.driver_info().is_empty());
        eprintln!(
            "device: {} / {} (validation {})",
            ctx.device_name(),
            ctx.driver_info(),
            ctx.validation_enabled()
        );
        finish(ctx);
    }

    #[test]
    fn device_filter_that_matches_nothing_is_a_clear_error() {
        let Some(ctx) = context() else { return };
        let opts = ContextOptions {
            validation: Validation::Off,
            device_filter: Some("no such device zzz".into()),
            pipeline_cache_dir: None,
        };
        match Context::new(&opts) {
            Err(Error::NoDevice(msg)) => {
                assert!(msg.contains("no such device zzz"), "{msg}");
                assert!(msg.contains(ctx.device_name()), "{msg}");
            }
            Err(e) => panic!("unexpected error: {e}"),
            Ok(_) => panic!("filter matched a device"),
        }
        finish(ctx);
    }

    #[test]
    fn buffer_round_trip() {
        let Some(ctx) = context() else { return };
        let data: Vec<f32> = (0..100).map(|i| i as f32 * 0.5).collect();
        let mut buf = Buffer::from_slice(
            &ctx,
            &data,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            "round trip",
        )
        .expect("buffer");
        assert_eq!(buf.read::<f32>().expect("read"), data);
        buf.write(&[7u32, 8, 9]).expect("write");
        assert_eq!(&buf.read::<u32>().expect("read")[..3], &[7, 8, 9]);
        assert!(matches!(
            buf.write(&[0u8; 401]),
            Err(Error::InvalidArgument(_))
        ));

        let empty =
            Buffer::from_slice::<u32>(&ctx, &[], vk::BufferUsageFlags::STORAGE_BUFFER, "empty")
                .expect("empty buffer");
        assert_eq!(empty.size(), 16);

        let gpu = Buffer::new(
            &ctx,
            64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuOnly,
            "gpu",
        )
        .expect("gpu buffer");
        // lavapipe's device-local memory is also host-visible and coherent, so reading may
        // succeed there; it must never panic.
        let _ = gpu.read::<u32>();

        buf.destroy(&ctx);
        empty.destroy(&ctx);
        gpu.destroy(&ctx);
        finish(ctx);
    }

    #[test]
    fn image_upload_download() {
        let Some(ctx) = context() else { return };
        let format = vk::Format::R32G32B32A32_SFLOAT;
        let image = Image::new_2d(&ctx, 7, 5, format, "round trip image").expect("image");
        let texel = Image::texel_size(format).expect("texel size") as usize;
        assert_eq!(texel, 16);
        let texels: Vec<f32> = (0..7 * 5 * 4).map(|i| i as f32 - 10.0).collect();
        let bytes: Vec<u8> = bytemuck::cast_slice(&texels).to_vec();
        image.upload(&ctx, &bytes).expect("upload");
        assert_eq!(image.download(&ctx).expect("download"), bytes);

        assert!(matches!(
            image.upload(&ctx, &bytes[1..]),
            Err(Error::InvalidArgument(_))
        ));
        image.clear(&ctx).expect("clear");
        assert!(image
            .download(&ctx)
            .expect("download")
            .iter()
            .all(|&b| b == 0));

        assert!(matches!(
            Image::new_2d(&ctx, 0, 5, format, "zero"),
            Err(Error::InvalidArgument(_))
        ));
        assert!(matches!(
            Image::texel_size(vk::Format::D32_SFLOAT),
            Err(Error::InvalidArgument(_))
        ));
        image.destroy(&ctx);
        finish(ctx);
    }

    #[test]
    fn timer_measures_non_negative_time() {
        let Some(ctx) = context() else { return };
        let timer = match GpuTimer::new(&ctx, 2, "smoke timer") {
            Ok(t) => t,
            Err(e) if !on_ci() => {
                eprintln!("skipping timer test: {e}");
                return finish(ctx);
            }
            Err(e) => panic!("timestamps are required under CI: {e}"),
        };
        ctx.one_shot("timestamps", |cmd| {
            timer.reset(&ctx, cmd);
            timer.write(&ctx, cmd, 0)?;
            timer.write(&ctx, cmd, 1)
        })
        .expect("one_shot");
        let elapsed = timer.elapsed_ns(&ctx, 0, 1).expect("elapsed");
        assert!(elapsed >= 0.0 && elapsed.is_finite(), "{elapsed}");
        assert_eq!(timer.read_ns(&ctx, 0, 2).expect("read").len(), 2);
        assert!(matches!(
            timer.read_ns(&ctx, 1, 2),
            Err(Error::InvalidArgument(_))
        ));
        timer.destroy(&ctx);
        finish(ctx);
    }

    #[test]
    fn one_shot_propagates_record_errors() {
        let Some(ctx) = context() else { return };
        let result = ctx.one_shot("failing", |_| Err(Error::InvalidArgument("boom".into())));
        assert!(matches!(result, Err(Error::InvalidArgument(m)) if m == "boom"));
        // The context is still usable afterwards.
        ctx.one_shot("empty", |_| Ok(()))
            .expect("one_shot after error");
        finish(ctx);
    }

    const DOUBLE_GLSL: &str = r"#version 450
layout(local_size_x = 64) in;
layout(constant_id = 0) const uint OFFSET = 0;
layout(set = 0, binding = 0, std430) buffer Data { float values[]; };
layout(push_constant) uniform Push { uint count; float scale; };
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < count) {
        values[i] = values[i] * 2.0 * scale + float(OFFSET);
    }
}
";

    /// Compiles GLSL compute source with glslangValidator, or `None` when it is missing.
    fn compile_glsl(source: &str, stem: &str) -> Option<Vec<u32>> {
        let dir =
            std::env::temp_dir().join(format!("burnish-vk-test-{}-{stem}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let src = dir.join(format!("{stem}.comp"));
        let spv = dir.join(format!("{stem}.spv"));
        std::fs::write(&src, source).expect("write shader");
        let output = std::process::Command::new("glslangValidator")
            .args(["-V", "--target-env", "vulkan1.2", "-S", "comp", "-o"])
            .arg(&spv)
            .arg(&src)
            .output();
        let output = match output {
            Ok(o) => o,
            Err(e) if !on_ci() => {
                eprintln!("skipping pipeline test: glslangValidator unavailable ({e})");
                return None;
            }
            Err(e) => panic!("glslangValidator is required under CI: {e}"),
        };
        assert!(
            output.status.success(),
            "glslangValidator failed:\n{}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        let bytes = std::fs::read(&spv).expect("read SPIR-V");
        let _ = std::fs::remove_dir_all(&dir);
        Some(bytemuck::pod_collect_to_vec(&bytes))
    }

    #[test]
    fn compute_pipeline_doubles_values() {
        let Some(ctx) = context() else { return };
        let Some(spirv) = compile_glsl(DOUBLE_GLSL, "double") else {
            return finish(ctx);
        };
        let pipeline = ComputePipeline::new(
            &ctx,
            "double",
            &spirv,
            "main",
            &[BindingKind::StorageBuffer],
            8,
            &[(0, 3)],
        )
        .expect("pipeline");
        eprintln!("pipeline creation took {:?}", pipeline.creation_time());

        let count = 100u32;
        let input: Vec<f32> = (0..count + 4).map(|i| i as f32).collect();
        let buf = Buffer::from_slice(&ctx, &input, vk::BufferUsageFlags::STORAGE_BUFFER, "values")
            .expect("buffer");
        let mut push = Vec::new();
        push.extend_from_slice(&count.to_ne_bytes());
        push.extend_from_slice(&0.5f32.to_ne_bytes());

        // Mismatches are errors, not panics or validation failures.
        ctx.one_shot("bad dispatches", |cmd| {
            let bad_len = pipeline.dispatch(&ctx, cmd, &[], &push, [1, 1, 1]);
            assert!(matches!(bad_len, Err(Error::InvalidArgument(_))));
            let bad_push =
                pipeline.dispatch(&ctx, cmd, &[Binding::Buffer(&buf)], &push[..4], [1, 1, 1]);
            assert!(matches!(bad_push, Err(Error::InvalidArgument(_))));
            Ok(())
        })
        .expect("one_shot");

        ctx.one_shot("double", |cmd| {
            pipeline.dispatch(
                &ctx,
                cmd,
                &[Binding::Buffer(&buf)],
                &push,
                [count.div_ceil(64), 1, 1],
            )?;
            ctx.transfer_to_host_barrier(cmd);
            Ok(())
        })
        .expect("dispatch");

        let output = buf.read::<f32>().expect("read");
        for (i, (&got, &was)) in output.iter().zip(&input).enumerate() {
            let want = if (i as u32) < count { was + 3.0 } else { was };
            assert_eq!(got, want, "element {i}");
        }

        let image = Image::new_2d(&ctx, 4, 4, vk::Format::R32_SFLOAT, "wrong kind").expect("image");
        ctx.one_shot("wrong kind", |cmd| {
            let wrong = pipeline.dispatch(&ctx, cmd, &[Binding::Image(&image)], &push, [1, 1, 1]);
            assert!(matches!(wrong, Err(Error::InvalidArgument(_))));
            Ok(())
        })
        .expect("one_shot");

        image.destroy(&ctx);
        buf.destroy(&ctx);
        pipeline.destroy(&ctx);
        finish(ctx);
    }

    const SAMPLE_GLSL: &str = r"#version 450
layout(local_size_x = 1) in;
layout(set = 0, binding = 0) uniform texture2D tex;
layout(set = 0, binding = 1) uniform sampler smp;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D level1;
layout(set = 0, binding = 3, std430) buffer Out { vec4 values[]; };
void main() {
    // Texel (1, 0) of level 0 at its centre, the same u one period later (repeat),
    // v beyond the bottom edge (clamp), level 1 texel (0, 0), and halfway between levels.
    vec2 c = vec2(1.5 / 4.0, 0.5 / 2.0);
    values[0] = textureLod(sampler2D(tex, smp), c, 0.0);
    values[1] = textureLod(sampler2D(tex, smp), c + vec2(1.0, 0.0), 0.0);
    values[2] = textureLod(sampler2D(tex, smp), vec2(c.x, 7.0), 0.0);
    values[3] = textureLod(sampler2D(tex, smp), vec2(0.25, 0.5), 1.0);
    values[4] = textureLod(sampler2D(tex, smp), c, 0.5);
    imageStore(level1, ivec2(1, 0), vec4(42.0));
}
";

    #[test]
    fn mipped_image_levels_sampling_and_level_storage() {
        let Some(ctx) = context() else { return };
        let format = vk::Format::R32G32B32A32_SFLOAT;
        assert_eq!(Image::full_mip_count(4, 2), 3);
        assert_eq!(Image::full_mip_count(1, 1), 1);
        assert_eq!(Image::full_mip_count(1024, 512), 11);
        assert_eq!(Image::mip_extent(5, 3, 1), (2, 1));
        assert_eq!(Image::mip_extent(5, 3, 7), (1, 1));
        assert!(matches!(
            Image::new_2d_mipped(&ctx, 4, 2, format, 4, "too many"),
            Err(Error::InvalidArgument(_))
        ));
        let image = Image::new_2d_mipped(&ctx, 4, 2, format, 3, "mipped").expect("image");
        assert_eq!(image.mip_levels(), 3);
        assert_eq!(image.level_extent(1).expect("level 1"), (2, 1));
        assert!(image.mip_view(3).is_err());
        assert_ne!(image.mip_view(0).expect("view"), image.view());
        // Level 0: texel i has value i in every channel; level 1: 100 + i; level 2: 200.
        let level0: Vec<f32> = (0..8).flat_map(|i| [i as f32; 4]).collect();
        let level1: Vec<f32> = (0..2).flat_map(|i| [100.0 + i as f32; 4]).collect();
        image
            .upload_level(&ctx, 0, bytemuck::cast_slice(&level0))
            .expect("upload 0");
        image
            .upload_level(&ctx, 1, bytemuck::cast_slice(&level1))
            .expect("upload 1");
        image
            .upload_level(&ctx, 2, bytemuck::cast_slice(&[200.0f32; 4]))
            .expect("upload 2");
        assert!(matches!(
            image.upload_level(&ctx, 1, bytemuck::cast_slice(&level0)),
            Err(Error::InvalidArgument(_))
        ));
        let read = |level| -> Vec<f32> {
            bytemuck::pod_collect_to_vec(&image.download_level(&ctx, level).expect("download"))
        };
        assert_eq!(read(0), level0);
        assert_eq!(read(1), level1);

        let sampler = Sampler::equirect(&ctx, "test sampler").expect("sampler");
        let Some(spirv) = compile_glsl(SAMPLE_GLSL, "sample") else {
            sampler.destroy(&ctx);
            image.destroy(&ctx);
            return finish(ctx);
        };
        let kinds = [
            BindingKind::SampledImage,
            BindingKind::Sampler,
            BindingKind::StorageImage,
            BindingKind::StorageBuffer,
        ];
        let pipeline =
            ComputePipeline::new(&ctx, "sample", &spirv, "main", &kinds, 0, &[]).expect("pipeline");
        let out = Buffer::from_slice(
            &ctx,
            &[0f32; 20],
            vk::BufferUsageFlags::STORAGE_BUFFER,
            "sample out",
        )
        .expect("buffer");
        ctx.one_shot("wrong bindings", |cmd| {
            let swapped = [
                Binding::Sampler(&sampler),
                Binding::SampledImage(&image),
                Binding::ImageLevel(&image, 1),
                Binding::Buffer(&out),
            ];
            let e = pipeline.dispatch(&ctx, cmd, &swapped, &[], [1, 1, 1]);
            assert!(matches!(e, Err(Error::InvalidArgument(_))));
            let bad_level = [
                Binding::SampledImage(&image),
                Binding::Sampler(&sampler),
                Binding::ImageLevel(&image, 3),
                Binding::Buffer(&out),
            ];
            let e = pipeline.dispatch(&ctx, cmd, &bad_level, &[], [1, 1, 1]);
            assert!(matches!(e, Err(Error::InvalidArgument(m)) if m.contains("level 3")));
            Ok(())
        })
        .expect("one_shot");
        ctx.one_shot("sample", |cmd| {
            let bindings = [
                Binding::SampledImage(&image),
                Binding::Sampler(&sampler),
                Binding::ImageLevel(&image, 1),
                Binding::Buffer(&out),
            ];
            pipeline.dispatch(&ctx, cmd, &bindings, &[], [1, 1, 1])?;
            ctx.transfer_to_host_barrier(cmd);
            Ok(())
        })
        .expect("dispatch");
        let got = out.read::<f32>().expect("read");
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * b.abs().max(1.0);
        assert!(close(got[0], 1.0), "centre {}", got[0]);
        assert!(close(got[4], 1.0), "repeat {}", got[4]);
        assert!(close(got[8], 5.0), "clamp {}", got[8]);
        assert!(close(got[12], 100.0), "level 1 {}", got[12]);
        // Halfway between level 0 (1.0) and level 1 at the same uv (bilinear of 100, 101).
        let lod1 = 100.0 + (1.5f32 / 4.0 * 2.0 - 0.5);
        assert!(close(got[16], 0.5 * (1.0 + lod1)), "trilinear {}", got[16]);
        assert_eq!(
            read(1),
            vec![100.0, 100.0, 100.0, 100.0, 42.0, 42.0, 42.0, 42.0]
        );
        assert_eq!(read(0), level0, "writing level 1 must not touch level 0");

        out.destroy(&ctx);
        pipeline.destroy(&ctx);
        sampler.destroy(&ctx);
        image.destroy(&ctx);
        finish(ctx);
    }
}
