//! The rigid target body: six degrees of freedom, integrated with the net's velocity
//! Verlet and, for its rotation, the symmetric splitting of the free rigid body of
//! Dullweber, Leimkuhler and McLachlan (J. Chem. Phys. 107, 5840, 1997).
//!
//! The state is the centre of mass `X` (m), its velocity `V` (m/s), the orientation
//! `Q` (a unit quaternion, body to world) and the angular momentum in body axes
//! `pi` (kg m^2/s), with the principal moments of inertia `I` (kg m^2) on the body
//! axes. A step of length `h` under a force `F` and a torque `tau` (world frame) is
//!
//! ```text
//! V  += F h / (2 M),        pi += Q^T tau h / 2                (kick)
//! X  += V h,                free rotation over h                (drift)
//! ... forces at the new pose ...
//! V  += F' h / (2 M),       pi += Q'^T tau' h / 2               (kick)
//! ```
//!
//! The free rotation splits the kinetic energy `T = sum pi_i^2 / (2 I_i)` into its
//! three terms, each of which is a rotation about one body axis with a constant
//! rate, solved exactly: `R1(h/2) R2(h/2) R3(h) R2(h/2) R1(h/2)`. Each sub-flow
//! turns `pi` by `-theta` and `Q` by `+theta` about body axis `i`
//! (`theta = h pi_i / I_i`), so the world angular momentum `Q pi` is kept to
//! rounding; the splitting is symplectic and time-reversible, so the energy error
//! is bounded, of order `h^2`, with no drift. The translation is velocity Verlet.

use glam::{DQuat, DVec3};

/// The kinematic state of the rigid body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBody {
    /// Centre of mass, m.
    pub position: DVec3,
    /// Velocity of the centre of mass, m/s.
    pub velocity: DVec3,
    /// Orientation, body to world (unit quaternion).
    pub orientation: DQuat,
    /// Angular momentum in body axes, kg m^2/s.
    pub momentum_body: DVec3,
}

/// Mass properties of the rigid body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Mass M, kg.
    pub mass: f64,
    /// Principal moments of inertia on the body axes, kg m^2.
    pub inertia: DVec3,
}

impl RigidBody {
    /// Angular velocity in body axes, rad/s.
    pub fn omega_body(&self, m: &MassProperties) -> DVec3 {
        self.momentum_body / m.inertia
    }
    /// Angular velocity in the world frame, rad/s.
    pub fn omega_world(&self, m: &MassProperties) -> DVec3 {
        self.orientation * self.omega_body(m)
    }
    /// Angular momentum about the centre of mass in the world frame, kg m^2/s.
    pub fn angular_momentum(&self) -> DVec3 {
        self.orientation * self.momentum_body
    }
    /// Translational kinetic energy, J.
    pub fn translational_energy(&self, m: &MassProperties) -> f64 {
        0.5 * m.mass * self.velocity.length_squared()
    }
    /// Rotational kinetic energy, J.
    pub fn rotational_energy(&self, m: &MassProperties) -> f64 {
        0.5 * self.momentum_body.dot(self.momentum_body / m.inertia)
    }
    /// Kinetic energy, J.
    pub fn kinetic_energy(&self, m: &MassProperties) -> f64 {
        self.translational_energy(m) + self.rotational_energy(m)
    }
    /// Velocity of the material point at `p` (world, m), m/s.
    pub fn point_velocity(&self, m: &MassProperties, p: DVec3) -> DVec3 {
        self.velocity + self.omega_world(m).cross(p - self.position)
    }

    /// A kick of `h` seconds by force `force` (N) and torque `torque` (N m, world,
    /// about the centre of mass). Returns the change of the kinetic energy split as
    /// the kick's own parts: for each `(force_part, torque_part)` of `parts`, its
    /// exact share `V_mid . F_part h / 2 + omega_mid . tau_part h / 2`, with the
    /// mean velocities of before and after (their sum is the exact change of the
    /// kinetic energy over the kick).
    pub fn kick<const P: usize>(
        &mut self,
        m: &MassProperties,
        h: f64,
        force: DVec3,
        torque: DVec3,
        parts: [(DVec3, DVec3); P],
    ) -> [f64; P] {
        let v0 = self.velocity;
        let w0 = self.omega_body(m);
        self.velocity += force * (h / m.mass);
        let inv = self.orientation.inverse();
        self.momentum_body += (inv * torque) * h;
        let (vm, wm) = ((v0 + self.velocity) * 0.5, (w0 + self.omega_body(m)) * 0.5);
        parts.map(|(f, t)| vm.dot(f) * h + wm.dot(inv * t) * h)
    }

    /// The drift of `h` seconds: the centre of mass moves with its velocity, and the
    /// body turns freely (the splitting of the module's documentation).
    pub fn drift(&mut self, m: &MassProperties, h: f64) {
        self.position += self.velocity * h;
        self.free_rotation(m, h);
    }

    /// The free rotation over `h` seconds: `R1(h/2) R2(h/2) R3(h) R2(h/2) R1(h/2)`.
    pub fn free_rotation(&mut self, m: &MassProperties, h: f64) {
        for (axis, frac) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            self.rotate_about(m, axis, frac * h);
        }
        self.orientation = self.orientation.normalize();
    }

    /// The exact flow of `pi_i^2 / (2 I_i)` over `h`: a turn by `theta = h pi_i / I_i`
    /// about body axis `i`.
    fn rotate_about(&mut self, m: &MassProperties, i: usize, h: f64) {
        let theta = h * self.momentum_body[i] / m.inertia[i];
        let (s, c) = theta.sin_cos();
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let (pj, pk) = (self.momentum_body[j], self.momentum_body[k]);
        // pi turns by -theta about axis i.
        self.momentum_body[j] = c * pj + s * pk;
        self.momentum_body[k] = -s * pj + c * pk;
        let axis = [DVec3::X, DVec3::Y, DVec3::Z][i];
        self.orientation *= DQuat::from_axis_angle(axis, theta);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sub-flow keeps the world angular momentum: pi turns one way, Q the other.
    #[test]
    fn a_sub_rotation_keeps_the_world_angular_momentum() {
        let m = MassProperties { mass: 2.0, inertia: DVec3::new(1.0, 2.0, 3.0) };
        let mut b = RigidBody {
            position: DVec3::ZERO,
            velocity: DVec3::ZERO,
            orientation: DQuat::from_rotation_y(0.3),
            momentum_body: DVec3::new(0.4, 1.0, -0.7),
        };
        let l0 = b.angular_momentum();
        for i in 0..3 {
            b.rotate_about(&m, i, 0.37);
        }
        assert!((b.angular_momentum() - l0).length() < 1e-14);
    }
}
