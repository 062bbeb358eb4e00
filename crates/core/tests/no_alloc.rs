//! The controller's per-sample update does not allocate, and a whole run allocates only the
//! sensor's delay line (once).

use impadm::control::{AdmittanceControl, Controller, Hybrid, ImpedanceControl};
use impadm::mass::{MassIo, MassKinematics, MassSetup};
use impadm::plant::Input;
use impadm::policy::FixedDuty;
use impadm::profile::Ref1;

fn drive<C: Controller<MassIo>>(c: &mut C) -> f64 {
    let mut acc = 0.0;
    for k in 0..5000 {
        let t = f64::from(k) * 1e-3;
        let input = Input {
            t,
            kin: MassKinematics {
                x: 0.01 * t.sin(),
                v: 0.01 * t.cos(),
            },
            force: -13.0 * t.sin(),
            reference: Ref1 {
                pos: 0.5,
                vel: 0.0,
                acc: 0.0,
            },
        };
        match c.update(&input).unwrap() {
            impadm::plant::Command::Effort(f) => acc += f,
            impadm::plant::Command::Setpoint(sp) => acc += sp.x,
            impadm::plant::Command::Blend {
                effort, setpoint, ..
            } => acc += effort + setpoint.x,
        }
    }
    acc
}

#[test]
fn controller_updates_do_not_allocate() {
    let laws = MassSetup::nominal(1300.0).laws();
    let mut hybrid = Hybrid::new(laws, FixedDuty(0.6), 20);
    let mut imp = ImpedanceControl::new(laws);
    let mut adm = AdmittanceControl::new(laws);
    // n = 1 with the thesis's reset: a transfer at every period boundary.
    let mut reset =
        Hybrid::new(laws, FixedDuty(1.0), 20).with_full_duty(impadm::control::FullDuty::Reset);
    // Averaged control: both laws at every sample.
    let mut averaged =
        Hybrid::new(laws, FixedDuty(0.6), 20).with_mixing(impadm::control::Mixing::Average);
    let info = allocation_counter::measure(|| {
        std::hint::black_box(
            drive(&mut hybrid)
                + drive(&mut imp)
                + drive(&mut adm)
                + drive(&mut reset)
                + drive(&mut averaged),
        );
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn the_estimated_map_and_the_supervisor_do_not_allocate() {
    use impadm::estimate::{Axis, EstimatorParams, StiffnessEstimator};
    use impadm::policy::{
        DutyMap, EstimatedMapParams, EstimatedMapPolicy, Policy, Supervised, Supervisor,
        SupervisorParams,
    };
    let laws = MassSetup::nominal(1300.0).laws();
    let map = DutyMap::new(vec![10.0, 1000.0, 5000.0], vec![0.95, 0.7, 0.2]).unwrap();
    let est = StiffnessEstimator::new(EstimatorParams::NOMINAL).unwrap();
    let policy = Policy::Estimated(
        EstimatedMapPolicy::new(map, est, Axis::MASS, EstimatedMapParams::DEFAULT).unwrap(),
    );
    let supervised = Policy::Supervised(Box::new(Supervised {
        inner: policy.clone(),
        supervisor: Supervisor::new(SupervisorParams::DEFAULT, Axis::MASS).unwrap(),
    }));
    // Built (and boxed) before the measurement; updates, switches and period decisions inside.
    let mut a = Hybrid::new(laws, policy, 20);
    let mut b = Hybrid::new(laws, supervised, 20);
    let info = allocation_counter::measure(|| {
        std::hint::black_box(drive(&mut a) + drive(&mut b));
    });
    assert_eq!(info.count_total, 0, "{info:?}");
    // The drive's force is −1300 N/m × x: the estimate found it.
    let k = a.policy().estimate().unwrap().stiffness;
    assert!((k - 1300.0).abs() < 130.0, "{k}");
}

#[test]
fn a_run_allocates_only_the_delay_line() {
    let s = MassSetup::nominal(1300.0);
    let mut c = Hybrid::new(s.laws(), FixedDuty(0.6), 20);
    let (plant, task) = (s.plant(), s.task());
    let info = allocation_counter::measure(|| {
        let o = impadm::sim::simulate(&plant, &mut c, &task, &s.sim, &mut ());
        std::hint::black_box(o);
    });
    assert_eq!(info.count_total, 1, "{info:?}");
}
