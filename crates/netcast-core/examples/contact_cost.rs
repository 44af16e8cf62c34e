//! The cost of the target's contact within a step (docs/performance.md, "Contact").
//!
//! Flies `scenarios/capture-sphere.toml` (the reference net) and times every step
//! and, after it, a second contact pass (`TargetPose::contacts`, the whole of
//! the contact's work in a force evaluation) at the positions, velocities and
//! target pose the step ended with, into a set of its own that has seen every
//! state of the flight in turn: its broad phase (the candidate list and the
//! clearances) wakes and sleeps as the flight's own does. A pass repeated at one
//! state instead finds every clear segment still asleep, and gave the tumbling
//! box 3 to 5 points less than a clock read around the flight's own passes.
//!
//! The step's time includes its own pass, so the share is that of the contact in
//! a step. Each row is one 0.1 s of the flight (summed over its steps); the
//! default prints the rows at 0.5, 1.2, 2.5 and 3.6 s (before the catch: the
//! broad phase alone; then during it), `--whole-flight` every row from 0.1 s to
//! 4.9 s and then the whole flight's share (the sum of the passes over the sum
//! of the steps) and the largest row's. With `contact.interval` = m the
//! flight's pass comes every m steps, and so does the second one.
//!
//! A scenario file given as an argument (`*.toml`) is flown instead.
//!
//! ```text
//! cargo run --release -p netcast-core --example contact_cost [-- [--whole-flight] [SCENARIO.toml]]
//! ```

use netcast_core::forces::contact::{ContactSet, TargetPose};
use netcast_core::{Scenario, Simulation};
use std::time::Instant;

fn main() {
    let default = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/capture-sphere.toml").to_string();
    let path = std::env::args().skip(1).find(|a| a.ends_with(".toml")).unwrap_or(default);
    let s: Scenario = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let whole = std::env::args().any(|a| a == "--whole-flight");
    let mut sim = Simulation::new(&s).unwrap();
    let interval = u64::from(sim.model().target.as_ref().expect("a scenario with a target").interval);
    println!("time s  contacts  step us  contact us a step  contact share");
    let shown = |row: u32| whole || [5, 12, 25, 36].contains(&row);
    let mut set = ContactSet::default();
    let (mut step_sum, mut pass_sum, mut largest) = (0.0, 0.0, 0.0f64);
    let (mut steps_taken, mut steps_counted) = (0u64, 0u64);
    for row in 1..=49u32 {
        let end = f64::from(row) * 0.1;
        let (mut step, mut pass, mut count) = (0.0, 0.0, 0u64);
        while sim.state().time < end {
            let start = Instant::now();
            sim.step().unwrap();
            let stepped = Instant::now();
            steps_taken += 1;
            if steps_taken.is_multiple_of(interval) {
                let (model, st) = (sim.model(), sim.state());
                let t = model.target.as_ref().unwrap();
                let pose = TargetPose {
                    shape: &t.shape,
                    mass: &t.mass,
                    fixed: t.fixed,
                    body: &st.target[0].trial,
                    travel: st.target[0].travel,
                };
                pose.contacts(
                    &t.law,
                    &t.segments,
                    &t.segment_nodes,
                    &t.lone,
                    |i| st.position[i],
                    |i| st.velocity[i],
                    |i| st.inverse_mass[i],
                    &mut set,
                );
                pass += stepped.elapsed().as_secs_f64();
            }
            step += (stepped - start).as_secs_f64();
            count += 1;
        }
        if row == 1 {
            continue; // the first row holds the start-up
        }
        (step_sum, pass_sum, largest) = (step_sum + step, pass_sum + pass, largest.max(pass / step));
        steps_counted += count;
        if shown(row) {
            println!(
                "{:6.2}  {:8}  {:7.2}  {:17.2}  {:12.1} %",
                sim.state().time,
                set.points.len(),
                step / count as f64 * 1e6,
                pass / count as f64 * 1e6,
                100.0 * pass / step
            );
        }
    }
    if whole {
        println!(
            "whole flight: {:.1} % of the step time, at the most {:.1} % (a step {:.3} us, a pass {:.3} us)",
            100.0 * pass_sum / step_sum,
            100.0 * largest,
            step_sum / steps_counted as f64 * 1e6,
            pass_sum / steps_counted as f64 * 1e6
        );
    }
}
