//! The corpus of malformed scenario files (`tests/data/bad/`, listed with the field each must be
//! refused for in its README): `vpf sim --scenario FILE` exits with status 2 and one line on
//! stderr naming the file and the field, and never panics.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/bad")
}

/// The README's table: (file, text the error must contain).
fn expectations() -> Vec<(String, String)> {
    let readme = std::fs::read_to_string(corpus_dir().join("README.md")).unwrap();
    let cell = |c: &str| c.trim().trim_matches('`').trim().to_string();
    readme
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split(" | ").collect();
            let file = cell(cells.first()?.trim_start_matches('|'));
            file.ends_with(".toml").then(|| {
                let last = cells.last().map_or("", |c| c.trim_end_matches('|'));
                (file, cell(last))
            })
        })
        .collect()
}

#[test]
fn every_bad_file_is_listed_and_every_listed_file_exists() {
    let listed: Vec<String> = expectations().into_iter().map(|(f, _)| f).collect();
    let mut present: Vec<String> = std::fs::read_dir(corpus_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    present.sort();
    let mut sorted = listed.clone();
    sorted.sort();
    assert_eq!(sorted, present);
    assert!(listed.len() >= 10, "{listed:?}");
    for (file, field) in expectations() {
        assert!(field.len() >= 4, "{file}: no field to look for: {field:?}");
    }
    let missing = expectations()
        .into_iter()
        .find(|(f, _)| f == "missing-key-count.toml");
    assert_eq!(
        missing.map(|(_, e)| e).as_deref(),
        Some("keys: missing field `count`")
    );
}

#[test]
fn vpf_refuses_every_bad_file_with_status_2_and_one_line_naming_file_and_field() {
    let out_dir = std::env::temp_dir().join(format!("vpf-bad-scenarios-{}", std::process::id()));
    let mut failures = Vec::new();
    for (file, field) in expectations() {
        let output = Command::new(env!("CARGO_BIN_EXE_vpf"))
            .current_dir(corpus_dir())
            .args(["sim", "--scenario", &file, "--out"])
            .arg(&out_dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        let lines: Vec<&str> = stderr.lines().collect();
        let good = output.status.code() == Some(2)
            && lines.len() == 1
            && lines[0].starts_with(&format!("vpf: error: {file}: "))
            && lines[0].contains(&field)
            && !stderr.contains("panicked");
        if !good {
            failures.push(format!(
                "{file} (status {:?}, expected to name {field:?}): {stderr}",
                output.status.code()
            ));
        }
    }
    assert!(!out_dir.exists(), "a refused scenario wrote outputs");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn bad_arguments_exit_with_status_2_and_one_line() {
    let run = |args: &[&str]| {
        let output = Command::new(env!("CARGO_BIN_EXE_vpf"))
            .args(args)
            .output()
            .unwrap();
        (
            output.status.code(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let out = std::env::temp_dir().join(format!("vpf-bad-args-{}", std::process::id()));
    let out = out.to_string_lossy();
    for (args, names) in [
        (
            vec!["sim", "--scenario", "no-such-scenario", "--out", &out],
            "no-such-scenario",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "paper-6.2-rt",
                "--keys",
                "1",
                "--out",
                &out,
            ],
            "--keys",
        ),
        (
            vec![
                "sim",
                "--scenario",
                "paper-6.2-rt",
                "--runs",
                "0",
                "--out",
                &out,
            ],
            "--runs",
        ),
    ] {
        let (code, stderr) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(names), "{args:?}: {stderr}");
    }
    // clap's own usage errors: status 2 as well.
    let (code, stderr) = run(&["sim", "--seed", "-1"]);
    assert_eq!(code, Some(2), "{stderr}");
}
