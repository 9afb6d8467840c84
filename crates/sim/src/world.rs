//! The simulated world: Rapier bodies, the hydrodynamic wrench every step, thrusters.

use rapier3d_f64::glamx::EulerRot;
use rapier3d_f64::math::{Rotation, Vector};
use rapier3d_f64::prelude::*;

use crate::Error;
use crate::arm::{Arm, ArmParams};
use crate::grasp::{Gripper, JawParams, Object, ObjectParams};
use crate::hydro::{Thruster, Wrench, wrench};
use crate::params::{VehicleParams, WaterParams};

/// What the run needs besides the vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldConfig {
    /// Physics steps per second.
    pub rate_hz: f64,
    /// Depth of the seabed (m, NED z), if there is one.
    pub seabed_depth: Option<f64>,
    /// Water current (world, m/s).
    pub current: [f64; 3],
    /// Initial position of the vehicle's centre of gravity (NED, m).
    pub position: [f64; 3],
    /// Initial roll, pitch, yaw (rad; ZYX).
    pub rpy: [f64; 3],
    /// The manipulator, if the vehicle carries one.
    pub arm: Option<ArmParams>,
    /// Rapier solver iterations (substeps) per step. Each one refactors the arm multibody's
    /// mass matrix, which is most of a step's cost; 1 holds joints, limits and contacts at
    /// these step sizes (every validation and arm test passes with it).
    pub solver_iterations: usize,
    /// The jaws on the arm's wrist (only with an arm).
    pub jaws: Option<JawParams>,
    /// The object lying on the seabed (needs a seabed).
    pub object: Option<ObjectParams>,
    /// Fixed obstacles (boxes).
    pub obstacles: Vec<Obstacle>,
}

/// A fixed box in the world (a rock, a wreck's part).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Its centre (NED, m).
    pub position: [f64; 3],
    /// Length, width, height (m).
    pub size: [f64; 3],
    /// Heading (rad).
    #[serde(default)]
    pub yaw: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            rate_hz: 500.0,
            seabed_depth: None,
            current: [0.0; 3],
            position: [0.0, 0.0, 10.0],
            rpy: [0.0; 3],
            arm: None,
            solver_iterations: 1,
            jaws: None,
            object: None,
            obstacles: Vec::new(),
        }
    }
}

/// The vehicle's ground truth (what the simulator knows and the architectures never read).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct VehicleTruth {
    /// Position of the centre of gravity (NED, m).
    pub position: [f64; 3],
    /// Orientation, body to world (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Roll, pitch, yaw (rad, ZYX).
    pub rpy: [f64; 3],
    /// Velocity in the body frame (u, v, w; m/s).
    pub body_velocity: [f64; 3],
    /// Angular velocity in the body frame (p, q, r; rad/s).
    pub body_rates: [f64; 3],
    /// Velocity in the world frame (m/s).
    pub world_velocity: [f64; 3],
    /// Submerged fraction (1 under water).
    pub submerged: f64,
}

/// A simulated world with one vehicle.
pub struct Sim {
    world: PhysicsWorld,
    vehicle: RigidBodyHandle,
    params: VehicleParams,
    water: WaterParams,
    thrusters: Vec<Thruster>,
    current: Vector,
    dt: f64,
    steps: u64,
    last: Option<Wrench>,
    arm: Option<Arm>,
    gripper: Option<Gripper>,
    object: Option<Object>,
}

impl std::fmt::Debug for Sim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sim")
            .field("steps", &self.steps)
            .field("dt", &self.dt)
            .finish_non_exhaustive()
    }
}

fn rotation_from_rpy(rpy: [f64; 3]) -> Rotation {
    Rotation::from_euler(EulerRot::ZYX, rpy[2], rpy[1], rpy[0])
}

impl Sim {
    /// A world with `params`' vehicle.
    pub fn new(
        params: VehicleParams,
        water: WaterParams,
        config: &WorldConfig,
    ) -> Result<Self, Error> {
        params.validate()?;
        if !(config.rate_hz.is_finite() && config.rate_hz >= 10.0 && config.rate_hz <= 100_000.0) {
            return Err(Error::Params {
                field: "rate_hz".into(),
                why: format!("{} is not a physics rate in 10..=100000 Hz", config.rate_hz),
            });
        }
        let dt = 1.0 / config.rate_hz;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO; // weight and buoyancy are applied explicitly
        world.integration_parameters.dt = dt;
        world.integration_parameters.num_solver_iterations = config.solver_iterations.max(1);
        // Recycling keeps contact points up to 5 cm stale: fingers closing on an object by a
        // centimetre would press against where it was. Contacts are few here; update them.
        world.integration_parameters.contact_recycling = false;

        let a = &params.added_mass;
        let m_a = (a[0] + a[1] + a[2]) / 3.0;
        let mass = params.mass + m_a;
        let inertia = Vector::new(
            params.inertia[0] + a[3],
            params.inertia[1] + a[4],
            params.inertia[2] + a[5],
        );
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::from(config.position))
            .rotation(rotation_from_rpy(config.rpy).to_scaled_axis())
            .additional_mass_properties(MassProperties::new(Vector::ZERO, mass, inertia))
            .can_sleep(false);
        let h = params.hull_half_extents;
        let hull = ColliderBuilder::cuboid(h[0], h[1], h[2])
            .density(0.0)
            .friction(0.5)
            .collision_groups(crate::groups::hull());
        let (vehicle, _) = world.insert(body, hull);
        if let Some(depth) = config.seabed_depth {
            world.insert(
                RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, depth + 1.0)),
                ColliderBuilder::cuboid(5000.0, 5000.0, 1.0)
                    .friction(0.8)
                    .collision_groups(crate::groups::world()),
            );
        }
        for (i, o) in config.obstacles.iter().enumerate() {
            let ok = o
                .position
                .iter()
                .chain(&o.size)
                .chain([&o.yaw])
                .all(|x| x.is_finite())
                && o.size.iter().all(|&x| x > 0.0);
            if !ok {
                return Err(Error::Params {
                    field: format!("obstacles[{i}]"),
                    why: "needs a finite position and yaw and a positive size".into(),
                });
            }
            world.insert(
                RigidBodyBuilder::fixed().pose(Pose::from_parts(
                    Vector::from(o.position),
                    Rotation::from_rotation_z(o.yaw),
                )),
                ColliderBuilder::cuboid(o.size[0] / 2.0, o.size[1] / 2.0, o.size[2] / 2.0)
                    .friction(0.8)
                    .collision_groups(crate::groups::world()),
            );
        }
        let thrusters = params
            .thrusters
            .iter()
            .cloned()
            .map(Thruster::new)
            .collect();
        let arm = match &config.arm {
            Some(a) => Some(Arm::build(a.clone(), &mut world, vehicle)?),
            None => None,
        };
        let gripper = match (&config.jaws, &arm) {
            (Some(j), Some(a)) => {
                let wrist = *a.links.last().ok_or_else(|| Error::Params {
                    field: "arm".into(),
                    why: "has no links for the jaws".into(),
                })?;
                Some(Gripper::build(j.clone(), &mut world, wrist)?)
            }
            (Some(_), None) => {
                return Err(Error::Params {
                    field: "jaws".into(),
                    why: "need an arm".into(),
                });
            }
            (None, _) => None,
        };
        let object = match (&config.object, config.seabed_depth) {
            (Some(o), Some(depth)) => Some(Object::build(o.clone(), &mut world, depth)?),
            (Some(_), None) => {
                return Err(Error::Params {
                    field: "object".into(),
                    why: "needs a seabed to lie on".into(),
                });
            }
            (None, _) => None,
        };
        Ok(Self {
            world,
            vehicle,
            params,
            water,
            thrusters,
            current: Vector::from(config.current),
            dt,
            steps: 0,
            last: None,
            arm,
            gripper,
            object,
        })
    }

    /// The physics step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time (ns).
    pub fn time_ns(&self) -> u64 {
        (self.steps as f64 * self.dt * 1e9).round() as u64
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The vehicle description.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Thruster commands in [−1, 1], in the order of the description (saturated).
    pub fn set_thrusters(&mut self, commands: &[f64]) -> Result<(), Error> {
        if commands.len() != self.thrusters.len() {
            return Err(Error::Params {
                field: "thruster commands".into(),
                why: format!(
                    "{} commands for {} thrusters",
                    commands.len(),
                    self.thrusters.len()
                ),
            });
        }
        for (t, &c) in self.thrusters.iter_mut().zip(commands) {
            t.set_command(c);
        }
        Ok(())
    }

    /// Fails (or repairs) thruster `i`.
    pub fn set_thruster_failed(&mut self, i: usize, failed: bool) {
        if let Some(t) = self.thrusters.get_mut(i) {
            t.failed = failed;
        }
    }

    /// The thrusters.
    pub fn thrusters(&self) -> &[Thruster] {
        &self.thrusters
    }

    /// Sets the water current (world, m/s).
    pub fn set_current(&mut self, current: [f64; 3]) {
        self.current = Vector::from(current);
    }

    /// Places the vehicle (tests: initial conditions).
    pub fn set_vehicle(
        &mut self,
        position: [f64; 3],
        rpy: [f64; 3],
        body_velocity: [f64; 3],
        body_rates: [f64; 3],
    ) {
        let rotation = rotation_from_rpy(rpy);
        let b = &mut self.world.bodies[self.vehicle];
        b.set_position(Pose::from_parts(Vector::from(position), rotation), true);
        b.set_linvel(rotation * Vector::from(body_velocity), true);
        b.set_angvel(rotation * Vector::from(body_rates), true);
    }

    /// One physics step: thrusters, the hydrodynamic wrench of the current state, Rapier.
    pub fn step(&mut self) {
        let dt = self.dt;
        for t in &mut self.thrusters {
            t.advance(dt);
        }
        let b = &self.world.bodies[self.vehicle];
        let (position, rotation) = (b.translation(), *b.rotation());
        let w = wrench(
            &self.params,
            &self.water,
            position,
            rotation,
            b.linvel(),
            b.angvel(),
            self.current,
        );
        let forces: Vec<_> = self
            .thrusters
            .iter()
            .map(|t| t.force(position, rotation))
            .collect();
        let b = &mut self.world.bodies[self.vehicle];
        b.reset_forces(true);
        b.reset_torques(true);
        b.add_force(w.damping_force, true);
        b.add_torque(w.damping_torque, true);
        for f in [w.weight, w.buoyancy].iter().chain(&forces) {
            b.add_force_at_point(f.force, f.point, true);
        }
        self.last = Some(w);
        if let Some(arm) = &self.arm {
            for &l in &arm.links {
                let b = &mut self.world.bodies[l];
                b.reset_forces(true);
                b.reset_torques(true);
            }
            arm.apply(&mut self.world);
            arm.drag(&mut self.world, self.current);
        }
        if let Some(o) = &self.object {
            o.forces(
                &mut self.world,
                self.current,
                self.water.density,
                self.water.gravity,
            );
        }
        if let Some(g) = &mut self.gripper {
            for &f in &g.fingers {
                let b = &mut self.world.bodies[f];
                b.reset_forces(true);
                b.reset_torques(true);
            }
            g.update(&mut self.world, self.object.as_ref(), self.dt);
        }
        self.world.step();
        self.steps += 1;
    }

    /// Runs `seconds` of simulated time.
    pub fn run_for(&mut self, seconds: f64) {
        let n = (seconds / self.dt).round() as u64;
        for _ in 0..n {
            self.step();
        }
    }

    /// The arm, if there is one.
    pub fn arm(&self) -> Option<&Arm> {
        self.arm.as_ref()
    }

    /// Joint velocity commands (rad/s; see [`Arm::set_velocities`]).
    pub fn set_arm_velocities(&mut self, speeds: &[f64]) -> Result<(), Error> {
        match &mut self.arm {
            Some(arm) => arm.set_velocities(speeds),
            None => Err(Error::Params {
                field: "arm".into(),
                why: "this vehicle has no arm".into(),
            }),
        }
    }

    /// Joint angles (rad), empty without an arm.
    pub fn arm_angles(&self) -> Vec<f64> {
        self.arm
            .as_ref()
            .map_or_else(Vec::new, |a| a.angles(&self.world))
    }

    /// The tool frame's pose in the world (NED), if there is an arm.
    pub fn tool_pose(&self) -> Option<Pose> {
        self.arm.as_ref().map(|a| a.tool_pose(&self.world))
    }

    /// Range from the vehicle's centre along its body z (down) to the seabed, an obstacle or
    /// the object, up to `max` m: what an echo sounder under the hull measures.
    pub fn range_below(&self, max: f64) -> Option<f64> {
        let b = &self.world.bodies[self.vehicle];
        let ray = Ray::new(b.translation(), *b.rotation() * Vector::Z);
        let filter = QueryFilter::new()
            .groups(InteractionGroups::new(
                Group::ALL,
                crate::groups::WORLD,
                InteractionTestMode::And,
            ))
            .exclude_rigid_body(self.vehicle);
        self.world
            .cast_ray(&ray, max, true, filter)
            .map(|(_, toi)| toi)
    }

    /// Arm links and fingers touching the world (seabed, obstacles, the object): (which
    /// part, how far in, m — negative is penetration). A diagnostic, and what a collision
    /// monitor would watch.
    pub fn arm_contacts(&self) -> Vec<(String, f64)> {
        let mut parts: Vec<(String, RigidBodyHandle)> = Vec::new();
        if let Some(a) = &self.arm {
            for (i, &l) in a.links.iter().enumerate() {
                parts.push((format!("link {i}"), l));
            }
        }
        if let Some(g) = &self.gripper {
            for (i, &f) in g.fingers.iter().enumerate() {
                parts.push((format!("finger {i}"), f));
            }
        }
        let mut out = Vec::new();
        for (name, body) in parts {
            for &c in self.world.bodies[body].colliders() {
                for pair in self.world.narrow_phase.contact_pairs_with(c) {
                    let other = if pair.collider1 == c {
                        pair.collider2
                    } else {
                        pair.collider1
                    };
                    let d = pair
                        .manifolds()
                        .iter()
                        .flat_map(|m| &m.points)
                        .map(|p| p.dist)
                        .fold(f64::INFINITY, f64::min);
                    if d <= crate::grasp::CONTACT_DISTANCE {
                        let what = if self.object.as_ref().is_some_and(|o| o.collider == other) {
                            "object"
                        } else {
                            "world"
                        };
                        out.push((format!("{name} on {what}"), d));
                    }
                }
            }
        }
        out
    }

    /// Jaw opening speed (m/s, negative closes).
    pub fn set_jaw_velocity(&mut self, v: f64) -> Result<(), Error> {
        match &mut self.gripper {
            Some(g) => {
                g.set_velocity(v);
                Ok(())
            }
            None => Err(Error::Params {
                field: "jaws".into(),
                why: "this vehicle has no jaws".into(),
            }),
        }
    }

    /// The opening between the fingers (m), if there are jaws.
    pub fn jaw_opening(&self) -> Option<f64> {
        self.gripper.as_ref().map(|g| g.opening(&self.world))
    }

    /// Whether each finger touches the object (real contacts).
    pub fn jaw_contacts(&self) -> [bool; 2] {
        match (&self.gripper, &self.object) {
            (Some(g), Some(o)) => g.contacts(&self.world, o),
            _ => [false; 2],
        }
    }

    /// Whether the jaws hold the object.
    pub fn holds_object(&self) -> bool {
        self.gripper.as_ref().is_some_and(Gripper::holds)
    }

    /// The object slips out of the jaws (a fault): the hold goes and the fingers turn
    /// slippery for half a second, so the object slides out under its own weight and the
    /// contact is lost for real. Returns whether it was held.
    pub fn slip_object(&mut self) -> bool {
        let pinched = self.jaw_contacts() == [true, true];
        match &mut self.gripper {
            Some(g) => g.slip(&mut self.world, pinched),
            None => false,
        }
    }

    /// Whether the jaws grip the object: held by the attach rule, or pinched between both
    /// fingers (carried by friction while the arm moves).
    pub fn grips_object(&self) -> bool {
        self.holds_object() || self.jaw_contacts() == [true, true]
    }

    /// The object's pose, if there is one.
    pub fn object_pose(&self) -> Option<Pose> {
        self.object.as_ref().map(|o| o.pose(&self.world))
    }

    /// The object's description, if there is one.
    pub fn object_params(&self) -> Option<&ObjectParams> {
        self.object.as_ref().map(|o| &o.params)
    }

    /// Force (N) and torque about the wrist (N·m) from the object, world frame.
    pub fn wrist_wrench(&self) -> ([f64; 3], [f64; 3]) {
        match (&self.gripper, &self.object) {
            (Some(g), Some(o)) => {
                let (f, t) = g.wrist_wrench(&self.world, o, self.dt);
                (f.to_array(), t.to_array())
            }
            _ => ([0.0; 3], [0.0; 3]),
        }
    }

    /// Force on the wrist from the object (world frame, N).
    pub fn wrist_force(&self) -> [f64; 3] {
        self.wrist_wrench().0
    }

    /// The vehicle's pose in the world.
    pub fn vehicle_pose(&self) -> Pose {
        *self.world.bodies[self.vehicle].position()
    }

    /// The vehicle's ground truth.
    pub fn vehicle(&self) -> VehicleTruth {
        let b = &self.world.bodies[self.vehicle];
        let q = *b.rotation();
        let inv = q.inverse();
        let (yaw, pitch, roll) = q.to_euler(EulerRot::ZYX);
        let v = b.linvel();
        let vb = inv * v;
        let wb = inv * b.angvel();
        let p = b.translation();
        VehicleTruth {
            position: p.to_array(),
            quaternion: [q.w, q.x, q.y, q.z],
            rpy: [roll, pitch, yaw],
            body_velocity: vb.to_array(),
            body_rates: wb.to_array(),
            world_velocity: v.to_array(),
            submerged: self.last.map_or(1.0, |w| w.submerged),
        }
    }
}
