//! Helpers shared by the end-to-end tests: the built binary, the shared
//! recordings (skipping when absent), and CSV reading.
#![allow(dead_code)]

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The `iemd` binary that `cargo test --workspace` builds for iemd-cli, beside
/// this test's own executable: target/<profile>/deps/<test>-<hash> ->
/// target/<profile>/iemd.
pub fn iemd_bin() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(Path::parent).unwrap();
    let bin = dir.join(format!("iemd{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.exists(),
        "{} not found: run `cargo test --workspace` (or `cargo build -p iemd-cli`) first",
        bin.display()
    );
    bin
}

/// Runs the binary with `args`.
pub fn iemd(args: &[&str]) -> Output {
    Command::new(iemd_bin()).args(args).output().unwrap()
}

/// Runs the binary with `args`, `input` on its standard input (written
/// whole, then closed).
pub fn iemd_with_stdin(args: &[&str], input: &[u8]) -> Output {
    let mut child = Command::new(iemd_bin())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A recording in ../shared/data, or `None` after printing why the test skips.
pub fn data(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!(
            "SKIP: {} not found (the shared recordings are not beside this clone)",
            p.display()
        );
        None
    }
}

/// A CSV with a header: (names, columns).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for line in lines {
        for (c, f) in line.split(',').enumerate() {
            cols[c].push(f.parse::<f64>().unwrap());
        }
    }
    (names, cols)
}

/// The text of a one-column CSV: the header `name`, then a value a line.
pub fn column_csv(name: &str, values: &[f64]) -> String {
    let mut text = format!("{name}\n");
    for v in values {
        text.push_str(&format!("{v}\n"));
    }
    text
}

/// A recording simulated by `iemd simulate ARGS -o DIR/NAME`; its path.
pub fn simulated(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let path = dir.join(name);
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend(["-o", path.to_str().unwrap()]);
    let o = iemd(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    path
}

/// A configuration file that sends records of more than 1000 samples the
/// low-memory way (`denoise.low_memory_above`), and an empty directory to
/// serve as TMPDIR.
pub fn low_memory_setup(dir: &Path) -> (PathBuf, PathBuf) {
    let config = dir.join("lean.toml");
    fs::write(&config, "[denoise]\nlow_memory_above = 1000\n").unwrap();
    let tmp = dir.join("tmp");
    fs::create_dir(&tmp).unwrap();
    (config, tmp)
}
