//! End to end: the built `iemd` binary on real recordings and on bad files.
//!
//! The binary is the one `cargo test --workspace` builds for the iemd-cli
//! package, found beside this test's own executable (`target/<profile>/iemd`).
//! Tests on recordings skip, saying so, when `../shared/data/` is absent.

mod common;
use common::{data, iemd, iemd_with_stdin, read_csv, stderr};

use std::fs;
use std::path::Path;

use std::io::Write;

/// max |sum of the IMF and residue columns - x| / max |x|.
fn reconstruction_error(imf_cols: &[Vec<f64>], x: &[f64]) -> f64 {
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (i, xi) in x.iter().enumerate() {
        let s: f64 = imf_cols.iter().map(|c| c[i]).sum();
        worst = worst.max((s - xi).abs());
    }
    worst / scale
}

/// Column `c` (0-based) of a comma-separated file with one header line.
fn csv_column(path: &Path, c: usize) -> Vec<f64> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(c).unwrap().trim().parse().unwrap())
        .collect()
}

#[test]
fn decompose_real_csv_by_name_sums_back_and_reports() {
    let Some(input) = data("imucal/example_ferraris_session.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("imfs.csv");
    let rep = dir.path().join("report.json");
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "--column",
        "gyr_y",
        "-o",
        out.to_str().unwrap(),
        "--json",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (names, cols) = read_csv(&out);
    let x = csv_column(&input, 2);
    assert_eq!(cols[0].len(), x.len());
    assert_eq!(names.last().unwrap(), "residue");
    assert_eq!(names[0], "imf_1");
    let err = reconstruction_error(&cols, &x);
    assert!(err <= 1e-12, "reconstruction error {err}");

    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    let n = report["n_imfs"].as_u64().unwrap() as usize;
    assert_eq!(
        n + 1,
        names.len(),
        "one CSV column per IMF plus the residue"
    );
    assert!(n >= 5, "only {n} IMFs on 10,376 samples");
    assert_eq!(report["column"], "gyr_y");
    assert_eq!(report["samples"].as_u64(), Some(x.len() as u64));
    assert_eq!(report["imfs"].as_array().unwrap().len(), n);
    for imf in report["imfs"].as_array().unwrap() {
        assert!(imf["siftings"].as_u64().is_some());
        assert!(["criterion", "cap", "few_extrema"].contains(&imf["stop"].as_str().unwrap()));
    }
    assert!(report["stop"].is_string());
}

#[test]
fn decompose_keeps_time_column_and_derives_fs() {
    let Some(input) = data("Gait-Tracking/short_walk.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("imfs.csv");
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "--column",
        "3", // 1-based: "Gyroscope Y (deg/s)"
        "-o",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["column"], "Gyroscope Y (deg/s)");
    assert_eq!(report["time_column"], "Time (s)");
    let fs_hz = report["fs_hz"].as_f64().unwrap();
    assert!(
        (fs_hz - 400.0).abs() < 5.0,
        "fs {fs_hz}, the NGIMU logs at 400 Hz"
    );
    let (names, cols) = read_csv(&out);
    assert_eq!(names[0], "Time (s)");
    let t = csv_column(&input, 0);
    assert_eq!(cols[0], t, "the time column is copied exactly");
    let x = csv_column(&input, 2);
    assert!(reconstruction_error(&cols[1..], &x) <= 1e-12);
}

#[test]
fn decompose_single_row_file_as_one_column() {
    let Some(input) = data("fast-foav/gyro2_x.txt") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("imfs.csv");
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let x: Vec<f64> = fs::read_to_string(&input)
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(x.len(), 238_256);
    assert_eq!(report["samples"].as_u64(), Some(238_256));
    assert_eq!(report["fs_source"], "default");
    let (names, cols) = read_csv(&out);
    println!("gyro2_x.txt: {} IMFs", names.len() - 1);
    assert_eq!(cols[0].len(), x.len());
    assert!(reconstruction_error(&cols, &x) <= 1e-12);
}

#[test]
fn stdin_to_stdout() {
    let x: Vec<f64> = (0..2000)
        .map(|i| (i as f64 * 0.31).sin() + 0.3 * (i as f64 * 0.017).sin())
        .collect();
    let text: String = std::iter::once("rate".to_string())
        .chain(x.iter().map(|v| format!("{v}")))
        .collect::<Vec<_>>()
        .join("\n");
    let o = iemd_with_stdin(&["decompose", "-", "-o", "-"], text.as_bytes());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let mut lines = out.lines();
    assert!(lines.next().unwrap().starts_with("imf_1,"));
    let sums: Vec<f64> = lines
        .map(|l| l.split(',').map(|f| f.parse::<f64>().unwrap()).sum())
        .collect();
    assert_eq!(sums.len(), x.len());
    for (s, v) in sums.iter().zip(&x) {
        assert!((s - v).abs() <= 1e-12 * 1.3, "{s} vs {v}");
    }
}

/// Runs `decompose` on a file with `content` and returns (exit code, stderr).
fn decompose_text(name: &str, content: &str, extra: &[&str]) -> (Option<i32>, String, bool) {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join(name);
    fs::write(&input, content).unwrap();
    let out = dir.path().join("out.csv");
    let mut args = vec![
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = iemd(&args);
    (o.status.code(), stderr(&o), out.exists())
}

fn assert_bad(name: &str, content: &str, extra: &[&str], expect: &[&str]) {
    let (code, err, wrote) = decompose_text(name, content, extra);
    assert_eq!(code, Some(2), "exit code for {name}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(name), "the message names the file: {err}");
    for e in expect {
        assert!(err.contains(e), "{e:?} missing from: {err}");
    }
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    assert!(!wrote, "no output may be written for bad input");
}

#[test]
fn bad_inputs_exit_2_with_one_line_naming_line_and_column() {
    let good_rows = "0,1.0,2.0\n0.01,1.5,2.5\n0.02,1.2,2.2\n";
    assert_bad("empty.csv", "", &[], &["empty"]);
    assert_bad("header.csv", "time,gx,gy\n", &[], &["line 1", "header"]);
    assert_bad(
        "ragged.csv",
        &format!("time,gx,gy\n{good_rows}0.03,1.1\n"),
        &[],
        &["line 5", "2 fields"],
    );
    assert_bad(
        "text.csv",
        &format!("time,gx,gy\n{good_rows}0.03,abc,1\n"),
        &["--column", "gx"],
        &["line 5, column 2 (\"gx\")", "\"abc\" is not a number"],
    );
    assert_bad(
        "nan.csv",
        &format!("time,gx,gy\n{good_rows}0.03,1,NaN\n"),
        &["--column", "3"],
        &[
            "line 5, column 3 (\"gy\")",
            "\"NaN\" is not a finite number",
        ],
    );
    assert_bad(
        "inf.tsv",
        "gx\tgy\n1\t2\n3\tinf\n",
        &["--column", "gy"],
        &["line 3, column 2 (\"gy\")", "\"inf\""],
    );
    assert_bad(
        "missing.csv",
        &format!("time,gx,gy\n{good_rows}"),
        &["--column", "gz"],
        &["no column \"gz\"", "\"gx\""],
    );
    assert_bad(
        "index.csv",
        &format!("time,gx,gy\n{good_rows}"),
        &["--column", "7"],
        &["no column 7"],
    );
    assert_bad(
        "backwards.csv",
        &format!("time,gx,gy\n{good_rows}0.015,1,1\n"),
        &[],
        &["line 5, column 1 (\"time\")", "backwards"],
    );
    let (code, err, _) = decompose_text("fs.txt", "1\n2\n3\n", &["--fs=0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--fs"), "{err}");
}

#[test]
fn bad_config_exits_2_and_good_config_applies() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("x.txt");
    let x: Vec<String> = (0..3000)
        .map(|i| format!("{}", (i as f64 * 0.7).sin() + (i as f64 * 0.05).sin()))
        .collect();
    fs::write(&input, x.join("\n")).unwrap();
    let out = dir.path().join("o.csv");
    let cfg = dir.path().join("emd.toml");
    fs::write(
        &cfg,
        "[emd]\nmax_imfs = 1\n[emd.stop]\nrule = \"fixed\"\nsiftings = 3\n",
    )
    .unwrap();
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["n_imfs"], 1);
    assert_eq!(r["imfs"][0]["siftings"], 3);
    assert_eq!(r["stop"], "max_imfs");

    fs::write(&cfg, "[emd]\nmax_sifting = 3\n").unwrap();
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("emd.toml") && e.contains("max_sifting"), "{e}");

    let json_cfg = dir.path().join("bad.json");
    fs::write(&json_cfg, r#"{"emd": {"max_siftings": 0}}"#).unwrap();
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--config",
        json_cfg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("max_siftings"), "{}", stderr(&o));
}

#[test]
fn print_default_config_is_json_that_reads_back() {
    let o = iemd(&["config", "--print-default"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["emd"]["max_siftings"], 50);
    let c: iemd_core::Config = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(c, iemd_core::Config::default());
}

#[test]
fn output_equal_to_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("x.csv");
    let content = "gx\n1\n2\n1\n3\n0\n2\n";
    fs::write(&input, content).unwrap();
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        input.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        fs::read_to_string(&input).unwrap(),
        content,
        "the input is untouched"
    );
    // The same file by another name.
    let other = dir.path().join(".").join("x.csv");
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "--json",
        other.to_str().unwrap(),
        "-o",
        "-",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(fs::read_to_string(&input).unwrap(), content);
}

#[test]
fn failed_run_leaves_existing_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bad.csv");
    fs::write(&input, "gx\n1\nx\n").unwrap();
    let out = dir.path().join("out.csv");
    fs::write(&out, "previous\n").unwrap();
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(fs::read_to_string(&out).unwrap(), "previous\n");
    let leftovers: Vec<_> = fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".iemd-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
}

#[test]
fn gzip_input_and_named_time_column() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("log.tsv.gz");
    let x: Vec<f64> = (0..3000)
        .map(|i| (i as f64 * 0.4).sin() + 0.5 * (i as f64 * 0.03).cos())
        .collect();
    let mut text = String::from("stamp\tgx\n");
    for (i, v) in x.iter().enumerate() {
        text.push_str(&format!("{}\t{v}\n", i as f64 * 0.005));
    }
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(text.as_bytes()).unwrap();
    fs::write(&input, gz.finish().unwrap()).unwrap();
    let out = dir.path().join("imfs.csv");
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "--time-column",
        "stamp",
        "-o",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["column"], "gx");
    assert!((r["fs_hz"].as_f64().unwrap() - 200.0).abs() < 1e-6);
    let (names, cols) = read_csv(&out);
    assert_eq!(names[0], "stamp");
    assert!(reconstruction_error(&cols[1..], &x) <= 1e-12);
}

#[test]
fn low_memory_way_writes_the_same_file() {
    // Above a lowered `denoise.low_memory_above` the IMFs but IMF_1 sit in an
    // anonymous temporary file and the CSV is written from it a block of rows
    // at a time (65,536 rows: the record spans several blocks): same bytes.
    let dir = tempfile::tempdir().unwrap();
    let inp = common::simulated(
        dir.path(),
        "sweep.csv",
        &["--profile", "sweep", "--duration", "1500", "--seed", "6"],
    );
    let (lean, tmp) = common::low_memory_setup(dir.path());
    let mut outs = Vec::new();
    for (name, config) in [("plain.csv", None), ("lean.csv", Some(&lean))] {
        let out = dir.path().join(name);
        let mut cmd = std::process::Command::new(common::iemd_bin());
        cmd.args([
            "decompose",
            inp.to_str().unwrap(),
            "--column",
            "gyro_x",
            "-o",
        ])
        .arg(&out)
        .env("TMPDIR", &tmp);
        if let Some(c) = config {
            cmd.arg("--config").arg(c);
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        outs.push(std::fs::read(&out).unwrap());
    }
    assert!(outs[0].len() > 1_000_000);
    assert_eq!(outs[0], outs[1]);
    assert_eq!(std::fs::read_dir(&tmp).unwrap().count(), 0);
}
