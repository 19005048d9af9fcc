//! `burnish brdf sample` and `burnish brdf eval --with-pdf`, run as a user would.

use std::path::Path;
#[path = "common/cli.rs"]
mod cli_support;

use cli_support::{assert_clean_failure, burnish, stderr};
use std::process::Output;

fn read_rows(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn sample(
    dir: &Path,
    brdf: &str,
    params: &[&str],
    wo: &str,
    device: &str,
    extra: &[&str],
) -> (Output, std::path::PathBuf) {
    let out = dir.join(format!("{brdf}_{device}.csv"));
    let mut args = vec![
        "brdf", "sample", "--brdf", brdf, "--wo", wo, "--count", "2000", "--device", device,
    ];
    for p in params {
        args.push("--param");
        args.push(p);
    }
    args.extend_from_slice(extra);
    args.push("--output");
    let o = out.to_str().unwrap().to_string();
    let mut owned: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    owned.push(o);
    let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
    (burnish(&refs), out)
}

/// GPU and CPU rows agree (same sequence points), failed rows are 0,0,0,0,0, and the
/// mean weight estimates the albedo (Lambert: kd exactly).
#[test]
fn brdf_sample_gpu_matches_cpu() {
    let dir = tempfile::tempdir().unwrap();
    for (brdf, params) in [
        ("lambert", vec!["kd=0.5"]),
        ("ggx_aniso", vec!["alpha_x=0.1", "alpha_y=0.4"]),
        ("ward", vec!["alpha_x=0.2", "alpha_y=0.05"]),
        ("banks", vec!["n=20"]),
    ] {
        let mut res = Vec::new();
        for device in ["gpu", "cpu"] {
            let (o, path) = sample(
                dir.path(),
                brdf,
                &params,
                "0.5,0.1,0.8602325",
                device,
                &["--seed", "3", "--rotate"],
            );
            assert!(o.status.success(), "{brdf} {device}: {}", stderr(&o));
            let (header, rows) = read_rows(&path);
            assert_eq!(header, "wi_x,wi_y,wi_z,pdf,weight");
            assert_eq!(rows.len(), 2000);
            res.push(rows);
        }
        for (g, c) in res[0].iter().zip(&res[1]) {
            for r in [g, c] {
                assert!(r.iter().all(|v| v.is_finite()));
                if r[3] == 0.0 {
                    assert!(r.iter().all(|&v| v == 0.0), "{brdf}: failed row {r:?}");
                } else {
                    assert!(r[2] > 0.0 && r[3] > 0.0 && r[4] >= 0.0, "{brdf}: {r:?}");
                }
            }
        }
        let close = res[0]
            .iter()
            .zip(&res[1])
            .filter(|(g, c)| (0..3).all(|i| (g[i] - c[i]).abs() < 1e-4))
            .count();
        assert!(close >= 1990, "{brdf}: only {close} of 2000 rows agree");
        let mean: f64 = res[1].iter().map(|r| r[4]).sum::<f64>() / 2000.0;
        assert!(mean > 0.0 && mean < 1.2, "{brdf}: mean weight {mean}");
        if brdf == "lambert" {
            assert!(
                res[1].iter().all(|r| (r[4] - 0.5).abs() < 1e-9),
                "Lambert weight = kd"
            );
        }
    }
}

#[test]
fn brdf_eval_with_pdf() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(
        &input,
        "wi_x,wi_y,wi_z,wo_x,wo_y,wo_z\n0,0,1,0,0,1\n0.6,0,0.8,-0.6,0,0.8\n0,0.6,-0.8,0,0,1\n",
    )
    .unwrap();
    let mut cols = Vec::new();
    for device in ["gpu", "cpu"] {
        let out = dir.path().join(format!("{device}.csv"));
        let o = burnish(&[
            "brdf",
            "eval",
            "--brdf",
            "ggx_aniso",
            "--device",
            device,
            "--with-pdf",
            "--input",
            input.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{device}: {}", stderr(&o));
        let (header, rows) = read_rows(&out);
        assert_eq!(header, "f,pdf");
        assert_eq!(rows.len(), 3);
        cols.push(rows);
    }
    for (g, c) in cols[0].iter().zip(&cols[1]) {
        for i in 0..2 {
            assert!(
                (g[i] - c[i]).abs() <= 1e-3 * c[i].abs() + 1e-5,
                "{g:?} vs {c:?}"
            );
        }
    }
    assert!(cols[1][0][1] > 0.0, "pdf at the mirror direction");
    assert_eq!(cols[1][2], vec![0.0, 0.0], "below the horizon: f = pdf = 0");
    // Without the flag the output keeps its one-column form.
    let out = dir.path().join("plain.csv");
    let o = burnish(&[
        "brdf",
        "eval",
        "--brdf",
        "ward",
        "--device",
        "cpu",
        "--input",
        input.to_str().unwrap(),
        "--output",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_eq!(read_rows(&out).0, "f");
}

#[test]
fn brdf_sample_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let out = out.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut a = vec!["brdf", "sample", "--device", "cpu", "--output", out];
        a.extend_from_slice(extra);
        burnish(&a)
    };
    assert_clean_failure(
        &run(&["--brdf", "nope", "--wo", "0,0,1", "--count", "10"]),
        "unknown BRDF",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0,0,2", "--count", "10"]),
        "unit vector",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0.6,0,-0.8", "--count", "10"]),
        "below the horizon",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "1,0,0", "--count", "10"]),
        "below the horizon",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0,1", "--count", "10"]),
        "X,Y,Z",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0,0,x", "--count", "10"]),
        "not a number",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0,0,1", "--count", "0"]),
        "--count",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0,0,1", "--count", "100000001"]),
        "--count",
    );
    assert_clean_failure(
        &run(&["--brdf", "ward", "--wo", "0,0,1", "--count", "-5"]),
        "count",
    );
    assert_clean_failure(
        &run(&[
            "--brdf", "ward", "--param", "n=3", "--wo", "0,0,1", "--count", "5",
        ]),
        "no parameter",
    );
    assert_clean_failure(
        &run(&[
            "--brdf",
            "ward",
            "--param",
            "alpha_x=-1",
            "--wo",
            "0,0,1",
            "--count",
            "5",
        ]),
        "alpha_x",
    );
}
