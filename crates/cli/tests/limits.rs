//! Bounded resources (issue 11, item 6): inputs whose work or memory passes a documented limit
//! are refused up front, naming the key and value, before anything runs or is written; a huge
//! sensor delay is an error, not an aborted allocation; `--threads` is bounded; `simulate`
//! streams its trace. Every child is killed after a deadline, so a regression (an input that
//! runs for hours) fails instead of hanging.

mod common;

use common::{DEADLINE, assert_cli_refuses, assert_refused, configs, impadm, os, scenarios};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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
    assert_cli_refuses(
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
    let sweep = scenarios().join("sweep_mass_steps.toml");
    let train = configs().join("mass_budget.toml");
    let stability = configs().join("stability_mass.toml");
    for n in ["0", "100000"] {
        // Each command refuses in its own words, naming the flag.
        let needle = if n == "0" {
            "must be at least 1".to_string()
        } else {
            format!("--threads {n}: at most")
        };
        let mut commands = vec![
            vec![
                os("sweep"),
                sweep.as_os_str(),
                os("--grid"),
                os("controller.duty=0,1"),
            ],
            vec![os("train"), train.as_os_str()],
        ];
        if n != "0" {
            commands.push(vec![os("stability"), stability.as_os_str()]);
        }
        for mut args in commands {
            args.extend([
                os("--threads"),
                os(n),
                os("--out"),
                out.as_os_str(),
                os("-q"),
            ]);
            assert_cli_refuses(&args, &[&needle, "--threads"]);
        }
    }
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
    assert_cli_refuses(
        &[
            os("train"),
            file.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("-q"),
        ],
        &[
            "one generation",
            "training_set.duration = 10000",
            "--allow-large",
        ],
    );
    assert!(!out.exists());
    // One evaluation of 34 runs of 1e4 s is 3.4e9 plant steps, inside the limit; of 1e5 s, not.
    std::fs::write(&file, format!("{text}\n[training_set]\nduration = 1e5\n")).unwrap();
    assert_cli_refuses(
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
        &["training_set.duration = 100000", "--allow-large"],
    );
}

/// The recommended 1-DOF config (normalised: its cost scales take a simulation of every fixed n
/// on 47 stiffnesses × 2 steps × 4 draws, about a minute in a debug build) with `extra` added
/// to its `[training_set]`, after `normalise = true`.
fn normalised_config(dir: &Path, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(configs().join("mass.toml")).unwrap();
    assert!(
        text.contains("normalise = true\n"),
        "configs/mass.toml normalises"
    );
    let file = dir.join("normalised.toml");
    std::fs::write(
        &file,
        text.replace("normalise = true\n", &format!("normalise = true\n{extra}")),
    )
    .unwrap();
    file
}

/// A limit, a folder or a key that `train` and `evaluate` refuse is refused at once with a
/// normalised set too: the cost scales (simulations) were computed while loading, before any
/// other check, so a config over the step limit ran for hours before being refused.
#[test]
fn a_normalised_config_is_checked_before_any_simulation() {
    let fast = Duration::from_secs(20);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let long = normalised_config(tmp.path(), "duration = 1e4\n");
    let started = Instant::now();
    let (ok, _, err) = impadm(
        &[
            os("train"),
            long.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("-q"),
        ],
        fast,
    );
    assert_refused(
        ok,
        &err,
        &["training_set.duration = 10000", "--allow-large"],
    );
    let (ok, _, err) = impadm(
        &[
            os("evaluate"),
            os("--duty"),
            os("0.5"),
            os("--config"),
            long.as_os_str(),
            os("--out"),
            tmp.path().join("e.json").as_os_str(),
            os("-q"),
        ],
        fast,
    );
    assert_refused(
        ok,
        &err,
        &["training_set.duration = 10000", "--allow-large"],
    );
    assert!(!out.exists() && !tmp.path().join("e.json").exists());
    // The output folder is checked before the cost scales too.
    let mine = tmp.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    let plain = normalised_config(tmp.path(), "");
    let (ok, _, err) = impadm(
        &[
            os("train"),
            plain.as_os_str(),
            os("--out"),
            mine.as_os_str(),
            os("-q"),
        ],
        fast,
    );
    assert_refused(ok, &err, &["not an impadm output folder", "notes.txt"]);
    assert_eq!(
        std::fs::read_to_string(mine.join("notes.txt")).unwrap(),
        "mine"
    );
    println!("three refusals in {:?}", started.elapsed());
}

/// Runs `impadm args` on a pseudo-terminal (util-linux `script`), returning what it drew there
/// (stdout and stderr together), or `None` where `script` is missing.
fn on_a_terminal(args: &[&str]) -> Option<String> {
    let mut cmd = String::from(env!("CARGO_BIN_EXE_impadm"));
    for a in args {
        cmd.push_str(&format!(" '{a}'"));
    }
    let out = std::process::Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .stdin(std::process::Stdio::null())
        .output()
        .ok()?;
    assert!(
        out.status.success(),
        "{cmd}: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `evaluate` shows a progress bar on a terminal (runs, the sweep's 21 × 34 runs, held-out
/// seeds), none with --quiet, and none off a terminal.
#[test]
fn evaluate_shows_progress_on_a_terminal_only() {
    let tmp = tempfile::tempdir().unwrap();
    let out = |name: &str| tmp.path().join(name).display().to_string();
    let (a, b, c) = (out("a.json"), out("b.json"), out("c.json"));
    let cases: [(&[&str], &str); 3] = [
        (
            &["evaluate", "--duty", "0.5", "--out", a.as_str()],
            "/34 runs",
        ),
        (&["evaluate", "--sweep", "--out", b.as_str()], "/714 runs"),
        (
            &[
                "evaluate",
                "impedance",
                "--seeds",
                "1001..1002",
                "--out",
                c.as_str(),
            ],
            "/2 seeds",
        ),
    ];
    for (args, bar) in cases {
        let Some(drawn) = on_a_terminal(args) else {
            println!("no `script` on this machine: the terminal half is not checked");
            break;
        };
        assert!(drawn.contains(bar), "no {bar:?} bar in: {drawn}");
        let mut quiet = args.to_vec();
        quiet.push("-q");
        let drawn = on_a_terminal(&quiet).unwrap();
        assert!(drawn.trim().is_empty(), "--quiet drew: {drawn}");
    }
    // Off a terminal (stderr a pipe) indicatif draws nothing.
    let (ok, stdout, err) = impadm(
        &[os("evaluate"), os("--duty"), os("0.5"), os("--out"), os(&a)],
        DEADLINE,
    );
    assert!(ok && stdout.contains("F = "), "{err}");
    assert!(err.is_empty(), "{err}");
}

/// A validation set past the limits was accepted: 10 000 stiffnesses × 2 steps × 1000 draws
/// (2·10^7 runs, each finalist on all of them at the end, ~800 GB of precomputed references)
/// trained and then grew past 5 GB. Refused up front, naming the validation's keys.
#[test]
fn a_validation_set_past_the_limits_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("v.toml");
    let out = tmp.path().join("out");
    std::fs::write(
        &file,
        "plant = \"mass\"\n[validation]\ndraws = 1000\nstiffness = { from = 10, to = 100000, step = 10 }\nfinalists = 2\n[optimizer]\nkind = \"ga\"\npopulation = 16\nmax_generations = 1\n",
    )
    .unwrap();
    let train = [
        os("train"),
        file.as_os_str(),
        os("--out"),
        out.as_os_str(),
        os("-q"),
    ];
    assert_cli_refuses(
        &train,
        &[
            "the validation would take",
            "validation.finalists = 2",
            "10000 stiffnesses",
            "1000 draws",
            "--allow-large",
        ],
    );
    assert!(!out.exists());
    // Within the step limit (one finalist on 4·10^5 one-second runs is 4e9 steps), past the
    // memory limit (4·10^8 samples of ~40 bytes).
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("to = 100000", "to = 2000")
        .replace("finalists = 2", "finalists = 1");
    std::fs::write(&file, text).unwrap();
    assert_cli_refuses(
        &train,
        &[
            "the validation set would need about",
            "GiB",
            "--allow-large",
        ],
    );
    // The cost scales of a normalised set are the 21 fixed n on every run: 50 runs of 1000 s
    // are 5e8 plant steps, a generation of 2 is 1e9, the scales 1.05e10, past the limit.
    std::fs::write(
        &file,
        "plant = \"mass\"\n[training_set]\nnormalise = true\nduration = 1e3\nstiffness = { from = 10, to = 250, step = 10 }\n[optimizer]\nkind = \"ga\"\npopulation = 2\n",
    )
    .unwrap();
    assert_cli_refuses(
        &train,
        &[
            "the cost scales of training_set.normalise = true would take 1.05e10 plant steps",
            "25 stiffnesses",
            "--allow-large",
        ],
    );
    assert!(!out.exists());
}
