//! Step-halving study: `cargo run --release --example halving -- [key=value ...]`.
//! Runs the scenario at its automatic step and at 1/2 and 1/4 of it, and prints
//! the first opening, the effective working and the energy closure for each.
use netcast_core::{Scenario, Simulation};

fn main() {
    let mut s = Scenario::default();
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').expect("arguments are key=value");
        s.set(k, v).expect("a known key");
    }
    let dt0 = Simulation::new(&s).expect("valid scenario").dt();
    println!(
        "{:>10} {:>9} {:>8} {:>9} {:>8} {:>8} {:>10}",
        "dt s", "peak m2", "t_pk s", "max m2", "t_eff s", "d_eff m", "closure"
    );
    for div in [1.0, 2.0, 4.0] {
        let mut r = s.clone();
        r.integrator.dt = dt0 / div;
        let m = Simulation::new(&r).expect("valid").run().expect("run completes").summary;
        println!(
            "{:>10.3e} {:>9.3} {:>8.4} {:>9.3} {:>8.4} {:>8.4} {:>10.2e}",
            m.dt_s,
            m.peak_area_m2,
            m.peak_time_s,
            m.max_area_m2,
            m.effective_time_s,
            m.effective_distance_m,
            m.max_closure_rel
        );
    }
}
