//! The controller in a 1 kHz control loop, as a robot's control computer would run it.
//!
//! The controller object is the one the simulator uses: measurements in, command out, no
//! allocation, no knowledge of the plant. Here the "robot" behind the `RobotIo` trait is a
//! simulated 1-DOF mass (swap in your drive's API); the loop keeps a fixed 1 ms period with an
//! absolute deadline and reports its worst-case computation time. The controller runs inside the
//! safety layer (MODEL §17): at 150–160 ms the force sensor drops out (NaN), the guard holds the
//! impedance law on the last good force, and 50 ms after the sensor is back the policy resumes.
//!
//! Run: `cargo run --release -p impadm --example deploy_loop`

use impadm::control::Controller;
use impadm::estimate::{Axis, EstimatorParams, StiffnessEstimator};
use impadm::mass::{MassIo, MassKinematics, MassPlant, MassSetup};
use impadm::plant::{Command, Input, IoCommand, Plant};
use impadm::policy::{
    DutyMap, EstimatedMapParams, EstimatedMapPolicy, Policy, Supervised, Supervisor,
    SupervisorParams,
};
use impadm::profile::{CommandProfile, Ref1};
use impadm::safety::{Guarded, SafetyParams};
use std::time::{Duration, Instant};

/// What a robot's drive offers the control loop.
trait RobotIo {
    /// Joint/Cartesian position and velocity, and the force-sensor reading.
    fn read(&mut self) -> (MassKinematics, f64);
    /// Hands the drive a force (torque mode) or a set-point with its rate (position mode).
    fn write(&mut self, command: IoCommand<MassIo>);
}

/// A stand-in robot: the 1-DOF plant integrated for one sample per `write`.
struct SimulatedRobot {
    plant: MassPlant,
    state: nalgebra::Vector2<f64>,
    t: f64,
    h: f64,
    substeps: u32,
}

impl RobotIo for SimulatedRobot {
    fn read(&mut self) -> (MassKinematics, f64) {
        (
            self.plant.kinematics(&self.state),
            self.plant.contact_force(self.t, &self.state),
        )
    }

    fn write(&mut self, command: IoCommand<MassIo>) {
        let t_k = self.t;
        for s in 0..self.substeps {
            let ts = t_k + f64::from(s) * self.h;
            self.state = impadm::integrate::rk4(
                |t, x| self.plant.deriv(t, x, &command, t_k),
                ts,
                &self.state,
                self.h,
            );
        }
        self.t += self.h * f64::from(self.substeps);
    }
}

fn main() {
    let setup = MassSetup::nominal(1300.0);
    let mut robot = SimulatedRobot {
        plant: setup.plant(),
        state: nalgebra::Vector2::zeros(),
        t: 0.0,
        h: setup.sim.timing.plant_step(),
        substeps: setup.sim.timing.substeps,
    };
    // The duty policy: the optimal-n map read at an online stiffness estimate, under the
    // oscillation supervisor (MODEL §12a). The map is a coarse reading of
    // maps/mass_optimal_wide.csv; `FixedDuty(0.6)` or a trained network drop in the same way.
    let map = DutyMap::new(
        vec![10.0, 1000.0, 2000.0, 3000.0, 5000.0, 10_000.0],
        vec![0.95, 0.75, 0.55, 0.4, 0.25, 0.05],
    )
    .expect("a valid map");
    let estimator = StiffnessEstimator::new(EstimatorParams::NOMINAL).expect("valid settings");
    let estimated =
        EstimatedMapPolicy::new(map, estimator, Axis::MASS, EstimatedMapParams::DEFAULT)
            .expect("valid settings");
    let policy = Policy::Supervised(Box::new(Supervised {
        inner: Policy::Estimated(estimated),
        supervisor: Supervisor::new(SupervisorParams::DEFAULT, Axis::MASS).expect("valid"),
    }));
    // The guards: effort and set-point limits, the duty's change per period, a force older than
    // 3 ms is a fault, and a fault clears after 50 ms of good measurements.
    let safety = SafetyParams {
        effort_limit: Some(200.0),
        setpoint_velocity_limit: Some(2.0),
        duty_step_limit: Some(0.25),
        stale_after: Some(0.003),
        recover_after: Some(0.05),
        ..SafetyParams::OFF
    };
    safety
        .validate(setup.sim.timing.sample_period)
        .expect("valid guards");
    let period_samples = setup.sim.timing.period_samples;
    let hybrid = impadm::control::Hybrid::new(setup.laws(), policy, period_samples)
        .with_duty_step_limit(safety.duty_step_samples(period_samples));
    let mut controller = Guarded::new(setup.laws(), hybrid, safety);
    let mut faulted = false;
    let trajectory = CommandProfile::step(0.5);
    let period = Duration::from_millis(1);
    let start = Instant::now();
    let mut worst = Duration::ZERO;
    let mut last = (0.0, Ref1::default());
    for k in 0..300u32 {
        let deadline = start + period * k;
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        let tick = Instant::now();
        let t = f64::from(k) * 1e-3;
        let (kin, force) = robot.read();
        // A sensor dropout: the reading is NaN for 10 ms.
        let force = if (150..160).contains(&k) {
            f64::NAN
        } else {
            force
        };
        let reference = trajectory.eval(t);
        let input = Input {
            t,
            kin,
            force,
            reference,
        };
        // The force was measured now (a drive reports the sensor's own time stamp here).
        let command = controller
            .update_stamped(&input, t)
            .expect("the safety layer never fails");
        worst = worst.max(tick.elapsed());
        robot.write(command);
        last = (kin.x, reference);
        if controller.in_fallback() != faulted {
            faulted = controller.in_fallback();
            match controller.fault() {
                Some(f) if faulted => {
                    println!(
                        "t = {t:.3} s  fault: {} at {:.3} s; holding impedance",
                        f.kind.name(),
                        f.time
                    )
                }
                _ => println!("t = {t:.3} s  fault cleared; the policy resumes"),
            }
        }
        if k % 50 == 0 {
            let what = match command {
                Command::Effort(f) => format!("force {f:8.3} N"),
                Command::Setpoint(sp) => format!("set-point {:.5} m", sp.x),
                Command::Blend {
                    effort,
                    setpoint,
                    weight,
                } => format!(
                    "{:.2} × force {effort:8.3} N + {weight:.2} × set-point {:.5} m",
                    1.0 - weight,
                    setpoint.x
                ),
            };
            println!("t = {t:.3} s  x = {:.5} m  {what}", kin.x);
        }
    }
    println!(
        "final x = {:.5} m for x_0 = {} m; worst controller update {:?}",
        last.0, last.1.pos, worst
    );
    let a = controller.activity();
    println!(
        "guards: {} fault(s), {} recovery, {} fallback samples, {} saturated, {} rate-limited",
        a.faults, a.recoveries, a.fallback, a.saturated, a.rate_limited
    );
    if let Some(e) = controller.inner().policy().estimate() {
        println!(
            "stiffness estimate {:.0} ± {:.0} N/m (true 1300 N/m); duty {:.2}",
            e.stiffness,
            e.stiffness_std,
            controller.duty()
        );
    }
}
