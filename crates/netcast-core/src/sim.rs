//! The run: build a simulation from a scenario, step it or run it to the end, and
//! get the time series and the summary as plain data.
//!
//! ```
//! use netcast_core::{Scenario, Simulation};
//! let mut s = Scenario::default();
//! s.duration = 0.05;
//! let out = Simulation::new(&s).unwrap().run().unwrap();
//! assert_eq!(out.series.rows.len(), 6); // t = 0, 0.01, ..., 0.05
//! assert!(out.summary.energy.closure_rel.abs() < 1e-3);
//! ```

use crate::forces::brake::BrakeLaw;
use crate::forces::environment::{Environment, Vacuum};
use crate::forces::tear_belt::{belt_elastic_energy, belt_status, BeltStatus};
use crate::forces::thread::elastic_energy;
use crate::forces::{belt_lengths, Evaluation, ForceModel};
use crate::integrate::rk4::RungeKutta4;
use crate::integrate::verlet::VelocityVerlet;
use crate::integrate::TimeStepper;
use crate::metrics::area::hull_area;
use crate::metrics::energy::EnergyBudget;
use crate::metrics::working::{Spell, WorkingTracker};
use crate::metrics::{centre_of_mass, CentreOfMass};
use crate::model::{Model, ThreadClass};
use crate::scenario::{EnvironmentKind, IntegratorKind, Scenario, ScenarioError};
use crate::state::State;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A position or velocity became NaN or infinite.
    #[error("the state became non-finite at t = {time_s:.6} s, first at {element}; the step {dt_s:.3e} s is too large: try integrator.dt = {suggested_dt_s:.3e}")]
    NonFinite {
        /// Simulated time, s.
        time_s: f64,
        /// The first element found non-finite.
        element: String,
        /// The step in use, s.
        dt_s: f64,
        /// A step to try, s.
        suggested_dt_s: f64,
    },
    /// The energy budget stopped closing.
    #[error("the energy budget broke at t = {time_s:.6} s: closure error {closure_rel:.3e} of the initial energy exceeds integrator.max_energy_error = {bound:.3e}; most strained: {element}; try integrator.dt = {suggested_dt_s:.3e}")]
    EnergyBudget {
        /// Simulated time, s.
        time_s: f64,
        /// Closure error, relative.
        closure_rel: f64,
        /// The bound, relative.
        bound: f64,
        /// The most strained element.
        element: String,
        /// A step to try, s.
        suggested_dt_s: f64,
    },
}

/// Largest tension in each thread class, N.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClassTensions {
    /// Mesh threads, N.
    pub mesh: f64,
    /// Edge lines, N.
    pub edge: f64,
    /// Diagonal lines, N.
    pub diagonal: f64,
    /// Pilot risers, N.
    pub riser: f64,
    /// Connecting tether, N.
    pub tether: f64,
}

impl ClassTensions {
    /// The value for one class.
    pub fn get(&self, c: ThreadClass) -> f64 {
        match c {
            ThreadClass::Mesh => self.mesh,
            ThreadClass::Edge => self.edge,
            ThreadClass::Diagonal => self.diagonal,
            ThreadClass::Riser => self.riser,
            ThreadClass::Tether => self.tether,
        }
    }
    fn slot(&mut self, c: ThreadClass) -> &mut f64 {
        match c {
            ThreadClass::Mesh => &mut self.mesh,
            ThreadClass::Edge => &mut self.edge,
            ThreadClass::Diagonal => &mut self.diagonal,
            ThreadClass::Riser => &mut self.riser,
            ThreadClass::Tether => &mut self.tether,
        }
    }
    fn raise(&mut self, other: &ClassTensions) {
        for c in ThreadClass::ALL {
            let s = self.slot(c);
            *s = s.max(other.get(c));
        }
    }
}

/// One row of the time series, at one output time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Time, s.
    pub t_s: f64,
    /// Spread area (perimeter polygon, projected), m^2.
    pub spread_area_m2: f64,
    /// Convex-hull area of the projected net nodes, m^2.
    pub hull_area_m2: f64,
    /// Spread area / design area.
    pub area_fraction: f64,
    /// Centre of mass of net and pilots (position m, velocity m/s).
    pub com: CentreOfMass,
    /// Energy budget.
    pub energy: EnergyBudget,
    /// Released tether length r l0, m.
    pub released_length_m: f64,
    /// Magnitude of the brake force now, N.
    pub brake_force_n: f64,
    /// Belts torn (past l1, not broken).
    pub belts_torn: usize,
    /// Belts broken (past l3).
    pub belts_broken: usize,
    /// Largest tension in each class since the previous row (over every step), N.
    pub max_tension: ClassTensions,
}

/// The time series at the output interval.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeSeries {
    /// Rows in time order, from t = 0 to the end.
    pub rows: Vec<Row>,
}

/// The summary of a run (reference scenario, "What a run reports").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// First opening's peak area, m^2 (0 if the net never reached the opening fraction).
    pub peak_area_m2: f64,
    /// Time of the first opening's peak, s.
    pub peak_time_s: f64,
    /// Largest spread area of the flight, m^2.
    pub max_area_m2: f64,
    /// Time of the largest spread area, s.
    pub max_area_time_s: f64,
    /// Effective working time of the first spell, s (0 if none).
    pub effective_time_s: f64,
    /// Effective working distance of the first spell, m.
    pub effective_distance_m: f64,
    /// Effective working time over all spells, s.
    pub effective_time_total_s: f64,
    /// Effective working distance over all spells, m.
    pub effective_distance_total_m: f64,
    /// Every spell of effective working.
    pub spells: Vec<Spell>,
    /// Centre of mass at the end.
    pub final_com: CentreOfMass,
    /// Largest tension of the flight in each class, N.
    pub max_tension_n: ClassTensions,
    /// Energy budget at the end.
    pub energy: EnergyBudget,
    /// Largest |closure error| over the output rows.
    pub max_closure_rel: f64,
    /// Time step used, s.
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Force evaluations made.
    pub force_evaluations: u64,
    /// Integrator used.
    pub integrator: String,
    /// Released tether length at the end, m.
    pub released_length_m: f64,
    /// Belts torn at the end.
    pub belts_torn: usize,
    /// Belts broken at the end.
    pub belts_broken: usize,
    /// Nodes in the model.
    pub nodes: usize,
    /// Links (thread segments) in the model.
    pub segments: usize,
}

/// What a run returns.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// The summary metrics.
    pub summary: Summary,
    /// The time series.
    pub series: TimeSeries,
}

/// What an [`Observer`] is shown at an output time.
pub struct Frame<'a> {
    /// The model.
    pub model: &'a Model,
    /// The committed state.
    pub state: &'a State,
    /// The evaluation at that state (tensions, belt forces).
    pub evaluation: &'a Evaluation,
    /// The time-series row, when this is an output row.
    pub row: Option<&'a Row>,
    /// The snapshot index, when this is a snapshot time.
    pub snapshot: Option<usize>,
    /// Fraction of the run done, 0..=1.
    pub progress: f64,
}

/// Watches a run at its output rows and snapshot times (writers, progress bars).
pub trait Observer {
    /// Called at each output row and each snapshot time, in time order.
    fn frame(&mut self, frame: &Frame<'_>);
}

impl Observer for () {
    fn frame(&mut self, _: &Frame<'_>) {}
}

/// Running energy integrals (J).
#[derive(Clone, Debug, Default)]
struct Dissipation {
    damping: f64,
    belt_work: f64,
    brake: f64,
    environment_work: f64,
}

/// The parts of the force at the start of a step that the energy budget needs.
#[derive(Clone, Debug, Default)]
struct PreviousForces {
    damping_force: Vec<DVec3>,
    belt_vector: Vec<DVec3>,
    brake: Option<(usize, DVec3)>,
    environment_force: Vec<DVec3>,
}

impl PreviousForces {
    /// Buffers sized for a model.
    fn new(model: &Model) -> PreviousForces {
        PreviousForces { damping_force: vec![DVec3::ZERO; model.node_count], ..PreviousForces::default() }
    }
    /// Keeps the forces of `e`, the evaluation at the start of a step. The per-node
    /// arrays are swapped, not copied: every evaluation overwrites them whole.
    fn save(&mut self, e: &mut Evaluation) {
        std::mem::swap(&mut self.damping_force, &mut e.damping_force);
        std::mem::swap(&mut self.environment_force, &mut e.environment_force);
        self.belt_vector.clone_from(&e.belt_vector);
        self.brake = e.brake;
    }
}

/// A simulation in progress.
pub struct Simulation {
    scenario: Scenario,
    model: Model,
    brake: BrakeLaw,
    environment: Box<dyn Environment>,
    state: State,
    current: Evaluation,
    previous: PreviousForces,
    stepper: Box<dyn TimeStepper>,
    dt: f64,
    total_steps: u64,
    steps_per_row: u64,
    snapshot_steps: Vec<u64>,
    step: u64,
    initial_energy: f64,
    launched_energy: f64,
    dissipation: Dissipation,
    tracker: WorkingTracker,
    row_tension: ClassTensions,
    flight_tension: ClassTensions,
    series: TimeSeries,
    max_closure: f64,
    force_evaluations: u64,
    previous_velocity: Vec<DVec3>,
}

impl Simulation {
    /// Builds the model, the initial state and the stepper of a scenario.
    pub fn new(scenario: &Scenario) -> Result<Simulation, SimError> {
        let model = Model::build(scenario)?;
        let brake = BrakeLaw {
            force: scenario.brake.force,
            area_min: scenario.brake.area_min,
            area_max: scenario.brake.area_max,
        };
        let environment: Box<dyn Environment> = match scenario.environment.kind {
            EnvironmentKind::Vacuum => Box::new(Vacuum),
            EnvironmentKind::Ground => Box::new(crate::forces::environment::Ground::from_scenario(scenario, &model)),
            EnvironmentKind::Orbit => Box::new(crate::forces::environment::Orbit::from_config(&scenario.environment)),
        };
        let stepper: Box<dyn TimeStepper> = match scenario.integrator.kind {
            IntegratorKind::Verlet => Box::new(VelocityVerlet::default()),
            IntegratorKind::Rk4 => Box::new(RungeKutta4::default()),
        };
        let interval = scenario.output.interval;
        let (dt, steps_per_row) = if scenario.integrator.dt > 0.0 {
            let dt = scenario.integrator.dt;
            (dt, ((interval / dt).round() as u64).max(1))
        } else {
            // Shrink the automatic step so that it divides the output interval.
            let bound = model.stable_step(scenario.integrator.safety);
            let m = (interval / bound).ceil().max(1.0);
            (interval / m, m as u64)
        };
        let total_steps = (scenario.duration / dt - 1e-9).ceil().max(1.0) as u64;
        let snaps = scenario.output.snapshots as u64;
        let snapshot_steps = (0..=snaps).map(|k| (k * total_steps + snaps / 2) / snaps).collect();
        let state = State::initial(&model);
        let mut current = Evaluation::new(&model);
        {
            let fm = ForceModel { model: &model, brake: &brake, environment: environment.as_ref() };
            fm.evaluate(&state, 0.0, &state.position, &state.velocity, &mut current);
        }
        // The launch energy of every pilot mass, whenever it fires.
        let initial_energy: f64 =
            model.launch_velocity.iter().map(|&(i, v)| 0.5 * model.mass[i as usize] * v.length_squared()).sum();
        let launched_energy = kinetic_energy(&state);
        let ad = model.design_area;
        let tracker =
            WorkingTracker::new(scenario.metrics.effective_fraction * ad, scenario.metrics.opening_fraction * ad);
        let previous = PreviousForces::new(&model);
        let mut sim = Simulation {
            scenario: scenario.clone(),
            model,
            brake,
            environment,
            state,
            current,
            previous,
            stepper,
            dt,
            total_steps,
            steps_per_row,
            snapshot_steps,
            step: 0,
            initial_energy,
            launched_energy,
            dissipation: Dissipation::default(),
            tracker,
            row_tension: ClassTensions::default(),
            flight_tension: ClassTensions::default(),
            series: TimeSeries::default(),
            max_closure: 0.0,
            force_evaluations: 1,
            previous_velocity: Vec::new(),
        };
        sim.previous_velocity = sim.state.velocity.clone();
        let tensions = sim.class_tensions();
        sim.row_tension = tensions;
        sim.flight_tension = tensions;
        let com = centre_of_mass(&sim.model, &sim.state.position, &sim.state.velocity);
        sim.tracker.push(0.0, sim.current.spread_area, com.position.z);
        Ok(sim)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The committed state.
    pub fn state(&self) -> &State {
        &self.state
    }
    /// The scenario the run was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The evaluation at the committed state.
    pub fn evaluation(&self) -> &Evaluation {
        &self.current
    }
    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }
    /// Steps the whole run takes.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }
    /// Whether the run has reached its duration.
    pub fn is_finished(&self) -> bool {
        self.step >= self.total_steps
    }

    fn class_tensions(&self) -> ClassTensions {
        let m = self.current.max_tension;
        ClassTensions { mesh: m[0], edge: m[1], diagonal: m[2], riser: m[3], tether: m[4] }
    }

    /// Advances one step: integrate, account the energy, commit the history, pay
    /// out the tether, feed the metrics.
    pub fn step(&mut self) -> Result<(), SimError> {
        let fm = ForceModel { model: &self.model, brake: &self.brake, environment: self.environment.as_ref() };
        // `previous_velocity` holds the velocities at the start of the step already:
        // the last pass of the previous step left them there.
        self.previous.save(&mut self.current);
        self.stepper.step(&fm, &mut self.state, self.dt, &mut self.current);
        self.step += 1;
        self.force_evaluations += self.stepper.evaluations_per_step() as u64;
        self.state.time = self.step as f64 * self.dt;
        // Energy integrals over the step: the work each force did in the scheme
        // (see metrics::energy).
        let (old, new) = (&self.previous, &self.current);
        let (v0, v1) = (&self.previous_velocity, &self.state.velocity);
        let q = 0.25 * self.dt;
        let belts = &self.model.belts;
        let mut belt_work = 0.0;
        for k in 0..belts.len() {
            let (a, b) = (belts.a[k] as usize, belts.b[k] as usize);
            let f = old.belt_vector[k] + new.belt_vector[k];
            belt_work += q * f.dot(v0[b] - v0[a] + v1[b] - v1[a]);
        }
        let mut brake = 0.0;
        for (m, f) in old.brake.iter().chain(new.brake.iter()) {
            brake -= q * f.dot(v0[*m] + v1[*m]);
        }
        let mut environment = 0.0;
        for (i, (f0, f1)) in old.environment_force.iter().zip(&new.environment_force).enumerate() {
            environment += q * (*f0 + *f1).dot(v0[i] + v1[i]);
        }
        // One pass over the nodes: the damping work, the centre of mass of the net
        // (for the effective distance), and the velocities kept for the next step.
        let (model, position) = (&self.model, &self.state.position);
        let n_net = model.net_node_count;
        let (damping, (net_mass, moment)) = crate::parallel::reduce_node_blocks_mut(
            model,
            &mut self.previous_velocity,
            |r, v0| {
                // The net's nodes first, with the centre of mass in the same loop (its
                // sums and the damping sum run side by side), then the tether's.
                let (mut d, mut m, mut p) = (0.0, 0.0, DVec3::ZERO);
                let split = n_net.clamp(r.start, r.end) - r.start;
                let (d0, d1, v1) = (&old.damping_force[r.clone()], &new.damping_force[r.clone()], &v1[r.clone()]);
                let (mass, x) = (&model.mass[r.clone()], &position[r]);
                for (i, v0) in v0.iter_mut().enumerate() {
                    d -= q * (d0[i] + d1[i]).dot(*v0 + v1[i]);
                    *v0 = v1[i];
                    if i < split {
                        m += mass[i];
                        p += x[i] * mass[i];
                    }
                }
                (d, (m, p))
            },
            |a, b| (a.0 + b.0, (a.1 .0 + b.1 .0, a.1 .1 + b.1 .1)),
        );
        let d = &mut self.dissipation;
        d.damping += damping;
        d.belt_work += belt_work;
        d.brake += brake;
        d.environment_work += environment;
        // The rest is serial: keep an idle worker awake for the next step's block pass.
        crate::parallel::keep_awake(self.model.schedule.is_parallel(), || self.commit_step(net_mass, moment))
    }

    /// The serial end of a step: the belts' history, the payout, the pilots' firing
    /// and the metrics feed.
    fn commit_step(&mut self, net_mass: f64, moment: DVec3) -> Result<(), SimError> {
        // Commit the belts' history.
        for (m, &e) in self.state.belt_max_elongation.iter_mut().zip(&self.current.belt_elongation) {
            *m = m.max(e);
        }
        // Pay out: release N while |r_NM| > l0.
        let mut released = false;
        if let Some(t) = &self.model.tether {
            loop {
                let r = self.state.payout.released;
                if r + 2 >= t.nodes.len() {
                    break; // N is the launcher end: the tether is fully out.
                }
                let link = t.links[r] as usize;
                if self.model.link_length(link, &self.state.position) <= t.segment_length {
                    break;
                }
                let n = t.nodes[r + 1] as usize;
                self.state.inverse_mass[n] = 1.0 / self.model.mass[n];
                self.state.payout.released += 1;
                released = true;
            }
        }
        // Fire the pilot masses whose delay has come: from rest to their launch velocity.
        for (k, &p) in self.model.pilots.iter().enumerate() {
            if self.state.inverse_mass[p] == 0.0
                && self.model.pilot_delay[k] > 0.0
                && self.state.time >= self.model.pilot_delay[k]
            {
                let v = self.model.launch_velocity_of(p);
                self.state.velocity[p] = v;
                self.previous_velocity[p] = v;
                self.state.inverse_mass[p] = 1.0 / self.model.mass[p];
                self.launched_energy += 0.5 * self.model.mass[p] * v.length_squared();
                released = true;
            }
        }
        if released {
            // The brake moves to the new M_N, a pilot mass moves: re-evaluate at the
            // same positions (no work is done).
            let fm = ForceModel { model: &self.model, brake: &self.brake, environment: self.environment.as_ref() };
            fm.evaluate(&self.state, self.state.time, &self.state.position, &self.state.velocity, &mut self.current);
            self.force_evaluations += 1;
        }
        let tensions = self.class_tensions();
        self.row_tension.raise(&tensions);
        self.flight_tension.raise(&tensions);
        let com = moment / net_mass;
        if !com.is_finite() {
            return Err(self.non_finite());
        }
        self.tracker.push(self.state.time, self.current.spread_area, com.z);
        Ok(())
    }

    fn non_finite(&self) -> SimError {
        let i = (0..self.model.node_count)
            .find(|&i| !self.state.position[i].is_finite() || !self.state.velocity[i].is_finite())
            .unwrap_or(0);
        SimError::NonFinite {
            time_s: self.state.time,
            element: self.model.kind(i).to_string(),
            dt_s: self.dt,
            suggested_dt_s: self.dt / 2.0,
        }
    }

    /// The energy budget at the committed state.
    pub fn energy(&self) -> EnergyBudget {
        let links = &self.model.links;
        let mut u = 0.0;
        for l in 0..links.len() {
            u += elastic_energy(
                self.model.link_length(l, &self.state.position),
                links.rest_length[l],
                links.stiffness[l],
            );
        }
        let mut ub = 0.0;
        let law = self.model.belt_params.law;
        for k in 0..self.model.belts.len() {
            ub += belt_elastic_energy(
                law,
                &belt_lengths(&self.model, k),
                self.current.belt_elongation[k],
                self.state.belt_max_elongation[k],
            );
        }
        let d = &self.dissipation;
        let mut b = EnergyBudget {
            initial_j: self.initial_energy,
            launched_j: self.launched_energy,
            kinetic_j: kinetic_energy(&self.state),
            elastic_threads_j: u,
            elastic_belts_j: ub,
            damping_j: d.damping,
            tearing_j: d.belt_work - ub,
            brake_j: d.brake,
            environment_work_j: d.environment_work,
            closure_rel: 0.0,
        };
        b.closure_rel = (b.accounted_j() - self.launched_energy) / self.initial_energy;
        b
    }

    fn belt_counts(&self) -> (usize, usize) {
        let (mut torn, mut broken) = (0, 0);
        for k in 0..self.model.belts.len() {
            match belt_status(&belt_lengths(&self.model, k), self.state.belt_max_elongation[k]) {
                BeltStatus::Torn => torn += 1,
                BeltStatus::Broken => broken += 1,
                BeltStatus::Intact => {}
            }
        }
        (torn, broken)
    }

    /// The time-series row at the committed state; resets the per-row tension maxima.
    fn record_row(&mut self) -> Result<Row, SimError> {
        let energy = self.energy();
        if !energy.kinetic_j.is_finite() {
            return Err(self.non_finite());
        }
        if energy.closure_rel.abs() > self.scenario.integrator.max_energy_error {
            let links = &self.model.links;
            let (worst, _) = (0..links.len()).fold((0, f64::MIN), |acc, l| {
                let strain = self.model.link_length(l, &self.state.position) / links.rest_length[l] - 1.0;
                if strain > acc.1 {
                    (l, strain)
                } else {
                    acc
                }
            });
            let element = format!(
                "{} segment {} between {} and {}",
                links.class[worst].name(),
                worst,
                self.model.kind(links.a[worst] as usize),
                self.model.kind(links.b[worst] as usize)
            );
            return Err(SimError::EnergyBudget {
                time_s: self.state.time,
                closure_rel: energy.closure_rel,
                bound: self.scenario.integrator.max_energy_error,
                element,
                suggested_dt_s: self.dt / 2.0,
            });
        }
        self.max_closure = self.max_closure.max(energy.closure_rel.abs());
        let com = centre_of_mass(&self.model, &self.state.position, &self.state.velocity);
        let (belts_torn, belts_broken) = self.belt_counts();
        let area = self.current.spread_area;
        let net_nodes = &self.state.position[..self.model.sheet_node_count()];
        let row = Row {
            t_s: self.state.time,
            spread_area_m2: area,
            hull_area_m2: hull_area(net_nodes),
            area_fraction: area / self.model.design_area,
            com,
            energy,
            released_length_m: self.state.released_length(&self.model),
            brake_force_n: self.current.brake.map_or(0.0, |(_, f)| f.length()),
            belts_torn,
            belts_broken,
            max_tension: self.row_tension,
        };
        self.row_tension = self.class_tensions();
        Ok(row)
    }

    /// Runs to the end with no observer.
    pub fn run(self) -> Result<RunOutput, SimError> {
        self.run_with(&mut ())
    }

    /// Runs to the end, showing each output row and snapshot to `observer`.
    pub fn run_with(mut self, observer: &mut dyn Observer) -> Result<RunOutput, SimError> {
        let mut next_snapshot = 0usize;
        loop {
            let is_row = self.step.is_multiple_of(self.steps_per_row) || self.is_finished();
            let snapshot = if self.snapshot_steps.get(next_snapshot) == Some(&self.step) {
                next_snapshot += 1;
                Some(next_snapshot - 1)
            } else {
                None
            };
            if is_row || snapshot.is_some() {
                let row = if is_row { Some(self.record_row()?) } else { None };
                let frame = Frame {
                    model: &self.model,
                    state: &self.state,
                    evaluation: &self.current,
                    row: row.as_ref(),
                    snapshot,
                    progress: self.step as f64 / self.total_steps as f64,
                };
                observer.frame(&frame);
                if let Some(r) = row {
                    self.series.rows.push(r);
                }
            }
            if self.is_finished() {
                break;
            }
            self.step()?;
        }
        Ok(RunOutput { summary: self.summary(), series: self.series })
    }

    /// The summary at the committed state.
    pub fn summary(&self) -> Summary {
        let spells = self.tracker.all_spells();
        let first = spells.first();
        let (peak_time_s, peak_area_m2) = self.tracker.first_peak.unwrap_or((0.0, 0.0));
        let (belts_torn, belts_broken) = self.belt_counts();
        Summary {
            peak_area_m2,
            peak_time_s,
            max_area_m2: self.tracker.max_area.1,
            max_area_time_s: self.tracker.max_area.0,
            effective_time_s: first.map_or(0.0, |s| s.end_s - s.start_s),
            effective_distance_m: first.map_or(0.0, |s| s.distance_m),
            effective_time_total_s: spells.iter().map(|s| s.end_s - s.start_s).sum(),
            effective_distance_total_m: spells.iter().map(|s| s.distance_m).sum(),
            spells,
            final_com: centre_of_mass(&self.model, &self.state.position, &self.state.velocity),
            max_tension_n: self.flight_tension,
            energy: self.energy(),
            max_closure_rel: self.max_closure,
            dt_s: self.dt,
            steps: self.step,
            force_evaluations: self.force_evaluations,
            integrator: self.stepper.name().to_string(),
            released_length_m: self.state.released_length(&self.model),
            belts_torn,
            belts_broken,
            nodes: self.model.node_count,
            segments: self.model.links.len(),
        }
    }
}

/// Kinetic energy of the free nodes, J.
fn kinetic_energy(state: &State) -> f64 {
    state
        .velocity
        .iter()
        .zip(&state.inverse_mass)
        .filter(|(_, &im)| im > 0.0)
        .map(|(v, &im)| 0.5 * v.length_squared() / im)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The energy budget takes the velocities at the start of a step from
    /// `previous_velocity`, which the budget pass of the step before fills. Anything
    /// that changes a velocity between steps (a pilot mass firing) must change it
    /// there too, or the next step's work integrals use a stale velocity.
    #[test]
    fn start_velocities_follow_the_state_through_a_pilot_firing() {
        let mut s = Scenario::default();
        s.duration = 0.02;
        s.pilots.delay = [0.01, 0.0, 0.0, 0.0];
        s.environment.kind = EnvironmentKind::Ground;
        let mut sim = Simulation::new(&s).unwrap();
        let p = sim.model.pilots[0];
        let mut fired = false;
        while !sim.is_finished() {
            sim.step().unwrap();
            fired |= sim.state.velocity[p] != DVec3::ZERO;
            assert_eq!(sim.previous_velocity, sim.state.velocity, "after step {}", sim.step);
        }
        assert!(fired, "the late pilot fired within the run");
    }
}
