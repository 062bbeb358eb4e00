//! Bounded resources (issue 11, item 6): inputs whose work or memory passes a documented limit
//! are refused up front, naming the key and value, before anything runs or is written; a huge
//! sensor delay is an error, not an aborted allocation; `--threads` is bounded; `simulate`
//! streams its trace. Every child is killed after a deadline, so a regression (an input that
//! runs for hours) fails instead of hanging.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// Runs impadm with `args`, killing it after `limit` (a failure). Returns (success, stdout,
/// stderr).
fn impadm(args: &[&std::ffi::OsStr], limit: Duration) -> (bool, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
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
    let (mut out, mut err) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (status.success(), out, err)
}

const DEADLINE: Duration = Duration::from_secs(60);

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

/// `impadm simulate` of the scenario `text` into a fresh folder: (success, stderr, folder).
fn simulate(text: &str, extra: &[&str]) -> (bool, String, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let mut args = vec![
        os("simulate"),
        file.as_os_str(),
        os("--out"),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(|s| os(s)));
    let (ok, _, err) = impadm(&args, DEADLINE);
    (ok, err, tmp)
}

fn assert_refused(ok: bool, err: &str, needles: &[&str]) {
    assert!(!ok, "accepted; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

const MASS: &str = "plant = \"mass\"\n[environment]\nstiffness = 1300\n[controller]\nkind = \"hybrid\"\nduty = 0.6\n";

#[test]
fn a_long_simulation_is_refused_naming_the_duration() {
    let (ok, err, tmp) = simulate(&format!("duration = 1e5\n{MASS}"), &[]);
    assert_refused(
        ok,
        &err,
        &["duration = 100000", "trace.csv would hold", "--allow-large"],
    );
    assert!(!tmp.path().join("out").exists(), "an output was written");
}

#[test]
fn a_huge_sensor_delay_is_an_error_not_an_aborted_allocation() {
    // 1e5 s of delay at h = 0.1 ms is a delay line of 1e9 samples (8 GB): refused before it is
    // allocated, with and without --allow-large.
    let text = format!("duration = 1e5\n{MASS}[sensor]\ndelay = 1e5\n");
    for extra in [&[][..], &["--allow-large"][..]] {
        let (ok, err, _tmp) = simulate(&text, extra);
        assert_refused(ok, &err, &["sensor.delay", "100000"]);
    }
    let (ok, err, _tmp) = simulate(
        &format!("{MASS}[sensor]\ndelay = 1e5\n"),
        &["--allow-large"],
    );
    assert_refused(ok, &err, &["sensor.delay"]);
    // Within the run but past the delay line's limit: named with the limit.
    let (ok, err, _tmp) = simulate(
        &format!("duration = 8000\n{MASS}[sensor]\ndelay = 7000\n"),
        &["--allow-large"],
    );
    assert_refused(ok, &err, &["sensor.delay = 7000", "67108864"]);
}

#[test]
fn too_many_runs_are_refused_naming_the_count() {
    let mut text = format!("duration = 0.002\n{MASS}");
    for i in 0..1001 {
        text.push_str(&format!("[[runs]]\nname = \"r{i}\"\n"));
    }
    let (ok, err, tmp) = simulate(&text, &[]);
    assert_refused(ok, &err, &["1001 runs", "[[runs]]", "at most 1000"]);
    assert!(!tmp.path().join("out").exists());
}

#[test]
fn simulate_streams_every_sample_and_shows_no_bar_off_a_terminal() {
    // 30 001 samples: every one is in trace.csv; the plots use a decimated copy.
    let (ok, err, tmp) = simulate(&format!("duration = 30\n{MASS}"), &[]);
    assert!(ok, "{err}");
    let csv = std::fs::read_to_string(tmp.path().join("out/trace.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 30_001);
    assert!(
        csv.lines().nth(30_001).unwrap().contains(",3e1,"),
        "the last row is t = 30"
    );
    assert!(tmp.path().join("out/error.png").is_file());
    // stderr is a pipe here: indicatif draws nothing.
    assert!(err.is_empty(), "{err}");
}

#[test]
fn a_sweep_past_the_step_limit_is_refused_naming_the_grid_and_duration() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let (ok, _, err) = impadm(
        &[
            os("sweep"),
            scenarios().join("sweep_mass_steps.toml").as_os_str(),
            os("--grid"),
            os("environment.stiffness=10:1010:10"),
            os("--set"),
            os("duration=1e4"),
            os("--out"),
            out.as_os_str(),
            os("-q"),
        ],
        DEADLINE,
    );
    assert_refused(
        ok,
        &err,
        &[
            "plant steps",
            "101 points",
            "duration = 10000",
            "--allow-large",
        ],
    );
    assert!(!out.exists());
}

#[test]
fn thread_counts_are_bounded() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for n in ["0", "100000"] {
        let (ok, _, err) = impadm(
            &[
                os("sweep"),
                scenarios().join("sweep_mass_steps.toml").as_os_str(),
                os("--grid"),
                os("controller.duty=0,1"),
                os("--threads"),
                os(n),
                os("--out"),
                out.as_os_str(),
                os("-q"),
            ],
            DEADLINE,
        );
        let needle = if n == "0" {
            "must be at least 1".to_string()
        } else {
            format!("--threads {n}: at most")
        };
        assert_refused(ok, &err, &[&needle, "--threads"]);
        let (ok, _, err) = impadm(
            &[
                os("train"),
                configs().join("mass_budget.toml").as_os_str(),
                os("--threads"),
                os(n),
                os("--out"),
                out.as_os_str(),
                os("-q"),
            ],
            DEADLINE,
        );
        let needle = if n == "0" {
            "must be at least 1".to_string()
        } else {
            format!("--threads {n}: at most")
        };
        assert_refused(ok, &err, &[&needle, "--threads"]);
    }
    let (ok, _, err) = impadm(
        &[
            os("stability"),
            configs().join("stability_mass.toml").as_os_str(),
            os("--threads"),
            os("100000"),
            os("--out"),
            out.as_os_str(),
            os("-q"),
        ],
        DEADLINE,
    );
    assert_refused(ok, &err, &["--threads 100000", "at most"]);
    assert!(!out.exists());
}

/// `impadm stability` of the config `text`.
fn stability(text: &str) -> (bool, String) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("c.toml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let (ok, _, err) = impadm(
        &[
            os("stability"),
            file.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("-q"),
        ],
        DEADLINE,
    );
    assert!(!out.exists());
    (ok, err)
}

#[test]
fn a_stability_grid_with_a_long_period_or_many_substeps_is_refused() {
    let (ok, err) = stability(
        "[setup]\nplant = \"mass\"\nmass = { viscous = 0.0, coulomb = 0.0 }\n[grid]\nstiffness = [10, 1300]\nduty = \"grid\"\nperiods = [10.0]\ndelays = [0.002]\n",
    );
    assert_refused(ok, &err, &["grid.periods value 10 s", "--allow-large"]);
    let (ok, err) = stability(
        "[setup]\nplant = \"mass\"\nmass = { viscous = 0.0, coulomb = 0.0 }\ntiming = { substeps = 200 }\n[grid]\nstiffness = { from = 250, to = 25000, step = 250 }\nduty = \"grid\"\nperiods = [0.005, 0.01, 0.02, 0.04]\ndelays = [0.0, 0.002, 0.003]\n",
    );
    assert_refused(ok, &err, &["timing.substeps = 200", "--allow-large"]);
}

#[test]
fn a_training_whose_generation_passes_the_limit_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(configs().join("mass_budget.toml")).unwrap();
    assert!(!text.contains("[training_set]"), "the test adds its own");
    let file = tmp.path().join("c.toml");
    std::fs::write(&file, format!("{text}\n[training_set]\nduration = 1e4\n")).unwrap();
    let out = tmp.path().join("out");
    let (ok, _, err) = impadm(
        &[
            os("train"),
            file.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("-q"),
        ],
        DEADLINE,
    );
    assert_refused(
        ok,
        &err,
        &[
            "one generation",
            "training_set.duration = 10000",
            "--allow-large",
        ],
    );
    assert!(!out.exists());
    // One evaluation of 34 runs of 1e4 s is 3.4e9 plant steps, inside the limit; of 1e5 s, not.
    std::fs::write(&file, format!("{text}\n[training_set]\nduration = 1e5\n")).unwrap();
    let (ok, _, err) = impadm(
        &[
            os("evaluate"),
            os("--duty"),
            os("0.5"),
            os("--config"),
            file.as_os_str(),
            os("--out"),
            tmp.path().join("e.json").as_os_str(),
            os("-q"),
        ],
        DEADLINE,
    );
    assert_refused(
        ok,
        &err,
        &["training_set.duration = 100000", "--allow-large"],
    );
}
