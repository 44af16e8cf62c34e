//! Writes `DIR/replay.html` of a short reference flight with a target body: a
//! sphere of radius 1 m on the launch axis, 1 m/s towards the launcher from 20 m,
//! turning about z. The scenario has no target yet; this page exercises the
//! page's target drawing hook ([`netcast_io::replay::Target`]) in the browser
//! tests (`scripts/test-browser`).
//!
//! `cargo run --release -p netcast-io --example replay_target -- DIR`

use netcast_core::Scenario;
use netcast_io::replay::{self, ReplayCase, Target, TargetShape};
use std::path::PathBuf;

/// Start of the sphere's centre on the launch axis, m.
const START_Z_M: f64 = 20.0;
/// Its speed towards the launcher, m/s.
const SPEED_M_S: f64 = 1.0;
/// Its spin about z, rad/s.
const SPIN_RAD_S: f64 = 0.5;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).ok_or("usage: replay_target DIR")?);
    let mut s = Scenario::default();
    s.set("duration", "1.5")?;
    let case = netcast_io::run_case("target", &s, &dir, true, &|_| {})?;
    let frames = case.replay.as_ref().ok_or("the replay frames were recorded")?;
    let poses = frames
        .t_s
        .iter()
        .map(|&t| {
            let half = 0.5 * SPIN_RAD_S * t;
            [0.0, 0.0, START_Z_M - SPEED_M_S * t, 0.0, 0.0, half.sin(), half.cos()]
        })
        .collect();
    let target = Target { shape: TargetShape::Sphere { radius: 1.0 }, poses };
    let page = dir.join(replay::FILE);
    replay::write(
        &page,
        "netcast replay: a target body (test page)",
        &[ReplayCase { case: &case, target: Some(&target) }],
    )?;
    println!("{}", page.display());
    Ok(())
}
