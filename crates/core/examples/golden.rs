use impadm::mass::{ControllerKind, MassSetup};
fn main() {
    for (ke, kind) in [
        (10.0, ControllerKind::Impedance),
        (1300.0, ControllerKind::Hybrid { duty: 0.6 }),
        (3200.0, ControllerKind::Admittance),
        (10.0, ControllerKind::Admittance),
        (3200.0, ControllerKind::Impedance),
    ] {
        let mut s = MassSetup::nominal(ke);
        s.sim.sensor.noise = 0.0;
        let o = s.run(kind).unwrap();
        s.command = impadm::profile::CommandProfile::step(-0.5);
        let o2 = s.run(kind).unwrap();
        println!(
            "{ke} {kind:?} {:?} back {:?} max {:e}",
            o.cost, o2.cost, o.max_abs_error
        );
    }
}
