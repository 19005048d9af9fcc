//! `burnish render --plan uber|planned --explain` and `burnish bench plan`, run as a
//! user would.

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

#[test]
fn bench_plan_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let o = burnish(&[
        "bench",
        "plan",
        "--size",
        "32",
        "--samples",
        "4",
        "--runs",
        "1",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for row in [
        "| planned |",
        "| uber |",
        "| hand-written blinn_phong |",
        "| cold |",
        "| warm |",
    ] {
        assert!(report.contains(row), "{row} in\n{report}");
    }
    // Planned and uber frames are the same image: the report's difference column.
    for line in report.lines().filter(|l| l.contains("| planned |")) {
        let diff: f64 = line.split('|').nth(9).unwrap().trim().parse().unwrap();
        assert!(diff <= 1e-5, "{line}");
    }
}

#[test]
fn bench_plan_rejects_bad_arguments() {
    let o = burnish(&["bench", "plan", "--strategy", "fastest"]);
    assert_clean_failure(&o, "unknown strategy 'fastest'");
    let o = burnish(&["bench", "plan", "--samples", "0"]);
    assert_clean_failure(&o, "--samples 0 must be between 1 and");
    let o = burnish(&["bench", "plan", "--map", "/nonexistent/x.hdr"]);
    assert_clean_failure(&o, "/nonexistent/x.hdr");
}
