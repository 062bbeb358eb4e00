//! Prints the stability tables of `docs/stability.md`: ρ at a few points, the largest stable
//! duty per stiffness at δ = 20 ms, and the critical stiffness per duty for each δ and delay,
//! exact map against the thesis's eq 4.6. Nominal 1-DOF model, friction and noise off.
//!
//! `cargo run -p impadm --example stability_tables` (a few seconds).

use impadm::mass::MassSetup;
use impadm::stability::{Duties, GridRow, max_stable_duty, rho_grid, setup_at};

const PERIODS: [f64; 4] = [0.005, 0.01, 0.02, 0.04];
const DELAYS: [f64; 3] = [0.0, 2e-3, 3e-3];

fn base() -> MassSetup {
    let mut s = MassSetup::nominal(1000.0);
    s.plant.viscous = 0.0;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s
}

fn points() {
    println!("## ρ per period, δ = 20 ms (exact / eq 4.6)\n");
    let kes = [10.0, 1300.0, 3200.0, 5000.0, 8000.0];
    let duties = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
    println!(
        "| T_d | k_e | n = 0 | 0.2 | 0.4 | 0.6 | 0.8 | 1 |\n|---|---|---|---|---|---|---|---|"
    );
    let rows = rho_grid(&base(), &kes, Duties::List(&duties), &[0.02], &DELAYS).unwrap();
    for c in rows.chunks(duties.len()) {
        let cells: Vec<String> = c
            .iter()
            .map(|r| format!("{:.4} / {:.4}", r.rho_exact, r.rho_eq46))
            .collect();
        let (d, k) = (c[0].delay * 1e3, c[0].stiffness);
        println!("| {d} ms | {k} | {} |", cells.join(" | "));
    }
}

fn limits() {
    println!("\n## Largest stable n (all of 0..n stable), δ = 20 ms\n");
    let kes = [
        1000.0, 2000.0, 2500.0, 3000.0, 3200.0, 3500.0, 4000.0, 5000.0, 6000.0, 8000.0, 10000.0,
        12000.0, 15000.0, 20000.0,
    ];
    let head: Vec<String> = kes.iter().map(|k| format!("{k}")).collect();
    println!("| T_d \\ k_e | {} |", head.join(" | "));
    println!("|---{}|", "|---".repeat(kes.len()));
    for d in DELAYS {
        let s = setup_at(&base(), 0.02, d, 1000.0).unwrap();
        let l = max_stable_duty(&s, &kes).unwrap();
        let cells: Vec<String> = l
            .iter()
            .map(|n| n.map_or("none".into(), |n| format!("{n}")))
            .collect();
        println!("| {} ms | {} |", d * 1e3, cells.join(" | "));
    }
}

/// The first grid stiffness where `rho(row) >= 1`.
fn first(rows: &[&GridRow], rho: impl Fn(&GridRow) -> f64) -> String {
    rows.iter()
        .find(|r| rho(r) >= 1.0)
        .map_or("> 25000".into(), |r| format!("{}", r.stiffness))
}

fn critical() {
    println!("\n## First unstable k_e (250 N/m grid up to 25 000), exact / eq 4.6\n");
    let kes: Vec<f64> = (1..=100).map(|i| 250.0 * f64::from(i)).collect();
    let duties = [0.2, 0.4, 0.6, 0.8, 1.0];
    println!("| δ | T_d | n = 0.2 | 0.4 | 0.6 | 0.8 | 1 |\n|---|---|---|---|---|---|---|");
    let rows = rho_grid(&base(), &kes, Duties::List(&duties), &PERIODS, &DELAYS).unwrap();
    for block in rows.chunks(kes.len() * duties.len()) {
        let cells: Vec<String> = (0..duties.len())
            .map(|j| {
                let col: Vec<&GridRow> = block.iter().skip(j).step_by(duties.len()).collect();
                format!(
                    "{} / {}",
                    first(&col, |r| r.rho_exact),
                    first(&col, |r| r.rho_eq46)
                )
            })
            .collect();
        let (p, d) = (block[0].period * 1e3, block[0].delay * 1e3);
        println!("| {p} ms | {d} ms | {} |", cells.join(" | "));
    }
}

fn main() {
    points();
    limits();
    critical();
}
