//! Thesis claims on the optimal fixed duty cycle (§4.3 figs 4.7–4.10, §5.2.2 fig 5.8, §6.1),
//! measured with `impadm sweep` with nominal parameters: steps of +0.5 m and −0.5 m, friction,
//! delay and noise on, the cost of a point the sum of the two J.
//!
//! 1-DOF: the stiffnesses are the thesis's training set of fig 5.8 (10, 210, …, 3210 N/m) plus
//! 1500 and 3200 N/m of figs 4.9–4.10; 2-DOF (slower per run): 10, 410, 810, 1500, 2010, 2610,
//! 3200 N/m. The duties are n = 0, 0.05, …, 1 (the quantiser's resolution at δ = 20 ms).
//! Together about two seconds on two cores.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Plant {
    Mass,
    Arm,
}

impl Plant {
    fn name(self) -> &'static str {
        match self {
            Plant::Mass => "mass",
            Plant::Arm => "arm",
        }
    }

    fn stiffnesses(self) -> String {
        let mut k: Vec<u32> = match self {
            Plant::Mass => (0..17).map(|i| 10 + 200 * i).chain([1500, 3200]).collect(),
            Plant::Arm => vec![10, 410, 810, 1500, 2010, 2610, 3200],
        };
        k.sort_unstable();
        k.iter().map(u32::to_string).collect::<Vec<_>>().join(",")
    }
}

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// Runs one sweep of `sweep_<plant>_steps.toml` into the test's scratch folder.
fn sweep(plant: Plant, name: &str, grid: &[String]) -> PathBuf {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}_{}", plant.name()));
    let scenario = scenarios().join(format!("sweep_{}_steps.toml", plant.name()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_impadm"));
    cmd.arg("sweep")
        .arg(scenario)
        .arg("--out")
        .arg(&out)
        .arg("-q");
    for g in grid {
        cmd.arg("--grid").arg(g);
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "sweep {grid:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

type Map = BTreeMap<u32, (f64, f64)>;

/// k_e → (n*, J*) from `optimal.csv`, one sweep per plant and test binary.
fn optimal(plant: Plant) -> &'static Map {
    static MASS: OnceLock<Map> = OnceLock::new();
    static ARM: OnceLock<Map> = OnceLock::new();
    let cell = if plant == Plant::Mass { &MASS } else { &ARM };
    cell.get_or_init(|| {
        let dir = sweep(
            plant,
            "sweep_claims_hybrid",
            &[
                format!("environment.stiffness={}", plant.stiffnesses()),
                "controller.duty=0:1:0.05".into(),
            ],
        );
        let mut r = csv::Reader::from_path(dir.join("optimal.csv")).unwrap();
        assert_eq!(
            r.headers().unwrap().iter().collect::<Vec<_>>(),
            ["stiffness", "duty", "cost"]
        );
        r.records()
            .map(|rec| {
                let rec = rec.unwrap();
                (
                    rec[0].parse().unwrap(),
                    (rec[1].parse().unwrap(), rec[2].parse().unwrap()),
                )
            })
            .collect()
    })
}

/// (k_e, controller) → J of the pure controllers, from a sweep over `controller.kind`.
fn pure(plant: Plant) -> BTreeMap<(u32, String), f64> {
    let dir = sweep(
        plant,
        "sweep_claims_pure",
        &[
            format!("environment.stiffness={}", plant.stiffnesses()),
            "controller.kind=impedance,admittance".into(),
        ],
    );
    let mut r = csv::Reader::from_path(dir.join("points.csv")).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            assert_eq!(&rec[3], "true", "{rec:?}");
            (
                (rec[0].parse().unwrap(), rec[1].to_string()),
                rec[2].parse().unwrap(),
            )
        })
        .collect()
}

fn table(m: &Map) -> String {
    m.iter()
        .map(|(k, (n, j))| format!("{k}: n* = {n:.2}, J* = {j:.3e}"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Thesis §5.2.2 / §6.1, MODEL §15: "the best fixed n falls as k_e rises (about 1 at 10 N/m,
/// about 0.4 at 3200 N/m)". Non-increasing is checked up to one quantisation step (0.05): the
/// cost is flat near its minimum, so neighbouring duties trade places with the noise.
fn optimal_duty_falls_as_stiffness_rises(plant: Plant) {
    let m = optimal(plant);
    let count = plant.stiffnesses().split(',').count();
    assert_eq!(m.len(), count, "{}", table(m));
    let n = |k: u32| m[&k].0;
    assert!(n(10) >= 0.9, "n* at 10 N/m = {:.2}: {}", n(10), table(m));
    assert!(
        n(3200) < 0.6,
        "n* at 3200 N/m = {:.2}: {}",
        n(3200),
        table(m)
    );
    let v: Vec<(&u32, &(f64, f64))> = m.iter().collect();
    for w in v.windows(2) {
        assert!(
            w[1].1.0 <= w[0].1.0 + 0.05 + 1e-12,
            "n* rises by more than 0.05 from {} to {} N/m: {}",
            w[0].0,
            w[1].0,
            table(m)
        );
    }
    // Fig 5.8: the distribution is "quite uniform": n* spans most of [0.4, 1].
    assert!(n(10) - n(3200) >= 0.4, "{}", table(m));
}

#[test]
fn claim_the_optimal_duty_falls_as_stiffness_rises() {
    optimal_duty_falls_as_stiffness_rises(Plant::Mass);
}

/// The same on the 2-DOF arm (MODEL §15 item 2).
#[test]
fn claim_the_arms_optimal_duty_falls_as_stiffness_rises() {
    optimal_duty_falls_as_stiffness_rises(Plant::Arm);
}

/// Thesis §4.3 (figs 4.8–4.10), MODEL §15: "the hybrid with the best n is at least as good as
/// both" pure controllers, at every stiffness; and strictly better somewhere in between, where
/// "the Hybrid System can combine the robustness of Impedance Control in stiff environments with
/// the accuracy of Admittance Control in soft contact". The pure controllers are separate runs
/// (`controller.kind`), not the duties 0 and 1 of the same sweep.
fn hybrid_at_the_optimal_duty_beats_both_pure_controllers(plant: Plant) {
    let m = optimal(plant);
    let p = pure(plant);
    let mut rows = Vec::new();
    for (&k, &(n, j)) in m {
        let (imp, adm) = (p[&(k, "impedance".into())], p[&(k, "admittance".into())]);
        rows.push(format!(
            "{k}: n* = {n:.2} J* = {j:.3e}, J_imp = {imp:.3e}, J_adm = {adm:.3e}"
        ));
        assert!(
            j <= imp.min(adm) * (1.0 + 1e-12),
            "at {k} N/m the optimal hybrid loses: {}",
            rows.join("\n")
        );
    }
    // In the middle of the range the best pure controller costs about twice the hybrid or more.
    let mid = |k: u32| {
        let (imp, adm) = (p[&(k, "impedance".into())], p[&(k, "admittance".into())]);
        imp.min(adm) / m[&k].1
    };
    assert!(
        mid(1500) >= 1.8,
        "at 1500 N/m min(J_imp, J_adm)/J* = {:.2}:\n{}",
        mid(1500),
        rows.join("\n")
    );
}

#[test]
fn claim_the_hybrid_at_the_optimal_duty_beats_both_pure_controllers() {
    hybrid_at_the_optimal_duty_beats_both_pure_controllers(Plant::Mass);
}

/// The same on the 2-DOF arm.
#[test]
fn claim_the_arms_hybrid_at_the_optimal_duty_beats_both_pure_controllers() {
    hybrid_at_the_optimal_duty_beats_both_pure_controllers(Plant::Arm);
}

/// Figs 4.8–4.10 (and their 2-DOF analogues): the shipped scenarios compare impedance,
/// admittance and the hybrid whose n comes from the shipped map; on the step up alone (the map
/// minimises the sum over both steps) the hybrid is still at least as good as both.
#[test]
fn claim_figs_4_8_to_4_10_the_mapped_hybrid_is_at_least_as_good_as_both() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rows = Vec::new();
    for plant in ["mass", "arm"] {
        for (fig, k) in [("4_8", 10), ("4_9", 1500), ("4_10", 3200)] {
            let file = scenarios().join(format!("fig{fig}_{plant}_ke{k}.toml"));
            let out = tmp.path().join(format!("{plant}{k}"));
            let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
                .arg("simulate")
                .arg(&file)
                .arg("--out")
                .arg(&out)
                .arg("-q")
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                    .unwrap();
            let runs = s["runs"].as_array().unwrap();
            let j = |name: &str| {
                let r = runs.iter().find(|r| r["name"] == name).unwrap();
                r["cost"].as_f64().unwrap()
            };
            let hybrid = runs.iter().find(|r| r["policy"] == "map").unwrap();
            assert_eq!(hybrid["name"], "hybrid, optimal n", "{s}");
            let (imp, adm, hyb) = (j("impedance"), j("admittance"), j("hybrid, optimal n"));
            rows.push(format!(
                "{plant} {k} N/m: J_imp = {imp:.3e}, J_adm = {adm:.3e}, J_hybrid = {hyb:.3e}"
            ));
            assert!(hyb <= imp.min(adm) * (1.0 + 1e-12), "{}", rows.join("\n"));
        }
    }
}
