//! `burnish render --plan uber|planned --explain`, run as a user would.

#[path = "common/cli.rs"]
mod cli_support;

use cli_support::{assert_clean_failure, burnish, stderr};

#[test]
fn explain_prints_the_plan_and_both_plans_render() {
    let dir = tempfile::tempdir().unwrap();
    for (plan, dispatches) in [("planned", 1), ("uber", 1)] {
        let out = dir.path().join(format!("{plan}.exr"));
        let o = burnish(&[
            "render",
            "--scene",
            "sphere",
            "--brdf",
            "ward",
            "--size",
            "32x32",
            "--plan",
            plan,
            "--explain",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{plan}: {}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains(&format!("frame plan ({plan})")), "{text}");
        assert!(text.contains("analytic G-buffer"), "{text}");
        assert!(text.contains("BRDFs: ward"), "{text}");
        assert!(!text.contains("environment ("), "{text}");
        assert_eq!(text.matches("dispatch:").count(), 1 + dispatches, "{text}");
        if plan == "planned" {
            assert!(text.contains("BRDF_ONLY = 4 (ward)"), "{text}");
        }
        assert!(out.exists());
    }
}

#[test]
fn unknown_plan_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.exr");
    let o = burnish(&[
        "render",
        "--size",
        "8x8",
        "--plan",
        "fast",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "unknown plan 'fast'");
}
