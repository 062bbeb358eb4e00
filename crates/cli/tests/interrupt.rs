//! Ctrl-C during `impadm train` (issue 14: it printed nothing): the run says that it can be
//! resumed and the exact command, and that command finishes the training.

#![cfg(unix)]

use std::path::Path;
use std::process::{Command, Stdio};

fn impadm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_impadm"))
}

/// A training long enough (hundreds of generations) that the interrupt lands mid-run.
const LONG: &str = r#"
title = "long"
plant = "mass"
seed = 5
[training_set]
stiffness = [10, 610, 1210, 1810]
duration = 0.5
[bounds]
hidden_lower = [-1500, -100, -10]
hidden_upper = [1500, 100, 10]
[optimizer]
kind = "ga"
population = 16
max_generations = 400
function_tolerance = 0
"#;

fn log_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("log.csv"))
        .map(|l| l.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

#[test]
fn ctrl_c_during_train_prints_the_resume_command() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("long.toml");
    std::fs::write(&cfg, LONG).unwrap();
    let out = tmp.path().join("run");
    let mut child = impadm()
        .arg("train")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait (without a time limit on the result) for a few generations' checkpoints.
    while !(log_rows(&out) >= 3 && out.join("checkpoint.json").exists()) {
        if child.try_wait().unwrap().is_some() {
            panic!("the training ended before it could be interrupted");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    let command = format!("impadm train --resume {}", out.display());
    assert!(
        err.contains("interrupted") && err.contains(&command),
        "no resume command in: {err}"
    );
    assert!(!out.join("weights.json").exists(), "it finished instead");
    // The command it printed continues the training to its end.
    let o = impadm()
        .args(["train", "--resume"])
        .arg(&out)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("weights.json").is_file());
}
