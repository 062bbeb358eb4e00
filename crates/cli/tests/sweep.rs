//! `impadm sweep` end to end: its outputs, independence of the thread count, the optimal map as
//! a policy, the shipped maps, and bad grids that fail before anything runs or is written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn impadm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_impadm"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario(name: &str) -> PathBuf {
    repo().join("scenarios").join(name)
}

/// A coarse stiffness × duty grid: 6 stiffnesses × 21 duties.
const COARSE: [&str; 4] = [
    "--grid",
    "environment.stiffness=10:3210:640",
    "--grid",
    "controller.duty=0:1:0.05",
];

fn sweep(scenario: &Path, out: &Path, args: &[&str]) -> Output {
    impadm()
        .arg("sweep")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("-q")
        .args(args)
        .output()
        .unwrap()
}

fn sweep_ok(scenario: &Path, out: &Path, args: &[&str]) {
    let o = sweep(scenario, out, args);
    assert!(
        o.status.success(),
        "sweep {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `(stiffness, duty, cost)` rows of an `optimal.csv`.
fn optimal_rows(dir: &Path) -> Vec<(f64, f64, f64)> {
    let mut r = csv::Reader::from_path(dir.join("optimal.csv")).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| rec[i].parse::<f64>().unwrap();
            (f(0), f(1), f(2))
        })
        .collect()
}

#[test]
fn writes_points_summary_optimal_map_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    sweep_ok(&scenario("sweep_mass_steps.toml"), &out, &COARSE);
    let points = read(&out.join("points.csv"));
    let lines: Vec<&str> = points.lines().collect();
    assert_eq!(
        lines[0],
        "environment.stiffness,controller.duty,cost,stable,label,cost_up,cost_down,label_up,label_down"
    );
    assert_eq!(lines.len(), 1 + 6 * 21, "rows of points.csv");
    assert!(lines[1].starts_with("10,0,"), "{}", lines[1]);
    assert!(lines[126].starts_with("3210,1,"), "{}", lines[126]);
    // Every point is stable here, and its cost is the sum of its runs' costs.
    let mut r = csv::Reader::from_reader(points.as_bytes());
    for rec in r.records() {
        let rec = rec.unwrap();
        assert_eq!(&rec[3], "true", "{rec:?}");
        let f = |i: usize| rec[i].parse::<f64>().unwrap();
        assert!((f(2) - (f(5) + f(6))).abs() <= 1e-15 * f(2), "{rec:?}");
        // The point's label is the worse of its runs' labels.
        let rank = |l: &str| {
            [
                "converged",
                "oscillating",
                "diverging",
                "diverged",
                "failed",
            ]
            .iter()
            .position(|x| *x == l)
            .unwrap_or_else(|| panic!("unknown label {l:?}: {rec:?}"))
        };
        assert_eq!(rank(&rec[4]), rank(&rec[7]).max(rank(&rec[8])), "{rec:?}");
    }
    // The labels are not all one value: admittance at 3210 N/m keeps oscillating.
    assert!(
        points
            .lines()
            .any(|l| l.starts_with("3210,1,") && l.contains(",oscillating,")),
        "{points}"
    );
    let optimal = read(&out.join("optimal.csv"));
    assert_eq!(optimal.lines().next(), Some("stiffness,duty,cost"));
    let rows = optimal_rows(&out);
    assert_eq!(
        rows.iter().map(|r| r.0).collect::<Vec<_>>(),
        vec![10.0, 650.0, 1290.0, 1930.0, 2570.0, 3210.0]
    );
    let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["points"], 126, "{s}");
    assert_eq!(s["runs_simulated"], 252, "{s}");
    assert_eq!(s["stable_points"], 126, "{s}");
    let by_label: u64 = s["labels"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(by_label, 126, "{s}");
    assert_eq!(s["plant"], "mass", "{s}");
    assert_eq!(s["grid"][0]["count"], 6, "{s}");
    assert_eq!(s["grid"][1]["count"], 21, "{s}");
    assert_eq!(s["optimal"]["file"], "optimal.csv", "{s}");
    assert!(s["wall_time_s"].as_f64().unwrap() > 0.0, "{s}");
    assert!(s["impadm_version"].is_string(), "{s}");
    for name in ["cost_map", "optimal_duty"] {
        let png = std::fs::read(out.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
        assert!(read(&out.join(format!("{name}.svg"))).starts_with("<svg"));
    }
    // Nothing hidden but impadm's marker inside, nothing at all beside.
    let hidden = |dir: &Path| -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect()
    };
    assert_eq!(hidden(&out), vec![".impadm-output"], "staging left behind");
    assert!(hidden(tmp.path()).is_empty(), "{:?}", hidden(tmp.path()));
}

/// Issue 11 item 4a: a sweep without a duty axis left the earlier sweep's optimal.csv (which a
/// map policy would then read) and its plots beside its own points.csv.
#[test]
fn a_sweep_replaces_the_earlier_sweeps_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let s = scenario("sweep_mass_steps.toml");
    sweep_ok(
        &s,
        &out,
        &[
            "--grid",
            "environment.stiffness=10,1500",
            "--grid",
            "controller.duty=0,1",
        ],
    );
    assert!(out.join("optimal.csv").is_file());
    let o = impadm()
        .arg("sweep")
        .arg(&s)
        .arg("--out")
        .arg(&out)
        .args(["--grid", "runs.up.seed=1,2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "optimal.csv",
        "cost_map.png",
        "cost_map.svg",
        "optimal_duty.png",
    ] {
        assert!(!out.join(f).exists(), "the earlier sweep's {f} survived");
    }
    assert!(read(&out.join("points.csv")).starts_with("runs.up.seed,"));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!(
            "replaced the earlier output in {} (impadm sweep,",
            out.display()
        )),
        "{stdout}"
    );
}

/// MODEL §3: "the same seed gives the same run bit for bit, on any thread count".
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    let s = scenario("sweep_mass_steps.toml");
    let mut args = COARSE.to_vec();
    sweep_ok(&s, &one, &[&args[..], &["--threads", "1"]].concat());
    args.extend(["--threads", "2"]);
    sweep_ok(&s, &two, &args);
    for f in ["points.csv", "optimal.csv"] {
        let (a, b) = (read(&one.join(f)), read(&two.join(f)));
        let first_diff = a.lines().zip(b.lines()).find(|(x, y)| x != y);
        assert!(a == b, "{f} differs on 1 and 2 threads: {first_diff:?}");
    }
    let threads = |d: &Path| {
        let s: serde_json::Value = serde_json::from_str(&read(&d.join("summary.json"))).unwrap();
        s["threads"].as_u64().unwrap()
    };
    assert_eq!((threads(&one), threads(&two)), (1, 2));
}

/// The `optimal.csv` a sweep writes is a map policy: at a grid stiffness it reproduces the
/// optimum's cost exactly.
#[test]
fn the_optimal_map_loads_as_a_map_policy() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    sweep_ok(&scenario("sweep_mass_steps.toml"), &out, &COARSE);
    let (k, n, j) = optimal_rows(&out)[2];
    let text = read(&scenario("sweep_mass_steps.toml"))
        .replace("stiffness = 1500", &format!("stiffness = {k}"))
        .replace("duty = 0.5", "map = \"optimal.csv\"");
    assert!(text.contains("map = \"optimal.csv\""), "{text}");
    let file = out.join("map_policy.toml");
    std::fs::write(&file, text).unwrap();
    let sim = tmp.path().join("sim");
    let o = impadm()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&sim)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_str(&read(&sim.join("summary.json"))).unwrap();
    let runs = s["runs"].as_array().unwrap();
    assert!(runs.iter().all(|r| r["policy"] == "map"), "{s}");
    let total: f64 = runs.iter().map(|r| r["cost"].as_f64().unwrap()).sum();
    assert!(
        ((total - j) / j).abs() < 1e-12,
        "map policy at k_e = {k}: J = {total:e}; the sweep's optimum n = {n}: J = {j:e}"
    );
}

/// A stiffness × duty sweep of the arm, and of a per-run key.
#[test]
fn the_arm_sweeps_too() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("arm");
    sweep_ok(
        &scenario("sweep_arm_steps.toml"),
        &out,
        &[
            "--grid",
            "controller.duty=0:1:0.25",
            "--grid",
            "environment.stiffness=10,1500,3200",
        ],
    );
    let rows = optimal_rows(&out);
    assert_eq!(rows.len(), 3, "{rows:?}");
    assert!(rows.iter().all(|r| r.2 > 0.0 && r.2 < 1e-4), "{rows:?}");
    let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["plant"], "arm", "{s}");
    // The duty axis came first: points.csv keeps the grid's order.
    let points = read(&out.join("points.csv"));
    assert!(points.starts_with("controller.duty,environment.stiffness,cost,"));
    assert!(points.lines().nth(2).unwrap().starts_with("0,1500,"));

    // Any key: one run's seed; no optimal map for such a grid.
    let seeds = tmp.path().join("seeds");
    sweep_ok(
        &scenario("sweep_mass_steps.toml"),
        &seeds,
        &["--grid", "runs.up.seed=1,2,3"],
    );
    assert!(!seeds.join("optimal.csv").exists());
    let p = read(&seeds.join("points.csv"));
    let costs: Vec<&str> = p
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    let downs: Vec<&str> = p
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(5).unwrap())
        .collect();
    assert!(costs[0] != costs[1] && costs[1] != costs[2], "{p}");
    assert!(downs[0] == downs[1] && downs[1] == downs[2], "{p}");
}

/// The shipped maps are what the sweep of docs/SWEEP.md writes (checked at three stiffnesses):
/// byte for byte on the scalar path that wrote them; on the lane kernels (the default) the same
/// stiffnesses and duties, the costs to 1e-9 relative.
#[test]
fn the_shipped_maps_are_the_sweeps_optimum() {
    for (plant, file) in [("mass", "mass_optimal.csv"), ("arm", "arm_optimal.csv")] {
        let shipped = read(&repo().join("maps").join(file));
        let map = impadm_scenario::weights::parse_map_csv(&shipped)
            .unwrap_or_else(|e| panic!("maps/{file}: {e}"));
        let ks: Vec<f64> = map.points().map(|p| p.0).collect();
        assert_eq!(ks.len(), 321, "maps/{file}");
        assert_eq!((ks[0], ks[320]), (10.0, 3210.0), "maps/{file}");
        let grid = [
            "--grid",
            "environment.stiffness=10,1500,3200",
            "--grid",
            "controller.duty=0:1:0.05",
        ];
        let tmp = tempfile::tempdir().unwrap();
        let scalar = tmp.path().join("scalar");
        let mut args = grid.to_vec();
        args.push("--scalar");
        sweep_ok(
            &scenario(&format!("sweep_{plant}_steps.toml")),
            &scalar,
            &args,
        );
        for line in read(&scalar.join("optimal.csv")).lines().skip(1) {
            assert!(
                shipped.lines().any(|l| l == line),
                "maps/{file} lacks the scalar sweep's row {line}"
            );
        }
        let lanes = tmp.path().join("lanes");
        sweep_ok(
            &scenario(&format!("sweep_{plant}_steps.toml")),
            &lanes,
            &grid,
        );
        let fields = |l: &str| -> (String, String, f64) {
            let v: Vec<&str> = l.split(',').collect();
            (v[0].into(), v[1].into(), v[2].parse().unwrap())
        };
        for line in read(&lanes.join("optimal.csv")).lines().skip(1) {
            let (k, n, c) = fields(line);
            let row = shipped
                .lines()
                .skip(1)
                .map(fields)
                .find(|r| r.0 == k)
                .unwrap_or_else(|| panic!("maps/{file} lacks k_e = {k}"));
            assert_eq!(row.1, n, "maps/{file} at k_e = {k}: the duty");
            assert!(
                (row.2 - c).abs() <= 1e-9 * c.abs(),
                "maps/{file} at k_e = {k}: cost {} vs the lanes' {c}",
                row.2
            );
        }
    }
}

/// An unstable point costs `inf`; a stiffness without a stable duty is left out of the map.
#[test]
fn unstable_points_cost_inf_and_stay_out_of_the_map() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("sweep_mass_steps.toml");
    // Against a 1e5 N/m wall admittance diverges and impedance converges. (A divergence bound
    // below the step no longer singles out admittance: the reference itself crosses it.)
    let out = tmp.path().join("a");
    let grid = [
        "--grid",
        "environment.stiffness=100000,3200",
        "--grid",
        "controller.duty=0,1",
    ];
    sweep_ok(&s, &out, &grid);
    let points = read(&out.join("points.csv"));
    let row = points.lines().find(|l| l.starts_with("100000,1,")).unwrap();
    assert_eq!(
        row, "100000,1,inf,false,diverged,inf,inf,diverged,diverged",
        "{points}"
    );
    assert_eq!(
        optimal_rows(&out)
            .iter()
            .map(|r| (r.0, r.1))
            .collect::<Vec<_>>(),
        vec![(3200.0, 0.0), (100000.0, 0.0)]
    );
    let out = tmp.path().join("b");
    let grid = [
        "--grid",
        "environment.stiffness=100000,3200",
        "--grid",
        "controller.duty=1",
    ];
    sweep_ok(&s, &out, &grid);
    assert_eq!(
        optimal_rows(&out).iter().map(|r| r.0).collect::<Vec<_>>(),
        vec![3200.0]
    );
    let s: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["unstable_points"], 1, "{s}");
    assert_eq!(
        s["optimal"]["stiffnesses_without_a_stable_duty"],
        serde_json::json!([100000.0]),
        "{s}"
    );
    assert!(out.join("cost_map.png").exists());
}

/// Runs a failing sweep; checks the exit, the message and that nothing was written.
fn fails(scenario: &Path, args: &[&str], needles: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = sweep(scenario, &out, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr {err:?} lacks {n:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "{args:?} created {}", out.display());
}

#[test]
fn bad_grids_fail_cleanly_without_output() {
    let s = scenario("sweep_mass_steps.toml");
    for (args, needles) in [
        (
            vec!["--grid", "controller.duty=0:1"],
            vec!["--grid controller.duty=0:1", "expected KEY=START:STOP:STEP"],
        ),
        (
            vec!["--grid", "controller.duty=0:1:zero"],
            vec!["STEP `zero` is not a finite number"],
        ),
        (
            vec!["--grid", "environment.stiffness=3210:10:20"],
            vec!["STOP (10) is below START (3210)"],
        ),
        (
            vec!["--grid", "controller.duty"],
            vec!["--grid controller.duty", "expected KEY=START:STOP:STEP"],
        ),
        (
            vec![
                "--grid",
                "controller.duty=0:1:0.5",
                "--grid",
                "controller.duty=0,1",
            ],
            vec!["already swept"],
        ),
        (
            vec![
                "--grid",
                "controller.duty=0:1:0.5",
                "--set",
                "controller.duty=0.3",
            ],
            vec!["--set controller.duty=0.3", "swept by --grid"],
        ),
        (
            vec!["--grid", "controller.duty=0:1:0.5", "--threads", "0"],
            vec!["--threads must be at least 1"],
        ),
        (
            vec!["--grid", "controller.dutty=0:1:0.5"],
            vec!["grid point 1 of 3", "controller.dutty=0", "dutty"],
        ),
        (
            vec![
                "--grid",
                "controller.duty=0:1:0.5",
                "--set",
                "controller.kind=impedance",
            ],
            vec!["run \"up\" is impedance", "no effect"],
        ),
    ] {
        fails(&s, &args, &needles);
    }
    fails(
        &repo().join("scenarios/no_such_file.toml"),
        &["--grid", "controller.duty=0:1:0.5"],
        &["no such file"],
    );
    // No --grid at all: clap's usage error.
    fails(&s, &[], &["--grid"]);
}

/// Issue 11 item 3: grid values equal as numbers but written differently ran every point and
/// then failed in the plot, losing every result. They are refused before anything runs, naming
/// the axis and the repeated value as written.
#[test]
fn grid_values_equal_as_numbers_are_refused_before_anything_runs() {
    let s = scenario("sweep_mass_steps.toml");
    fails(
        &s,
        &[
            "--grid",
            "environment.stiffness=10,1500",
            "--grid",
            "controller.duty=0,0.5,0.50,1",
        ],
        &[
            "--grid controller.duty=0,0.5,0.50,1",
            "`0.50` is the same value as `0.5`",
        ],
    );
    fails(
        &s,
        &[
            "--grid",
            "environment.stiffness=10,10.0,1500",
            "--grid",
            "controller.duty=0:1:0.5",
        ],
        &[
            "--grid environment.stiffness=10,10.0,1500",
            "`10.0` is the same value as `10`",
        ],
    );
}

/// "An invalid value at a grid point fails before anything runs, naming the point."
#[test]
fn an_invalid_value_at_a_grid_point_fails_before_anything_runs() {
    let started = std::time::Instant::now();
    fails(
        &scenario("sweep_mass_steps.toml"),
        &[
            "--grid",
            "environment.stiffness=10:3210:10",
            "--grid",
            "controller.duty=0:1.2:0.05",
        ],
        &[
            "grid point 22 of 8025",
            "environment.stiffness=10, controller.duty=1.05",
            "controller.duty",
            "must lie in [0, 1]",
        ],
    );
    // 8025 points × 2 runs would take tens of seconds; resolving them takes well under that.
    let t = started.elapsed().as_secs_f64();
    assert!(t < 10.0, "the failing sweep took {t:.1} s: did it run?");
}
