use netcast_core::forces::contact::{ContactSet, TargetPose};
use netcast_core::{Scenario, Simulation};
fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/capture-sphere.toml");
    let s: Scenario = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    while sim.state().time < 3.6 {
        sim.step().unwrap();
    }
    let (model, st) = (sim.model(), sim.state());
    let t = model.target.as_ref().unwrap();
    let pose = TargetPose { shape: &t.shape, mass: &t.mass, fixed: t.fixed, body: &st.target[0].trial };
    let mut set = ContactSet::default();
    let start = std::time::Instant::now();
    for _ in 0..2_000_000 {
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
    println!("{} contacts, {:.3} us", set.points.len(), start.elapsed().as_secs_f64() / 2e6 * 1e6);
}
