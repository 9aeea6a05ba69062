//! End to end: missing samples and gap filling in `iemd denoise`, and
//! bit-identical output whatever the number of threads.

mod common;
use common::{iemd_bin, read_csv, stderr};

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// A 3-axis table with a time column at 100 Hz; `hole(row, axis)` says which
/// fields to leave empty or write as `nan`.
fn table(path: &Path, n: usize, hole: impl Fn(usize, usize) -> Option<&'static str>) {
    let mut s = String::from("time,gx,gy,gz\n");
    let mut state = 12345u64;
    for i in 0..n {
        write!(s, "{}", i as f64 / 100.0).unwrap();
        for a in 0..3 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6;
            let v = (a as f64 + 1.0) * (0.3 * i as f64 / 100.0 * 6.0).sin() + noise;
            match hole(i, a) {
                Some(h) => write!(s, ",{h}").unwrap(),
                None => write!(s, ",{v}").unwrap(),
            }
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

fn run(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new(iemd_bin());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn missing_samples_are_refused_by_default_and_filled_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("gaps.csv");
    // gy: an empty field at row 100, two nan at rows 500-501; gz: one inf.
    table(&src, 2000, |i, a| match (i, a) {
        (100, 1) => Some(""),
        (500 | 501, 1) => Some("nan"),
        (1500, 2) => Some("inf"),
        _ => None,
    });
    let out = dir.path().join("out.csv");
    let rep = dir.path().join("rep.json");
    let (s, o, r) = (
        src.to_str().unwrap(),
        out.to_str().unwrap(),
        rep.to_str().unwrap(),
    );
    let base = ["denoise", s, "--columns", "gx,gy,gz", "-o", o, "--json", r];

    let e = run(&base, &[]);
    assert_eq!(e.status.code(), Some(2), "{}", stderr(&e));
    // Data line 102 holds row 100 (line 1 is the header).
    assert_eq!(
        stderr(&e).trim(),
        format!("error: {s}: line 102, column 3 (\"gy\"): \"\" is not a number")
    );
    assert!(!out.exists());

    let ok = run(&[&base[..], &["--fill-gaps", "2"]].concat(), &[]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let (names, cols) = read_csv(&out);
    assert_eq!(names, ["time", "gx", "gy", "gz"]);
    assert!(
        cols.iter()
            .all(|c| c.len() == 2000 && c.iter().all(|v| v.is_finite()))
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(report["fill_gaps"], 2);
    let gaps = |a: usize| report["axes"][a]["report"]["gaps_filled"].clone();
    assert_eq!(gaps(0), serde_json::json!([]));
    assert_eq!(
        gaps(1),
        serde_json::json!([{"start": 100, "len": 1}, {"start": 500, "len": 2}])
    );
    assert_eq!(gaps(2), serde_json::json!([{"start": 1500, "len": 1}]));

    // A limit below the longest gap: the error names it and its column.
    let e = run(&[&base[..], &["--fill-gaps", "1"]].concat(), &[]);
    assert_eq!(e.status.code(), Some(2));
    assert_eq!(
        stderr(&e).trim(),
        format!(
            "error: {s}: a gap of 2 non-finite samples at index 500 of axis 1 is longer \
             than denoise.fill_gaps = 1 (column \"gy\")"
        )
    );

    // The same option from a configuration file.
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, "[denoise]\nfill_gaps = 2\n").unwrap();
    std::fs::remove_file(&out).unwrap();
    let ok = run(
        &[&base[..], &["--config", cfg.to_str().unwrap()]].concat(),
        &[],
    );
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert_eq!(read_csv(&out).1, cols);
}

#[test]
fn output_is_bit_identical_across_thread_counts_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("in.csv");
    table(&src, 3000, |_, _| None);
    let mut outputs = Vec::new();
    let envs: [&[(&str, &str)]; 4] = [
        &[("RAYON_NUM_THREADS", "1")],
        &[("RAYON_NUM_THREADS", "2")],
        &[("RAYON_NUM_THREADS", "2")],
        &[("IEMD_PARALLELISM", "off")],
    ];
    for (i, env) in envs.iter().enumerate() {
        let out = dir.path().join(format!("out{i}.csv"));
        let o = run(
            &[
                "denoise",
                src.to_str().unwrap(),
                "--columns",
                "gx,gy,gz",
                "-o",
                out.to_str().unwrap(),
            ],
            env,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        // Bytes: the shortest round-trip form, so equal text is equal bits.
        outputs.push(std::fs::read(&out).unwrap());
    }
    for (i, o) in outputs.iter().enumerate().skip(1) {
        assert!(o == &outputs[0], "run {i} ({:?}) differs", envs[i]);
    }
}
