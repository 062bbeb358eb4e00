//! The arm's soft-contact cost of the per-period reset (docs/ARM_SOFT_CONTACT.md).
//!
//! At 10 N/m one impedance sample per period (n = 0.95) costs the arm about 10× pure admittance,
//! while on the mass it helps. These tests pin the explanation, not the numbers: the cost comes
//! from the impedance sample's torque shortfall (unmodelled friction and model error) being copied
//! into the admittance model by the transfer, and the mass escapes it only because its slower
//! servo (larger `k_v/k_p`) leaves pure admittance with a lag that the transfer removes.

use impadm::arm::{ArmSetup, ControllerKind, JointFriction};
use impadm::mass::MassSetup;

const N: f64 = 0.95;

fn arm(s: &ArmSetup, kind: ControllerKind) -> f64 {
    s.run(kind).unwrap().cost.unwrap()
}

fn mass(s: &MassSetup, kind: ControllerKind) -> f64 {
    s.run(kind).unwrap().cost.unwrap()
}

fn hybrid() -> ControllerKind {
    ControllerKind::Hybrid { duty: N }
}

fn nominal_arm() -> ArmSetup {
    let mut s = ArmSetup::nominal(10.0);
    s.sim.seed = 1;
    s
}

fn nominal_mass() -> MassSetup {
    let mut s = MassSetup::nominal(10.0);
    s.sim.seed = 1;
    s
}

#[test]
fn the_arm_pays_for_one_impedance_sample_in_soft_contact() {
    let s = nominal_arm();
    let (h, a) = (arm(&s, hybrid()), arm(&s, ControllerKind::Admittance));
    assert!(h > 5.0 * a, "n = {N}: {h:.3e}, admittance {a:.3e}");
    // The mass, same stiffness and duty: the hybrid wins.
    let m = nominal_mass();
    let (h, a) = (mass(&m, hybrid()), mass(&m, ControllerKind::Admittance));
    assert!(h < a, "mass n = {N}: {h:.3e}, admittance {a:.3e}");
}

#[test]
fn without_the_impedance_shortfall_the_reset_helps_the_arm() {
    // The impedance law compensates neither the joint friction nor the model error; the servo
    // does (stiffly). With both gone the impedance torque is what the servo would give, and the
    // transfer no longer hands the admittance model a velocity error.
    let mut s = nominal_arm();
    s.model = s.arm;
    s.friction = JointFriction::NONE;
    let (h, a) = (arm(&s, hybrid()), arm(&s, ControllerKind::Admittance));
    assert!(h < a, "n = {N}: {h:.3e}, admittance {a:.3e}");
    // Either one alone is not enough.
    for (name, edit) in [
        ("exact model", (true, false)),
        ("no friction", (false, true)),
    ] {
        let mut s = nominal_arm();
        if edit.0 {
            s.model = s.arm;
        }
        if edit.1 {
            s.friction = JointFriction::NONE;
        }
        let (h, a) = (arm(&s, hybrid()), arm(&s, ControllerKind::Admittance));
        assert!(h > 2.0 * a, "{name}: n = {N}: {h:.3e}, admittance {a:.3e}");
    }
}

#[test]
fn the_mass_with_the_arms_servo_ratio_pays_too() {
    // k_v/k_p: 1.4 ms on the mass, 0.5 ms on the arm. Give the mass the arm's ratio and its pure
    // admittance improves (less servo lag), so the reset's cost shows.
    let mut m = nominal_mass();
    m.servo.kv /= 2.8;
    let (h, a) = (mass(&m, hybrid()), mass(&m, ControllerKind::Admittance));
    assert!(h > a, "mass, k_v/2.8: n = {N}: {h:.3e}, admittance {a:.3e}");
    // And the arm with the mass's ratio loses far less than 10×.
    let mut s = nominal_arm();
    s.servo.kv *= 2.8;
    let (h, a) = (arm(&s, hybrid()), arm(&s, ControllerKind::Admittance));
    assert!(
        h < 2.0 * a,
        "arm, k_v·2.8: n = {N}: {h:.3e}, admittance {a:.3e}"
    );
}
