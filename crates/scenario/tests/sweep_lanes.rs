//! Issue 15 item 4: a sweep's points on the lane kernels give the scalar path's rows (the same
//! stability, labels, maps and files, costs to 1e-9 relative), and a point the kernels do not
//! reproduce goes the scalar way.

use impadm_scenario::sweep::{
    Axis, Engine, Grid, PointRow, lane_runs, points_csv, run_names, run_points, stiffness_duty_rows,
};
use impadm_scenario::{Override, Scenario, load_str_at};
use std::path::Path;

fn scenarios() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios"))
}

/// The points of `file` over `grid` with `sets` applied first, as `impadm sweep` resolves them.
fn points(file: &str, grid: &[&str], sets: &[&str]) -> (Grid, Vec<Scenario>) {
    let text = std::fs::read_to_string(scenarios().join(file)).unwrap();
    let grid = Grid::new(grid.iter().map(|g| Axis::parse(g).unwrap()).collect()).unwrap();
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let points = (0..grid.len())
        .map(|i| {
            let mut o = sets.clone();
            o.extend(grid.overrides(i));
            load_str_at(&text, &o, scenarios()).unwrap()
        })
        .collect();
    (grid, points)
}

fn rows(points: &[Scenario], engine: Engine) -> Vec<PointRow> {
    run_points(points, engine, &|_| {})
        .into_iter()
        .collect::<anyhow::Result<_>>()
        .unwrap()
}

/// The CSV with every cost column blanked (compared apart).
fn without_costs(csv: &[u8]) -> Vec<Vec<String>> {
    let text = String::from_utf8(csv.to_vec()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    std::iter::once(header.iter().map(|s| s.to_string()).collect())
        .chain(lines.map(|l| {
            l.split(',')
                .zip(&header)
                .map(|(v, h)| {
                    if h.starts_with("cost") && v != "inf" {
                        "<cost>".into()
                    } else {
                        v.to_string()
                    }
                })
                .collect()
        }))
        .collect()
}

/// Both engines on the grid; returns how many points went to the kernels.
fn both_ways(file: &str, grid: &[&str], sets: &[&str]) -> usize {
    let (grid, points) = points(file, grid, sets);
    let batched = points.iter().filter(|p| lane_runs(p).is_some()).count();
    let lanes = rows(&points, Engine::Lanes);
    let scalar = rows(&points, Engine::Scalar);
    let mut worst = 0.0_f64;
    for (i, (a, b)) in lanes.iter().zip(&scalar).enumerate() {
        assert_eq!(a.runs.len(), b.runs.len());
        for (x, y) in a.runs.iter().zip(&b.runs) {
            assert_eq!(
                (x.stable, x.label),
                (y.stable, y.label),
                "{file} point {i} ({})",
                grid.describe(i)
            );
            match (x.cost, y.cost) {
                (Some(p), Some(q)) => {
                    let rel = (p - q).abs() / p.abs().max(q.abs()).max(f64::MIN_POSITIVE);
                    worst = worst.max(rel);
                    assert!(rel <= 1e-9, "{file} point {i}: {p} vs {q}");
                }
                (p, q) => assert_eq!(p, q, "{file} point {i}"),
            }
        }
        assert_eq!(a.stable(), b.stable());
        assert_eq!(a.label(), b.label());
    }
    let names = run_names(&points);
    assert_eq!(
        without_costs(&points_csv(&grid, &names, &lanes)),
        without_costs(&points_csv(&grid, &names, &scalar))
    );
    match (
        stiffness_duty_rows(&grid, &lanes),
        stiffness_duty_rows(&grid, &scalar),
    ) {
        (Some((ma, oa, na)), Some((mb, ob, nb))) => {
            assert_eq!(na, nb, "stiffnesses without a stable duty");
            assert_eq!(ma.stiffness, mb.stiffness);
            assert_eq!(ma.duty, mb.duty);
            let pick = |o: &[impadm_scenario::sweep::Optimum]| {
                o.iter().map(|r| (r.stiffness, r.duty)).collect::<Vec<_>>()
            };
            assert_eq!(pick(&oa), pick(&ob), "the optimal-n map");
        }
        (None, None) => {}
        _ => panic!("one engine found a stiffness × duty grid, the other not"),
    }
    println!(
        "{file}: {batched} of {} points batched, largest relative cost difference {worst:.1e}",
        points.len()
    );
    batched
}

#[test]
fn mass_sweep_on_the_lanes_equals_the_scalar_sweep() {
    // 5000 N/m makes high duties oscillate or diverge: every label but "failed" appears.
    let grid = [
        "environment.stiffness=10,1500,3200,5000,9000",
        "controller.duty=0:1:0.25",
    ];
    assert_eq!(both_ways("sweep_mass_steps.toml", &grid, &[]), 25);
    // Pure impedance and admittance, and no noise with a fractional delay.
    let grid = [
        "controller.kind=impedance,admittance",
        "environment.stiffness=10,3200",
    ];
    assert_eq!(
        both_ways(
            "sweep_mass_steps.toml",
            &grid,
            &["sensor.noise=0", "sensor.delay=0.00215"]
        ),
        4
    );
}

#[test]
fn arm_sweep_on_the_lanes_equals_the_scalar_sweep() {
    let grid = [
        "environment.stiffness=10,3200,6000",
        "controller.duty=0,0.5,1",
    ];
    assert_eq!(both_ways("sweep_arm_steps.toml", &grid, &[]), 9);
}

#[test]
fn points_the_kernels_do_not_reproduce_go_the_scalar_way() {
    // A safety guard, a unilateral contact, a sensor glitch, the averaged hybrid: each point
    // runs scalar (and the rows still agree, trivially).
    for set in [
        "safety.effort_limit=500",
        "environment.contact=\"spring_damper\"",
        "sensor.glitch={ kind = \"nan\", start = 0.3, duration = 0.01 }",
        "controller.kind=\"averaged\"",
    ] {
        let (_, p) = points(
            "sweep_mass_steps.toml",
            &["environment.stiffness=10,1500"],
            &[set],
        );
        assert!(p.iter().all(|p| lane_runs(p).is_none()), "{set}");
        assert_eq!(
            both_ways(
                "sweep_mass_steps.toml",
                &["environment.stiffness=10,1500"],
                &[set]
            ),
            0,
            "{set}"
        );
    }
    // One run of a point unsupported: the whole point goes scalar; the others stay batched.
    let (_, p) = points(
        "sweep_mass_steps.toml",
        &["runs.up.safety.effort_limit=500,1e9"],
        &[],
    );
    assert!(p.iter().all(|p| lane_runs(p).is_none()));
    assert_eq!(
        both_ways(
            "sweep_mass_steps.toml",
            &["environment.stiffness=10,1500", "controller.duty=0,1"],
            &[]
        ),
        4
    );
}
