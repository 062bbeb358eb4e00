//! The latency of one `update` through the C ABI, per controller: one million calls each in a
//! closed loop against the core's plant (so the inputs are a real run's: contact, switches, the
//! stiffness and the command changing), every call timed on its own with `Instant` around it,
//! then the median, p99, p99.9 and max. Also the memory size of each handle.
//!
//! Then the same for four controllers inside the safety layer with every guard on
//! (`common::ALL_GUARDS`: the guarded update path, with the check, the filter and the limits).
//!
//! Run: `cargo run --release -p impadm-ffi --example latency [-- CALLS]` (default 1 000 000).
//! The numbers include the timer's own cost (printed first: two `Instant::now()` in a row).
#![allow(unsafe_code)] // calls the C ABI

#[path = "../tests/common/mod.rs"]
mod common;

use common::{arm_loop, controllers, handle, mass_loop, scenario};
use impadm_ffi::impadm_controller_free;
use impadm_scenario::Setup;
use std::time::Instant;

fn percentiles(mut ns: Vec<u32>) -> String {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() as f64 * q) as usize).min(ns.len() - 1)];
    let mean = ns.iter().map(|&v| f64::from(v)).sum::<f64>() / ns.len() as f64;
    format!(
        "{:>7} {:>7} {:>7} {:>8} {:>9} {:>8.0}",
        at(0.5),
        at(0.99),
        at(0.999),
        at(0.9999),
        ns[ns.len() - 1],
        mean
    )
}

fn main() {
    let calls: usize = std::env::args()
        .nth(1)
        .map_or(1_000_000, |a| a.parse().expect("CALLS: a number"));
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "# {calls} timed update calls per controller; load average {}",
        load.trim()
    );

    // The timer alone.
    let mut ns: Vec<u32> = Vec::with_capacity(calls);
    for _ in 0..calls {
        let a = Instant::now();
        let b = Instant::now();
        ns.push((b - a).as_nanos() as u32);
    }
    println!(
        "{:<40} {:>7} {:>7} {:>7} {:>8} {:>9} {:>8}",
        "update latency (ns)", "median", "p99", "p99.9", "p99.99", "max", "mean"
    );
    println!("{:<40} {}", "(timer only)", percentiles(ns));

    let guarded = [
        "mass hybrid n=0.6",
        "mass estimated + supervisor",
        "arm hybrid n=0.6",
        "arm estimated + supervisor",
    ];
    let runs = ["mass", "arm"]
        .into_iter()
        .flat_map(controllers)
        .map(|(l, c)| (l, c, false));
    let with_guards = ["mass", "arm"]
        .into_iter()
        .flat_map(controllers)
        .filter(|(l, _)| guarded.contains(&l.as_str()))
        .map(|(l, c)| (format!("{l} + all guards"), c, true));
    for (label, controller, guards) in runs.chain(with_guards) {
        let mut text = scenario(
            label.split(' ').next().unwrap(),
            &controller,
            calls as f64 * 1e-3,
        );
        if guards {
            text.push_str(common::ALL_GUARDS);
        }
        let run = impadm_scenario::load_str(&text, &[])
            .unwrap()
            .runs
            .remove(0);
        let h = handle(&text);
        let mut ns: Vec<u32> = Vec::with_capacity(calls);
        let time = |f: &mut dyn FnMut()| {
            let a = Instant::now();
            f();
            let b = Instant::now();
            ns.push((b - a).as_nanos() as u32);
        };
        match &run.setup {
            Setup::Mass(s) => mass_loop(h, s, &s.plant(), calls, time),
            Setup::Arm(s) => arm_loop(h, s, &s.plant(), calls, time),
        };
        // SAFETY: the live handle made above, freed once.
        unsafe { impadm_controller_free(h) };
        println!("{label:<40} {}", percentiles(ns));
    }

    // The task-space controller, 7 joints, on the synthetic robot state of examples/c/task.c
    // (the state is built outside the timed call).
    for (label, controller, guards) in [
        (
            "task 7 joints hybrid n=0.6",
            "kind = \"hybrid\"\nduty = 0.6".to_string(),
            false,
        ),
        (
            "task 7 joints impedance",
            "kind = \"impedance\"".to_string(),
            false,
        ),
        (
            "task 7 joints admittance",
            "kind = \"admittance\"".to_string(),
            false,
        ),
        (
            "task 7 joints hybrid n=0.6 + all guards",
            "kind = \"hybrid\"\nduty = 0.6".to_string(),
            true,
        ),
    ] {
        let mut text = scenario("arm", &controller, calls as f64 * 1e-3);
        if guards {
            text.push_str(common::ALL_GUARDS);
        }
        let h = common::task::task(&text, &common::task::example_params());
        let mut ns: Vec<u32> = Vec::with_capacity(calls);
        for k in 0..calls {
            let (s, w) = common::task::synthetic_state(k % 20_000);
            let state = common::task::state_of(&s);
            let w: [f64; 6] = w.into();
            let mut c = common::task::blank_command();
            let a = Instant::now();
            // SAFETY: a live handle, valid pointers.
            let st = unsafe {
                impadm_ffi::impadm_task_update(
                    h,
                    k as f64 * 1e-3,
                    &state,
                    w.as_ptr(),
                    std::ptr::null(),
                    &mut c,
                )
            };
            let b = Instant::now();
            assert_eq!(st, impadm_ffi::IMPADM_OK);
            ns.push((b - a).as_nanos() as u32);
        }
        // SAFETY: the live handle made above, freed once.
        unsafe { impadm_ffi::impadm_task_controller_free(h) };
        println!("{label:<40} {}", percentiles(ns));
    }
    println!(
        "impadm_task_controller (7 joints, the whole handle, one allocation): {}",
        std::mem::size_of::<impadm_ffi::impadm_task_controller>()
    );

    use impadm::arm::{ArmIo, ArmLaws, ArmPlant};
    use impadm::control::AnyController;
    use impadm::mass::{MassIo, MassLaws, MassPlant};
    use impadm::safety::Guarded;
    use std::mem::size_of;
    println!("\n# memory (bytes, std::mem::size_of)");
    println!(
        "impadm_controller (the whole handle, one allocation): {}",
        size_of::<impadm_ffi::impadm_controller>()
    );
    println!(
        "  1-DOF controller AnyController<MassLaws>: {}, its plant (servo, reference): {}",
        size_of::<AnyController<MassLaws, MassIo>>(),
        size_of::<MassPlant>()
    );
    println!(
        "  arm controller AnyController<ArmLaws>: {}, its plant: {}",
        size_of::<AnyController<ArmLaws, ArmIo>>(),
        size_of::<ArmPlant>()
    );
    println!(
        "  held inside the safety layer: Guarded<MassLaws, AnyController>: {}, \
         Guarded<ArmLaws, AnyController>: {}",
        size_of::<Guarded<MassLaws, MassIo, AnyController<MassLaws, MassIo>>>(),
        size_of::<Guarded<ArmLaws, ArmIo, AnyController<ArmLaws, ArmIo>>>()
    );
    println!(
        "  on the heap besides: the supervised policy's box {} B; a map's points 16 B each \
         (maps/*_optimal_wide.csv: a few hundred); a piecewise stiffness or command profile's points",
        size_of::<impadm::policy::Supervised>()
    );
}
