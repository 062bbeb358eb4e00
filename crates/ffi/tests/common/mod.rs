//! Shared by the tests and the latency example: every controller and policy a scenario can name,
//! for both plants, as scenario texts; and a closed loop that drives a handle through the C ABI
//! against the core's own plant (so the inputs are a real run's: contact, switches, the
//! estimator converging, the stiffness changing).
#![allow(dead_code, unsafe_code)] // shared by several test crates; calls the C ABI

use impadm::arm::{ArmSetpoint, ArmSetup};
use impadm::integrate::rk4;
use impadm::mass::{MassSetpoint, MassSetup};
use impadm::plant::{Command, Plant};
use impadm_ffi::*;
use nalgebra::Vector2;
use std::ffi::CString;

pub mod task;

/// The repository's root (maps and weights live there).
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every controller and policy, as `(label, [controller] table body)`, for `plant`.
pub fn controllers(plant: &str) -> Vec<(String, String)> {
    let root = root();
    let file = |p: &str| format!("{:?}", root.join(p).display().to_string());
    let map = file(&format!("maps/{plant}_optimal_wide.csv"));
    let weights = file(&format!("weights/{plant}/weights.json"));
    [
        ("impedance", "kind = \"impedance\"".to_string()),
        ("admittance", "kind = \"admittance\"".to_string()),
        ("hybrid n=0.6", "kind = \"hybrid\"\nduty = 0.6".to_string()),
        (
            "averaged n=0.6",
            "kind = \"averaged\"\nduty = 0.6".to_string(),
        ),
        (
            "hybrid n=1 reset",
            "kind = \"hybrid\"\nduty = 1.0\nfull_duty = \"reset\"".to_string(),
        ),
        (
            "map",
            format!("kind = \"hybrid\"\npolicy = \"map\"\nmap = {map}"),
        ),
        (
            "network",
            format!("kind = \"hybrid\"\npolicy = \"neural\"\nweights = {weights}"),
        ),
        (
            "estimated",
            format!("kind = \"hybrid\"\npolicy = \"estimated\"\nmap = {map}\nestimator = {{}}"),
        ),
        (
            "estimated + supervisor",
            format!(
                "kind = \"hybrid\"\npolicy = \"estimated\"\nmap = {map}\nestimator = {{}}\n\
                 supervisor = {{}}"
            ),
        ),
        (
            "n=1 + supervisor",
            "kind = \"hybrid\"\nduty = 1.0\nsupervisor = {}".to_string(),
        ),
    ]
    .into_iter()
    .map(|(l, c)| (format!("{plant} {l}"), c))
    .collect()
}

/// A scenario of `seconds` for `plant` with `controller`: the stiffness steps soft → stiff →
/// medium → very stiff every quarter, the command steps up and down.
pub fn scenario(plant: &str, controller: &str, seconds: f64) -> String {
    let q = seconds / 4.0;
    format!(
        "plant = \"{plant}\"\nduration = {seconds:?}\nseed = 1001\n\
         [environment]\nstiffness = {{ kind = \"piecewise\", times = [0, {q:?}, {:?}, {:?}], \
         values = [300, 2500, 800, 4000] }}\n\
         [command]\nkind = \"steps\"\ntimes = [0, {:?}, {:?}, {:?}]\n\
         values = [0.5, 0.2, 0.4, 0.1]\n\
         [controller]\n{controller}\n",
        2.0 * q,
        3.0 * q,
        q * 0.5,
        q * 1.5,
        q * 2.5,
    )
}

/// A `[safety]` table with every guard on (for a scenario text): limits that act in the
/// scenarios of [`scenario`], a stale check and a recovery after 50 ms.
pub const ALL_GUARDS: &str = "[safety]\neffort_limit = 30.0\nsetpoint_velocity_limit = 0.3\n\
    setpoint_acceleration_limit = 20.0\nduty_step_limit = 0.25\nstale_after = 0.005\n\
    recover_after = 0.05\nforce_filter = 100.0\nretarget_time = 0.1\n";

/// The folder holding `libimpadm_ffi.a` / `.so` of this build: this test runs from
/// `<target>/<profile>/deps/`, where `cargo test` also leaves the libraries it built for it
/// (first choice); `<target>/<profile>/` holds those of the last `cargo build`, maybe older.
pub fn library_dir() -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let mut candidates: Vec<std::path::PathBuf> = exe
        .ancestors()
        .skip(1)
        .take(3)
        .map(std::path::Path::to_path_buf)
        .collect();
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR") {
        candidates.push(std::path::PathBuf::from(&dir).join("debug"));
        candidates.push(std::path::PathBuf::from(dir).join("release"));
    }
    candidates
        .into_iter()
        .find(|d| d.join("libimpadm_ffi.a").is_file() && d.join("libimpadm_ffi.so").is_file())
        .unwrap_or_else(|| {
            panic!(
                "no libimpadm_ffi.a beside {} (nor under CARGO_TARGET_DIR)",
                exe.display()
            )
        })
}

/// A new handle for `text` (panics with the library's message on failure).
pub fn handle(text: &str) -> *mut impadm_controller {
    let c = CString::new(text).unwrap();
    let mut h = std::ptr::null_mut();
    // SAFETY: a NUL-terminated string, NULL run name, a valid out pointer.
    let s = unsafe { impadm_controller_new_from_scenario(c.as_ptr(), std::ptr::null(), &mut h) };
    assert_eq!(s, IMPADM_OK, "{}", last_error());
    h
}

/// This thread's last error message.
pub fn last_error() -> String {
    let mut buf = vec![0u8; 1024];
    // SAFETY: `buf` holds `len` writable bytes.
    let n = unsafe { impadm_last_error_message(buf.as_mut_ptr().cast(), buf.len()) };
    buf.truncate(n.min(1023));
    String::from_utf8(buf).unwrap()
}

/// What a closed loop saw.
#[derive(Debug, Default, Clone, Copy)]
pub struct Seen {
    /// Phase changes between consecutive samples.
    pub switches: usize,
    /// The smallest and largest duty reported.
    pub duty_min: f64,
    pub duty_max: f64,
    /// The normal displacement at the end (m).
    pub final_position: f64,
}

impl Seen {
    fn new() -> Self {
        Self {
            duty_min: f64::INFINITY,
            duty_max: f64::NEG_INFINITY,
            ..Self::default()
        }
    }
    fn record(&mut self, h: *mut impadm_controller, last: &mut Option<impadm_phase>) {
        let (mut duty, mut phase) = (0.0, impadm_phase::IMPADM_PHASE_IMPEDANCE);
        // SAFETY: a live handle, valid out pointers.
        unsafe {
            assert_eq!(impadm_controller_duty(h, &mut duty), IMPADM_OK);
            assert_eq!(impadm_controller_phase(h, &mut phase), IMPADM_OK);
        }
        self.duty_min = self.duty_min.min(duty);
        self.duty_max = self.duty_max.max(duty);
        if last.is_some_and(|p| p != phase) {
            self.switches += 1;
        }
        *last = Some(phase);
    }
}

/// Runs `samples` samples of the 1-DOF `setup` with the controller behind `h` (called through
/// `impadm_mass_update` with a NULL reference), the plant integrated as the simulator does (the
/// force read exactly, no sensor model). `time` wraps each update call. Allocates nothing.
pub fn mass_loop(
    h: *mut impadm_controller,
    setup: &MassSetup,
    plant: &impadm::mass::MassPlant,
    samples: usize,
    time: impl FnMut(&mut dyn FnMut()),
) -> Seen {
    mass_loop_with(h, setup, plant, samples, time, |_, _| {}, |_| {})
}

/// As [`mass_loop`], with `corrupt(k, [x, v, force])` changing what sample `k`'s update is
/// given (the plant is not changed) and `each` seeing every command.
pub fn mass_loop_with(
    h: *mut impadm_controller,
    setup: &MassSetup,
    plant: &impadm::mass::MassPlant,
    samples: usize,
    mut time: impl FnMut(&mut dyn FnMut()),
    mut corrupt: impl FnMut(usize, &mut [f64; 3]),
    mut each: impl FnMut(&impadm_mass_command),
) -> Seen {
    let timing = setup.sim.timing;
    let (dt, step) = (timing.sample_period, timing.plant_step());
    let mut x = plant.initial_state();
    let mut seen = Seen::new();
    let mut last = None;
    for k in 0..samples {
        let t = k as f64 * dt;
        let kin = plant.kinematics(&x);
        let mut given = [kin.x, kin.v, plant.contact_force(t, &x)];
        corrupt(k, &mut given);
        let [gx, gv, force] = given;
        let mut c = impadm_mass_command {
            kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
            effort: 0.0,
            setpoint: 0.0,
            setpoint_rate: 0.0,
            weight: 0.0,
        };
        let mut status = IMPADM_OK;
        time(&mut || {
            // SAFETY: a live handle, NULL reference, a valid out pointer.
            status = unsafe { impadm_mass_update(h, t, gx, gv, force, std::ptr::null(), &mut c) };
        });
        assert_eq!(status, IMPADM_OK, "sample {k}");
        each(&c);
        seen.record(h, &mut last);
        let u = match c.kind {
            impadm_command_kind::IMPADM_COMMAND_EFFORT => Command::Effort(c.effort),
            impadm_command_kind::IMPADM_COMMAND_SETPOINT => Command::Setpoint(MassSetpoint {
                x: c.setpoint,
                v: c.setpoint_rate,
            }),
            impadm_command_kind::IMPADM_COMMAND_BLEND => Command::Blend {
                effort: c.effort,
                setpoint: MassSetpoint {
                    x: c.setpoint,
                    v: c.setpoint_rate,
                },
                weight: c.weight,
            },
        };
        for s in 0..timing.substeps {
            let ts = t + f64::from(s) * step;
            x = rk4(|tt, xx| plant.deriv(tt, xx, &u, t), ts, &x, step);
        }
    }
    seen.final_position = plant.normal_position(&x);
    seen
}

/// As [`mass_loop`] for the arm (`impadm_arm_update`).
pub fn arm_loop(
    h: *mut impadm_controller,
    setup: &ArmSetup,
    plant: &impadm::arm::ArmPlant,
    samples: usize,
    time: impl FnMut(&mut dyn FnMut()),
) -> Seen {
    arm_loop_with(h, setup, plant, samples, time, |_, _| {}, |_| {})
}

/// As [`arm_loop`], with `corrupt(k, [q0, q1, q̇0, q̇1, F_x, F_y])` changing what sample `k`'s
/// update is given and `each` seeing every command.
pub fn arm_loop_with(
    h: *mut impadm_controller,
    setup: &ArmSetup,
    plant: &impadm::arm::ArmPlant,
    samples: usize,
    mut time: impl FnMut(&mut dyn FnMut()),
    mut corrupt: impl FnMut(usize, &mut [f64; 6]),
    mut each: impl FnMut(&impadm_arm_command),
) -> Seen {
    let timing = setup.sim.timing;
    let (dt, step) = (timing.sample_period, timing.plant_step());
    let mut x = plant.initial_state();
    let mut seen = Seen::new();
    let mut last = None;
    for k in 0..samples {
        let t = k as f64 * dt;
        let kin = plant.kinematics(&x);
        let f = plant.contact_force(t, &x);
        let mut given = [kin.q[0], kin.q[1], kin.q_dot[0], kin.q_dot[1], f[0], f[1]];
        corrupt(k, &mut given);
        let (q, qd, force) = (
            [given[0], given[1]],
            [given[2], given[3]],
            [given[4], given[5]],
        );
        let mut c = impadm_arm_command {
            kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
            effort: [0.0; 2],
            setpoint: [0.0; 2],
            setpoint_rate: [0.0; 2],
            weight: 0.0,
        };
        let mut status = IMPADM_OK;
        time(&mut || {
            // SAFETY: a live handle, arrays of two, NULL reference, a valid out pointer.
            status = unsafe {
                impadm_arm_update(
                    h,
                    t,
                    q.as_ptr(),
                    qd.as_ptr(),
                    force.as_ptr(),
                    std::ptr::null(),
                    &mut c,
                )
            };
        });
        assert_eq!(status, IMPADM_OK, "sample {k}");
        each(&c);
        seen.record(h, &mut last);
        let u = match c.kind {
            impadm_command_kind::IMPADM_COMMAND_EFFORT => Command::Effort(Vector2::from(c.effort)),
            impadm_command_kind::IMPADM_COMMAND_SETPOINT => Command::Setpoint(ArmSetpoint {
                q: Vector2::from(c.setpoint),
                q_dot: Vector2::from(c.setpoint_rate),
            }),
            impadm_command_kind::IMPADM_COMMAND_BLEND => Command::Blend {
                effort: Vector2::from(c.effort),
                setpoint: ArmSetpoint {
                    q: Vector2::from(c.setpoint),
                    q_dot: Vector2::from(c.setpoint_rate),
                },
                weight: c.weight,
            },
        };
        for s in 0..timing.substeps {
            let ts = t + f64::from(s) * step;
            x = rk4(|tt, xx| plant.deriv(tt, xx, &u, t), ts, &x, step);
        }
    }
    seen.final_position = plant.normal_position(&x);
    seen
}
