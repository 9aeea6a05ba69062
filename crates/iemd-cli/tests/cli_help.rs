//! The binary starts, and its help and version work. (The end-to-end tests of
//! the subcommands are in the top-level `tests/` crate; this file also makes
//! `cargo test --workspace` build the `iemd` binary they run.)

use std::process::Command;

fn iemd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_iemd"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn help_lists_the_subcommands() {
    let out = iemd(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for sub in ["decompose", "demo", "config"] {
        assert!(text.contains(sub), "{sub} missing from --help:\n{text}");
    }
}

/// `version` of `[workspace.package]` in the top-level Cargo.toml, read from
/// the file (the one place the version is written).
fn workspace_version() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.toml");
    let manifest: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    manifest["workspace"]["package"]["version"]
        .as_str()
        .unwrap()
        .to_string()
}

#[test]
fn version_and_usage_errors() {
    let out = iemd(&["--version"]);
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        format!("iemd {}\n", workspace_version())
    );
    // A usage error is bad input: exit code 2.
    assert_eq!(iemd(&["decompose"]).status.code(), Some(2));
    assert_eq!(iemd(&["no-such-subcommand"]).status.code(), Some(2));
}
