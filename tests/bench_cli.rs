//! `burnish bench --suite FILE`, run as a user would, on a tiny matrix (32×32, a
//! 256-sample reference): every output file exists and parses, the HTML page links
//! every figure, bad suite files get errors naming the line, a run that fails part-way
//! or is killed keeps its finished cases, `--filter` runs exactly the matching cases
//! and `--compare` flags exactly the cases that changed.

use std::path::Path;
#[path = "common/cli.rs"]
mod cli_support;

use cli_support::{assert_clean_failure, burnish, stderr};

const TINY: &str = r#"name = "tiny"
size = 32
reference_samples = 256
runs = 5
threshold = 0.05

[[matrix]]
name = "strategies"
brdfs = [{ brdf = "ggx_aniso", alpha_x = 0.05, alpha_y = 0.3 }]
lighting = [{ name = "sun", synthetic = "sun" }, { name = "flat", synthetic = "constant" }]
strategies = ["prefiltered", "grid", "mc", "fis", "mis"]
samples = [4, 40]

[[matrix]]
name = "lights"
brdfs = [{ brdf = "ward", alpha_x = 0.1, alpha_y = 0.3 }]
lighting = [{ point_lights = true }]
"#;

/// Cases TINY describes: per map, prefiltered once and four strategies at two N; one
/// point-light case.
const TINY_CASES: usize = 2 * (1 + 4 * 2) + 1;

fn assert_vulkan_clean(err: &str) {
    assert!(
        !err.contains("burnish: vulkan ["),
        "validation messages: {err}"
    );
    assert!(!err.contains("live resource"), "leaked resources: {err}");
    assert!(!err.contains("panicked"), "must not panic: {err}");
}

fn pngs(dir: &Path) -> Vec<std::path::PathBuf> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "png"))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_tiny_suite_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("tiny.toml");
    std::fs::write(&suite, TINY).unwrap();
    let out = dir.path().join("out");
    let o = burnish(&[
        "bench",
        "--suite",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--note",
        "a tiny test run",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_vulkan_clean(&err);

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["complete"], true);
    assert_eq!(json["total_cases"], TINY_CASES);
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), TINY_CASES);
    assert_eq!(json["machine"]["note"], "a tiny test run");
    for m in ["device", "driver", "cpu", "lp_num_threads", "date"] {
        assert!(
            json["machine"][m].as_str().is_some_and(|s| !s.is_empty()),
            "machine.{m}"
        );
    }
    for c in cases {
        let t = &c["gpu_ms"];
        let (lo, med, hi) = (
            t["min"].as_f64().unwrap(),
            t["median"].as_f64().unwrap(),
            t["max"].as_f64().unwrap(),
        );
        assert!(0.0 < lo && lo <= med && med <= hi, "{c}");
        assert_eq!(t["runs"].as_array().unwrap().len(), 5);
        assert!(c["wall_ms"]["median"].as_f64().unwrap() >= med, "{c}");
        let e = &c["errors"];
        for k in [
            "rmse",
            "rel_mse",
            "rel_rmse",
            "rel_rmse_box3",
            "max_abs",
            "frac_above",
        ] {
            assert!(e[k].as_f64().is_some_and(f64::is_finite), "{k} in {c}");
        }
        assert!(e["pixels"].as_u64().unwrap() > 0);
        // The same-run roofline, and each environment pass as a fraction of it.
        let peak = c["roofline_gflops"].as_f64().unwrap();
        assert!(peak.is_finite() && peak > 0.0, "{c}");
        if c["strategy"] != "lights" {
            let fpp = c["flops_per_pixel"].as_f64().unwrap();
            let frac = c["fraction_of_peak"].as_f64().unwrap();
            assert!(fpp > 0.0 && frac.is_finite() && frac > 0.0, "{c}");
            // Recomputed from the case's own figures: the fraction is what it says.
            let pixels = e["pixels"].as_u64().unwrap() as f64;
            let again = pixels * fpp / (med * 1e-3) / (peak * 1e9);
            assert!((again - frac).abs() <= 1e-9 * frac.max(1.0), "{c}");
        }
    }
    let roofline = &json["roofline"];
    assert!(roofline["gflops"].as_f64().unwrap() > 0.0, "{roofline}");
    // The lookup ceilings beside it, and every case (the direct pass included) with
    // the ceiling that binds it, its fraction of it and the predicted time.
    for k in [
        "gflops",
        "transcendental_g",
        "texture_g",
        "texture0_g",
        "memory_g",
        "memory_random_g",
        "image_load_g",
        "image_store_g",
        "invocation_g",
        "calibration",
    ] {
        let v = roofline["ceilings"][k].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{k} in {roofline}");
    }
    for c in cases {
        let bind = c["binding_ceiling"].as_str().unwrap();
        assert!(
            [
                "fma",
                "transcendental",
                "texture",
                "texture_lod0",
                "memory",
                "memory_random",
                "image_load",
                "image_store"
            ]
            .contains(&bind),
            "{c}"
        );
        let f = c["fraction_of_ceiling"].as_f64().unwrap();
        let p = c["predicted_ms"].as_f64().unwrap();
        assert!(f.is_finite() && f > 0.0 && p.is_finite() && p > 0.0, "{c}");
        assert!(c["ops_per_pixel"]["arith"].as_f64().unwrap() > 0.0, "{c}");
    }
    // The direct pass against its f64 CPU evaluation: f32 rounding only.
    let lights = cases.iter().find(|c| c["strategy"] == "lights").unwrap();
    assert!(
        lights["errors"]["rel_rmse"].as_f64().unwrap() < 1e-4,
        "{lights}"
    );

    let mut rdr = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let header = rdr.headers().unwrap().clone();
    for col in [
        "strategy",
        "samples",
        "gpu_ms_median",
        "rel_rmse",
        "rel_rmse_box3",
        "psnr_db",
    ] {
        assert!(header.iter().any(|h| h == col), "csv column {col}");
    }
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), TINY_CASES);

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Findings") && report.contains("| fis |"),
        "{report}"
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();

    let plots = pngs(&out.join("plots"));
    let grids = pngs(&out.join("grids"));
    // Per map: an error-vs-time and an error-vs-N plot, and an image grid.
    assert_eq!(plots.len(), 4, "{plots:?}");
    assert_eq!(grids.len(), 2, "{grids:?}");
    for p in plots.iter().chain(&grids) {
        let img = image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            img.width() >= 300 && img.height() >= 150,
            "{}: {}x{}",
            p.display(),
            img.width(),
            img.height()
        );
        let name = p.file_name().unwrap().to_str().unwrap();
        assert!(html.contains(name), "index.html shows {name}");
        // Shown and linked, by its path relative to the page.
        let rel = p.strip_prefix(&out).unwrap().to_str().unwrap();
        assert!(
            html.contains(&format!("<a href=\"{rel}\"><img src=\"{rel}\"")),
            "index.html links {rel}"
        );
    }
    for raw in ["results.json", "results.csv", "report.md"] {
        assert!(
            html.contains(&format!("<a href=\"{raw}\">")),
            "index.html links {raw}"
        );
    }
}

/// (case, time ratio, time flagged, error ratio, error flagged) of a compare.csv.
fn compare_rows(path: &Path) -> Vec<(String, f64, bool, f64, bool)> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    rdr.deserialize()
        .map(|r| {
            let r: std::collections::HashMap<String, String> = r.unwrap();
            (
                r["case"].clone(),
                r["time_ratio"].parse().unwrap(),
                r["time_flagged"].parse().unwrap(),
                r["error_ratio"].parse().unwrap(),
                r["error_flagged"].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn filter_runs_the_matching_cases_and_compare_flags_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("tiny.toml");
    std::fs::write(&suite, TINY).unwrap();
    let out = dir.path().join("first");
    let o = burnish(&[
        "bench",
        "--suite",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--filter",
        "/ sun /",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_vulkan_clean(&err);
    let json_path = out.join("results.json");
    let text = std::fs::read_to_string(&json_path).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Under the sun: prefiltered once, grid, mc, fis and mis at N = 4 and 40.
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(json["total_cases"], 9);
    assert_eq!(cases.len(), 9);
    let mut seen: Vec<(String, u64)> = cases
        .iter()
        .map(|c| {
            assert_eq!(c["lighting"], "sun", "{c}");
            (
                c["strategy"].as_str().unwrap().to_string(),
                c["samples"].as_u64().unwrap(),
            )
        })
        .collect();
    seen.sort();
    let mut want: Vec<(String, u64)> = vec![("prefiltered".into(), 0)];
    for s in ["grid", "mc", "fis", "mis"] {
        want.extend([(s.to_string(), 4), (s.to_string(), 40)]);
    }
    want.sort();
    assert_eq!(seen, want);

    // `*` matches any run of characters; no match is an error before any Vulkan work.
    let o = burnish(&[
        "bench",
        "--suite",
        suite.to_str().unwrap(),
        "--filter",
        "sun*velvet",
    ]);
    assert_clean_failure(&o, "matches no case");

    // A run against itself: every ratio 1, nothing flagged.
    let same = dir.path().join("same");
    let compare = |old: &Path, new: &Path, to: &Path| {
        let o = burnish(&[
            "bench",
            "compare",
            old.to_str().unwrap(),
            new.to_str().unwrap(),
            "--out",
            to.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        compare_rows(&to.join("compare.csv"))
    };
    let rows = compare(&json_path, &json_path, &same);
    assert_eq!(rows.len(), 9);
    for (case, t, tf, e, ef) in &rows {
        assert!(
            *t == 1.0 && *e == 1.0 && !tf && !ef,
            "{case}: {t} {tf} {e} {ef}"
        );
    }
    assert!(std::fs::read_to_string(same.join("compare.md"))
        .unwrap()
        .contains("0 flagged"));

    // One case's times doubled: exactly that case is flagged. The case chosen is the
    // one with the narrowest timed range, which doubling must leave (max < 2 min).
    let mut edited: serde_json::Value = json.clone();
    let narrowest = (0..9)
        .min_by(|&a, &b| {
            let spread = |i: usize| {
                let t = &cases[i]["gpu_ms"];
                t["max"].as_f64().unwrap() / t["min"].as_f64().unwrap()
            };
            spread(a).total_cmp(&spread(b))
        })
        .unwrap();
    let t = &mut edited["cases"][narrowest]["gpu_ms"];
    assert!(
        t["max"].as_f64().unwrap() < 2.0 * t["min"].as_f64().unwrap(),
        "{t}"
    );
    for k in ["median", "min", "max", "mean", "stdev"] {
        t[k] = (2.0 * t[k].as_f64().unwrap()).into();
    }
    for r in t["runs"].as_array_mut().unwrap() {
        *r = (2.0 * r.as_f64().unwrap()).into();
    }
    let doubled = dir.path().join("doubled.json");
    std::fs::write(&doubled, serde_json::to_string(&edited).unwrap()).unwrap();
    let rows = compare(&json_path, &doubled, &dir.path().join("doubled"));
    let flagged: Vec<_> = rows.iter().filter(|r| r.2 || r.4).collect();
    assert_eq!(flagged.len(), 1, "{rows:?}");
    let c = &cases[narrowest];
    let (case, t, _, e, ef) = flagged[0];
    let mut label = format!(
        "{}: {} {} / {} / {}",
        c["matrix"].as_str().unwrap(),
        c["scene"].as_str().unwrap(),
        c["brdf_label"].as_str().unwrap(),
        c["lighting"].as_str().unwrap(),
        c["strategy"].as_str().unwrap()
    );
    if c["samples"].as_u64().unwrap() > 0 {
        label.push_str(&format!(" N={}", c["samples"]));
    }
    if let Some(b) = c["lod_bias"].as_f64() {
        label.push_str(&format!(" bias={b}"));
    }
    assert_eq!(*case, label);
    assert!(
        (t - 2.0).abs() < 1e-12 && *e == 1.0 && !ef,
        "{:?}",
        flagged[0]
    );

    // `--compare` on a run: the new run's cases against the old file.
    let second = dir.path().join("second");
    let o = burnish(&[
        "bench",
        "--suite",
        suite.to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
        "--quiet",
        "--filter",
        "sun / mc",
        "--compare",
        json_path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = compare_rows(&second.join("compare.csv"));
    assert_eq!(rows.len(), 2, "mc at N = 4 and 40: {rows:?}");
    for (case, t, _, e, ef) in &rows {
        // The same images on the same device: the errors agree; times are measured.
        assert!(!ef && t.is_finite() && *t > 0.0, "{case}: {t} {e}");
    }
}

fn write_suite(dir: &Path, text: &str) -> String {
    let p = dir.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_suite_files_get_errors_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = |text: &str| {
        let suite = write_suite(dir.path(), text);
        let o = burnish(&["bench", "--suite", &suite, "--out", out.to_str().unwrap()]);
        assert_vulkan_clean(&stderr(&o));
        o
    };
    // TINY line 9 is the first matrix brdfs, 10 its lighting, 12 its samples.
    let unknown_brdf = TINY.replacen("\"ggx_aniso\"", "\"ggx_anisotropic\"", 1);
    assert_clean_failure(&run(&unknown_brdf), "bad.toml:9:");
    assert_clean_failure(&run(&unknown_brdf), "unknown BRDF 'ggx_anisotropic'");

    let negative = TINY.replace("samples = [4, 40]", "samples = [4, -40]");
    assert_clean_failure(&run(&negative), "bad.toml:12:");
    assert_clean_failure(&run(&negative), "sample count -40");

    let missing = TINY.replace(
        "{ name = \"flat\", synthetic = \"constant\" }",
        "{ name = \"flat\", file = \"no/such/map.hdr\" }",
    );
    assert_clean_failure(&run(&missing), "bad.toml:10:");
    assert_clean_failure(&run(&missing), "no/such/map.hdr");

    let unknown_key = TINY.replace("runs = 5", "runs = 5\nsampels = 3");
    assert_clean_failure(&run(&unknown_key), "bad.toml:5:");

    let syntax = TINY.replace("size = 32", "size = = 32");
    assert_clean_failure(&run(&syntax), "bad.toml:2:");
    assert!(!out.join("results.json").exists(), "nothing runs");
}

#[test]
fn a_run_that_fails_part_way_keeps_the_finished_cases() {
    let dir = tempfile::tempdir().unwrap();
    // The file exists, so the suite is valid; it fails to decode when its case runs.
    let corrupt = dir.path().join("corrupt.hdr");
    std::fs::write(
        &corrupt,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16 +X 32\n\x02\x02",
    )
    .unwrap();
    let text = format!(
        r#"size = 32
reference_samples = 256
[[matrix]]
name = "first"
brdfs = [{{ brdf = "ggx_aniso" }}]
lighting = [{{ synthetic = "sun" }}]
strategies = ["prefiltered", "mc"]
samples = [4]
[[matrix]]
name = "second"
brdfs = [{{ brdf = "ggx_aniso" }}]
lighting = [{{ file = "{}" }}]
strategies = ["mc"]
samples = [4]
"#,
        corrupt.display()
    );
    let suite = dir.path().join("partial.toml");
    std::fs::write(&suite, text).unwrap();
    let out = dir.path().join("out");
    let o = burnish(&[
        "bench",
        "--suite",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "corrupt.hdr");
    assert_clean_failure(&o, "results.json");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["complete"], false);
    assert_eq!(json["total_cases"], 3);
    assert!(json["error"].as_str().unwrap().contains("corrupt.hdr"));
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2, "the two cases before the corrupt map");
    assert_eq!(cases[0]["strategy"], "prefiltered");
    assert_eq!(cases[1]["strategy"], "mc");
}

#[test]
fn bench_env_still_parses_and_suites_reject_unknown_names() {
    // `bench env` is a subcommand beside the suite options.
    let o = burnish(&["bench", "env", "--help"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = burnish(&["bench", "--suite", "no_such_suite.toml"]);
    assert_clean_failure(&o, "no_such_suite.toml");
}

#[test]
fn bench_env_runs_the_env_suite_through_the_harness() {
    let dir = tempfile::tempdir().unwrap();
    // A small sky with a bright patch, so that the strategies differ.
    let map = dir.path().join("sky.hdr");
    let img = image::Rgb32FImage::from_fn(32, 16, |x, y| {
        let v = if (x, y) == (9, 4) {
            500.0
        } else {
            0.2 + 0.01 * x as f32
        };
        image::Rgb([v, v * 0.9, v * 0.8])
    });
    image::DynamicImage::ImageRgb32F(img).save(&map).unwrap();
    let out = dir.path().join("env");
    let docs = dir.path().join("docs");
    let o = burnish(&[
        "bench",
        "env",
        "--map",
        map.to_str().unwrap(),
        "--size",
        "16",
        "--samples",
        "4,16",
        "--reference-samples",
        "64",
        "--out",
        out.to_str().unwrap(),
        "--write-docs",
        docs.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_vulkan_clean(&err);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["suite"]["source"], "builtin:env");
    // One map, GGX and Ward: prefiltered once, five strategies (grid, mc, fis, mis,
    // split) at two N.
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2 * (1 + 5 * 2));
    assert!(cases
        .iter()
        .all(|c| c["size"] == 16 && c["reference_samples"] == 64));
    let table = std::fs::read_to_string(out.join("results.md")).unwrap();
    let rows: Vec<&str> = table
        .lines()
        .filter(|l| l.starts_with("| sky.hdr |"))
        .collect();
    assert_eq!(rows.len(), cases.len(), "{table}");
    assert!(
        rows[0].starts_with("| sky.hdr | ggx_aniso | prefiltered | – |"),
        "{table}"
    );
    let doc = std::fs::read_to_string(docs.join("bench-env.md")).unwrap();
    assert!(doc.contains(&table), "bench-env.md holds the table");
    // A flag out of range is the suite's error, before any Vulkan work.
    let o = burnish(&["bench", "env", "--samples", "0"]);
    assert_clean_failure(&o, "sample count 0 must be between 1 and");
}

#[test]
fn a_killed_run_leaves_the_finished_cases_in_results_json() {
    let dir = tempfile::tempdir().unwrap();
    // Long enough (about 70 cases) that it is still running when the first lands.
    let suite = dir.path().join("long.toml");
    std::fs::write(
        &suite,
        r#"size = 32
reference_samples = 256
[[matrix]]
name = "long"
brdfs = [{ brdf = "ggx_aniso", alpha_x = 0.05, alpha_y = 0.3 }, { brdf = "ward" }]
lighting = [{ synthetic = "sun" }]
strategies = ["mc", "fis", "mis"]
samples = [1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048]
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_burnish"))
        .args(["bench", "--quiet", "--suite"])
        .arg(&suite)
        .arg("--out")
        .arg(&out)
        .env("BURNISH_CACHE_DIR", dir.path().join("cache"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let json = out.join("results.json");
    let finished = |v: &serde_json::Value| v["cases"].as_array().map_or(0, |c| c.len());
    let started = std::time::Instant::now();
    loop {
        assert!(
            started.elapsed().as_secs() < 120,
            "no case finished in 2 minutes"
        );
        let done = std::fs::read_to_string(&json)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .map_or(0, |v| finished(&v));
        if done >= 2 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SIGKILL: no chance to clean up, as when a machine goes down or a user kills it.
    child.kill().unwrap();
    child.wait().unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["complete"], false, "the run was killed before its end");
    let n = finished(&v);
    assert!((2..72).contains(&n), "{n} cases");
    for c in v["cases"].as_array().unwrap() {
        assert!(c["gpu_ms"]["median"].as_f64().unwrap() > 0.0, "{c}");
        assert!(c["errors"]["rel_rmse"].as_f64().unwrap().is_finite(), "{c}");
    }
}
