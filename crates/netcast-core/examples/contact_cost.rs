//! The cost of the target's contact within a step (docs/performance.md, "Contact").
//!
//! Flies `scenarios/capture-sphere.toml` (the reference net) and, at a time before
//! the catch (the broad phase alone) and at times during it, measures 41 rounds
//! of 200 steps and of 200 contact passes
//! (`TargetPose::contacts`, the whole of the contact's work in a force
//! evaluation) at the same state. With `--whole-flight` it measures every 0.1 s
//! from 0.1 s to 4.9 s instead, and ends with the whole flight's share (the sum of
//! the passes over the sum of the steps, the samples equally spaced in time) and
//! the largest. With `contact.interval` = m the contact's cost per step is a
//! pass over m.
//!
//! A scenario file given as an argument (`*.toml`) is flown instead.
//!
//! ```text
//! cargo run --release -p netcast-core --example contact_cost [-- [--whole-flight] [SCENARIO.toml]]
//! ```

use netcast_core::forces::contact::{ContactSet, TargetPose};
use netcast_core::{Scenario, Simulation};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let default = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/capture-sphere.toml").to_string();
    let path = std::env::args().skip(1).find(|a| a.ends_with(".toml")).unwrap_or(default);
    let s: Scenario = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let n = 200;
    println!("time s  contacts  step us  contact us a step  contact share");
    let whole = std::env::args().any(|a| a == "--whole-flight");
    let times: Vec<f64> = if whole { (1..=49).map(|i| i as f64 * 0.1).collect() } else { vec![0.5, 1.2, 2.5, 3.6] };
    let (mut step_sum, mut pass_sum, mut largest) = (0.0, 0.0, 0.0f64);
    for t in times {
        while sim.state().time < t {
            sim.step().unwrap();
        }
        // Rounds of steps and of contact passes, interleaved, so that a change of
        // the machine's load falls on both; the share is the median of the rounds'.
        let (mut steps, mut passes, mut shares) = (Vec::new(), Vec::new(), Vec::new());
        let mut set = ContactSet::default();
        for _ in 0..41 {
            let start = Instant::now();
            for _ in 0..n {
                sim.step().unwrap();
            }
            let step = start.elapsed().as_secs_f64() / n as f64;
            let (model, st) = (sim.model(), sim.state());
            let t = model.target.as_ref().unwrap();
            let pose = TargetPose { shape: &t.shape, mass: &t.mass, fixed: t.fixed, body: &st.target[0].trial };
            let start = Instant::now();
            for _ in 0..n {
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
            }
            // A contact evaluated every m steps (contact.interval) costs a pass
            // every m steps.
            let pass = start.elapsed().as_secs_f64() / n as f64 / f64::from(t.interval);
            steps.push(step);
            passes.push(pass);
            shares.push(pass / step);
        }
        let (step, pass) = (median(steps), median(passes));
        let share = median(shares);
        (step_sum, pass_sum, largest) = (step_sum + step, pass_sum + pass, largest.max(share));
        println!(
            "{:6.2}  {:8}  {:7.2}  {:17.2}  {:12.1} %",
            sim.state().time,
            set.points.len(),
            step * 1e6,
            pass * 1e6,
            100.0 * share
        );
    }
    if whole {
        println!(
            "whole flight: {:.1} % of the step time, at the most {:.1} %",
            100.0 * pass_sum / step_sum,
            100.0 * largest
        );
    }
}
