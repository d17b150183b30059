//! The command line's outputs under pressure: a reader that closes the pipe early, a full disk,
//! and a second process on the same output directory.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn quadform() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quadform"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadform-cli-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `args` with a standard output whose reader goes away: after one line when `read_first`,
/// else before anything is written (so even a short output meets the closed pipe). The process
/// must end quietly (exit 0, no panic), as `ls | head -n 1` does.
fn closed_pipe(args: &[&str], read_first: bool) {
    let mut child = quadform()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    if read_first {
        let mut first = String::new();
        BufReader::new(stdout).read_line(&mut first).unwrap();
        assert!(!first.is_empty(), "{args:?} printed nothing");
    } else {
        drop(stdout);
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
}

#[test]
fn a_closed_pipe_is_a_quiet_exit() {
    closed_pipe(&["config", "show"], false);
    closed_pipe(&["tune", "--print-job"], false);
    closed_pipe(&["simulate", "--duration", "2", "--json"], false);
    closed_pipe(&["simulate", "--duration", "1"], false);
    // A trace larger than the pipe's buffer, cut after its header.
    closed_pipe(&["simulate", "--duration", "3", "--out", "-"], true);
    let dir = tmp("pipe-check");
    let file = dir.join("s.toml");
    std::fs::write(&file, "controller = \"pid\"\n").unwrap();
    closed_pipe(&["config", "check", file.to_str().unwrap()], false);
    let sens = tmp("pipe-sens");
    closed_pipe(
        &[
            "sensitivity",
            "--function",
            "ishigami",
            "--samples",
            "64",
            "--json",
            "--out",
            sens.to_str().unwrap(),
        ],
        false,
    );
    let study = tmp("pipe-paper");
    closed_pipe(
        &[
            "paper",
            "--duration",
            "1",
            "--json",
            "--out",
            study.to_str().unwrap(),
        ],
        false,
    );
}

#[test]
fn a_full_disk_is_exit_1_with_a_message() {
    if !std::path::Path::new("/dev/full").exists() {
        panic!("this test needs /dev/full (Linux)");
    }
    for args in [
        &["simulate", "--duration", "1", "--json"][..],
        &["config", "show"][..],
        &["simulate", "--duration", "1", "--out", "-"][..],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = quadform().args(args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.contains("No space left"), "{args:?}: {err}");
    }
}
