//! Helpers shared by the CLI suites that run `impadm` under a deadline: the runner, refusal
//! checks, and the repository's scenario and config folders.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long a child may run before it counts as not refused up front.
pub const DEADLINE: Duration = Duration::from_secs(60);

pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

pub fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

pub fn os(s: &str) -> &OsStr {
    OsStr::new(s)
}

/// Runs impadm with `args`, killing it after `limit` (a failure). Returns (success, stdout,
/// stderr).
pub fn impadm(args: &[&OsStr], limit: Duration) -> (bool, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drained while the child runs, so a chatty child never blocks on a full pipe.
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        stdout.read_to_string(&mut s).unwrap();
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        stderr.read_to_string(&mut s).unwrap();
        s
    });
    let started = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if started.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("impadm {args:?} still ran after {limit:?}: not refused up front");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (status.success(), out.join().unwrap(), err.join().unwrap())
}

/// Asserts a refusal: not a success, every needle in the message, and no panic.
pub fn assert_refused(ok: bool, err: &str, needles: &[&str]) {
    assert!(!ok, "accepted; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// Runs impadm with `args` under [`DEADLINE`] and asserts it refuses, naming every needle.
pub fn assert_cli_refuses(args: &[&OsStr], needles: &[&str]) {
    let (ok, _, err) = impadm(args, DEADLINE);
    assert_refused(ok, &err, needles);
}
