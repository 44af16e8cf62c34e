//! The paper's four cases in each environment: vacuum (the reference), a ground
//! test (gravity and air), and orbit (Clohessy-Wiltshire at 800 km), 5 s each.
//!
//! `cargo run --release -p netcast-core --example environments`
//! (one environment only: append `vacuum`, `ground` or `orbit`)
use netcast_core::scenario::EnvironmentKind;
use netcast_core::{Scenario, Simulation};
use std::time::Instant;

fn main() {
    let only = std::env::args().nth(1);
    let kinds =
        [("vacuum", EnvironmentKind::Vacuum), ("ground", EnvironmentKind::Ground), ("orbit", EnvironmentKind::Orbit)];
    println!(
        "{:<7} {:<11} {:>8} {:>7} {:>8} {:>7} {:>7} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>6}",
        "env",
        "case",
        "peak m2",
        "t_pk s",
        "max m2",
        "t_max s",
        "t_eff s",
        "d_eff m",
        "t_all s",
        "E0 J",
        "W_env J",
        "com y m",
        "closure",
        "wall s"
    );
    for (env, kind) in kinds {
        if only.as_deref().is_some_and(|o| o != env) {
            continue;
        }
        for (name, mut s) in Scenario::default().paper_cases() {
            s.environment.kind = kind;
            let start = Instant::now();
            let out = Simulation::new(&s).expect("valid scenario").run().expect("run completes");
            let wall = start.elapsed().as_secs_f64();
            let m = &out.summary;
            let e = &m.energy;
            println!(
                "{:<7} {:<11} {:>8.2} {:>7.3} {:>8.2} {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>9.2} {:>9.2} {:>9.3} {:>9.2e} {:>6.1}",
                env,
                name,
                m.peak_area_m2,
                m.peak_time_s,
                m.max_area_m2,
                m.max_area_time_s,
                m.effective_time_s,
                m.effective_distance_m,
                m.effective_time_total_s + 0.0, // an empty sum is -0.0
                e.initial_j,
                e.environment_work_j,
                m.final_com.position.y,
                m.max_closure_rel,
                wall
            );
        }
    }
}
