//! Classical fourth-order Runge-Kutta on `x' = v, v' = F(x, v) / m`, four force
//! evaluations a step (the first reused from the end of the previous step). Not
//! symplectic; kept as an independent cross-check of [`super::verlet`].

use super::TimeStepper;
use crate::forces::Evaluation;
use crate::forces::ForceModel;
use crate::lane::{Real, Vec3};
use crate::state::State;

/// Classical RK4.
#[derive(Clone, Debug)]
pub struct RungeKutta4<R: Real = f64> {
    x0: Vec<R::V3>,
    v0: Vec<R::V3>,
    sum_x: Vec<R::V3>,
    sum_v: Vec<R::V3>,
    x: Vec<R::V3>,
    v: Vec<R::V3>,
    stage: Option<Evaluation<R>>,
}

impl<R: Real> Default for RungeKutta4<R> {
    fn default() -> Self {
        RungeKutta4 {
            x0: Vec::new(),
            v0: Vec::new(),
            sum_x: Vec::new(),
            sum_v: Vec::new(),
            x: Vec::new(),
            v: Vec::new(),
            stage: None,
        }
    }
}

impl<R: Real> TimeStepper<R> for RungeKutta4<R> {
    // Each stage reads and writes six node arrays at once: one index reads clearer
    // than a zip of six.
    #[allow(clippy::needless_range_loop)]
    fn step(&mut self, forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, evaluation: &mut Evaluation<R>) {
        let n = state.position.len();
        for b in [&mut self.x0, &mut self.v0, &mut self.sum_x, &mut self.sum_v, &mut self.x, &mut self.v] {
            b.resize(n, R::V3::ZERO);
        }
        let stage = self.stage.get_or_insert_with(|| evaluation.clone());
        self.x0.copy_from_slice(&state.position);
        self.v0.copy_from_slice(&state.velocity);
        let im = &state.inverse_mass;
        // Stage 1 from the evaluation at the start of the step.
        for i in 0..n {
            let (kx, kv) = (self.v0[i], evaluation.force[i] * im[i]);
            self.sum_x[i] = kx;
            self.sum_v[i] = kv;
            self.x[i] = self.x0[i] + kx * R::splat(0.5 * dt);
            self.v[i] = self.v0[i] + kv * R::splat(0.5 * dt);
        }
        let t0 = state.time;
        // Stages 2 and 3.
        for (t_frac, next_frac) in [(0.5, 0.5), (0.5, 1.0)] {
            forces.evaluate(state, t0 + t_frac * dt, &self.x, &self.v, stage);
            for i in 0..n {
                let (kx, kv) = (self.v[i], stage.force[i] * im[i]);
                self.sum_x[i] += kx * R::splat(2.0);
                self.sum_v[i] += kv * R::splat(2.0);
                self.x[i] = self.x0[i] + kx * R::splat(next_frac * dt);
                self.v[i] = self.v0[i] + kv * R::splat(next_frac * dt);
            }
        }
        // Stage 4.
        forces.evaluate(state, t0 + dt, &self.x, &self.v, stage);
        for i in 0..n {
            let (kx, kv) = (self.v[i], stage.force[i] * im[i]);
            state.position[i] = self.x0[i] + (self.sum_x[i] + kx) * R::splat(dt / 6.0);
            state.velocity[i] = self.v0[i] + (self.sum_v[i] + kv) * R::splat(dt / 6.0);
        }
        state.time = t0 + dt;
        forces.evaluate(state, state.time, &state.position, &state.velocity, evaluation);
    }
    fn evaluations_per_step(&self) -> usize {
        4
    }
    fn name(&self) -> &'static str {
        "rk4"
    }
}
