//! End to end: `iemd stream` through the built binary: rows written as soon as
//! their lag has passed (through a pipe), the library's values, the time
//! column copied, one output row per input row, and bad input refused.

mod common;
use common::{iemd, iemd_bin, iemd_with_stdin, stderr};

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use iemd_core::{Config, Stream};

/// Longest wait for a row the binary owes us.
const TIMEOUT: Duration = Duration::from_secs(10);

/// A stream configuration whose first model takes over after 1.1 s (at 100
/// Hz, row 109), with refits every second on a 2 s window.
fn quick() -> Config {
    let mut c = Config::default();
    c.stream.window = 2.0;
    c.stream.refit_every = 1.0;
    c.stream.warmup = 1.0;
    c.stream.handover = 0.1;
    c.stream.blend = 0.1;
    c
}

/// [`quick`] as a TOML file for `--config`.
fn quick_toml(dir: &Path) -> String {
    let p = dir.join("quick.toml");
    let c = quick().stream;
    std::fs::write(
        &p,
        format!(
            "[stream]\nwindow = {}\nrefit_every = {}\nwarmup = {}\nhandover = {}\nblend = {}\n",
            c.window, c.refit_every, c.warmup, c.handover, c.blend
        ),
    )
    .unwrap();
    p.to_str().unwrap().to_string()
}

/// `n` rows at 100 Hz of three axes (a sine per axis plus uniform noise of
/// sd 0.17, from a fixed LCG): (time fields, rows of values).
fn signal(n: usize) -> (Vec<String>, Vec<[f64; 3]>) {
    let mut state = 99u64;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6
    };
    let times = (0..n).map(|i| format!("{:.3}", i as f64 / 100.0)).collect();
    let rows = (0..n)
        .map(|i| {
            let t = i as f64 / 100.0;
            [0, 1, 2].map(|a| {
                // Rounded as the CSV writes it, so that the library sees the same values.
                let v = (a as f64 + 1.0) * (2.0 * t + a as f64).sin() + noise();
                format!("{v:.6}").parse().unwrap()
            })
        })
        .collect();
    (times, rows)
}

/// One input line: time, gx, gy, gz and a text column (never parsed).
fn input_line(time: &str, r: &[f64; 3]) -> String {
    format!("{time},{:.6},{:.6},{:.6},ok\n", r[0], r[1], r[2])
}

const HEADER: &str = "time,gx,gy,gz,status\n";

fn table(path: &Path, times: &[String], rows: &[[f64; 3]]) {
    let mut s = String::from(HEADER);
    for (t, r) in times.iter().zip(rows) {
        s.push_str(&input_line(t, r));
    }
    std::fs::write(path, s).unwrap();
}

/// What the library's `Stream` gives for `rows` pushed one at a time, then
/// `finish`: one row per input row.
fn library(rows: &[[f64; 3]], fs: f64, cfg: &Config) -> Vec<Vec<f64>> {
    let mut s = Stream::new(3, fs, cfg).unwrap();
    let mut out = Vec::new();
    for r in rows {
        if let Some(o) = s.push(r).unwrap() {
            out.push(o.to_vec());
        }
    }
    out.extend(s.finish().chunks(3).map(<[f64]>::to_vec));
    out
}

/// A CSV the binary wrote: header names, then per row its fields as text.
fn parse(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let names = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (names, rows)
}

fn values(row: &[String]) -> Vec<f64> {
    row[1..].iter().map(|f| f.parse().unwrap()).collect()
}

/// The child is killed if the test fails while it runs.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Rows fed one at a time through a pipe: the output for row t is read
/// before row t + L + 1 is written (L = 5 at 100 Hz with --lag 0.05), the
/// rows left at the end come when the input closes, and the values are the
/// library's.
#[test]
fn each_row_comes_out_through_the_pipe_once_its_lag_has_passed() {
    let dir = tempfile::tempdir().unwrap();
    let config = quick_toml(dir.path());
    let n = 300;
    let lag = 5;
    let (times, rows) = signal(n);
    let child = Command::new(iemd_bin())
        .args([
            "stream",
            "--fs",
            "100",
            "--lag",
            "0.05",
            "--columns",
            "gx,gy,gz",
            "--config",
            &config,
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut child = Killed(child);
    let stdout = child.0.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut stdin = child.0.stdin.take().unwrap();
    let next = |what: &str| {
        rx.recv_timeout(TIMEOUT)
            .unwrap_or_else(|e| panic!("{what}: nothing on standard output within 10 s ({e})"))
    };
    let mut got: Vec<Vec<String>> = Vec::new();
    stdin.write_all(HEADER.as_bytes()).unwrap();
    for k in 0..n {
        stdin
            .write_all(input_line(&times[k], &rows[k]).as_bytes())
            .unwrap();
        stdin.flush().unwrap();
        if k == 0 {
            assert_eq!(next("the header"), "time,gx,gy,gz");
        }
        if k >= lag {
            // Row k - L is owed now, before row k + 1 is written.
            let line = next(&format!("output row {} after input row {k}", k - lag));
            let fields: Vec<String> = line.split(',').map(String::from).collect();
            assert_eq!(fields[0], times[k - lag], "line {line:?}");
            got.push(fields);
        }
        // Nothing more can be due until the next row is written.
        assert!(rx.try_recv().is_err(), "a row came early after input {k}");
        std::thread::sleep(Duration::from_millis(1));
    }
    drop(stdin);
    // The last L rows come when the input closes.
    for (k, time) in times.iter().enumerate().skip(n - lag) {
        let fields: Vec<String> = next(&format!("final row {k}"))
            .split(',')
            .map(String::from)
            .collect();
        assert_eq!(fields[0], *time);
        got.push(fields);
    }
    let status = child.0.wait().unwrap();
    assert!(status.success(), "exit {status}");
    assert!(rx.recv_timeout(TIMEOUT).is_err(), "rows after the last");

    let want = library(&rows, 100.0, &{
        let mut c = quick();
        c.stream.lag = 0.05;
        c
    });
    assert_eq!(got.len(), n);
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(values(g), *w, "row {k}");
    }
    // The model has taken over: after row 109 + blend the output is not the input.
    let changed = (150..n)
        .filter(|&k| values(&got[k]) != rows[k].to_vec())
        .count();
    assert_eq!(
        changed,
        n - 150,
        "rows equal to the input after the warm-up"
    );
}

/// A file in, a file out, the rate from the first 16 time stamps: the
/// library's values, the time fields as written, one row per input row;
/// with `--noise` and `--fs`, the library with that noise model.
#[test]
fn file_output_matches_the_library_and_copies_the_time_column() {
    let dir = tempfile::tempdir().unwrap();
    let config = quick_toml(dir.path());
    let n = 450;
    let (times, rows) = signal(n);
    let src = dir.path().join("in.csv");
    table(&src, &times, &rows);
    let out = dir.path().join("out.csv");
    let (s, o) = (src.to_str().unwrap(), out.to_str().unwrap());

    let run = |extra: &[&str]| {
        let mut args = vec![
            "stream",
            s,
            "--columns",
            "gx,gy,gz",
            "--lag",
            "0.1",
            "--config",
            &config,
            "-o",
            o,
        ];
        args.extend_from_slice(extra);
        let r = iemd(&args);
        assert!(r.status.success(), "{}", stderr(&r));
        assert!(
            r.stdout.is_empty(),
            "-o FILE writes nothing on standard output"
        );
        let (names, got) = parse(&std::fs::read_to_string(&out).unwrap());
        assert_eq!(names, ["time", "gx", "gy", "gz"]);
        assert_eq!(got.len(), n);
        let got_times: Vec<&String> = got.iter().map(|r| &r[0]).collect();
        assert_eq!(got_times, times.iter().collect::<Vec<_>>());
        got
    };
    let mut cfg = quick();
    cfg.stream.lag = 0.1;
    // The rate estimated from "0.000", "0.010", ... is 100 Hz to within
    // rounding, which changes no length in samples: the same bits as 100.
    let got = run(&[]);
    let want = library(&rows, 100.0, &cfg);
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(values(g), *w, "row {k}");
    }

    let noise = dir.path().join("noise.json");
    let model = r#"{"n_deg_per_sqrt_h": 1.0}"#;
    std::fs::write(&noise, model).unwrap();
    let got = run(&["--fs", "100", "--noise", noise.to_str().unwrap()]);
    cfg.denoise.noise = Some(iemd_core::noise_model::parse(model).unwrap());
    let want_noise = library(&rows, 100.0, &cfg);
    assert_ne!(want_noise, want, "the noise model changes the output");
    for (k, (g, w)) in got.iter().zip(&want_noise).enumerate() {
        assert_eq!(values(g), *w, "row {k} with --noise");
    }
}

/// The rows left at the end of the input are written: as many output rows as
/// input rows, for a causal filter, a short lag, and a lag longer than the
/// input (every row comes from `finish`); without a time column too.
#[test]
fn every_input_row_has_an_output_row() {
    let dir = tempfile::tempdir().unwrap();
    let config = quick_toml(dir.path());
    let n = 40;
    let (times, rows) = signal(n);
    let src = dir.path().join("short.csv");
    table(&src, &times, &rows);
    for lag in ["0", "0.05", "0.5"] {
        let o = iemd(&[
            "stream",
            src.to_str().unwrap(),
            "-c",
            "gx,gy,gz",
            "--lag",
            lag,
            "--config",
            &config,
        ]);
        assert!(o.status.success(), "--lag {lag}: {}", stderr(&o));
        let (_, got) = parse(&String::from_utf8(o.stdout).unwrap());
        assert_eq!(got.len(), n, "--lag {lag}");
        let got_times: Vec<&String> = got.iter().map(|r| &r[0]).collect();
        assert_eq!(got_times, times.iter().collect::<Vec<_>>(), "--lag {lag}");
    }

    // No time column, one column by index, from standard input.
    let mut text = String::new();
    for r in &rows {
        writeln!(text, "{}", r[1]).unwrap();
    }
    let o = iemd_with_stdin(
        &["stream", "-", "--lag", "0.05", "--config", &config],
        text.as_bytes(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("column_1"));
    assert_eq!(lines.count(), n);
}

/// Runs `iemd stream` on `text` with `args`: (exit code, stdout, stderr).
fn stream_text(dir: &Path, text: &str, args: &[&str]) -> (i32, String, String) {
    let src = dir.join("bad.csv");
    std::fs::write(&src, text).unwrap();
    let mut all = vec!["stream", src.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = iemd(&all);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr(&o),
    )
}

/// A bad cell (not a number, nan), a missing column, a ragged row, a
/// time going backwards, text that is not UTF-8, and empty input: a one-line
/// error naming the place, exit code 2, never a panic. Rows before a bad row
/// are written to standard output; a failed run leaves the -o file as it was.
#[test]
fn bad_input_is_a_one_line_error_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let config = quick_toml(dir.path());
    let (times, rows) = signal(200);
    let mut good = String::from(HEADER);
    for k in 0..49 {
        good.push_str(&input_line(&times[k], &rows[k]));
    }
    let args = ["-c", "gx,gy,gz", "--lag", "0.05", "--config", &config];
    let bad_name = dir.path().join("bad.csv").display().to_string();

    // Line 51 (row 49) holds "abc" in gy, the third column.
    let text = format!(
        "{good}0.490,1.0,abc,2.0,ok\n{}",
        input_line(&times[50], &rows[50])
    );
    let (code, out, err) = stream_text(dir.path(), &text, &args);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim_end(),
        format!("error: {bad_name}: line 51, column 3 (\"gy\"): \"abc\" is not a number")
    );
    // The 49 rows before it, with the values of a stream that ended there.
    let (_, got) = parse(&out);
    let mut cfg = quick();
    cfg.stream.lag = 0.05;
    let want = library(&rows[..49], 100.0, &cfg);
    assert_eq!(got.len(), 49);
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g[0], times[k]);
        assert_eq!(values(g), *w, "row {k}");
    }

    // The same into a file: a failed run leaves it as it was, and no
    // temporary file beside it.
    let out_file = dir.path().join("out.csv");
    let o = out_file.to_str().unwrap();
    std::fs::write(&out_file, "keep me\n").unwrap();
    let (code, _, err) = stream_text(dir.path(), &text, &[&args[..], &["-o", o]].concat());
    assert_eq!(code, 2, "{err}");
    assert_eq!(std::fs::read_to_string(&out_file).unwrap(), "keep me\n");
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["bad.csv", "out.csv", "quick.toml"]);

    let text = format!("{good}0.490,nan,1.0,2.0,ok\n");
    let (code, _, err) = stream_text(dir.path(), &text, &args);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("line 51, column 2 (\"gx\"): \"nan\" is not a finite number"),
        "{err}"
    );

    // A missing column: nothing written, the -o file kept.
    let (code, out, err) = stream_text(
        dir.path(),
        &good,
        &["-c", "gx,gw", "--config", &config, "-o", o],
    );
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty());
    assert_eq!(
        err.trim_end(),
        format!(
            "error: {bad_name}: no column \"gw\"; columns are \"time\", \"gx\", \"gy\", \"gz\", \"status\""
        )
    );
    assert_eq!(std::fs::read_to_string(&out_file).unwrap(), "keep me\n");

    let cases: [(String, &str); 6] = [
        (
            format!("{good}0.490,1,2\n"),
            "line 51: 3 fields, but line 2 has 5",
        ),
        (
            format!("{good}0.1,1,2,3,ok\n"),
            "line 51, column 1 (\"time\"): time goes backwards: 0.1 after 0.48",
        ),
        (
            format!("{good}0.490,1e999,2,3,ok\n"),
            "\"1e999\" is not a finite number",
        ),
        (
            format!("{good}0.490,1,\u{0}\u{1},3,ok\n"),
            "line 51, column 3",
        ),
        (String::new(), "no data: the file is empty"),
        (
            HEADER.to_string(),
            "no data: line 1 is a header and no data rows follow",
        ),
    ];
    for (text, want) in &cases {
        let (code, _, err) = stream_text(dir.path(), text, &args);
        assert_eq!(code, 2, "{want}: {err}");
        assert!(err.contains(want), "want {want:?}, got {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let mut bytes = good.clone().into_bytes();
    bytes.extend_from_slice(b"0.490,\xff\xfe,1,2,ok\n");
    std::fs::write(dir.path().join("bytes.csv"), &bytes).unwrap();
    let o = iemd(&[
        "stream",
        dir.path().join("bytes.csv").to_str().unwrap(),
        "-c",
        "gx,gy,gz",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("line 51") && err.contains("not UTF-8"),
        "{err}"
    );

    // Options: a negative lag, a zero rate, a lag the window cannot hold.
    for (extra, want) in [
        (&["--lag", "-1"][..], "--lag -1: the lag must be"),
        (&["--fs", "0"][..], "--fs 0: the sampling rate must be"),
        (
            &["--lag", "5"][..],
            "stream.window = 2: is too short at this rate",
        ),
    ] {
        let (code, out, err) = stream_text(
            dir.path(),
            &good,
            &[&["--config", config.as_str()][..], extra].concat(),
        );
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(out.is_empty(), "{extra:?}");
        assert!(err.contains(want), "{extra:?}: {err}");
    }
}
