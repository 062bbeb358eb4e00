//! The C and C++ examples, compiled against the checked-in header and the library cargo built
//! for this test (the static library for C, the shared one for C++), run, and checked: the loop
//! settles where the target impedance says, and every command they printed equals the Rust
//! controller's for the same inputs.

#![allow(unsafe_code)] // the shared module calls the C ABI

mod common;

use impadm::control::{AnyController, Controller, Hybrid};
use impadm::mass::{MassKinematics, MassSetup};
use impadm::plant::{Command, Input};
use impadm::policy::FixedDuty;
use impadm::profile::CommandProfile;
use std::path::PathBuf;
use std::process::Command as Process;

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(cmd: &mut Process) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

fn have(compiler: &str) -> bool {
    Process::new(compiler)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// One printed sample: the inputs the program gave `impadm_mass_update` and what it returned.
struct Sample {
    t: f64,
    x: f64,
    v: f64,
    force: f64,
    command: Command<f64, (f64, f64)>,
}

fn samples(out: &str) -> Vec<Sample> {
    out.lines()
        .filter_map(|l| l.strip_prefix("sample "))
        .map(|l| {
            let f: Vec<f64> = l
                .split_whitespace()
                .map(|w| w.parse().expect("a number"))
                .collect();
            assert_eq!(f.len(), 9, "{l}");
            let command = if f[5] == 0.0 {
                Command::Effort(f[6])
            } else {
                Command::Setpoint((f[7], f[8]))
            };
            Sample {
                t: f[1],
                x: f[2],
                v: f[3],
                force: f[4],
                command,
            }
        })
        .collect()
}

fn final_x(out: &str) -> f64 {
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("final x = "))
        .expect("a final line");
    line.split_whitespace().next().unwrap().parse().unwrap()
}

/// Feeds the printed inputs to `controller` and checks every command against the printed one
/// (to 1e-12, relative to the value's size); returns the number of set-point samples.
fn replay<C: Controller<impadm::mass::MassIo>>(
    controller: &mut C,
    command: &CommandProfile,
    samples: &[Sample],
) -> usize {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    let mut setpoints = 0;
    for (k, s) in samples.iter().enumerate() {
        let input = Input {
            t: s.t,
            kin: MassKinematics { x: s.x, v: s.v },
            force: s.force,
            reference: command.eval(s.t),
        };
        let rust = controller
            .update(&input)
            .expect("the 1-DOF laws do not fail");
        match (rust, s.command) {
            (Command::Effort(a), Command::Effort(b)) => {
                assert!(close(a, b), "sample {k}: {a} vs {b}")
            }
            (Command::Setpoint(a), Command::Setpoint((x, v))) => {
                setpoints += 1;
                assert!(
                    close(a.x, x) && close(a.v, v),
                    "sample {k}: {a:?} vs ({x}, {v})"
                );
            }
            (a, b) => panic!("sample {k}: Rust {a:?}, C {b:?}"),
        }
    }
    setpoints
}

/// `K_d x_0 / (K_d + k_e)`: where the target impedance settles against the examples' spring
/// (1300 N/m), within the Coulomb friction's band (3 N over K_d + k_e ≈ 2 mm).
const SETTLED: f64 = 100.0 * 0.5 / (100.0 + 1300.0);

#[test]
fn the_c_loop_settles_and_matches_the_rust_controller() {
    let dir = crate_dir();
    let lib = common::library_dir();
    let exe = tempfile::tempdir().unwrap();
    let bin = exe.path().join("mass_loop");
    run(Process::new("cc")
        .args([
            "-std=c11",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
        ])
        .arg(format!("-I{}", dir.join("include").display()))
        .arg(dir.join("examples/c/mass_loop.c"))
        .arg(lib.join("libimpadm_ffi.a"))
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&bin));
    let out = run(Process::new(&bin).args(["--trace", "2000"]));
    let printed = samples(&out);
    assert_eq!(printed.len(), 2000);
    let x = final_x(&out);
    assert!(
        (x - SETTLED).abs() < 2.5e-3,
        "final x = {x}, expected {SETTLED} ± 2.5 mm:\n{out}"
    );

    // The same controller in Rust, built from the core directly: nominal laws, n = 0.6.
    let setup = MassSetup::nominal(1300.0);
    let mut rust = Hybrid::for_timing(setup.laws(), FixedDuty(0.6), &setup.sim.timing);
    let setpoints = replay(&mut rust, &CommandProfile::step(0.5), &printed);
    // n = 0.6 of every 20-sample period is admittance: 12 of 20.
    assert_eq!(setpoints, 2000 * 12 / 20);
    assert!(
        out.contains("a NaN position: IMPADM_ERROR_NON_FINITE_INPUT (x = NaN"),
        "{out}"
    );
}

#[test]
fn the_cpp_hardware_interface_settles_and_matches_the_rust_controller() {
    if !have("c++") {
        // CI installs one and sets IMPADM_REQUIRE_CXX=1 (.ci/run): there a skip is a failure.
        assert!(
            std::env::var_os("IMPADM_REQUIRE_CXX").is_none(),
            "no C++ compiler (c++) on this machine, and IMPADM_REQUIRE_CXX is set"
        );
        eprintln!("skipped: no C++ compiler (c++) on this machine");
        return;
    }
    let dir = crate_dir();
    let lib = common::library_dir();
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("hardware_interface");
    run(Process::new("c++")
        .args(["-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror"])
        .arg(format!("-I{}", dir.join("include").display()))
        .arg(dir.join("examples/cpp/hardware_interface.cpp"))
        .arg(format!("-L{}", lib.display()))
        .arg("-limpadm_ffi")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-o")
        .arg(&bin));
    // The estimated map under the supervisor: the policy that observes every sample.
    let map = dir.join("../../maps/mass_optimal_wide.csv");
    let scenario = format!(
        "plant = \"mass\"\nseed = 1001\n[environment]\nstiffness = 1300\n[controller]\n\
         kind = \"impedance\"\n[[runs]]\nname = \"estimated\"\ncontroller = {{ kind = \"hybrid\", \
         policy = \"estimated\", map = {:?}, estimator = {{}}, supervisor = {{}} }}\n",
        map.display().to_string()
    );
    let file = tmp.path().join("scenario.toml");
    std::fs::write(&file, &scenario).unwrap();
    // Cargo's LD_LIBRARY_PATH for tests lists `<target>/debug` (where `cargo build` leaves a
    // possibly older library) before the rpath: run with the rpath alone.
    let out = run(Process::new(&bin)
        .env_remove("LD_LIBRARY_PATH")
        .arg(&file)
        .arg("2000")
        .arg("estimated"));
    let printed = samples(&out);
    assert_eq!(printed.len(), 2000);
    let x = final_x(&out);
    assert!(
        (x - SETTLED).abs() < 2.5e-3,
        "final x = {x}, expected {SETTLED} ± 2.5 mm"
    );
    assert!(
        out.contains("a bad scenario: impadm_controller_new_from_scenario: IMPADM_ERROR_SCENARIO"),
        "{out}"
    );

    let loaded = impadm_scenario::load_str(&scenario, &[]).unwrap();
    let run0 = &loaded.runs[0];
    assert_eq!(run0.name, "estimated");
    let impadm_scenario::Setup::Mass(setup) = &run0.setup else {
        panic!("a mass scenario")
    };
    let mut rust =
        AnyController::new(setup.laws(), &run0.controller, &setup.sim.timing, "x, ẋ, F̃").unwrap();
    let setpoints = replay(&mut rust, &setup.command, &printed);
    // The policy changed the duty along the run (it is not a fixed n).
    assert!(setpoints > 0 && setpoints < 2000, "{setpoints}");
}

/// The number after `key` in `line` (`key` ends before the number).
fn number_after(line: &str, key: &str) -> f64 {
    let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
    rest.split(|c: char| c.is_whitespace() || c == ',' || c == ')')
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|e| panic!("{key} in {line}: {e}"))
}

#[test]
fn the_c_safety_example_reports_its_faults_and_recoveries_and_settles_retargeted() {
    let dir = crate_dir();
    let lib = common::library_dir();
    let exe = tempfile::tempdir().unwrap();
    let bin = exe.path().join("safety");
    run(Process::new("cc")
        .args([
            "-std=c11",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
        ])
        .arg(format!("-I{}", dir.join("include").display()))
        .arg(dir.join("examples/c/safety.c"))
        .arg(lib.join("libimpadm_ffi.a"))
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&bin));
    let out = run(&mut Process::new(&bin));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 7, "{out}");
    assert_eq!(
        lines[0],
        "effort_limit -1: IMPADM_ERROR_INVALID_PARAMETER (safety.effort_limit = -1: must be a \
         finite number > 0)"
    );
    // The NaN force at sample 500: a force fault at its time, a finite fallback.
    assert!(
        lines[1].starts_with("sample 500: fault force at t = 0.500 s (age 0.0000 s)"),
        "{out}"
    );
    assert!(lines[1].ends_with("(finite 1)"), "{out}");
    let effort = number_after(lines[1], "fallback effort ");
    assert!(effort.abs() < 45.0, "{out}");
    // Cleared by recover_after: 50 ms of good samples after the glitch (51 or 52, rounding).
    let rec = |l: &str| -> i64 {
        let k = l
            .strip_prefix("sample ")
            .unwrap()
            .strip_suffix(": recovered")
            .unwrap();
        k.parse().unwrap()
    };
    assert!((551..=552).contains(&rec(lines[2])), "{out}");
    // The stale sample at 700: 20 ms old.
    assert!(lines[3].starts_with("sample 700: fault stale at t = 0.700 s (age 0.0200 s)"));
    assert!(lines[3].ends_with("(finite 1)"), "{out}");
    assert!((751..=752).contains(&rec(lines[4])), "{out}");
    // The counters: two faults, two recoveries, one fallback sample per latched sample, and the
    // 45 N limit acting at the step (the law asks ~50 N at the start).
    let act = lines[5];
    assert!(act.starts_with("activity: "), "{out}");
    assert_eq!(number_after(act, "faults ") as i64, 2, "{out}");
    assert_eq!(number_after(act, "recoveries ") as i64, 2, "{out}");
    let latched = (rec(lines[2]) - 500) + (rec(lines[4]) - 700);
    assert_eq!(number_after(act, "fallback ") as i64, latched, "{out}");
    assert!(number_after(act, "saturated ") > 0.0, "{out}");
    // The retarget to K_d = 60 N/m took: the robot settles where 60 N/m says, not 100.
    let x = number_after(lines[6], "final x = ");
    let settled = 60.0 * 0.5 / (60.0 + 1300.0);
    assert!((x - settled).abs() < 2.5e-3, "{out}");
    assert!((x - SETTLED).abs() > 10e-3, "{out}");
}

/// The scenario text of `examples/c/task.c`.
const TASK_SCENARIO: &str = "plant = \"arm\"\n[environment]\nstiffness = 1300\n[controller]\nkind = \"hybrid\"\nduty = 0.6\n\
    [command]\nkind = \"step\"\namplitude = 0.002\n";

#[test]
fn the_c_task_example_prints_the_rust_controllers_torques() {
    use impadm::ndof::{NdofIo, NdofLaws, TaskReference};
    let dir = crate_dir();
    let lib = common::library_dir();
    let exe = tempfile::tempdir().unwrap();
    let bin = exe.path().join("task");
    run(Process::new("cc")
        .args([
            "-std=c11",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
        ])
        .arg(format!("-I{}", dir.join("include").display()))
        .arg(dir.join("examples/c/task.c"))
        .arg(lib.join("libimpadm_ffi.a"))
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&bin));
    let out = run(&mut Process::new(&bin));
    let source = std::fs::read_to_string(dir.join("examples/c/task.c")).unwrap();
    assert!(
        source.contains("kind = \\\"hybrid\\\"\\n\"\n    \"duty = 0.6\\n\"")
            && source.contains("\"amplitude = 0.002\\n\""),
        "TASK_SCENARIO is task.c's scenario"
    );
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "joints = 9: IMPADM_ERROR_INVALID_PARAMETER (impadm_task_params.joints = 9: must be 1 to \
         7 (IMPADM_MAX_JOINTS))",
        "{out}"
    );
    let printed: Vec<Vec<f64>> = lines[1..]
        .iter()
        .map(|l| {
            let f: Vec<f64> = l
                .strip_prefix("sample ")
                .unwrap_or_else(|| panic!("{l}"))
                .split_whitespace()
                .map(|w| w.parse().unwrap())
                .collect();
            assert_eq!(f.len(), 11, "{l}");
            f
        })
        .collect();
    assert_eq!(printed.len(), 10, "{out}");

    // The same controller in Rust: the core's AnyController over NdofLaws<7>, the same state.
    let params = common::task::example_params();
    let loaded = impadm_scenario::load_str(TASK_SCENARIO, &[]).unwrap();
    let run0 = &loaded.runs[0];
    let impadm_scenario::Setup::Arm(s) = &run0.setup else {
        panic!("an arm scenario")
    };
    let cfg = common::task::config_of::<7>(&params, s.sim.timing.sample_period);
    let laws = NdofLaws::new(cfg).unwrap();
    let mut rust: AnyController<NdofLaws<7>, NdofIo<7>> = AnyController::new(
        laws,
        &run0.controller,
        &s.sim.timing,
        impadm::arm::POLICY_INPUTS,
    )
    .unwrap();
    let mut kinds = [0; 3];
    for k in 0..100 {
        let (state, wrench) = common::task::synthetic_state(k);
        let t = k as f64 * 1e-3;
        let c = s.command.eval(t);
        let input = Input {
            t,
            kin: state,
            force: wrench,
            reference: TaskReference::along_normal(&cfg.frame, c.pos, c.vel, c.acc),
        };
        let bias = state.coriolis + state.gravity;
        let (kind, tau) = match rust.update(&input).unwrap() {
            Command::Effort(e) => (0, e),
            Command::Setpoint(sp) => (1, cfg.servo.torque(&sp, &state.q, &state.q_dot, &bias, 0.0)),
            Command::Blend { .. } => panic!("the hybrid does not blend"),
        };
        if k % 10 == 0 {
            let p = &printed[k / 10];
            assert_eq!(p[0] as usize, k);
            assert_eq!(p[2] as i32, kind, "sample {k}");
            kinds[kind as usize] += 1;
            for j in 0..7 {
                let (a, b) = (p[4 + j], tau[j]);
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    "sample {k} joint {j}: C {a} vs Rust {b}"
                );
            }
        }
    }
    // Both laws were printed (n = 0.6: samples 0..7 of 20 impedance, 8..19 admittance).
    assert!(kinds[0] > 0 && kinds[1] > 0, "{kinds:?}");
}
