//! End-to-end test of `iemd evaluate`. It runs the hidden `--tiny` size (shorter
//! records than `--quick`) because the test profile is barely optimised; the
//! `--quick` run time is measured on a release build, not here.

mod common;

use std::fs;

use common::{iemd, stderr};
use serde_json::Value;

const SCHEMES: [&str; 5] = ["raw", "ar", "emd", "paper", "iemd"];

fn finite(v: &Value, key: &str) -> f64 {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"));
    assert!(x.is_finite(), "{key} = {x}");
    x
}

#[test]
fn evaluate_writes_tables_json_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("eval.json");
    let plots = dir.path().join("plots");
    let o = iemd(&[
        "evaluate",
        "--tiny",
        "--json",
        json.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for t in ["Table 4", "Table 5", "Table 6", "Table 7", "Table 9"] {
        assert!(text.contains(t), "{t} missing:\n{text}");
    }
    let v: Value = serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["schemes"], serde_json::json!(SCHEMES));
    for exp in ["static", "rotation", "swing"] {
        let rows = v[exp]["rows"].as_array().unwrap();
        let names: Vec<&str> = rows.iter().map(|r| r["scheme"].as_str().unwrap()).collect();
        assert_eq!(names, SCHEMES, "{exp}");
        let raw = finite(&rows[0], "rmse_deg_per_s");
        // The 3dm-10a noise is about 0.3 deg/s RMS at 100 Hz.
        assert!(raw > 0.2 && raw < 0.5, "{exp} raw RMSE {raw}");
        for r in rows {
            let e = finite(r, "rmse_deg_per_s");
            assert!(
                e > 0.0 && e <= raw * 1.01,
                "{exp} {}: {e} vs raw {raw}",
                r["scheme"]
            );
            if exp != "static" {
                finite(r, "snr_db");
            } else {
                assert!(r["snr_db"].is_null());
            }
        }
        // The default must beat raw by a wide margin on these records.
        assert!(finite(&rows[4], "rmse_deg_per_s") < 0.5 * raw, "{exp}");
    }
    let allan = &v["static"]["rows"][0]["allan"];
    // The simulated sensor: N = 1.8 deg/h^0.5, B = 108 deg/h.
    let n = finite(allan, "n_deg_per_sqrt_h");
    assert!((n - 1.8).abs() < 0.4, "N {n}");
    let veh = &v["vehicle"];
    assert!(!veh["outages"].as_array().unwrap().is_empty());
    let rows = veh["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["scheme"].as_str().unwrap()).collect();
    assert_eq!(names, SCHEMES);
    for r in rows {
        for variant in ["as_simulated", "bias_aligned"] {
            let e = &r[variant];
            for key in [
                "north_abs_mean_m",
                "north_std_m",
                "north_abs_max_m",
                "east_abs_mean_m",
                "east_std_m",
                "east_abs_max_m",
            ] {
                let x = finite(e, key);
                assert!((0.0..1e4).contains(&x), "{variant} {key} {x}");
            }
            assert!(finite(e, "north_abs_max_m") >= finite(e, "north_abs_mean_m"));
        }
        // Removing the alignment bias of 0.2 deg/s must shrink the error.
        assert!(
            finite(&r["bias_aligned"], "east_abs_max_m")
                < finite(&r["as_simulated"], "east_abs_max_m")
        );
    }
    for name in [
        "signal_static.svg",
        "signal_rotation.svg",
        "signal_swing.svg",
        "imfs_static.svg",
        "imfs_swing.svg",
        "bhattacharyya.svg",
        "acf_variance.svg",
        "allan.svg",
        "position_error.svg",
    ] {
        let svg = fs::read_to_string(plots.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}"
        );
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "{name} has no line"
        );
    }
}

#[test]
fn evaluate_refuses_a_plot_directory_that_is_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not_a_dir");
    fs::write(&file, "x").unwrap();
    let o = iemd(&["evaluate", "--tiny", "--plots", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not_a_dir"), "{}", stderr(&o));
}
