//! Hydrodynamics and thrusters: the wrench that Rapier does not compute.
//!
//! **Added mass** is folded into the rigid body's mass and inertia (Stonefish's approach)
//! instead of being applied as `−M_A·ν̇` from the previous step's acceleration, which
//! oscillates. With the body origin at the centre of gravity, translational added mass that is
//! the same on the three axes (Girona 500: 49 kg) and diagonal rotational added mass, folding
//! is exact: the body-frame equations of a rigid body of mass `m + m_a` contain the added-mass
//! Coriolis terms `C_A(ν)ν` of Fossen's model, and for a current that is constant in the world
//! frame `M_A·ν̇_r = M_A·ν̇`. Anisotropic translational added mass is averaged to one scalar (the
//! Munk moment it would cause is then left out: see `docs/sim.md`).

use rapier3d_f64::math::{Rotation, Vector};

use crate::params::{ThrusterParams, VehicleParams, WaterParams};

/// A force at a point, both in the world frame.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PointForce {
    /// The force (N).
    pub force: Vector,
    /// Where it acts (m, world).
    pub point: Vector,
}

/// The hydrodynamic and restoring wrench on the vehicle for one step.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Wrench {
    /// Damping force at the centre of gravity (world, N).
    pub damping_force: Vector,
    /// Damping torque (world, N·m).
    pub damping_torque: Vector,
    /// Weight at the centre of gravity.
    pub weight: PointForce,
    /// Buoyancy at the centre of buoyancy.
    pub buoyancy: PointForce,
    /// Submerged fraction used (0 in air, 1 fully submerged).
    pub submerged: f64,
}

/// Submerged fraction of a sphere of radius `r` whose centre is at depth `depth` (NED z).
pub fn submerged_fraction(depth: f64, r: f64) -> f64 {
    if depth >= r {
        1.0
    } else if depth <= -r {
        0.0
    } else {
        let s = depth + r;
        (s * s * (3.0 * r - s) / (4.0 * r * r * r)).clamp(0.0, 1.0)
    }
}

/// The wrench for the vehicle at `position` (of its centre of gravity), `rotation` (body to
/// world), with world velocities `linvel`, `angvel`, in a `current` (world, m/s).
pub fn wrench(
    p: &VehicleParams,
    water: &WaterParams,
    position: Vector,
    rotation: Rotation,
    linvel: Vector,
    angvel: Vector,
    current: Vector,
) -> Wrench {
    let inv = rotation.inverse();
    let cb_world = position + rotation * Vector::from(p.centre_of_buoyancy);
    let submerged = submerged_fraction(cb_world.z, p.surface_radius);
    let v_r = inv * (linvel - current);
    let w = inv * angvel;
    let d = &p.linear_damping;
    let q = &p.quadratic_damping;
    let f_body = -Vector::new(
        d[0] * v_r.x + q[0] * v_r.x.abs() * v_r.x,
        d[1] * v_r.y + q[1] * v_r.y.abs() * v_r.y,
        d[2] * v_r.z + q[2] * v_r.z.abs() * v_r.z,
    ) * submerged;
    let t_body = -Vector::new(
        d[3] * w.x + q[3] * w.x.abs() * w.x,
        d[4] * w.y + q[4] * w.y.abs() * w.y,
        d[5] * w.z + q[5] * w.z.abs() * w.z,
    ) * submerged;
    // Crossing the surface: radiation damping on the world vertical.
    let surface = if submerged > 0.0 && submerged < 1.0 {
        Vector::new(0.0, 0.0, -p.surface_heave_damping * linvel.z)
    } else {
        Vector::ZERO
    };
    let g = water.gravity;
    let buoyancy = water.density * g * p.volume(water) * submerged;
    Wrench {
        damping_force: rotation * f_body + surface,
        damping_torque: rotation * t_body,
        weight: PointForce {
            force: Vector::new(0.0, 0.0, p.mass * g),
            point: position,
        },
        buoyancy: PointForce {
            force: Vector::new(0.0, 0.0, -buoyancy),
            point: cb_world,
        },
        submerged,
    }
}

/// A thruster's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Thruster {
    /// Its description.
    pub params: ThrusterParams,
    /// The command in [−1, 1] (saturated on input).
    pub command: f64,
    /// The thrust it produces now (N).
    pub thrust: f64,
    /// A failed thruster produces nothing.
    pub failed: bool,
}

impl Thruster {
    /// A thruster at rest.
    pub fn new(params: ThrusterParams) -> Self {
        Self {
            params,
            command: 0.0,
            thrust: 0.0,
            failed: false,
        }
    }

    /// Sets the command, saturated to [−1, 1] (NaN counts as 0).
    pub fn set_command(&mut self, cmd: f64) {
        self.command = if cmd.is_nan() {
            0.0
        } else {
            cmd.clamp(-1.0, 1.0)
        };
    }

    /// The steady thrust of the current command.
    pub fn target_thrust(&self) -> f64 {
        if self.failed {
            return 0.0;
        }
        let u = self.params.rpm_per_command * self.command;
        self.params.k * u.abs() * u
    }

    /// Advances the first-order thrust dynamics by `dt` (exact discretisation).
    pub fn advance(&mut self, dt: f64) {
        if self.failed {
            self.thrust = 0.0;
            return;
        }
        let target = self.target_thrust();
        let tau = self.params.time_constant;
        let alpha = if tau > 0.0 {
            1.0 - (-dt / tau).exp()
        } else {
            1.0
        };
        self.thrust += alpha * (target - self.thrust);
    }

    /// The force it applies now, in the world frame, and where.
    pub fn force(&self, position: Vector, rotation: Rotation) -> PointForce {
        PointForce {
            force: rotation * (Vector::from(self.params.direction) * self.thrust),
            point: position + rotation * Vector::from(self.params.position),
        }
    }
}
