//! End to end: `iemd denoise` and `iemd demo` through the built binary.

mod common;
use common::{data, iemd, read_csv, stderr};

use iemd_core::{Config, denoise_axes};

#[test]
fn denoise_writes_named_columns_and_matches_the_library() {
    let Some(src) = data("Gait-Tracking/short_walk.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clean.csv");
    let rep = dir.path().join("report.json");
    let o = iemd(&[
        "denoise",
        src.to_str().unwrap(),
        "--columns",
        "2,3,4",
        "-o",
        out.to_str().unwrap(),
        "--json",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (names, cols) = read_csv(&out);
    assert_eq!(
        names,
        [
            "Time (s)",
            "Gyroscope X (deg/s)",
            "Gyroscope Y (deg/s)",
            "Gyroscope Z (deg/s)"
        ]
    );
    let (in_names, in_cols) = read_csv(&src);
    assert_eq!(cols[0], in_cols[0], "the time column is copied as it is");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    let fs = report["fs_hz"].as_f64().unwrap();
    assert!((fs - 400.0).abs() < 5.0, "fs {fs}");
    let axes: Vec<&[f64]> = (1..4).map(|c| in_cols[c].as_slice()).collect();
    let lib = denoise_axes(&axes, fs, &Config::default()).unwrap();
    for a in 0..3 {
        assert_eq!(cols[a + 1], lib[a].denoised, "axis {}", in_names[a + 1]);
        let r = &report["axes"][a]["report"];
        assert_eq!(r["n_imfs"].as_u64().unwrap() as usize, lib[a].imfs.len());
        assert!(r["chosen"].is_string());
        assert_eq!(
            r["bhattacharyya"].as_array().unwrap().len(),
            lib[a].imfs.len()
        );
    }
}

#[test]
fn paper_scheme_reports_models_and_causal_filter_runs() {
    let Some(src) = data("imucal/example_ferraris_session.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper.csv");
    let o = iemd(&[
        "denoise",
        src.to_str().unwrap(),
        "--columns",
        "gyr_x",
        "--fs",
        "102.4",
        "--scheme",
        "paper",
        "--causal",
        "-o",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["scheme"], "paper");
    assert_eq!(report["smoother"], false);
    let r = &report["axes"][0]["report"];
    let (j, k) = (r["j"].as_u64().unwrap(), r["k"].as_u64().unwrap());
    assert_eq!(
        r["models"].as_array().unwrap().len() as u64,
        k.saturating_sub(j)
    );
}

#[test]
fn bad_scheme_and_short_input_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let inp = dir.path().join("short.csv");
    std::fs::write(&inp, "time,gx\n0,1\n0.01,2\n0.02,3\n").unwrap();
    let out = dir.path().join("o.csv");
    let o = iemd(&[
        "denoise",
        inp.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("too short"), "{}", stderr(&o));
    assert!(!out.exists(), "no output on failure");
    let o = iemd(&[
        "denoise",
        inp.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--scheme",
        "wavelet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scheme"), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1);
}

#[test]
fn demo_runs_every_scheme() {
    let o = iemd(&["demo", "--duration", "20"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for s in ["raw", "iemd", "paper", "emd", "ar"] {
        assert!(
            text.lines().any(|l| l.starts_with(s)),
            "{s} missing from:\n{text}"
        );
    }
}

#[test]
fn low_memory_way_writes_the_same_file() {
    // A simulated 3-axis swing above a lowered `low_memory_above`: axes one at
    // a time, IMFs in a temporary file; the output file is the same bytes, and
    // no temporary file is left (the store's file has no name).
    let dir = tempfile::tempdir().unwrap();
    let inp = common::simulated(
        dir.path(),
        "swing.csv",
        &[
            "--profile",
            "swing",
            "--duration",
            "30",
            "--axes",
            "3",
            "--seed",
            "5",
        ],
    );
    let (lean, tmp) = common::low_memory_setup(dir.path());
    let mut outs = Vec::new();
    let rep = dir.path().join("report.json");
    for (name, config) in [("plain.csv", None), ("lean.csv", Some(&lean))] {
        let out = dir.path().join(name);
        let mut args = vec![
            "denoise",
            inp.to_str().unwrap(),
            "--columns",
            "gyro_x,gyro_y,gyro_z",
            "-o",
            out.to_str().unwrap(),
            "--json",
            rep.to_str().unwrap(),
        ];
        if let Some(c) = config {
            args.extend(["--config", c.to_str().unwrap()]);
        }
        let o = std::process::Command::new(common::iemd_bin())
            .args(&args)
            .env("TMPDIR", &tmp)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        outs.push(std::fs::read(&out).unwrap());
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
        assert_eq!(r["low_memory"], config.is_some());
    }
    assert_eq!(outs[0], outs[1]);
    assert_eq!(std::fs::read_dir(&tmp).unwrap().count(), 0);
    // No temporary directory: an error that says so, and no output.
    let out = dir.path().join("none.csv");
    let o = std::process::Command::new(common::iemd_bin())
        .args([
            "denoise",
            inp.to_str().unwrap(),
            "--columns",
            "gyro_x",
            "-o",
        ])
        .arg(&out)
        .args(["--config", lean.to_str().unwrap()])
        .env("TMPDIR", dir.path().join("missing"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("temporary IMF file") && e.contains("TMPDIR"),
        "{e}"
    );
    assert!(!out.exists());
}
