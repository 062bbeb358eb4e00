//! The admittance model keeps the desired trajectory continuous when the command steps or bends:
//! commands carry no Dirac impulses (MODEL §6), as in the reference trajectory.

use impadm::control::SwitchedLaws;
use impadm::mass::{MassAdmittance, MassIo, MassKinematics, MassSetup};
use impadm::plant::{Command, Input};
use impadm::profile::CommandProfile;
use impadm::sim::{FnObserver, Sample};

/// A mid-run step of the command moves x_d smoothly (it used to jump with the command).
#[test]
fn desired_position_is_continuous_across_a_command_step() {
    let mut s = MassSetup::nominal(1300.0);
    s.command = CommandProfile::Steps {
        times: vec![0.0, 0.5],
        values: vec![0.5, 0.0],
    };
    let mut xd = Vec::new();
    let mut obs = FnObserver(|smp: &Sample<'_, impadm::mass::MassPlant>| {
        if let Some(Command::Setpoint(sp)) = smp.command {
            xd.push(sp.x);
        }
    });
    let o = s
        .run_observed(impadm::control::ControllerKind::Admittance, &mut obs)
        .unwrap();
    assert!(o.stable());
    let jump = xd
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0f64, f64::max);
    assert!(
        jump < 5e-3,
        "largest change of x_d between samples: {jump} m (the command steps by 0.5 m)"
    );
}

/// With no force, a model on a ramp command stays exactly on it (the command enters as an input
/// affine over each sample, discretised exactly).
#[test]
fn model_tracks_a_ramp_command_exactly() {
    let s = MassSetup::nominal(0.0);
    let laws = s.laws();
    let cmd = CommandProfile::Ramp {
        amplitude: 0.5,
        start: 0.0,
        rise: 1.0,
    };
    let dt = s.sim.timing.sample_period;
    let mut st = MassAdmittance { x: 0.0, v: 0.5 };
    for k in 0..500 {
        let t = f64::from(k) * dt;
        let input = Input {
            t,
            kin: MassKinematics::default(),
            force: 0.0,
            reference: cmd.eval(t),
        };
        <impadm::mass::MassLaws as SwitchedLaws<MassIo>>::advance(&laws, &mut st, &input);
        let want = cmd.eval(t + dt);
        assert!(
            (st.x - want.pos).abs() < 1e-12 && (st.v - want.vel).abs() < 1e-10,
            "t = {t}: {st:?} vs {want:?}"
        );
    }
}
