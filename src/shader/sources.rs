//! The GLSL sources, embedded at build time so the binary runs from anywhere.
//!
//! A test checks that this table lists exactly the files under `shaders/`.

macro_rules! shader_table {
    ($($path:literal),* $(,)?) => {
        /// (path relative to `shaders/`, contents) of every shader file.
        pub static SHADERS: &[(&str, &str)] = &[
            $( ($path, include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/", $path))), )*
        ];
    };
}

shader_table!(
    "include/layout.glsl",
    "include/math.glsl",
    "include/frame.glsl",
    "include/brdf.glsl",
    "include/gbuffer.glsl",
    "include/baseline.glsl",
    "include/sequence.glsl",
    "include/warp.glsl",
    "include/env.glsl",
    "include/env_sampling.glsl",
    "include/shading.glsl",
    "include/env_lighting.glsl",
    "include/env_mis.glsl",
    "include/fis_set.glsl",
    "include/gbuffer_raster.glsl",
    "include/split_lights.glsl",
    "brdf/lambert.glsl",
    "brdf/phong.glsl",
    "brdf/blinn_phong.glsl",
    "brdf/banks.glsl",
    "brdf/ward.glsl",
    "brdf/ward_gmd.glsl",
    "brdf/ashikhmin_shirley.glsl",
    "brdf/ggx_aniso.glsl",
    "brdf/factorized.glsl",
    "pass/brdf_eval.comp",
    "pass/brdf_sample.comp",
    "pass/direct.comp",
    "pass/env_grid.comp",
    "pass/env_mc.comp",
    "pass/env_fis.comp",
    "pass/fis_set.comp",
    "pass/env_prefilter.comp",
    "pass/env_prefiltered.comp",
    "pass/env_mis.comp",
    "pass/env_split.comp",
    "pass/env_reference.comp",
    "pass/gbuffer_analytic.comp",
    "pass/env_downsample.comp",
    "pass/env_build_copy.comp",
    "pass/env_build_table.comp",
    "pass/env_sample_test.comp",
    "pass/tile_classify.comp",
    "pass/tile_compact.comp",
    "bench/direct_blinn_phong.comp",
    "bench/roofline_texture.comp",
    "bench/roofline_memory.comp",
    "bench/roofline_memory_random.comp",
    "bench/roofline_transcendental.comp",
    "bench/roofline_integer.comp",
    "bench/roofline_image_load.comp",
    "bench/roofline_image_store.comp",
    "bench/roofline_invocation.comp",
    "pass/roofline_fma.comp",
    "pass/gbuffer_raster.vert",
    "pass/gbuffer_raster.frag",
    "pass/gbuffer_raster_geometry.frag",
);

/// Looks up a shader file by its path relative to `shaders/`.
pub fn get(path: &str) -> Option<(&'static str, &'static str)> {
    SHADERS.iter().copied().find(|(p, _)| *p == path)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    fn walk(dir: &Path, root: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, root, out);
            } else {
                out.push(
                    p.strip_prefix(root)
                        .unwrap()
                        .to_string_lossy()
                        .replace('\\', "/"),
                );
            }
        }
    }

    #[test]
    fn table_lists_every_shader_file() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut on_disk = Vec::new();
        walk(&root, &root, &mut on_disk);
        on_disk.sort();
        let mut listed: Vec<String> = super::SHADERS.iter().map(|(p, _)| p.to_string()).collect();
        listed.sort();
        assert_eq!(
            on_disk, listed,
            "src/shader/sources.rs must list every file under shaders/"
        );
    }
}
