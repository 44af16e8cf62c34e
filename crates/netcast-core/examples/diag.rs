use glam::DVec3;
use netcast_core::sim::{Frame, Observer};
use netcast_core::{Scenario, Simulation};
struct P(Vec<(f64, f64)>);
impl Observer for P {
    fn frame(&mut self, f: &Frame<'_>) {
        if let Some(r) = f.row {
            let c = f.model.pilots.map(|p| f.state.position[p]);
            let turn = |v: DVec3| DVec3::new(-v.y, v.x, v.z);
            let w = (0..4).map(|k| (turn(c[k]) - c[(k + 1) % 4]).length() / c[k].length()).fold(0.0, f64::max);
            self.0.push((r.t_s, w));
        }
    }
}
fn main() {
    let s = Scenario::default();
    let mut p = P(vec![]);
    let base = Simulation::new(&s).unwrap().run_with(&mut p).unwrap().summary;
    for (t, w) in p.0.iter().step_by(25) { println!("t {t:.2} asym {w:.2e}"); }
    for eps in [1e-12, 1e-9, 1e-6] {
        let mut q = s.clone(); q.pilots.speed[0] *= 1.0 + eps;
        let m = Simulation::new(&q).unwrap().run().unwrap().summary;
        println!("eps {eps:e}: peak {:.3} at {:.4}, t_eff {:.4} (base {:.4}), d_eff {:.3}", m.peak_area_m2, m.peak_time_s, m.effective_time_s, base.effective_time_s, m.effective_distance_m);
    }
}
