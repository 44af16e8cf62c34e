//! The paper's comparison: four cases of the reference scenario, 5 s each.
//!
//! `cargo run --release --example paper`
use netcast_core::{Scenario, Simulation};
use std::time::Instant;

fn main() {
    println!(
        "{:<11} {:>9} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>9} {:>8} {:>8} {:>8} {:>9} {:>10} {:>7}",
        "case",
        "peak m2",
        "t_pk s",
        "max m2",
        "t_eff s",
        "d_eff m",
        "t_all s",
        "d_all m",
        "E0 J",
        "damp J",
        "tear J",
        "brake J",
        "closure",
        "dt s",
        "wall s"
    );
    for (name, s) in Scenario::default().paper_cases() {
        let start = Instant::now();
        let out = Simulation::new(&s).expect("valid scenario").run().expect("run completes");
        let wall = start.elapsed().as_secs_f64();
        let m = &out.summary;
        let e = &m.energy;
        println!(
            "{:<11} {:>9.2} {:>8.3} {:>9.2} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>9.3} {:>8.3} {:>8.3} {:>8.3} {:>9.2e} {:>10.3e} {:>7.3}",
            name, m.peak_area_m2, m.peak_time_s, m.max_area_m2, m.effective_time_s, m.effective_distance_m,
            m.effective_time_total_s, m.effective_distance_total_m, e.initial_j, e.damping_j, e.tearing_j,
            e.brake_j, m.max_closure_rel, m.dt_s, wall
        );
        println!(
            "{:<11} energy at 5 s: kinetic {:.3} J, threads {:.4} J, belts {:.4} J; tether out {:.1} m; belts torn {} broken {}; steps {}",
            "", e.kinetic_j, e.elastic_threads_j, e.elastic_belts_j, m.released_length_m, m.belts_torn, m.belts_broken, m.steps
        );
    }
}
