//! `burnish bench factor`, run as a user would on a tiny configuration (Blinn–Phong, map
//! sizes 8 and 16, a 16² frame): every output exists and parses, the error falls with the
//! map size, the timings are positive, `--write-docs` appends its section to an existing
//! results.md and replaces it on a second run, and the suite's report writer keeps it.

#[path = "common/cli.rs"]
mod cli_support;

use burnish::bench::factor::{keep_section, splice, BEGIN, END};
use cli_support::{assert_clean_failure, burnish, stderr};

#[test]
fn tiny_run_writes_every_output_and_the_error_falls_with_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let docs = dir.path().join("docs");
    std::fs::create_dir_all(&docs).unwrap();
    let before = "# What accuracy costs: results\n\nThe suite's text.\n";
    std::fs::write(docs.join("results.md"), before).unwrap();
    let run = || {
        let o = burnish(&[
            "bench",
            "factor",
            "--brdf",
            "blinn_phong",
            "--sizes",
            "8,16",
            "--maps",
            "8",
            "--frame",
            "16",
            "--runs",
            "3",
            "--error-pairs",
            "65536",
            "--out",
            out.to_str().unwrap(),
            "--write-docs",
            docs.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run();
    for f in [
        "factor.json",
        "factor.csv",
        "factor.md",
        "factor_error.png",
        "factor_time.png",
    ] {
        let p = out.join(f);
        assert!(
            p.metadata().is_ok_and(|m| m.len() > 0),
            "{} missing",
            p.display()
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("factor.json")).unwrap()).unwrap();
    let errors = json["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 2);
    let err = |n: u64| {
        errors
            .iter()
            .find(|r| r["size"] == n)
            .and_then(|r| r["error"].as_f64())
            .unwrap()
    };
    // Blinn–Phong's lobe is a function of ωh alone: 0.14 at 8², 0.04 at 16² (docs/factorization.md).
    println!("error 8² {:.4}, 16² {:.4}", err(8), err(16));
    assert!(
        err(16) < 0.5 * err(8),
        "error 8² {} → 16² {}",
        err(8),
        err(16)
    );
    assert!(err(8) < 0.3 && err(16) > 0.0);
    for r in errors {
        assert!(r["seconds"].as_f64().unwrap() > 0.0);
        assert!(r["iterations"].as_u64().unwrap() > 0);
    }
    let timings = json["timings"].as_array().unwrap();
    assert_eq!(timings.len(), 2, "1 and 8 lights");
    for t in timings {
        let (d, f) = (
            t["direct_ns"].as_f64().unwrap(),
            t["factored_ns"].as_f64().unwrap(),
        );
        assert!(d > 0.0 && f > 0.0 && d.is_finite() && f.is_finite(), "{t}");
    }
    let csv = std::fs::read_to_string(out.join("factor.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 + 2, "{csv}");
    let md = std::fs::read_to_string(out.join("factor.md")).unwrap();
    assert!(
        md.contains("| blinn_phong |") && md.contains("factored / direct"),
        "{md}"
    );
    // The section is appended to the existing document, once, and replaced by a rerun.
    let doc = std::fs::read_to_string(docs.join("results.md")).unwrap();
    assert!(doc.starts_with(before.trim_end()), "{doc}");
    assert_eq!(doc.matches(BEGIN).count(), 1);
    assert!(doc.trim_end().ends_with(END));
    assert!(doc.contains("results/factor_error.png"));
    assert!(docs.join("results/factor_error.png").exists());
    run();
    let doc2 = std::fs::read_to_string(docs.join("results.md")).unwrap();
    assert_eq!(doc2.matches(BEGIN).count(), 1, "{doc2}");
    assert_eq!(doc2.matches("The suite's text.").count(), 1);
}

/// What the suite's report writer does with the section: it rewrites the rest and
/// keeps the section (src/bench/report/mod.rs calls these two).
#[test]
fn the_section_survives_a_rewrite_of_the_rest() {
    let section = format!("{BEGIN}\n## factor\n\n| a |\n{END}\n");
    let old = format!("# old\n\nold text\n\n{section}");
    let kept = keep_section(&old).unwrap();
    assert_eq!(kept, section);
    let new = splice("# new\n\nnew text\n", kept);
    assert_eq!(new, format!("# new\n\nnew text\n\n{section}"));
    // Replacing, not appending, when the new text has one already.
    let newer = splice(&new, &format!("{BEGIN}\nnewer\n{END}\n"));
    assert_eq!(
        newer,
        format!("# new\n\nnew text\n\n{BEGIN}\nnewer\n{END}\n")
    );
    assert_eq!(keep_section("# no section\n"), None);
}

#[test]
fn bad_sources_and_sizes_fail_with_a_clear_error() {
    let o = burnish(&["bench", "factor", "--brdf", "velvet", "--sizes", "8"]);
    assert_clean_failure(&o, "velvet");
    let o = burnish(&[
        "bench", "factor", "--brdf", "lambert", "--sizes", "1", "--frame", "8",
    ]);
    assert_clean_failure(&o, "map size 1");
}
