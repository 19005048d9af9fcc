//! `burnish bench embed`, run as a user would, tiny (64×32, few calls and frames): it
//! writes embed.json and embed.md, and every figure in them is finite and positive.

#[path = "common/cli.rs"]
#[allow(dead_code)] // the helpers this test does not use
mod cli_support;

use cli_support::{burnish, stderr};

#[test]
fn bench_embed_writes_finite_positive_figures() {
    let out = std::env::temp_dir().join(format!("burnish-bench-embed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = burnish(&[
        "bench",
        "embed",
        "--size",
        "64",
        "--height",
        "32",
        "--records",
        "20",
        "--frames",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("embed.json")).unwrap()).unwrap();
    assert_eq!(
        (json["width"].as_u64(), json["height"].as_u64()),
        (Some(64), Some(32))
    );
    for (key, runs) in [
        ("record_us", 20),
        ("embed_gpu_ms", 3),
        ("renderer_gpu_ms", 3),
    ] {
        let s = &json[key];
        for field in ["median", "min", "max"] {
            let v = s[field].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v > 0.0, "{key}.{field} = {v}");
        }
        assert_eq!(s["runs"].as_array().map(Vec::len), Some(runs), "{key}");
    }
    let ratio = json["gpu_ratio"].as_f64().unwrap_or(f64::NAN);
    assert!(ratio.is_finite() && ratio > 0.0, "gpu_ratio = {ratio}");
    let md = std::fs::read_to_string(out.join("embed.md")).unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains(&md), "embed.md is what the command printed");
    for row in [
        "`ShadingPass::record` CPU time",
        "embedding API",
        "`Renderer`",
    ] {
        assert!(md.contains(row), "embed.md lacks {row}:\n{md}");
    }
    assert!(
        md.contains(&format!("{ratio:.3}")),
        "embed.md shows the ratio:\n{md}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
