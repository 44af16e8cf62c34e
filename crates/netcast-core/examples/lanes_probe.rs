use netcast_core::batch::{fly, Lanes};
use netcast_core::Scenario;
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(8, |a| a.parse().unwrap());
    let dur: f64 = args.get(2).map_or(0.5, |a| a.parse().unwrap());
    let flights: Vec<Scenario> = (0..n).map(|i| { let mut s = Scenario::default(); s.duration = dur; s.pilots.speed[0] += 1e-4 * i as f64; s }).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for lanes in [1usize, 2, 4, 8, 1, 4, 8] {
        let t = Instant::now();
        let r = pool.install(|| fly(&flights, Lanes::Fixed(lanes), &|| ()));
        let el = t.elapsed().as_secs_f64();
        let steps = r[0].as_ref().unwrap().summary.steps as f64;
        let segs = r[0].as_ref().unwrap().summary.segments as f64;
        println!("lanes {lanes}: {el:.3} s, {:.2} ns per segment-step per flight", el / (steps * segs * n as f64) * 1e9);
    }
}
