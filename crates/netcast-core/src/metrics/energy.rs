//! The energy budget.
//!
//! ```text
//! E_0 = K + U_threads + U_belts + D_damping + D_tearing + D_brake - W_environment
//! ```
//!
//! `K = sum m v^2 / 2` is the kinetic energy of the free nodes, `U_threads` the
//! elastic energy `k (l - l0)^2 / 2` of the taut threads, `U_belts` the recoverable
//! elastic energy of the belts, all state functions (J).
//!
//! The other terms are the work each non-conservative force does in the time
//! scheme, summed over the steps. Velocity Verlet changes the kinetic energy over a
//! step by exactly `dK = dt/4 sum_i (F_i,n + F_i,n+1) . (v_i,n + v_i,n+1)`, so this
//! same sum, restricted to one kind of force, is that force's share of `dK`:
//! - damping: the damping part `T_d = T - k (l - l0)` of every thread (it includes
//!   the clamp that stops a thread from pushing),
//! - tearing: the work done on the belts less their recoverable energy `U_belts`,
//! - brake: the work of the brake force on `M_N`, negated,
//! - environment: the work of the environment's forces, `W_environment`.
//!
//! With a target (docs/capture.md) the budget gains its kinetic energy `K_target`,
//! the contacts' elastic energy `U_contact = sum k delta^2 / 2` (state functions),
//! the work dissipated by the contact's damping and by its friction (their work on
//! the nodes by the same sum, on the target by the exact shares of its kicks,
//! [`crate::rigid::RigidBody::kick`]), and the work `W_closing` the drawstring
//! puts in: the jump of `U_threads` when it shortens the edge lines' natural
//! length at fixed positions. The target's initial kinetic energy counts in E_0.
//!
//! The fixed launcher node does no work, nor does a pilot mass held in the
//! launcher before it fires; firing puts in its launch energy, counted as
//! `launched` (E_0 once every pilot has fired). What is left, the closure error
//! `(K + U + D - W - launched) / E_0`, is the discrepancy between the work of the threads'
//! elastic forces and the change of their elastic energy: the integration error of
//! the conservative part. Under RK4 the same sums are a second-order estimate.
//! The dissipated terms themselves converge with the step (docs/validation.md).

use serde::{Deserialize, Serialize};

/// The energy budget at one time, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// The launch energy E_0: the kinetic energy of every pilot mass at firing, J.
    pub initial_j: f64,
    /// Launch energy put in so far (E_0 once every pilot mass has fired), J.
    pub launched_j: f64,
    /// Kinetic energy, J.
    pub kinetic_j: f64,
    /// Elastic energy in the threads, J.
    pub elastic_threads_j: f64,
    /// Recoverable elastic energy in the belts, J.
    pub elastic_belts_j: f64,
    /// Dissipated by thread damping, J.
    pub damping_j: f64,
    /// Absorbed by tearing the belts, J.
    pub tearing_j: f64,
    /// Dissipated by the tether brake, J.
    pub brake_j: f64,
    /// Work done on the net by the environment, J.
    pub environment_work_j: f64,
    /// Kinetic energy of the target, translational and rotational, J (0 without one).
    #[serde(default)]
    pub target_kinetic_j: f64,
    /// Elastic energy of the contacts with the target, J.
    #[serde(default)]
    pub contact_elastic_j: f64,
    /// Dissipated by the contact's damping, J.
    #[serde(default)]
    pub contact_j: f64,
    /// Dissipated by the contact's friction, J.
    #[serde(default)]
    pub friction_j: f64,
    /// Work done on the net by the closing mechanism (the drawstring's winch), J.
    #[serde(default)]
    pub closing_j: f64,
    /// Closure error relative to E_0: (K + U + D - W - launched) / E_0.
    pub closure_rel: f64,
}

impl EnergyBudget {
    /// Sum of the stored and dissipated terms less the environment's work, J.
    pub fn accounted_j(&self) -> f64 {
        let net = self.kinetic_j
            + self.elastic_threads_j
            + self.elastic_belts_j
            + self.damping_j
            + self.tearing_j
            + self.brake_j
            - self.environment_work_j;
        // Without a target and a closing mechanism the terms below are +0, which
        // leaves the sum's bits as they were.
        net + self.target_kinetic_j + self.contact_elastic_j + self.contact_j + self.friction_j - self.closing_j
    }
}
