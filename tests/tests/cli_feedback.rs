//! End to end: what the command line says and writes besides its results —
//! completions, --quiet, the progress bar, --threads, plots, interrupted runs —
//! and every subcommand on every real recording and on bad files.

mod common;
use common::{column_csv, data, iemd, iemd_bin, iemd_with_stdin, read_csv, stderr};

use std::fs;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A 3-axis CSV with a time column at 100 Hz: a slow tone plus seeded noise.
fn synthetic_csv(path: &Path, n: usize) {
    let mut s = String::from("time,gx,gy,gz\n");
    let mut state = 12345u64;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..n {
        let t = i as f64 / 100.0;
        let x = (t * 1.3).sin();
        s.push_str(&format!(
            "{t},{},{},{}\n",
            x + noise(),
            -x + noise(),
            0.2 + noise()
        ));
    }
    fs::write(path, s).unwrap();
}

fn temporaries(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".iemd-"))
        .collect()
}

#[test]
fn completions_for_bash_zsh_and_fish() {
    for shell in ["bash", "zsh", "fish"] {
        let o = iemd(&["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        for word in ["iemd", "denoise", "decompose", "allan", "plot", "threads"] {
            assert!(text.contains(word), "{shell} script lacks {word}");
        }
    }
    // The bash script is valid bash.
    let o = iemd(&["completions", "bash"]);
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("iemd.bash");
    fs::write(&script, &o.stdout).unwrap();
    match Command::new("bash").arg("-n").arg(&script).output() {
        Ok(check) => assert!(check.status.success(), "{}", stderr(&check)),
        Err(_) => println!("SKIP: bash not found; the bash script's syntax is not checked"),
    }
    let o = iemd(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
}

#[test]
fn every_subcommand_help_gives_units_defaults_and_an_example() {
    for sub in [
        "denoise",
        "decompose",
        "allan",
        "simulate",
        "demo",
        "config",
        "completions",
    ] {
        let o = iemd(&[sub, "--help"]);
        assert!(o.status.success(), "{sub}");
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(
            text.contains("Example"),
            "{sub} --help has no example:\n{text}"
        );
        assert!(
            text.contains(&format!("iemd {sub}")),
            "{sub}: no example of itself"
        );
        if !["config", "completions"].contains(&sub) {
            assert!(
                text.contains("deg/s") && (text.contains("Default") || text.contains("default")),
                "{sub} --help lacks units or defaults:\n{text}"
            );
        }
    }
    let o = iemd(&["--help"]);
    let text = String::from_utf8(o.stdout).unwrap();
    for word in [
        "--quiet",
        "--threads",
        "IEMD_PARALLELISM",
        "Exit codes",
        "completions",
    ] {
        assert!(text.contains(word), "{word} missing from iemd --help");
    }
}

#[test]
fn quiet_silences_warnings_but_not_errors() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("jitter.csv");
    // Every tenth step is twice as long: more than 5% jitter.
    let mut s = String::from("time,gx\n");
    let mut t = 0.0;
    for i in 0..400 {
        t += if i % 10 == 9 { 0.02 } else { 0.01 };
        s.push_str(&format!("{t},{}\n", (i as f64 * 0.3).sin()));
    }
    fs::write(&input, s).unwrap();
    let out = dir.path().join("o.csv");
    let args = [
        "decompose",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    let o = iemd(&args);
    assert!(o.status.success());
    assert!(stderr(&o).contains("warning:"), "{}", stderr(&o));
    let mut quiet = vec!["--quiet"];
    quiet.extend_from_slice(&args);
    let o = iemd(&quiet);
    assert!(o.status.success());
    assert_eq!(stderr(&o), "", "--quiet prints nothing on success");
    // The flag is global: after the subcommand too, and short.
    let mut late = args.to_vec();
    late.push("-q");
    let o = iemd(&late);
    assert_eq!(stderr(&o), "");
    // An error is still reported.
    let o = iemd(&["-q", "decompose", "no-such-file.csv", "-o", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-file.csv"), "{}", stderr(&o));
}

/// Runs `cmd` under a pseudo-terminal (util-linux `script`), so that standard
/// error is a terminal; returns what the terminal showed, or None without `script`.
fn on_a_terminal(cmd: &str) -> Option<String> {
    let o = Command::new("script")
        .args(["-qec", cmd, "/dev/null"])
        .env("IEMD_PROGRESS_DELAY_MS", "0")
        .stdin(Stdio::null())
        .output()
        .ok()?;
    assert!(o.status.success(), "{cmd}: {}", stderr(&o));
    Some(String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn progress_bar_only_on_a_terminal_and_never_with_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("x.csv");
    synthetic_csv(&input, 6000);
    let out = dir.path().join("o.json");
    // allan counts its axes on the bar like denoise, and is quick; its input
    // stays open half a second, so the bar is drawn while it is being read.
    let base = format!(
        "(cat '{}'; sleep 0.5) | '{}' allan - --columns gx,gy,gz --json '{}'",
        input.display(),
        iemd_bin().display(),
        out.display()
    );
    let Some(shown) = on_a_terminal(&base) else {
        println!("SKIP: `script` not found; the bar on a terminal is not checked");
        return;
    };
    assert!(
        shown.contains("reading") && shown.contains("/3 axes"),
        "no progress bar on a terminal: {shown:?}"
    );
    let shown = on_a_terminal(&format!("{base} --quiet")).unwrap();
    assert!(!shown.contains("axes"), "a bar despite --quiet: {shown:?}");
    // Standard error not a terminal: nothing, even with no delay.
    let o = Command::new(iemd_bin())
        .args(["allan", input.to_str().unwrap(), "--columns", "gx,gy,gz"])
        .args(["--json", out.to_str().unwrap()])
        .env("IEMD_PROGRESS_DELAY_MS", "0")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(stderr(&o), "");
}

#[test]
fn threads_change_nothing_in_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("x.csv");
    synthetic_csv(&input, 3000);
    let run = |extra: &[&str], env: Option<&str>| {
        let mut c = Command::new(iemd_bin());
        c.args(extra)
            .args(["denoise", input.to_str().unwrap(), "--columns", "2,3,4"])
            .args(["--scheme", "emd", "-o", "-"]);
        if let Some(v) = env {
            c.env("IEMD_PARALLELISM", v);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        o.stdout
    };
    let one = run(&["--threads", "1"], None);
    assert_eq!(run(&["--threads", "3"], None), one);
    assert_eq!(run(&[], Some("off")), one);
    assert_eq!(run(&["--threads", "2"], Some("off")), one);
    let o = iemd(&["--threads", "0", "config", "--print-default"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--threads"), "{}", stderr(&o));
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn plots_in_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("x.csv");
    synthetic_csv(&input, 4000);
    let inp = input.to_str().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();

    // denoise, scheme paper: its screening marks noise IMFs, and the class
    // colours (noise red, signal blue) are in the plot.
    let svg = p("denoise.svg");
    let o = iemd(&[
        "denoise",
        inp,
        "--columns",
        "gx,gy",
        "--scheme",
        "paper",
        "-o",
        &p("d.csv"),
        "--plot",
        &svg,
        "--json",
        &p("d.json"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(&svg).unwrap().to_ascii_lowercase();
    assert!(text.starts_with("<svg"), "not an SVG");
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(p("d.json")).unwrap()).unwrap();
    let classes = report["axes"][0]["report"]["classes"].as_array().unwrap();
    for (class, colour) in [("noise", "#d62728"), ("signal", "#1f77b4")] {
        let present = classes.iter().any(|c| c == class);
        assert_eq!(
            text.contains(colour),
            present,
            "colour of class {class} (present: {present})"
        );
    }
    assert!(
        text.contains("gx") && text.contains("gy"),
        "one column per axis"
    );

    let png = p("denoise.png");
    let o = iemd(&[
        "denoise",
        inp,
        "--columns",
        "gx",
        "-o",
        &p("d.csv"),
        "--plot",
        &png,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h) = png_size(&fs::read(&png).unwrap());
    assert_eq!(w, 700);
    assert!(h > 500, "height {h}");

    // decompose: one strip per IMF, plus the input and the residue.
    let png = p("imfs.png");
    let o = iemd(&[
        "decompose",
        inp,
        "--column",
        "gx",
        "-o",
        &p("i.csv"),
        "--plot",
        &png,
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let n = serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["n_imfs"]
        .as_u64()
        .unwrap() as u32;
    let (w, h) = png_size(&fs::read(&png).unwrap());
    assert_eq!((w, h), (700, 70 + 24 + 200 + 80 * (n + 1) + 35));
    let svg = p("imfs.svg");
    let o = iemd(&[
        "decompose",
        inp,
        "--column",
        "gx",
        "-o",
        &p("i.csv"),
        "--plot",
        &svg,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(&svg).unwrap();
    assert!(text.contains(&format!("IMF {n}")) && text.contains("residue"));

    // allan: PNG as well as SVG.
    let png = p("allan.png");
    let o = iemd(&["-q", "allan", inp, "--columns", "gx", "--plot", &png]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&fs::read(&png).unwrap()), (900, 650));

    // An unknown extension is refused before any work, and nothing is written.
    for sub in ["denoise", "decompose"] {
        let out = p(&format!("{sub}-never.csv"));
        let o = iemd(&[sub, inp, "-o", &out, "--plot", &p("plot.pdf")]);
        assert_eq!(o.status.code(), Some(2), "{sub}");
        assert!(stderr(&o).contains(".svg or .png"), "{}", stderr(&o));
        assert!(!Path::new(&out).exists());
    }
    let o = iemd(&["allan", inp, "--plot", &p("a.jpg")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn a_failed_rename_leaves_no_output_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("x.csv");
    synthetic_csv(&input, 500);
    // The target is a non-empty directory: the final rename fails.
    let target = dir.path().join("out.csv");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("keep"), "kept").unwrap();
    let o = iemd(&[
        "decompose",
        input.to_str().unwrap(),
        "-o",
        target.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("out.csv") && !e.contains("panicked"), "{e}");
    assert_eq!(fs::read_to_string(target.join("keep")).unwrap(), "kept");
    assert!(temporaries(dir.path()).is_empty(), "temporary file left");
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_output_and_no_temporary() {
    // The run waits on its standard input, which stays open: the outputs'
    // temporary files exist (they are made before the work) and nothing has
    // been written. Then the process is terminated.
    for signal in ["TERM", "INT"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("imfs.csv");
        let rep = dir.path().join("report.json");
        let mut child = Command::new(iemd_bin())
            .args(["decompose", "-", "-o", out.to_str().unwrap()])
            .args(["--json", rep.to_str().unwrap()])
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(b"gx\n1\n2\n3\n").unwrap();
        let start = Instant::now();
        while temporaries(dir.path()).len() < 2 {
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "the temporary files never appeared"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let killed = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let status = child.wait().unwrap();
        drop(stdin);
        assert!(!status.success(), "{signal}: the run was not interrupted");
        assert!(!out.exists() && !rep.exists(), "{signal}: partial output");
        assert!(
            temporaries(dir.path()).is_empty(),
            "{signal}: temporary files left: {:?}",
            temporaries(dir.path())
        );
    }
}

#[test]
fn denoise_and_allan_pipe_through_standard_input_and_output() {
    let n = 3000;
    let x: Vec<f64> = (0..n)
        .map(|i| (i as f64 * 0.05).sin() + 0.3 * (i as f64 * 1.7).sin())
        .collect();
    let text = column_csv("gx", &x);
    let pipe = |args: &[&str]| {
        let o = iemd_with_stdin(args, text.as_bytes());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    let out = pipe(&["denoise", "-", "-o", "-"]);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("gx"));
    let y: Vec<f64> = lines.map(|l| l.parse().unwrap()).collect();
    assert_eq!(y.len(), n);
    let lib = iemd_core::denoise(&x, 100.0, &iemd_core::Config::default()).unwrap();
    assert_eq!(y, lib.denoised);

    let report: serde_json::Value =
        serde_json::from_str(&pipe(&["allan", "-", "--json", "-"])).unwrap();
    assert_eq!(report["input"], "<stdin>");
    assert_eq!(report["samples"], n as u64);
    let table = pipe(&["allan", "-"]);
    assert!(
        table.starts_with("# <stdin>: 3000 samples at 100 Hz"),
        "{table}"
    );
}

/// The bad files of the issue, run through every subcommand that reads a table.
#[test]
fn bad_files_through_every_reading_subcommand() {
    let good = "0,1.0,2.0\n0.01,1.5,2.5\n0.02,1.2,2.2\n";
    let cases: Vec<(&str, String, Vec<&str>, Vec<&str>)> = vec![
        ("empty.csv", String::new(), vec![], vec!["empty"]),
        ("header.csv", "time,gx,gy\n".into(), vec![], vec!["header"]),
        (
            "ragged.csv",
            format!("time,gx,gy\n{good}0.03,1.1\n"),
            vec![],
            vec!["line 5", "2 fields"],
        ),
        (
            "text.csv",
            format!("time,gx,gy\n{good}0.03,abc,1\n"),
            vec!["gx"],
            vec!["line 5, column 2 (\"gx\")", "\"abc\""],
        ),
        (
            "nan.csv",
            format!("time,gx,gy\n{good}0.03,1,NaN\n"),
            vec!["gy"],
            vec!["line 5, column 3 (\"gy\")", "\"NaN\""],
        ),
        (
            "inf.txt",
            "gx gy\n1 2\n3 -inf\n".into(),
            vec!["2"],
            vec!["line 3, column 2 (\"gy\")", "\"-inf\""],
        ),
        (
            "backwards.csv",
            format!("time,gx,gy\n{good}0.015,1,1\n"),
            vec![],
            vec!["line 5, column 1 (\"time\")", "backwards"],
        ),
        (
            "missing.csv",
            format!("time,gx,gy\n{good}"),
            vec!["gyro_z"],
            vec!["no column \"gyro_z\""],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (name, content, columns, expect) in &cases {
        let input = dir.path().join(name);
        fs::write(&input, content).unwrap();
        for sub in ["denoise", "decompose", "allan"] {
            let out = dir.path().join(format!("{sub}-{name}.out"));
            let mut args = vec![sub, input.to_str().unwrap()];
            let flag = if sub == "decompose" {
                "--column"
            } else {
                "--columns"
            };
            if let Some(c) = columns.first() {
                args.extend([flag, c]);
            }
            if sub != "allan" {
                args.extend(["-o", out.to_str().unwrap()]);
            }
            let o = iemd(&args);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{sub} {name}: {e}");
            assert_eq!(e.trim_end().lines().count(), 1, "{sub} {name}: {e}");
            assert!(e.starts_with("error: ") && e.contains(name), "{sub}: {e}");
            for x in expect {
                assert!(e.contains(x), "{sub} {name}: {x:?} missing from {e}");
            }
            assert!(!e.contains("panicked") && !e.contains("backtrace"));
            assert!(!out.exists(), "{sub} {name}: output written");
        }
    }
    assert!(temporaries(dir.path()).is_empty());
}

/// Every reading subcommand on every real recording in ../shared/data.
#[test]
fn every_subcommand_on_every_recording() {
    // (file, gyro columns, fs when the file has no time column, whether
    // denoise and decompose run here: cli_denoise and cli_decompose already
    // run them on the others)
    let files: [(&str, &str, Option<&str>, bool); 5] = [
        ("Fusion/sensor_data.csv", "2,3,4", None, true),
        ("Gait-Tracking/short_walk.csv", "2,3,4", None, false),
        ("Gait-Tracking/long_walk.csv", "2,3,4", None, true),
        (
            "imucal/example_ferraris_session.csv",
            "gyr_x,gyr_y,gyr_z",
            Some("102.4"),
            false,
        ),
        ("fast-foav/gyro2_x.txt", "1", None, true),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (rel, cols, fs_hz, transform) in files {
        let Some(path) = data(rel) else { continue };
        let input = path.to_str().unwrap();
        let first = cols.split(',').next().unwrap();
        let mut extra: Vec<&str> = vec![];
        if let Some(f) = fs_hz {
            extra.extend(["--fs", f]);
        }
        let out = dir.path().join("out.csv");
        let o_path = out.to_str().unwrap();
        let mut args = vec!["-q", "allan", input, "--columns", cols, "--json", "-"];
        args.extend(&extra);
        let o = iemd(&args);
        assert!(o.status.success(), "allan {rel}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for axis in r["axes"].as_array().unwrap() {
            let adev = axis["allan"]["adev"].as_array().unwrap();
            assert!(adev.len() >= 5, "{rel}: {} taus", adev.len());
            assert!(adev.iter().all(|v| v.as_f64().unwrap() > 0.0));
        }
        if !transform {
            println!("{rel}: allan ran");
            continue;
        }

        // The IEMD scheme is the costliest; scheme emd keeps the test short on the long files.
        let mut args = vec!["-q", "denoise", input, "--columns", cols, "--scheme", "emd"];
        args.extend(["-o", o_path, "--json", "-"]);
        args.extend(&extra);
        let o = iemd(&args);
        assert!(o.status.success(), "denoise {rel}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let n_axes = cols.split(',').count();
        assert_eq!(r["axes"].as_array().unwrap().len(), n_axes, "{rel}");
        let (names, data_cols) = read_csv(&out);
        let has_time = r["time_column"].is_string();
        assert_eq!(names.len(), n_axes + has_time as usize, "{rel}");
        assert_eq!(data_cols[0].len() as u64, r["samples"].as_u64().unwrap());
        assert!(data_cols.iter().flatten().all(|v| v.is_finite()));

        let mut args = vec!["-q", "decompose", input, "--column", first, "-o", o_path];
        args.extend(["--json", "-"]);
        args.extend(&extra);
        let o = iemd(&args);
        assert!(o.status.success(), "decompose {rel}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(r["n_imfs"].as_u64().unwrap() >= 3, "{rel}");
        println!("{rel}: allan, denoise and decompose ran");
    }
}

#[test]
fn demo_and_simulate_write_json_reports() {
    let o = iemd(&["demo", "--duration", "20", "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["schema"], "iemd.demo/1");
    let schemes = r["schemes"].as_array().unwrap();
    assert_eq!(schemes.len(), 4);
    for s in schemes {
        assert_eq!(s["rmse_deg_per_s"].as_array().unwrap().len(), 3);
        assert_eq!(s["snr_db"].as_array().unwrap().len(), 3);
    }
    let raw = r["raw"]["rmse_deg_per_s"][0].as_f64().unwrap();
    let best = schemes
        .iter()
        .map(|s| s["rmse_deg_per_s"][0].as_f64().unwrap())
        .fold(f64::MAX, f64::min);
    assert!(
        best < raw,
        "no scheme beats the raw signal: {best} vs {raw}"
    );
}
