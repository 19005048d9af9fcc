//! External shader tools: glslangValidator (the reference GLSL compiler, used to
//! cross-check naga) and spirv-val. Both come from apt (`glslang-tools`, `spirv-tools`).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::{Error, Result};

/// Absolute path of the `shaders/` directory of this source tree.
pub fn shaders_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

fn run(cmd: &mut Command, what: &str, package: &str) -> Result<std::process::Output> {
    let out = cmd.output().map_err(|e| {
        Error::Tool(format!(
            "cannot run {what} ({e}); install it with `sudo apt-get install {package}`"
        ))
    })?;
    if !out.status.success() {
        return Err(Error::Tool(format!(
            "{what} failed:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    Ok(out)
}

/// Compiles a pass (path relative to `shaders/`) with `glslangValidator -V`, reading
/// the original files with glslang's own include support.
pub fn glslang_compile(pass: &str, out_dir: &Path) -> Result<Vec<u32>> {
    let input = shaders_dir().join(pass);
    let output = out_dir.join(format!("{}.glslang.spv", pass.replace('/', "_")));
    run(
        Command::new("glslangValidator")
            .arg("-V")
            .args(["--target-env", "vulkan1.2"])
            .arg("-o")
            .arg(&output)
            .arg(&input),
        "glslangValidator",
        "glslang-tools",
    )?;
    let bytes = std::fs::read(&output).map_err(|source| Error::Io {
        path: output.clone(),
        source,
    })?;
    super::compile::bytes_to_words(&bytes)
}

/// Runs `spirv-val --target-env vulkan1.2` on a module file.
pub fn spirv_val(path: &Path) -> Result<()> {
    run(
        Command::new("spirv-val")
            .args(["--target-env", "vulkan1.2"])
            .arg(path),
        "spirv-val",
        "spirv-tools",
    )
    .map(|_| ())
}
