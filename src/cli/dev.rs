//! `burnish dev`: regenerate the committed artifacts (spirv/, shaders/include/layout.glsl).

use std::path::Path;

use anyhow::Context as _;

use crate::shader::{self, compile::words_to_bytes, Variant};

#[derive(clap::Subcommand, Debug)]
pub enum DevCommand {
    /// Write shaders/include/layout.glsl and spirv/<pass>.spv in the source tree.
    Generate,
}

pub fn run(cmd: DevCommand) -> anyhow::Result<()> {
    match cmd {
        DevCommand::Generate => {
            let root = Path::new(env!("CARGO_MANIFEST_DIR"));
            let layout = root.join("shaders/include/layout.glsl");
            let generated = crate::gpu::glsl_layout();
            if std::fs::read_to_string(&layout).ok().as_deref() != Some(generated.as_str()) {
                std::fs::write(&layout, &generated)
                    .with_context(|| format!("writing {}", layout.display()))?;
                // Shader sources are embedded at build time, so SPIR-V built now
                // would still use the old layout.
                println!(
                    "wrote {}; rebuild and run `burnish dev generate` again to refresh spirv/",
                    layout.display()
                );
                return Ok(());
            }
            for pass in shader::PASSES {
                let words = shader::compile(pass, &Variant::default())?;
                let path = root.join(shader::committed_spirv_path(pass));
                std::fs::create_dir_all(path.parent().unwrap_or(root))?;
                std::fs::write(&path, words_to_bytes(&words))
                    .with_context(|| format!("writing {}", path.display()))?;
                println!("wrote {}", path.display());
            }
            Ok(())
        }
    }
}
