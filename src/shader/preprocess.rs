//! `#include` resolution.
//!
//! naga's GLSL front end has no `#include`, so the project resolves
//! `GL_GOOGLE_include_directive`-style includes itself: `#include "path"` is relative
//! to the including file; each file is included at most once (as if every file had
//! `#pragma once`); the `#extension GL_GOOGLE_include_directive` line, which naga
//! does not know, is blanked. glslang reads the same files unchanged, with its own
//! include support. A line map turns line numbers of the expanded text back into
//! (file, line) for error messages.

use std::collections::HashSet;

use super::sources;
use crate::{Error, Result};

/// Expanded shader text and where each of its lines came from.
#[derive(Debug, Clone)]
pub struct Expanded {
    /// The text with includes substituted.
    pub text: String,
    /// For each line of `text` (0-based), the source file and 1-based line.
    pub lines: Vec<(&'static str, usize)>,
}

impl Expanded {
    /// "file:line" for a 1-based line of the expanded text.
    pub fn origin(&self, line: usize) -> String {
        match self.lines.get(line.wrapping_sub(1)) {
            Some((f, l)) => format!("{f}:{l}"),
            None => format!("<expanded>:{line}"),
        }
    }
}

/// Expands `file` (relative to `shaders/`) with all its includes.
pub fn expand(file: &str) -> Result<Expanded> {
    let mut out = Expanded {
        text: String::new(),
        lines: Vec::new(),
    };
    let mut seen = HashSet::new();
    expand_into(file, None, &mut seen, &mut out)?;
    Ok(out)
}

fn expand_into(
    file: &str,
    included_from: Option<(&str, usize)>,
    seen: &mut HashSet<&'static str>,
    out: &mut Expanded,
) -> Result<()> {
    let Some((name, text)) = sources::get(file) else {
        let message = match included_from {
            Some((f, l)) => format!("{f}:{l}: cannot find included file '{file}'"),
            None => format!("no such shader '{file}'"),
        };
        return Err(Error::Shader {
            file: included_from.map_or(file, |(f, _)| f).to_string(),
            message,
        });
    };
    if !seen.insert(name) {
        return Ok(());
    }
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix("#include") {
            let target = parse_include(rest).ok_or_else(|| Error::Shader {
                file: name.to_string(),
                message: format!(
                    "{name}:{}: malformed #include (want #include \"path\")",
                    i + 1
                ),
            })?;
            let resolved = join(name, target);
            expand_into(&resolved, Some((name, i + 1)), seen, out)?;
        } else if trimmed.starts_with("#extension GL_GOOGLE_include_directive") {
            out.text.push('\n');
            out.lines.push((name, i + 1));
        } else if trimmed.starts_with("#version") && included_from.is_some() {
            return Err(Error::Shader {
                file: name.to_string(),
                message: format!(
                    "{name}:{}: #version is only allowed in a pass, not in an include",
                    i + 1
                ),
            });
        } else {
            out.text.push_str(line);
            out.text.push('\n');
            out.lines.push((name, i + 1));
        }
    }
    Ok(())
}

fn parse_include(rest: &str) -> Option<&str> {
    let rest = rest.trim();
    let inner = rest.strip_prefix('"')?;
    let end = inner.find('"')?;
    inner[end + 1..].trim().is_empty().then_some(&inner[..end])
}

/// Resolves `target` relative to the directory of `from`, folding `.` and `..`.
fn join(from: &str, target: &str) -> String {
    let mut parts: Vec<&str> = from.split('/').collect();
    parts.pop();
    for p in target.split('/') {
        match p {
            "." | "" => {}
            ".." => {
                parts.pop();
            }
            p => parts.push(p),
        }
    }
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn join_resolves_relative_paths() {
        assert_eq!(
            join("pass/direct.comp", "../include/brdf.glsl"),
            "include/brdf.glsl"
        );
        assert_eq!(
            join("include/brdf.glsl", "../brdf/ward.glsl"),
            "brdf/ward.glsl"
        );
        assert_eq!(join("include/brdf.glsl", "math.glsl"), "include/math.glsl");
    }

    #[test]
    fn parses_include_lines() {
        assert_eq!(parse_include(" \"a/b.glsl\""), Some("a/b.glsl"));
        assert_eq!(parse_include(" <a.glsl>"), None);
        assert_eq!(parse_include(" \"a.glsl\" junk"), None);
    }

    #[test]
    fn every_pass_expands_and_includes_once() {
        for pass in super::super::PASSES {
            let e = expand(pass).unwrap();
            assert_eq!(e.text.lines().count(), e.lines.len());
            assert!(!e.text.contains("#include"), "{pass} still has an #include");
            // layout.glsl is included by several files but must appear once.
            assert!(
                e.text.matches("struct GpuMaterial {").count() <= 1,
                "{pass}"
            );
        }
    }

    #[test]
    fn missing_include_names_the_file_and_line() {
        let err = expand_into(
            "include/does_not_exist.glsl",
            Some(("pass/direct.comp", 7)),
            &mut HashSet::new(),
            &mut Expanded {
                text: String::new(),
                lines: Vec::new(),
            },
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("pass/direct.comp:7"), "{err}");
        assert!(err.contains("does_not_exist"), "{err}");
    }
}
