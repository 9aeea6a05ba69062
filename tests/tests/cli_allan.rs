//! End to end: `iemd simulate` and `iemd allan`, checked against the library.
//! Tests on recordings skip, saying so, when `../shared/data/` is absent.

mod common;
use common::{column_csv, data, iemd, read_csv, stderr};

use std::fs;

use iemd_core::allan::{TauSet, noise_coefficients, oadev};
use iemd_core::simulate::{Profile, Simulation, simulate};

fn rel(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { ((a - b) / b).abs() }
}

#[test]
fn simulate_writes_the_library_output_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("swing.csv");
    let o = iemd(&[
        "simulate",
        "--profile",
        "swing",
        "--preset",
        "imu-200a",
        "--duration",
        "20",
        "--fs",
        "50",
        "--seed",
        "9",
        "--axes",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (names, cols) = read_csv(&out);
    assert_eq!(names, ["time", "truth_x", "truth_y", "gyro_x", "gyro_y"]);
    let lib = Simulation::from_preset(
        Profile::Swing {
            amplitude_deg_per_s: 10.0,
            frequency_hz: 0.4,
        },
        "imu-200a",
        50.0,
        20.0,
        2,
        9,
    )
    .unwrap();
    let s = simulate(&lib).unwrap();
    assert_eq!(cols[0], s.time);
    assert_eq!(cols[1], s.truth_gyro[0]);
    // Shortest round-trip formatting: the CSV holds the same bits.
    assert_eq!(cols[3], s.gyro[0]);
    assert_eq!(cols[4], s.gyro[1]);
}

#[test]
fn simulate_vehicle_has_accel_and_trajectory_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("drive.csv");
    let rep = dir.path().join("settings.json");
    let o = iemd(&[
        "simulate",
        "--profile",
        "vehicle",
        "--preset",
        "tactical",
        "--duration",
        "60",
        "--fs",
        "100",
        "-o",
        out.to_str().unwrap(),
        "--json",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (names, cols) = read_csv(&out);
    for n in [
        "gyro_z",
        "truth_accel_x",
        "accel_z",
        "pos_n",
        "vel_e",
        "yaw",
    ] {
        assert!(names.iter().any(|h| h == n), "{n} missing from {names:?}");
    }
    assert_eq!(cols[0].len(), 6000);
    let z = names.iter().position(|h| h == "truth_accel_z").unwrap();
    assert!((cols[z][0] + 9.80665).abs() < 1e-9);
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(report["preset"], "tactical");
    assert_eq!(report["simulation"]["seed"], 0);
}

#[test]
fn allan_json_matches_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("static.csv");
    let o = iemd(&[
        "simulate",
        "--preset",
        "3dm-10a",
        "--duration",
        "300",
        "--axes",
        "3",
        "--seed",
        "4",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rep = dir.path().join("allan.json");
    let svg = dir.path().join("allan.svg");
    let o = iemd(&[
        "allan",
        csv.to_str().unwrap(),
        "--columns",
        "gyro_x,gyro_z",
        "--taus",
        "decade",
        "--json",
        rep.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table.contains("adev_gyro_x") && table.contains("adev_gyro_z"),
        "{table}"
    );
    assert!(table.contains("deg/h^0.5"));

    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    // fs comes from the time column (1 / median step = 100 Hz).
    assert!((report["fs_hz"].as_f64().unwrap() - 100.0).abs() < 1e-9);
    let (_, cols) = read_csv(&csv);
    let lib = noise_coefficients(&cols[4], 100.0, &TauSet::Decade).unwrap();
    let ax = &report["axes"][0];
    assert_eq!(ax["column"], "gyro_x");
    let adev: Vec<f64> = ax["allan"]["adev"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(adev.len(), lib.allan.adev.len());
    for (a, b) in adev.iter().zip(&lib.allan.adev) {
        assert!(rel(*a, *b) < 1e-12, "{a} vs {b}");
    }
    let n = ax["coefficients"]["n_deg_per_sqrt_h"].as_f64().unwrap();
    assert!(rel(n, lib.coefficients.n_deg_per_sqrt_h.unwrap()) < 1e-12);
    // 3dm-10a: N = 1.8 deg/h^0.5 went in.
    assert!(rel(n, 1.8) < 0.1, "N = {n}");
    // A term that is not identified is null, never a number.
    for k in [
        "q_deg",
        "n_deg_per_sqrt_h",
        "b_deg_per_h",
        "k_deg_per_h_1p5",
        "r_deg_per_h2",
    ] {
        let v = &ax["coefficients"][k];
        assert!(v.is_null() || v.as_f64().unwrap() > 0.0, "{k}: {v}");
    }

    let plot = fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg"), "not an SVG");
    for label in ["tau (s)", "slope -1/2 (N)", "gyro_x", "gyro_z", "N = "] {
        assert!(plot.contains(label), "{label} missing from the plot");
    }
}

#[test]
fn allan_of_a_one_line_recording_matches_the_library() {
    let Some(input) = data("fast-foav/gyro2_x.txt") else {
        return;
    };
    let o = iemd(&["allan", input.to_str().unwrap(), "--fs", "1", "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["samples"], 238_256);
    let text = fs::read_to_string(&input).unwrap();
    let y: Vec<f64> = text
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let lib = oadev(&y, 1.0, &TauSet::Octave).unwrap();
    let adev = report["axes"][0]["allan"]["adev"].as_array().unwrap();
    assert_eq!(adev.len(), lib.adev.len());
    // What the data README states: 0.458 at m = 1, a floor near 0.018.
    assert!((adev[0].as_f64().unwrap() - 0.458).abs() < 0.001);
    let min = adev
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(f64::MAX, f64::min);
    assert!((0.012..0.024).contains(&min), "floor {min}");
}

#[test]
fn allan_reports_the_lines_of_a_real_static_record_and_denoise_takes_them() {
    let Some(input) = data("fast-foav/gyro2_x.txt") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let rep = dir.path().join("allan.json");
    // At 1 Hz (upstream states no rate) the record's strongest spur, a
    // narrow peak about 0.05 of the way to the sampling rate, sits at 0.0503
    // Hz; the lines are in the JSON and the table.
    let o = iemd(&[
        "allan",
        input.to_str().unwrap(),
        "--fs",
        "1",
        "--json",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("spectral lines"));
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    let lines = report["axes"][0]["lines"].as_array().unwrap();
    let spur = lines.iter().find(|l| {
        l["f_lo_hz"].as_f64().unwrap() < 0.0503 && 0.0503 < l["f_hi_hz"].as_f64().unwrap()
    });
    let spur = spur.unwrap_or_else(|| panic!("no line at 0.0503 Hz: {lines:?}"));
    let v = spur["variance"].as_f64().unwrap();
    assert!((2e-4..4e-3).contains(&v), "variance {v}");
    // The report is a noise file for denoise, lines and all.
    let csv = dir.path().join("x.csv");
    let text = fs::read_to_string(&input).unwrap();
    let rows: Vec<&str> = text.split_whitespace().take(20_000).collect();
    fs::write(&csv, format!("gyro\n{}\n", rows.join("\n"))).unwrap();
    let out = dir.path().join("y.csv");
    let o = iemd(&[
        "denoise",
        csv.to_str().unwrap(),
        "--fs",
        "1",
        "--noise",
        rep.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, cols) = read_csv(&out);
    assert_eq!(cols.last().unwrap().len(), 20_000);
}

#[test]
fn allan_bad_input_is_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    fs::write(&bad, "time,gyro_x\n0,1\n0.01,nan\n0.02,1\n0.03,2\n").unwrap();
    let o = iemd(&["allan", bad.to_str().unwrap(), "--columns", "gyro_x"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = iemd(&["allan", bad.to_str().unwrap(), "--taus", "hourly"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--taus"));
    let o = iemd(&["simulate", "--preset", "no-such-imu", "-o", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown preset"));
    let o = iemd(&["simulate", "--profile", "vehicle", "--axes", "1", "-o", "-"]);
    assert_eq!(o.status.code(), Some(2));
    // A constant column (a truth column of a static simulation, say) is long
    // enough: the message names the column and what is wrong with it.
    let flat = dir.path().join("flat.csv");
    let mut text = String::from("time,truth_x,gyro_x\n");
    for i in 0..2000 {
        text.push_str(&format!(
            "{},0,{}\n",
            i as f64 / 100.0,
            (i % 7) as f64 * 0.01
        ));
    }
    fs::write(&flat, text).unwrap();
    let o = iemd(&["allan", flat.to_str().unwrap(), "--columns", "truth_x"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("column truth_x") && e.contains("is the series constant?"),
        "{e}"
    );
    assert!(!e.contains("too short"), "{e}");
    let o = iemd(&["allan", flat.to_str().unwrap(), "--columns", "gyro_x", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn allan_of_a_low_passed_sensor_fits_past_the_filter_and_says_where() {
    // A static record through a one-pole low-pass (corner about 5 Hz at 100
    // Hz), as a gyro's on-chip filter gives it: its curve rises from 0.01 s.
    let s = simulate(
        &Simulation::from_preset(
            Profile::named("static").unwrap(),
            "3dm-10a",
            100.0,
            600.0,
            1,
            4,
        )
        .unwrap(),
    )
    .unwrap();
    let mut y = 0.0;
    let low: Vec<f64> = s.gyro[0]
        .iter()
        .map(|&g| {
            y = 0.7 * y + 0.3 * g;
            y
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("low.csv");
    fs::write(&csv, column_csv("gyro_x", &low)).unwrap();
    let svg = dir.path().join("low.svg");
    let o = iemd(&[
        "allan",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let fit = out.lines().find(|l| l.contains(": fit Q")).unwrap();
    assert!(!fit.contains("from 0.01 s"), "{fit}");
    let lib = noise_coefficients(&low, 100.0, &TauSet::Octave)
        .unwrap()
        .coefficients;
    assert!(
        lib.from_tau_s > 0.01 && fit.contains(&format!("from {} s", lib.from_tau_s)),
        "{fit}"
    );
    // N of the band: the low-pass keeps the white noise's density at low
    // frequencies, 1.8 deg/h^0.5 for this preset.
    let n = lib.n_deg_per_sqrt_h.unwrap();
    assert!(rel(n, 1.8) < 0.15, "N {n}");
    let plot = fs::read_to_string(&svg).unwrap();
    assert!(
        plot.contains(&format!("fit from {} s", lib.from_tau_s)),
        "no mark in the plot"
    );
}

#[test]
fn help_lists_simulate_and_allan() {
    let o = iemd(&["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for sub in ["simulate", "allan"] {
        assert!(text.contains(sub), "{sub} missing from --help:\n{text}");
    }
    let o = iemd(&["allan", "--help"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("--plot") && text.contains("deg/h^0.5"));
}
