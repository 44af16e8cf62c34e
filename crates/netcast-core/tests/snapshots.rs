//! The snapshot times shown to an observer (`snapshots.csv`, the snapshots figure).

use netcast_core::sim::{Frame, Observer};
use netcast_core::{Scenario, Simulation};

/// Every frame's (snapshot index, time) and the last frame's time.
#[derive(Default)]
struct Snaps {
    taken: Vec<(usize, f64)>,
    end_s: f64,
}
impl Observer for Snaps {
    fn frame(&mut self, f: &Frame<'_>) {
        if let Some(k) = f.snapshot {
            self.taken.push((k, f.state.time));
        }
        self.end_s = f.state.time;
    }
}

/// The snapshots of a flight: indices 0, 1, ... in order at increasing times, the
/// first at launch and the last at the end.
fn snapshots_of(s: &Scenario) -> (Snaps, u64) {
    let sim = Simulation::new(s).unwrap();
    let steps = sim.total_steps();
    let mut obs = Snaps::default();
    sim.run_with(&mut obs).unwrap();
    (obs, steps)
}

#[test]
fn snapshots_run_from_launch_to_the_end_at_equal_times() {
    let s = Scenario { duration: 0.3, ..Scenario::default() };
    let (obs, _) = snapshots_of(&s);
    let want = s.output.snapshots + 1;
    assert_eq!(obs.taken.iter().map(|t| t.0).collect::<Vec<_>>(), (0..want).collect::<Vec<_>>());
    assert_eq!(obs.taken[0].1, 0.0);
    assert_eq!(obs.taken[want - 1].1, obs.end_s, "the last snapshot is at the end");
}

/// A flight of fewer steps than `output.snapshots` has one snapshot at every step,
/// the last at the end; before, the schedule's repeated steps stopped it after the
/// second (13 asked for, 2 taken, the last at the first step, not at the end).
#[test]
fn a_flight_of_fewer_steps_than_snapshots_has_one_at_every_step_to_the_end() {
    let s = Scenario { duration: 5e-5, ..Scenario::default() };
    let (obs, steps) = snapshots_of(&s);
    assert!(steps < s.output.snapshots as u64, "{steps} steps");
    let indices: Vec<usize> = obs.taken.iter().map(|t| t.0).collect();
    assert_eq!(indices, (0..=steps as usize).collect::<Vec<_>>(), "one snapshot a step");
    assert!(obs.taken.windows(2).all(|w| w[1].1 > w[0].1), "times increase: {:?}", obs.taken);
    assert_eq!(obs.taken.last().unwrap().1, obs.end_s, "the last snapshot is at the end");
}
