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

use crate::forces::environment::{Environment, Vacuum};
use crate::forces::tear_belt::{belt_elastic_energy, belt_status, BeltStatus};
use crate::forces::thread::{elastic_energy, segment_tension};
use crate::forces::{Evaluation, ForceModel};
use crate::integrate::rk4::RungeKutta4;
use crate::integrate::verlet::VelocityVerlet;
use crate::integrate::{StepStart, TimeStepper};
use crate::lane::{Mask, Real, Vec3};
use crate::metrics::area::hull_area;
use crate::metrics::capture::{CaptureSummary, TargetSummary};
use crate::metrics::energy::EnergyBudget;
use crate::metrics::working::{Spell, WorkingTracker};
use crate::metrics::{centre_of_mass, CentreOfMass};
use crate::model::{LaneParams, Model, ThreadClass};
use crate::scenario::{ClosingTrigger, End, EnvironmentKind, IntegratorKind, Scenario, ScenarioError};
use crate::state::State;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A stop was asked ([`crate::stop`]: SIGINT or SIGTERM) before the run ended.
    #[error("interrupted by {} at t = {time_s:.6} s", crate::stop::signal_name(*signal))]
    Interrupted {
        /// The signal number.
        signal: i32,
        /// Simulated time, s.
        time_s: f64,
    },
    /// A position or velocity became NaN or infinite.
    #[error("the state became non-finite at t = {time_s:.6} s, first at {element}; the step {dt_s:.3e} s is too large (the model's stable step is {stable_dt_s:.3e} s at safety 1, the automatic step {auto_dt_s:.3e} s): try integrator.dt = {suggested_dt_s:.3e}, or integrator.dt = 0 for the automatic step")]
    NonFinite {
        /// Simulated time, s.
        time_s: f64,
        /// The first element found non-finite.
        element: String,
        /// The step in use, s.
        dt_s: f64,
        /// The model's stable step at safety 1 ([`Model::stable_step`]), s.
        stable_dt_s: f64,
        /// The automatic step at the scenario's safety (`integrator.dt = 0`), s.
        auto_dt_s: f64,
        /// A step to try, s: the automatic step, or half the step in use when that
        /// is already at or below the automatic step.
        suggested_dt_s: f64,
    },
    /// The energy budget stopped closing.
    #[error("the energy budget broke at t = {time_s:.6} s: closure error {closure_rel:.3e} of the initial energy exceeds integrator.max_energy_error = {bound:.3e}; most strained: {element}; the step is {dt_s:.3e} s (the model's stable step is {stable_dt_s:.3e} s at safety 1, the automatic step {auto_dt_s:.3e} s): try integrator.dt = {suggested_dt_s:.3e}, or integrator.dt = 0 for the automatic step")]
    EnergyBudget {
        /// Simulated time, s.
        time_s: f64,
        /// Closure error, relative.
        closure_rel: f64,
        /// The bound, relative.
        bound: f64,
        /// The most strained element.
        element: String,
        /// The step in use, s.
        dt_s: f64,
        /// The model's stable step at safety 1 ([`Model::stable_step`]), s.
        stable_dt_s: f64,
        /// The automatic step at the scenario's safety (`integrator.dt = 0`), s.
        auto_dt_s: f64,
        /// A step to try, s: the automatic step, or half the step in use when that
        /// is already at or below the automatic step.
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
    /// The target and its contact now (None without a target).
    #[serde(default)]
    pub capture: Option<CaptureRow>,
}

/// The target's part of a time-series row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaptureRow {
    /// Contacts (segments and lone nodes touching the target).
    pub contacts: usize,
    /// Nodes that carry a contact force.
    pub contact_nodes: usize,
    /// Magnitude of the resultant contact force on the target, N.
    pub contact_force_n: f64,
    /// Target's centre of mass, m.
    pub target_position: DVec3,
    /// Target's velocity, m/s.
    pub target_velocity: DVec3,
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
    /// Mass of the net's nodes and the pilot masses (the centre of mass's), kg.
    #[serde(default)]
    pub net_mass_kg: f64,
    /// The capture metrics (None without a target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capture: Option<CaptureSummary>,
    /// The target at the end (None without a target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetSummary>,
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

/// Running energy integrals (J), per lane.
#[derive(Clone, Copy, Debug)]
struct Dissipation<R> {
    damping: R,
    belt_work: R,
    brake: R,
    environment_work: R,
    contact: R,
    friction: R,
    closing: R,
}

/// The window over which the target's speed relative to the net is averaged for
/// `capture.captured`, s (the last half second of the flight).
pub const CO_MOVING_WINDOW_S: f64 = 0.5;

impl CaptureTracker {
    /// The mean speed of the sheet's centre of mass relative to the target over the
    /// last `window` seconds of the rows (or all of them, when shorter), m/s.
    fn relative_speed(&self, window: f64) -> Option<f64> {
        let &(t1, r1) = self.separation.last()?;
        let &(t0, r0) = self.separation.iter().rev().find(|(t, _)| *t <= t1 - window).or(self.separation.first())?;
        (t1 > t0).then(|| (r1 - r0).length() / (t1 - t0))
    }
}

/// What a flight's capture metrics follow from step to step.
#[derive(Clone, Debug, Default)]
struct CaptureTracker {
    /// The centre of mass of the net's sheet (mesh nodes and C, not the pilot
    /// masses, which swing about it) less the target's centre at each output row.
    separation: Vec<(f64, DVec3)>,
    /// A buffer for counting the nodes in contact.
    scratch: crate::forces::contact::NodeMarks,
    first_contact: Option<f64>,
    max_force: f64,
    max_nodes: usize,
    /// Largest speed of the net's centre of mass relative to the target over the
    /// output rows before the first contact (the approach speed), m/s.
    approach_speed: f64,
}

/// The parts of the force at the start of a step that the energy budget needs.
#[derive(Clone, Debug)]
struct PreviousForces<R: Real> {
    damping_force: Vec<R::V3>,
    belt_vector: Vec<R::V3>,
    brake: Vec<Option<(usize, DVec3)>>,
    environment_force: Vec<R::V3>,
    target: Vec<crate::forces::TargetForces>,
}

impl<R: Real> PreviousForces<R> {
    /// Buffers sized for a model.
    fn new(model: &Model) -> PreviousForces<R> {
        PreviousForces {
            damping_force: vec![R::V3::ZERO; model.node_count],
            belt_vector: Vec::new(),
            brake: vec![None; R::LANES],
            environment_force: Vec::new(),
            target: Vec::new(),
        }
    }
    /// Keeps the forces of `e`, the evaluation at the start of a step. The per-node
    /// arrays are swapped, not copied: every evaluation overwrites them whole.
    fn save(&mut self, e: &mut Evaluation<R>) {
        std::mem::swap(&mut self.damping_force, &mut e.damping_force);
        std::mem::swap(&mut self.environment_force, &mut e.environment_force);
        self.belt_vector.clone_from(&e.belt_vector);
        self.brake.clone_from(&e.brake);
        if !e.target.is_empty() {
            self.target.clone_from(&e.target);
        }
    }
}

/// A simulation in progress: one flight (`R = f64`), or a batch of flights that
/// share a topology, one per lane of `R` ([`crate::lane::F64x`]). Both run this
/// same code; a lane gives the same bits as its flight alone.
pub struct Simulation<R: Real = f64> {
    scenarios: Vec<Scenario>,
    model: Model,
    lanes: LaneParams<R>,
    environment: Box<dyn Environment<R>>,
    state: State<R>,
    current: Evaluation<R>,
    previous: PreviousForces<R>,
    stepper: Box<dyn TimeStepper<R>>,
    dt: f64,
    total_steps: u64,
    steps_per_row: u64,
    snapshot_steps: Vec<u64>,
    step: u64,
    initial_energy: R,
    launched_energy: R,
    dissipation: Dissipation<R>,
    trackers: Vec<WorkingTracker>,
    row_tension: Vec<ClassTensions>,
    flight_tension: Vec<ClassTensions>,
    series: Vec<TimeSeries>,
    max_closure: Vec<f64>,
    force_evaluations: Vec<u64>,
    /// The velocities at the start of the last step (the stepper's buffer for
    /// them), m/s.
    start_velocity: Vec<R::V3>,
    failed: Vec<Option<SimError>>,
    /// The step at which each lane's flight ended before its duration
    /// ([`crate::scenario::End::FirstSpell`]), and its summary then.
    ended_at: Vec<Option<u64>>,
    ended: Vec<Option<Summary>>,
    stop: crate::stop::Token,
    capture: Vec<CaptureTracker>,
}

/// The step and output cadence of a scenario, from its model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cadence {
    /// Time step, s.
    pub dt: f64,
    /// Steps between output rows.
    pub steps_per_row: u64,
    /// Steps of the whole run.
    pub total_steps: u64,
}

impl Cadence {
    /// The cadence of `scenario` flown on `model` (its own).
    ///
    /// With the contact every m steps (`contact.interval`), the rows and the end
    /// fall on states where it is evaluated, whose velocities have had both
    /// halves of its impulse: the steps of a row and of the run are multiples of
    /// m (rounded up).
    ///
    /// A count past what a `u64` holds (a step below 1e-18 s, an interval above
    /// 1e14 s at the reference step) stays at `u64::MAX`, a run that the estimate
    /// announces and that never ends: it wrapped to 0 steps with an even m, and
    /// the automatic step then grew past the stable step.
    pub fn of(scenario: &Scenario, model: &Model) -> Cadence {
        let interval = scenario.output.interval;
        let m = model.target.as_ref().map_or(1, |t| u64::from(t.interval));
        let whole = |n: u64| n.div_ceil(m).saturating_mul(m);
        let (dt, steps_per_row) = if scenario.integrator.dt > 0.0 {
            let dt = scenario.integrator.dt;
            (dt, whole(((interval / dt).round() as u64).max(1)))
        } else {
            // Shrink the automatic step so that it divides the output interval.
            let bound = model.stable_step(scenario.integrator.safety);
            let n = (interval / bound).ceil().max(1.0);
            if n < u64::MAX as f64 {
                let n = whole(n as u64);
                (interval / n as f64, n)
            } else {
                // Rows at the start and the end alone: the step is the bound.
                (bound, u64::MAX)
            }
        };
        let total_steps = whole((scenario.duration / dt - 1e-9).ceil().max(1.0) as u64);
        Cadence { dt, steps_per_row, total_steps }
    }
}

impl Simulation<f64> {
    /// Builds the model, the initial state and the stepper of a scenario.
    pub fn new(scenario: &Scenario) -> Result<Simulation, SimError> {
        Simulation::batch(std::slice::from_ref(scenario))
    }

    /// The committed state.
    pub fn state(&self) -> &State {
        &self.state
    }
    /// The evaluation at the committed state.
    pub fn evaluation(&self) -> &Evaluation {
        &self.current
    }
    /// The energy budget at the committed state.
    pub fn energy(&self) -> EnergyBudget {
        self.energies()[0]
    }
    /// The summary at the committed state.
    pub fn summary(&self) -> Summary {
        self.summary_of(0)
    }

    /// Runs to the end with no observer.
    pub fn run(self) -> Result<RunOutput, SimError> {
        self.run_with(&mut ())
    }

    /// Runs to the end, showing each output row and snapshot to `observer`.
    pub fn run_with(mut self, observer: &mut dyn Observer) -> Result<RunOutput, SimError> {
        self.drive(&mut |sim, is_row, snapshot| {
            let frame = Frame {
                model: &sim.model,
                state: &sim.state,
                evaluation: &sim.current,
                row: if is_row { sim.series[0].rows.last() } else { None },
                snapshot,
                progress: sim.step as f64 / sim.total_steps as f64,
            };
            observer.frame(&frame);
        });
        self.run_lanes().pop().expect("one lane")
    }
}

impl<R: Real> Simulation<R> {
    /// Builds a batch: one flight per lane, `scenarios.len() == R::LANES`. The
    /// flights must share a topology and a step ([`crate::batch::batch_key`]); only
    /// what [`LaneParams`] holds may differ.
    pub fn batch(scenarios: &[Scenario]) -> Result<Simulation<R>, SimError> {
        assert_eq!(scenarios.len(), R::LANES, "one scenario per lane");
        let models = scenarios.iter().map(Model::build).collect::<Result<Vec<_>, _>>()?;
        let scenario = &scenarios[0];
        assert!(
            R::LANES == 1 || !scenarios.iter().any(Scenario::has_capture),
            "a flight with a target or a closing mechanism flies alone"
        );
        let cadence = Cadence::of(scenario, &models[0]);
        if let Some(t) = &models[0].target {
            // Impulses every m steps stay clear of the threads' resonances while
            // m dt omega_max <= 1 (omega_max = 2 / thread_step).
            let limit = 0.5 * models[0].thread_step();
            let most = (limit / cadence.dt).floor().max(1.0);
            if f64::from(t.interval) > most {
                return Err(ScenarioError::OutOfRange {
                    key: "contact.interval".into(),
                    value: t.interval.to_string(),
                    allowed: format!(
                        "a whole number of steps from 1 to {most} with this net and step ({:.3e} s): \
                         the contact's impulses must come within 1 / omega_max = {:.3e} s of the fastest thread mode",
                        cadence.dt, limit
                    ),
                }
                .into());
            }
        }
        for (s, m) in scenarios.iter().zip(&models).skip(1) {
            assert_eq!(Cadence::of(s, m), cadence, "the flights of a batch share a step");
        }
        let lanes = LaneParams::<R>::gather(&models.iter().collect::<Vec<_>>());
        let model = models.into_iter().next().expect("one model per lane");
        let environment: Box<dyn Environment<R>> = match scenario.environment.kind {
            EnvironmentKind::Vacuum => Box::new(Vacuum),
            EnvironmentKind::Ground => Box::new(crate::forces::environment::Ground::from_scenario(scenario, &model)),
            EnvironmentKind::Orbit => Box::new(crate::forces::environment::Orbit::from_config(&scenario.environment)),
        };
        let stepper: Box<dyn TimeStepper<R>> = match scenario.integrator.kind {
            IntegratorKind::Verlet => Box::new(VelocityVerlet::<R>::default()),
            IntegratorKind::Rk4 => Box::new(RungeKutta4::<R>::default()),
        };
        let Cadence { dt, steps_per_row, total_steps } = cadence;
        let snaps = scenario.output.snapshots as u64;
        // Equal times to the nearest step; a flight of fewer steps than intervals
        // would repeat steps, and the run loop takes one snapshot a step, so each
        // step is kept once (a snapshot at every step, the last at the end).
        let mut snapshot_steps: Vec<u64> = (0..=u128::from(snaps))
            .map(|k| ((k * u128::from(total_steps) + u128::from(snaps / 2)) / u128::from(snaps)) as u64)
            .collect();
        snapshot_steps.dedup();
        let state = State::initial(&model, &lanes);
        let mut current = Evaluation::new(&model);
        {
            let fm = ForceModel {
                model: &model,
                lanes: &lanes,
                environment: environment.as_ref(),
                contact_weight: model.contact_weight(0),
            };
            fm.evaluate(&state, 0.0, &state.position, &state.velocity, &mut current);
        }
        // A target that overlaps the folded net at launch would start with the
        // penalty force of that depth, an energy the budget has no source for:
        // refused by the pose's key, with the deepest contact named.
        for (k, tf) in current.target.iter().enumerate() {
            let deepest = tf.contact.points.iter().max_by(|p, q| p.depth.total_cmp(&q.depth));
            if let Some(p) = deepest {
                let place = if p.a == p.b {
                    model.kind(p.a as usize).to_string()
                } else {
                    format!("the segment between {} and {}", model.kind(p.a as usize), model.kind(p.b as usize))
                };
                let t = &scenarios[k].target;
                return Err(ScenarioError::OutOfRange {
                    key: "target.position".into(),
                    value: format!("{:?}", t.position),
                    allowed: format!(
                        "a pose (with target.orientation and the size keys) whose body clears the folded net at \
                         launch: {place} starts {} m inside it, of {} in contact",
                        if p.depth >= 1e-3 { format!("{:.4}", p.depth) } else { format!("{:.3e}", p.depth) },
                        tf.contact.points.len()
                    ),
                }
                .into());
            }
        }
        // The launch energy of every pilot mass, whenever it fires.
        let mut initial_energy = R::splat(0.0);
        for &(i, v) in &lanes.launch_velocity {
            initial_energy += R::splat(0.5) * lanes.mass(&model, i as usize) * v.length_squared();
        }
        let mut launched_energy = kinetic_energy(&state);
        // A moving target brings its kinetic energy: it counts in E_0 from the start.
        if let Some(t) = &model.target {
            let k = R::splat(t.initial.kinetic_energy(&t.mass));
            initial_energy += k;
            launched_energy += k;
        }
        let ad = model.design_area;
        let trackers = scenarios
            .iter()
            .map(|s| WorkingTracker::new(s.metrics.effective_fraction * ad, s.metrics.opening_fraction * ad))
            .collect();
        let previous = PreviousForces::new(&model);
        let n = R::LANES;
        let zero = R::splat(0.0);
        let mut sim = Simulation {
            scenarios: scenarios.to_vec(),
            model,
            lanes,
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
            dissipation: Dissipation {
                damping: zero,
                belt_work: zero,
                brake: zero,
                environment_work: zero,
                contact: zero,
                friction: zero,
                closing: zero,
            },
            trackers,
            row_tension: vec![ClassTensions::default(); n],
            flight_tension: vec![ClassTensions::default(); n],
            series: vec![TimeSeries::default(); n],
            max_closure: vec![0.0; n],
            force_evaluations: vec![1; n],
            start_velocity: Vec::new(),
            failed: vec![None; n],
            ended_at: vec![None; n],
            ended: vec![None; n],
            stop: crate::stop::Token::default(),
            capture: vec![CaptureTracker::default(); n],
        };
        sim.start_velocity = sim.state.velocity.clone();
        let com = centre_of_mass::<R>(&sim.model, &sim.lanes, &sim.state.position, &sim.state.velocity);
        for k in 0..n {
            let tensions = sim.class_tensions(k);
            sim.row_tension[k] = tensions;
            sim.flight_tension[k] = tensions;
            sim.trackers[k].push(0.0, sim.current.spread_area.lane(k), com.position.z().lane(k));
        }
        sim.track_capture();
        Ok(sim)
    }

    /// Stops the run at the first step after `token` is asked to stop (as well as
    /// on the process-wide request, which every run obeys): it then ends with
    /// [`SimError::Interrupted`].
    pub fn with_stop(mut self, token: crate::stop::Token) -> Self {
        self.stop = token;
        self
    }

    /// The model (of lane 0; every lane shares its topology).
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// What differs between the lanes.
    pub fn lanes(&self) -> &LaneParams<R> {
        &self.lanes
    }
    /// The committed state of every lane.
    pub fn lane_state(&self) -> &State<R> {
        &self.state
    }
    /// The scenario the run was built from (lane 0's).
    pub fn scenario(&self) -> &Scenario {
        &self.scenarios[0]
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
    /// Whether the run has reached its duration, or every lane has failed or ended
    /// (`end = "first-spell"`).
    pub fn is_finished(&self) -> bool {
        self.step >= self.total_steps || (0..R::LANES).all(|k| self.failed[k].is_some() || self.ended_at[k].is_some())
    }
    /// The error of each lane that has failed.
    pub fn failures(&self) -> &[Option<SimError>] {
        &self.failed
    }
    fn all_failed(&self) -> bool {
        self.failed.iter().all(Option::is_some)
    }

    fn class_tensions(&self, k: usize) -> ClassTensions {
        let m = self.current.max_tension;
        ClassTensions {
            mesh: m[0].lane(k),
            edge: m[1].lane(k),
            diagonal: m[2].lane(k),
            riser: m[3].lane(k),
            tether: m[4].lane(k),
        }
    }

    /// Advances one step: integrate, account the energy, commit the history, pay
    /// out the tether, feed the metrics. A lane whose state turns non-finite fails
    /// alone; the step returns an error once every lane has failed.
    pub fn step(&mut self) -> Result<(), SimError> {
        let fm = ForceModel {
            model: &self.model,
            lanes: &self.lanes,
            environment: self.environment.as_ref(),
            contact_weight: self.model.contact_weight(self.step + 1),
        };
        self.previous.save(&mut self.current);
        // The stepper leaves the velocities at the start of the step in
        // `start_velocity` and takes the damping work and the net's centre of mass
        // in its last pass over the nodes.
        let start = StepStart { velocity: &mut self.start_velocity, damping_force: &self.previous.damping_force };
        let sums = self.stepper.step_with_sums(&fm, &mut self.state, self.dt, &mut self.current, start);
        self.step += 1;
        let evaluations = self.stepper.evaluations_per_step() as u64;
        for e in &mut self.force_evaluations {
            *e += evaluations;
        }
        self.state.time = self.step as f64 * self.dt;
        // Energy integrals over the step: the work each force did in the scheme
        // (see metrics::energy), from the velocities at the start of the step in
        // `start_velocity` and those at its end in the state. The contact's first.
        if !self.current.target.is_empty() {
            self.contact_work(0.25 * self.dt);
        }
        let (old, new) = (&self.previous, &self.current);
        let (v0, v1) = (&self.start_velocity, &self.state.velocity);
        let q = 0.25 * self.dt;
        let qr = R::splat(q);
        let belts = &self.model.belts;
        let mut belt_work = R::splat(0.0);
        for k in 0..belts.len() {
            let (a, b) = (belts.a[k] as usize, belts.b[k] as usize);
            let f = old.belt_vector[k] + new.belt_vector[k];
            belt_work += qr * f.dot(v0[b] - v0[a] + v1[b] - v1[a]);
        }
        // The brake acts on one node of each lane: its work lane by lane.
        let brake = R::from_fn(|k| {
            let mut brake = 0.0;
            for (m, f) in old.brake[k].iter().chain(new.brake[k].iter()) {
                brake -= q * f.dot(v0[*m].lane(k) + v1[*m].lane(k));
            }
            brake
        });
        let mut environment = R::splat(0.0);
        for (i, (f0, f1)) in old.environment_force.iter().zip(&new.environment_force).enumerate() {
            environment += qr * (*f0 + *f1).dot(v0[i] + v1[i]);
        }
        let (damping, net_mass, moment) = (sums.damping_work, sums.net_mass, sums.net_moment);
        let d = &mut self.dissipation;
        d.damping += damping;
        d.belt_work += belt_work;
        d.brake += brake;
        d.environment_work += environment;
        // The rest is serial: keep an idle worker awake for the next step's block pass.
        crate::parallel::keep_awake(self.model.schedule.is_parallel(), || self.commit_step(net_mass, moment));
        match self.failed.iter().find_map(Option::as_ref) {
            Some(e) if self.all_failed() => Err(e.clone()),
            _ => Ok(()),
        }
    }

    /// The work over the step of the contact's damping and friction on the nodes
    /// (the budget's sum over the contacts at both ends of the step) and on the
    /// target (its kicks' shares), and of the environment on the target.
    fn contact_work(&mut self, q: f64) {
        let (v0, v1) = (&self.start_velocity, &self.state.velocity);
        let (mut damping, mut friction, mut environment) =
            (self.dissipation.contact, self.dissipation.friction, self.dissipation.environment_work);
        for k in 0..R::LANES {
            let (mut wd, mut wf) = (0.0, 0.0);
            for tf in [&self.previous.target[k], &self.current.target[k]] {
                if tf.weight == 0.0 {
                    continue; // between two evaluations: the set did not act
                }
                let q = q * tf.weight; // the forces as they acted
                for c in &tf.contact.points {
                    let (a, b) = (c.a as usize, c.b as usize);
                    let va = v0[a].lane(k) + v1[a].lane(k);
                    let v = if a == b { va } else { va * (1.0 - c.s) + (v0[b].lane(k) + v1[b].lane(k)) * c.s };
                    wd += q * c.force.damping.dot(v);
                    wf += q * c.force.friction.dot(v);
                }
            }
            let w = self.state.target[k].work;
            damping.set_lane(k, damping.lane(k) - (wd + w[0]));
            friction.set_lane(k, friction.lane(k) - (wf + w[1]));
            environment.set_lane(k, environment.lane(k) + w[2]);
        }
        let d = &mut self.dissipation;
        (d.contact, d.friction, d.environment_work) = (damping, friction, environment);
    }

    /// Feeds the capture metrics from the evaluation at the committed state.
    fn track_capture(&mut self) {
        for (k, tf) in self.current.target.iter().enumerate() {
            if tf.weight == 0.0 {
                continue; // the last evaluation's set, taken already
            }
            let c = &mut self.capture[k];
            if !tf.contact.points.is_empty() && c.first_contact.is_none() {
                c.first_contact = Some(self.state.time);
            }
            c.max_force = c.max_force.max(tf.contact.body_force.total().length());
            // n points touch at most 2 n nodes: they are counted only where that
            // could raise the largest count.
            if 2 * tf.contact.points.len() > c.max_nodes {
                c.max_nodes = c.max_nodes.max(tf.contact.nodes_with(&mut c.scratch));
            }
        }
    }

    /// The drawstring: once its trigger and delay have passed, it shortens the edge
    /// lines' natural length at fixed positions; the jump of their elastic energy
    /// is the work it does. The edge lines' forces in the evaluation at the
    /// committed state are brought to the new length; nothing else changes.
    fn close(&mut self, k: usize) {
        let Some(c) = &self.model.closing else { return };
        let time = self.state.time;
        let start = match c.trigger {
            ClosingTrigger::Time => Some(c.delay),
            ClosingTrigger::Contact => self.capture[k].first_contact.map(|t| t + c.delay),
        };
        let Some(start) = start.filter(|&s| time >= s) else { return };
        let cs = &mut self.state.closing[k];
        cs.started.get_or_insert(start);
        let f = c.fraction(time - start);
        if f == cs.fraction {
            return;
        }
        cs.fraction = f;
        let links = &mut self.model.links;
        let (x, v, e) = (&self.state.position, &self.state.velocity, &mut self.current);
        let mut work = 0.0;
        for (&l, &l0) in c.links.iter().zip(&c.rest_length) {
            let l = l as usize;
            let (a, b) = (links.a[l] as usize, links.b[l] as usize);
            let (xa, xb, va, vb) = (x[a].lane(k), x[b].lane(k), v[a].lane(k), v[b].lane(k));
            let (old, new) = (links.rest_length[l], l0 * f);
            let length = (xb - xa).length();
            let (kl, cl) = (links.stiffness[l], links.damping[l]);
            work += elastic_energy(length, new, kl) - elastic_energy(length, old, kl);
            // Only these links' forces change: add the difference of their law at
            // the new and the old natural length (at the committed velocities).
            let t0 = segment_tension::<f64>(xa, xb, va, vb, old, kl, cl);
            let t1 = segment_tension::<f64>(xa, xb, va, vb, new, kl, cl);
            let df = t1.direction * t1.tension - t0.direction * t0.tension;
            let dd = t1.direction * t1.damping_tension - t0.direction * t0.damping_tension;
            for (i, sign) in [(a, 1.0), (b, -1.0)] {
                let (mut fi, mut di) = (e.force[i], e.damping_force[i]);
                fi.set_lane(k, fi.lane(k) + df * sign);
                di.set_lane(k, di.lane(k) + dd * sign);
                (e.force[i], e.damping_force[i]) = (fi, di);
            }
            let mut t = e.tension[l];
            t.set_lane(k, t.lane(k) + (t1.tension - t0.tension));
            e.tension[l] = t;
            let m = &mut e.max_tension[ThreadClass::Edge as usize];
            m.set_lane(k, m.lane(k).max(t.lane(k)));
            links.rest_length[l] = new;
        }
        let d = &mut self.dissipation.closing;
        d.set_lane(k, d.lane(k) + work);
    }

    /// The serial end of a step: the belts' history, the payout, the pilots' firing
    /// and the metrics feed, lane by lane where the lanes differ.
    fn commit_step(&mut self, net_mass: R, moment: R::V3) {
        self.track_capture();
        // Commit the belts' history.
        for (m, &e) in self.state.belt_max_elongation.iter_mut().zip(&self.current.belt_elongation) {
            *m = m.max(e);
        }
        let mut released = [false; 64];
        for (k, released) in released.iter_mut().enumerate().take(R::LANES) {
            if self.failed[k].is_some() || self.ended_at[k].is_some() {
                continue;
            }
            // Pay out: release N while |r_NM| > l0.
            if let Some(t) = &self.model.tether {
                loop {
                    let r = self.state.payout[k].released;
                    if r + 2 >= t.nodes.len() {
                        break; // N is the launcher end: the tether is fully out.
                    }
                    let link = t.links[r] as usize;
                    let (a, b) = (self.model.links.a[link] as usize, self.model.links.b[link] as usize);
                    let length = (self.state.position[b].lane(k) - self.state.position[a].lane(k)).length();
                    if length <= t.segment_length {
                        break;
                    }
                    let n = t.nodes[r + 1] as usize;
                    self.state.inverse_mass[n].set_lane(k, 1.0 / self.lanes.mass(&self.model, n).lane(k));
                    self.state.payout[k].released += 1;
                    *released = true;
                }
            }
            // Fire the pilot masses whose delay has come: from rest to their launch velocity.
            for (p, &node) in self.model.pilots.iter().enumerate() {
                let delay = self.lanes.pilot_delay[k][p];
                if self.state.inverse_mass[node].lane(k) == 0.0 && delay > 0.0 && self.state.time >= delay {
                    let v = self
                        .lanes
                        .launch_velocity
                        .iter()
                        .find(|(i, _)| *i as usize == node)
                        .map_or(DVec3::ZERO, |(_, v)| v.lane(k));
                    let m = self.lanes.mass(&self.model, node).lane(k);
                    self.state.velocity[node].set_lane(k, v);
                    self.state.inverse_mass[node].set_lane(k, 1.0 / m);
                    self.launched_energy.set_lane(k, self.launched_energy.lane(k) + 0.5 * m * v.length_squared());
                    *released = true;
                }
            }
            if self.model.closing.is_some() {
                self.close(k);
            }
        }
        let mask = lane_mask::<R>(&released);
        if mask.any() {
            // The brake moves to the new M_N, a pilot mass moves: re-evaluate at the
            // same positions (no work is done), in the lanes where that happened.
            let fm = ForceModel {
                model: &self.model,
                lanes: &self.lanes,
                environment: self.environment.as_ref(),
                contact_weight: self.model.contact_weight(self.step),
            };
            let (state, time) = (&self.state, self.state.time);
            if mask.all() {
                fm.evaluate(state, time, &state.position, &state.velocity, &mut self.current);
            } else {
                let mut e = self.current.clone();
                fm.evaluate(state, time, &state.position, &state.velocity, &mut e);
                self.current.take_lanes(mask, &e);
            }
            for (k, &r) in released.iter().enumerate().take(R::LANES) {
                self.force_evaluations[k] += r as u64;
            }
        }
        let com = moment / net_mass;
        let finite = com.is_finite();
        for k in 0..R::LANES {
            if self.failed[k].is_some() || self.ended_at[k].is_some() {
                continue;
            }
            if !finite.lane(k) {
                let e = self.non_finite(k);
                self.fail(k, e);
                continue;
            }
            let tensions = self.class_tensions(k);
            self.row_tension[k].raise(&tensions);
            self.flight_tension[k].raise(&tensions);
            self.trackers[k].push(self.state.time, self.current.spread_area.lane(k), com.z().lane(k));
            if self.scenarios[k].end == End::FirstSpell && self.trackers[k].first_spell_over() {
                self.ended_at[k] = Some(self.step);
            }
        }
    }

    /// Marks lane `k` failed with `error` and freezes it: folded, at rest and
    /// fixed, with no force, so that it takes no further part and its non-finite
    /// values cannot spread (every lane operation is lane-wise anyway).
    fn fail(&mut self, k: usize, error: SimError) {
        self.failed[k] = Some(error);
        self.freeze(k);
    }

    /// Freezes lane `k`: folded, at rest and fixed, with no force, so that it takes
    /// no further part and no value of it can turn non-finite.
    fn freeze(&mut self, k: usize) {
        let s = &mut self.state;
        for (i, p) in self.model.initial_position.iter().enumerate() {
            s.position[i].set_lane(k, *p);
            s.velocity[i].set_lane(k, DVec3::ZERO);
            s.inverse_mass[i].set_lane(k, 0.0);
        }
        // The nodes moved without a drift: no bound on their travel is known since.
        if let Some(t) = s.target.get_mut(k) {
            t.travel = f64::INFINITY;
        }
        for b in &mut s.belt_max_elongation {
            b.set_lane(k, 0.0);
        }
        let e = &mut self.current;
        for v in [&mut e.force, &mut e.damping_force, &mut e.environment_force, &mut e.belt_vector] {
            for x in v.iter_mut() {
                x.set_lane(k, DVec3::ZERO);
            }
        }
        e.brake[k] = None;
    }

    fn non_finite(&self, k: usize) -> SimError {
        let i = (0..self.model.node_count)
            .find(|&i| !self.state.position[i].lane(k).is_finite() || !self.state.velocity[i].lane(k).is_finite())
            .unwrap_or(0);
        let (stable_dt_s, auto_dt_s, suggested_dt_s) = self.step_hint(k);
        SimError::NonFinite {
            time_s: self.state.time,
            element: self.model.kind(i).to_string(),
            dt_s: self.dt,
            stable_dt_s,
            auto_dt_s,
            suggested_dt_s,
        }
    }

    /// The steps a blow-up of lane `k` names: the model's stable step at safety 1,
    /// the automatic step at the scenario's safety, and the step to try (the
    /// automatic step, or half the step in use when that is no larger). Only the
    /// messages use them.
    fn step_hint(&self, k: usize) -> (f64, f64, f64) {
        let scenario = &self.scenarios[k];
        let own = Model::build(scenario).ok();
        let model = own.as_ref().unwrap_or(&self.model);
        let stable = model.stable_step(1.0);
        let mut automatic = scenario.clone();
        automatic.integrator.dt = 0.0;
        let auto = Cadence::of(&automatic, model).dt;
        let suggested = if self.dt > auto { auto } else { self.dt / 2.0 };
        (stable, auto, suggested)
    }

    /// The energy budget of every lane at the committed state.
    pub fn energies(&self) -> Vec<EnergyBudget> {
        let links = &self.model.links;
        let position = &self.state.position;
        let mut u = R::splat(0.0);
        for l in 0..links.len() {
            let length = (position[links.b[l] as usize] - position[links.a[l] as usize]).length();
            u += elastic_energy(length, links.rest_length[l], links.stiffness[l]);
        }
        let mut ub = R::splat(0.0);
        let law = self.model.belt_params.law;
        for k in 0..self.model.belts.len() {
            ub += belt_elastic_energy(
                law,
                &self.lanes.belt(k),
                self.current.belt_elongation[k],
                self.state.belt_max_elongation[k],
            );
        }
        let kinetic = kinetic_energy(&self.state);
        let d = &self.dissipation;
        (0..R::LANES)
            .map(|k| {
                let launched = self.launched_energy.lane(k);
                let mut b = EnergyBudget {
                    initial_j: self.initial_energy.lane(k),
                    launched_j: launched,
                    kinetic_j: kinetic.lane(k),
                    elastic_threads_j: u.lane(k),
                    elastic_belts_j: ub.lane(k),
                    damping_j: d.damping.lane(k),
                    tearing_j: d.belt_work.lane(k) - ub.lane(k),
                    brake_j: d.brake.lane(k),
                    environment_work_j: d.environment_work.lane(k),
                    target_kinetic_j: self
                        .model
                        .target
                        .as_ref()
                        .map_or(0.0, |t| self.state.target[k].body.kinetic_energy(&t.mass)),
                    contact_elastic_j: self.current.target.get(k).map_or(0.0, |t| t.contact.elastic_energy),
                    contact_j: d.contact.lane(k),
                    friction_j: d.friction.lane(k),
                    closing_j: d.closing.lane(k),
                    closure_rel: 0.0,
                };
                b.closure_rel = (b.accounted_j() - launched) / b.initial_j;
                b
            })
            .collect()
    }

    fn belt_counts(&self, lane: usize) -> (usize, usize) {
        let (mut torn, mut broken) = (0, 0);
        for k in 0..self.model.belts.len() {
            let b = self.lanes.belt(k).lane(lane);
            match belt_status(&b, self.state.belt_max_elongation[k].lane(lane)) {
                BeltStatus::Torn => torn += 1,
                BeltStatus::Broken => broken += 1,
                BeltStatus::Intact => {}
            }
        }
        (torn, broken)
    }

    /// Records the time-series row at the committed state of every live lane (with
    /// `regular`, at a row step) or of the lanes ending now; a lane whose budget
    /// breaks or turns non-finite fails. Resets the per-row tension maxima.
    fn record_rows(&mut self, regular: bool) {
        let energies = self.energies();
        let com = centre_of_mass::<R>(&self.model, &self.lanes, &self.state.position, &self.state.velocity);
        for (k, energy) in energies.into_iter().enumerate() {
            let ending = self.ended_at[k] == Some(self.step);
            if self.failed[k].is_some() || self.ended[k].is_some() || !(regular || ending) {
                continue;
            }
            if let Some(t) = self.state.target.get(k) {
                let c = &mut self.capture[k];
                if c.first_contact.is_none() {
                    let v = (com.velocity.lane(k) - t.body.velocity).length();
                    c.approach_speed = c.approach_speed.max(v);
                }
                let (mut m, mut p) = (0.0, DVec3::ZERO);
                for i in 0..self.model.sheet_node_count() {
                    let mi = self.lanes.mass(&self.model, i).lane(k);
                    m += mi;
                    p += self.state.position[i].lane(k) * mi;
                }
                self.capture[k].separation.push((self.state.time, p / m - t.body.position));
            }
            match self.row(k, energy, com.lane::<R>(k)) {
                Ok(row) => {
                    self.series[k].rows.push(row);
                    self.row_tension[k] = self.class_tensions(k);
                }
                Err(e) => self.fail(k, e),
            }
        }
    }

    fn row(&mut self, k: usize, energy: EnergyBudget, com: CentreOfMass) -> Result<Row, SimError> {
        if !energy.kinetic_j.is_finite() {
            return Err(self.non_finite(k));
        }
        let bound = self.scenarios[k].integrator.max_energy_error;
        if energy.closure_rel.abs() > bound {
            let links = &self.model.links;
            let position = &self.state.position;
            let (worst, _) = (0..links.len()).fold((0, f64::MIN), |acc, l| {
                let length = (position[links.b[l] as usize].lane(k) - position[links.a[l] as usize].lane(k)).length();
                let strain = length / links.rest_length[l] - 1.0;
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
            let (stable_dt_s, auto_dt_s, suggested_dt_s) = self.step_hint(k);
            return Err(SimError::EnergyBudget {
                time_s: self.state.time,
                closure_rel: energy.closure_rel,
                bound,
                element,
                dt_s: self.dt,
                stable_dt_s,
                auto_dt_s,
                suggested_dt_s,
            });
        }
        self.max_closure[k] = self.max_closure[k].max(energy.closure_rel.abs());
        let (belts_torn, belts_broken) = self.belt_counts(k);
        let area = self.current.spread_area.lane(k);
        let net_nodes: Vec<DVec3> =
            self.state.position[..self.model.sheet_node_count()].iter().map(|p| p.lane(k)).collect();
        Ok(Row {
            t_s: self.state.time,
            spread_area_m2: area,
            hull_area_m2: hull_area(&net_nodes),
            area_fraction: area / self.model.design_area,
            com,
            energy,
            released_length_m: self.state.released_length(&self.model, k),
            brake_force_n: self.current.brake[k].map_or(0.0, |(_, f)| f.length()),
            belts_torn,
            belts_broken,
            max_tension: self.row_tension[k],
            capture: self.current.target.get(k).map(|t| CaptureRow {
                contacts: t.contact.points.len(),
                contact_nodes: t.contact.nodes(),
                contact_force_n: t.contact.body_force.total().length(),
                target_position: self.state.target[k].body.position,
                target_velocity: self.state.target[k].body.velocity,
            }),
        })
    }

    /// Runs every lane to the end (or to its failure) and returns each lane's
    /// output or error, in lane order.
    pub fn run_lanes(mut self) -> Vec<Result<RunOutput, SimError>> {
        if !self.is_finished() && !self.all_failed() {
            self.drive(&mut |_, _, _| ());
        }
        let summaries: Vec<Summary> = (0..R::LANES).map(|k| self.summary_of(k)).collect();
        let series = std::mem::take(&mut self.series);
        self.failed
            .into_iter()
            .zip(summaries.into_iter().zip(series))
            .map(|(failed, (summary, series))| match failed {
                Some(e) => Err(e),
                None => Ok(RunOutput { summary, series }),
            })
            .collect()
    }

    /// The run loop: records the rows and shows every output time to `frame`
    /// (with whether it is a row, and the snapshot index) until the end or until
    /// every lane has failed.
    fn drive(&mut self, frame: &mut dyn FnMut(&Self, bool, Option<usize>)) {
        let mut next_snapshot = 0usize;
        loop {
            let is_row = self.step.is_multiple_of(self.steps_per_row) || self.is_finished();
            let ending = (0..R::LANES).any(|k| self.ended_at[k] == Some(self.step) && self.ended[k].is_none());
            let snapshot = if self.snapshot_steps.get(next_snapshot) == Some(&self.step) {
                next_snapshot += 1;
                Some(next_snapshot - 1)
            } else {
                None
            };
            if is_row || ending {
                self.record_rows(is_row);
                // A lane that ends now keeps its summary and is frozen.
                for k in 0..R::LANES {
                    if self.ended_at[k] == Some(self.step) && self.ended[k].is_none() && self.failed[k].is_none() {
                        self.ended[k] = Some(self.compute_summary(k));
                        if !self.is_finished() {
                            self.freeze(k);
                        }
                    }
                }
                if self.all_failed() {
                    return;
                }
            }
            if is_row || snapshot.is_some() {
                frame(self, is_row, snapshot);
            }
            if self.is_finished() {
                return;
            }
            if let Some(signal) = self.stop.requested() {
                let time_s = self.state.time;
                for failed in self.failed.iter_mut().filter(|f| f.is_none()) {
                    *failed = Some(SimError::Interrupted { signal, time_s });
                }
                return;
            }
            if self.step().is_err() {
                return;
            }
        }
    }

    /// The summary of lane `k`: at the committed state, or at its end if its flight
    /// ended before the duration.
    pub fn summary_of(&self, k: usize) -> Summary {
        match &self.ended[k] {
            Some(s) => s.clone(),
            None => self.compute_summary(k),
        }
    }

    fn compute_summary(&self, k: usize) -> Summary {
        let tracker = &self.trackers[k];
        let spells = tracker.all_spells();
        let first = spells.first();
        let (peak_time_s, peak_area_m2) = tracker.first_peak.unwrap_or((0.0, 0.0));
        let (belts_torn, belts_broken) = self.belt_counts(k);
        let com = centre_of_mass::<R>(&self.model, &self.lanes, &self.state.position, &self.state.velocity);
        Summary {
            peak_area_m2,
            peak_time_s,
            max_area_m2: tracker.max_area.1,
            max_area_time_s: tracker.max_area.0,
            effective_time_s: first.map_or(0.0, |s| s.end_s - s.start_s),
            effective_distance_m: first.map_or(0.0, |s| s.distance_m),
            // From +0 (an empty f64 sum is -0, which the summary wrote as -0.0).
            effective_time_total_s: spells.iter().fold(0.0, |t, s| t + (s.end_s - s.start_s)),
            effective_distance_total_m: spells.iter().fold(0.0, |d, s| d + s.distance_m),
            spells,
            final_com: com.lane::<R>(k),
            max_tension_n: self.flight_tension[k],
            energy: self.energies()[k],
            max_closure_rel: self.max_closure[k],
            dt_s: self.dt,
            steps: self.step,
            force_evaluations: self.force_evaluations[k],
            integrator: self.stepper.name().to_string(),
            released_length_m: self.state.released_length(&self.model, k),
            belts_torn,
            belts_broken,
            nodes: self.model.node_count,
            segments: self.model.links.len(),
            net_mass_kg: (0..self.model.net_node_count).map(|i| self.lanes.mass(&self.model, i).lane(k)).sum(),
            capture: self.capture_summary(k, com.lane::<R>(k)),
            target: self.model.target.as_ref().map(|t| {
                let b = &self.state.target[k].body;
                TargetSummary {
                    final_position: b.position.to_array(),
                    final_velocity: b.velocity.to_array(),
                    final_angular_velocity: b.omega_body(&t.mass).to_array().map(f64::to_degrees),
                }
            }),
        }
    }

    /// The capture metrics of lane `k` at the committed state (metrics::capture).
    fn capture_summary(&self, k: usize, com: CentreOfMass) -> Option<CaptureSummary> {
        let t = self.model.target.as_ref()?;
        let c = &self.capture[k];
        let b = &self.state.target[k].body;
        let nodes: Vec<DVec3> = self.state.position[..self.model.net_node_count].iter().map(|p| p.lane(k)).collect();
        let samples: Vec<DVec3> = t.shape.samples().iter().map(|p| b.position + b.orientation * *p).collect();
        let inside = crate::metrics::capture::inside_hull(&nodes, &samples);
        let enclosed_fraction = inside.iter().filter(|&&i| i).count() as f64 / inside.len() as f64;
        let ring: Vec<DVec3> = self.model.perimeter.iter().map(|&i| self.state.position[i as usize].lane(k)).collect();
        let mouth_area_m2 = crate::metrics::capture::ring_area(&ring);
        let mouth_closure = (1.0 - mouth_area_m2 / self.model.design_area).clamp(0.0, 1.0);
        let relative_speed_m_s = c.relative_speed(CO_MOVING_WINDOW_S).unwrap_or((b.velocity - com.velocity).length());
        let enclosed = inside.iter().all(|&i| i);
        let co_moving = relative_speed_m_s <= 0.2 * c.approach_speed;
        Some(CaptureSummary {
            first_contact_s: c.first_contact,
            max_contact_force_n: c.max_force,
            max_contact_nodes: c.max_nodes,
            enclosed,
            enclosed_fraction,
            mouth_closure,
            mouth_area_m2,
            relative_speed_m_s,
            captured: enclosed && mouth_area_m2 < t.shape.smallest_section() && co_moving,
            quality: enclosed_fraction * mouth_closure,
        })
    }
}

/// The lane mask of `flags` (the first `R::LANES`).
fn lane_mask<R: Real>(flags: &[bool]) -> R::Mask {
    let mut m = R::Mask::splat(false);
    // A mask is built from comparisons: lane k is set where 1 > 0.
    let ones = R::from_fn(|k| if flags[k] { 1.0 } else { 0.0 });
    m = m | ones.gt(R::splat(0.0));
    m
}

/// Kinetic energy of the free nodes, J, per lane.
fn kinetic_energy<R: Real>(state: &State<R>) -> R {
    let zero = R::splat(0.0);
    let mut k = zero;
    for (v, &im) in state.velocity.iter().zip(&state.inverse_mass) {
        let free = im.gt(zero);
        if free.any() {
            k += R::select(free, R::splat(0.5) * v.length_squared() / im, zero);
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The energy budget takes the velocities at the start of a step from
    /// `start_velocity`, which the stepper fills. They must be the committed
    /// velocities the step started from, also after anything that changes a velocity
    /// between steps (a pilot mass firing), or the work integrals use a stale one.
    #[test]
    fn start_velocities_follow_the_state_through_a_pilot_firing() {
        let mut s = Scenario { duration: 0.02, ..Scenario::default() };
        s.pilots.delay = [0.01, 0.0, 0.0, 0.0];
        s.environment.kind = EnvironmentKind::Ground;
        let mut sim = Simulation::new(&s).unwrap();
        let p = sim.model.pilots[0];
        let mut fired = false;
        while !sim.is_finished() {
            let before = sim.state.velocity.clone();
            sim.step().unwrap();
            fired |= sim.state.velocity[p] != DVec3::ZERO;
            assert_eq!(sim.start_velocity, before, "step {}", sim.step);
        }
        assert!(fired, "the late pilot fired within the run");
    }

    /// Counts past a `u64`: `integrator.dt = 1e-320` with a target and
    /// `contact.interval = 2` wrapped the run's steps to 0 (the CLI wrote a flight
    /// of 0 steps and exit 0), and `output.interval = 1e300` grew the automatic step
    /// to 5.4e280 s. They stay at `u64::MAX` (a run the estimate announces) and at
    /// the stable step.
    #[test]
    fn step_counts_past_a_u64_stay_at_its_largest() {
        let mut s = Scenario::default();
        s.target.shape = crate::scenario::TargetShape::Sphere;
        s.contact.interval = 2;
        s.integrator.dt = 1e-320;
        let model = Model::build(&s).unwrap();
        let c = Cadence::of(&s, &model);
        assert_eq!((c.steps_per_row, c.total_steps), (u64::MAX, u64::MAX), "{c:?}");
        let sim = Simulation::new(&s).unwrap();
        assert_eq!(sim.total_steps(), u64::MAX);
        assert!(!sim.is_finished());

        let mut s = Scenario::default();
        s.output.interval = 1e300;
        let model = Model::build(&s).unwrap();
        let c = Cadence::of(&s, &model);
        assert!(c.dt <= model.stable_step(s.integrator.safety), "{c:?}");
        assert_eq!(c.total_steps, (s.duration / c.dt - 1e-9).ceil() as u64, "{c:?}");
        // The reference is as it was.
        let c = Cadence::of(&Scenario::default(), &model);
        assert_eq!((c.steps_per_row, c.total_steps), (1202, 601000), "{c:?}");
    }
}
