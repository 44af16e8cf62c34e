//! Shared helpers: a hand-built lumped-mass system stepped by the library's own
//! force path and integrators.
#![allow(dead_code)]

use glam::DVec3;
use netcast_core::forces::environment::Vacuum;
use netcast_core::forces::Evaluation;
use netcast_core::forces::ForceModel;
use netcast_core::integrate::verlet::VelocityVerlet;
use netcast_core::integrate::TimeStepper;
use netcast_core::model::{LaneParams, LinkSet, Model};
use netcast_core::State;

/// A free-form system being stepped with velocity Verlet.
pub struct Stepper {
    pub model: Model,
    pub lanes: LaneParams,
    pub state: State,
    pub current: Evaluation,
    verlet: VelocityVerlet,
}

impl Stepper {
    /// Builds the system; nodes listed in `fixed` do not move (infinite mass).
    pub fn new(mass: Vec<f64>, position: Vec<DVec3>, velocity: Vec<DVec3>, links: LinkSet, fixed: &[usize]) -> Self {
        let model = Model::from_parts(mass, position, velocity, links);
        let lanes = LaneParams::of(&model);
        let mut state = State::initial(&model, &lanes);
        for &i in fixed {
            state.inverse_mass[i] = 0.0;
        }
        let mut current = Evaluation::new(&model);
        ForceModel { model: &model, lanes: &lanes, environment: &Vacuum, contact_weight: 1.0 }.evaluate(
            &state,
            0.0,
            &state.position,
            &state.velocity,
            &mut current,
        );
        Stepper { model, lanes, state, current, verlet: VelocityVerlet::default() }
    }

    pub fn step(&mut self, dt: f64) {
        let fm = ForceModel { model: &self.model, lanes: &self.lanes, environment: &Vacuum, contact_weight: 1.0 };
        self.verlet.step(&fm, &mut self.state, dt, &mut self.current);
    }
}
