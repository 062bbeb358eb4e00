//! The out-of-sample protocol: its runs are the scalar simulator's runs on fresh seeds, every
//! controller meets the same noise, and the statistics are those of the runs.

use impadm::policy::NeuralPolicy;
use impadm::train::heldout::duty_grid;
use impadm::train::{Candidate, HeldOut, TrainingSet, simulate_set};

fn table_5_2() -> NeuralPolicy {
    // Thesis table 5.2 (a network trained on the thesis's set).
    let p = [
        -1338.19, -50.85, 3.08, -1479.27, -33.98, -6.09, 1284.81, 43.52, 0.22, 412.88, 40.0, 0.26,
        9.94, 1.71, -2.62, 3.26, 4.13, 0.46, -4.37,
    ];
    NeuralPolicy::from_params(3, &p).unwrap()
}

#[test]
fn held_out_runs_are_the_scalar_simulators_runs_on_the_fresh_seeds() {
    let mut set = TrainingSet::thesis_mass();
    set.stiffness = vec![100.0, 1900.0, 3900.0];
    let mut h = HeldOut::new(set.clone(), vec![1001, 1002]);
    h.duties = duty_grid(4);
    let net = Candidate::Neural(table_5_2());
    let r = h.evaluate(&net).unwrap();
    for (si, seed) in [1001u64, 1002].iter().enumerate() {
        let mut s = set.clone();
        s.noise_seed = *seed;
        let outcomes = simulate_set(&s, &net).unwrap();
        for (i, st) in r.per_stiffness.iter().enumerate() {
            for d in 0..2 {
                let scalar = outcomes[i * 2 + d].cost_or(s.penalty);
                let kernel = st.policy_runs[si * 2 + d];
                assert!(
                    (kernel - scalar).abs() <= 1e-9 * scalar,
                    "k_e {} seed {seed} step {d}: kernel {kernel} scalar {scalar}",
                    st.stiffness
                );
            }
        }
    }
}

#[test]
fn a_policy_equal_to_a_grid_duty_ties_it_run_for_run() {
    // Common random numbers: the policy n = 0.75 and the grid's n = 0.75 see the same noise, so
    // they tie in every run (no wins either way), while fresh seeds differ from each other.
    let mut set = TrainingSet::thesis_mass();
    set.stiffness = vec![700.0];
    let mut h = HeldOut::new(set, vec![5, 6, 7, 8]);
    h.duties = duty_grid(4);
    let r = h.evaluate(&Candidate::Fixed(0.75)).unwrap();
    let s = &r.per_stiffness[0];
    assert_eq!(s.policy, s.fixed[3]);
    assert_eq!(
        s.best_fixed, 3,
        "n = 0.75 is the grid's best at 700 N/m: {s:?}"
    );
    assert_eq!(s.vs_best_fixed.won, 0);
    assert_eq!(
        s.vs_impedance.won, 8,
        "n = 0.75 beats impedance at 700 N/m in every run"
    );
    assert!(
        s.policy.max > s.policy.min,
        "fresh seeds give different costs"
    );
}
