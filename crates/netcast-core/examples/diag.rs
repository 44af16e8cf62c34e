use netcast_core::{Scenario, Simulation};
fn main() {
    let mut s = Scenario::no_control();
    s.duration = 2.0; s.output.interval = 0.002;
    for div in [1.0, 2.0, 4.0] {
        let mut r = s.clone(); r.integrator.dt = 8.319e-6 / div;
        let out = Simulation::new(&r).unwrap().run().unwrap();
        println!("dt {:e} spells {:?}", r.integrator.dt, out.summary.spells.iter().map(|s| (s.start_s, s.end_s)).collect::<Vec<_>>());
        let rows: Vec<String> = out.series.rows.iter().filter(|r| r.t_s > 0.6 && r.t_s < 1.2).step_by(5).map(|r| format!("{:.0}", r.spread_area_m2)).collect();
        println!("{}", rows.join(" "));
    }
}
