//! The gripper's jaws, the target object, and the rule that makes a grasp hold.
//!
//! **Decided** (a documented simplification, as the issue allows): the jaws are two parallel
//! fingers on prismatic joints on the arm's wrist (the ARM 5E's jaws turn through 0–45°;
//! the opening width is what matters for the grasp), and a grasp *holds* by an attach rule
//! driven by real contact conditions rather than by friction alone, which a one-iteration
//! solver does not hold reliably: when both fingers are in Rapier contact with the object, the
//! jaws are commanded closed and have stopped moving (they push against it, up to their force
//! limit) for 20 consecutive steps, a fixed joint ties the object to the wrist at its current
//! pose. The joint goes when the jaws open, or when a slip fault removes it; the object then
//! falls for real and the contacts are lost for real.

use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Error;

/// The jaws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JawParams {
    /// Widest opening between the fingers (m).
    pub max_opening: f64,
    /// Narrowest (m).
    pub min_opening: f64,
    /// Opening at the start (m).
    pub initial_opening: f64,
    /// Finger length along the tool axis (m).
    pub finger_length: f64,
    /// Finger width (m) and thickness (m).
    pub finger_size: [f64; 2],
    /// Finger mass (kg).
    pub finger_mass: f64,
    /// Opening speed limit (m/s).
    pub max_speed: f64,
    /// Most force a finger pushes with (N).
    pub max_force: f64,
}

impl Default for JawParams {
    fn default() -> Self {
        Self {
            max_opening: 0.3,
            min_opening: 0.01,
            initial_opening: 0.2,
            finger_length: 0.12,
            finger_size: [0.05, 0.02],
            finger_mass: 0.3,
            max_speed: 0.05,
            max_force: 80.0,
        }
    }
}

/// The object to recover.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectParams {
    /// Where it lies on the seabed (north, east; m).
    pub position: [f64; 2],
    /// Its heading (rad).
    pub yaw: f64,
    /// Length, width, height (m).
    pub size: [f64; 3],
    /// Mass in air (kg).
    pub mass: f64,
    /// Friction coefficient.
    pub friction: f64,
}

impl Default for ObjectParams {
    fn default() -> Self {
        Self {
            position: [12.0, -4.0],
            yaw: (-15.2551f64).to_radians(),
            size: [0.3, 0.15, 0.1],
            mass: 6.0,
            friction: 0.8,
        }
    }
}

impl ObjectParams {
    /// Checks values.
    pub fn validate(&self) -> Result<(), Error> {
        let ok = self
            .position
            .iter()
            .chain([&self.yaw])
            .all(|x| x.is_finite())
            && self.size.iter().all(|&s| s.is_finite() && s > 0.0)
            && self.mass.is_finite()
            && self.mass > 0.0
            && self.friction.is_finite()
            && self.friction >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(Error::Params {
                field: "object".into(),
                why: "needs finite position and yaw, positive size and mass, friction ≥ 0".into(),
            })
        }
    }
}

/// Contact points closer than this count as touching (m).
pub const CONTACT_DISTANCE: f64 = 0.002;

/// Steps of firm contact before a grasp holds.
pub const ATTACH_STEPS: u32 = 20;

/// The jaws on the arm's last link.
#[derive(Debug)]
pub struct Gripper {
    pub(crate) params: JawParams,
    pub(crate) wrist: RigidBodyHandle,
    pub(crate) fingers: [RigidBodyHandle; 2],
    pub(crate) finger_colliders: [ColliderHandle; 2],
    joints: [ImpulseJointHandle; 2],
    /// Opening speed command (m/s; negative closes).
    command: f64,
    attached: Option<ImpulseJointHandle>,
    firm_steps: u32,
    /// Seconds left of a slip (fingers without friction, no new hold).
    slipping: f64,
}

/// The object in the world.
#[derive(Debug)]
pub struct Object {
    pub(crate) params: ObjectParams,
    pub(crate) body: RigidBodyHandle,
    pub(crate) collider: ColliderHandle,
}

fn x_to(axis_y_sign: f64) -> Rotation {
    Rotation::from_rotation_z(axis_y_sign * std::f64::consts::FRAC_PI_2)
}

impl Gripper {
    /// Adds the fingers to the multibody, on `wrist` (the last link, whose frame is the tool
    /// frame: z along the forearm, outwards).
    pub(crate) fn build(
        params: JawParams,
        world: &mut PhysicsWorld,
        wrist: RigidBodyHandle,
    ) -> Result<Self, Error> {
        let p = &params;
        let ok = p.min_opening > 0.0
            && p.min_opening < p.max_opening
            && (p.min_opening..=p.max_opening).contains(&p.initial_opening)
            && p.finger_length > 0.0
            && p.finger_size.iter().all(|&s| s > 0.0)
            && p.finger_mass > 0.0
            && p.max_speed > 0.0
            && p.max_force > 0.0;
        if !ok {
            return Err(Error::Params {
                field: "jaws".into(),
                why: "needs 0 < min_opening ≤ initial_opening ≤ max_opening and positive sizes, mass, speed and force".into(),
            });
        }
        let wrist_pose = *world.bodies[wrist].position();
        let half = Vector::new(
            p.finger_size[0] / 2.0,
            p.finger_size[1] / 2.0,
            p.finger_length / 2.0,
        );
        let mut fingers = Vec::new();
        let mut colliders = Vec::new();
        let mut joints = Vec::new();
        for side in [1.0, -1.0] {
            // Joint frame in the wrist: at the fingers' mid-length, X along ±y.
            let anchor = Pose::from_parts(Vector::new(0.0, 0.0, p.finger_length / 2.0), x_to(side));
            let finger_local = Pose::from_translation(Vector::new(
                0.0,
                side * p.initial_opening / 2.0,
                p.finger_length / 2.0,
            ));
            let m = p.finger_mass;
            let inertia = Vector::new(
                m * (half.y * half.y + half.z * half.z) / 3.0,
                m * (half.x * half.x + half.z * half.z) / 3.0,
                m * (half.x * half.x + half.y * half.y) / 3.0,
            );
            let body = RigidBodyBuilder::dynamic()
                .pose(wrist_pose * finger_local)
                .additional_mass_properties(MassProperties::new(Vector::ZERO, m, inertia))
                .can_sleep(false);
            let collider = ColliderBuilder::cuboid(half.x, half.y, half.z)
                .density(0.0)
                .friction(1.0)
                // Min, so that a slippery finger (a slip fault) is slippery against anything.
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(crate::groups::arm())
                .active_events(ActiveEvents::empty());
            let (finger, collider) = world.insert(body, collider);
            let data = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
                .local_frame1(anchor)
                .local_frame2(Pose::from_parts(Vector::ZERO, x_to(side)))
                .limits(JointAxis::LinX, [p.min_opening / 2.0, p.max_opening / 2.0])
                .motor_velocity(JointAxis::LinX, 0.0, 1.0e4)
                .motor_max_force(JointAxis::LinX, p.max_force)
                .contacts_enabled(false)
                .build();
            // An impulse joint, not a multibody link: two more degrees of freedom in the arm's
            // multibody would refactor a 12×12 mass matrix every step for two light fingers.
            let joint = world.impulse_joints.insert(wrist, finger, data, true);
            fingers.push(finger);
            colliders.push(collider);
            joints.push(joint);
        }
        Ok(Self {
            params,
            wrist,
            fingers: [fingers[0], fingers[1]],
            finger_colliders: [colliders[0], colliders[1]],
            joints: [joints[0], joints[1]],
            command: 0.0,
            attached: None,
            firm_steps: 0,
            slipping: 0.0,
        })
    }

    /// Opening speed (m/s, negative closes), clamped to the speed limit (NaN → 0).
    pub fn set_velocity(&mut self, v: f64) {
        let v = if v.is_nan() { 0.0 } else { v };
        self.command = v.clamp(-self.params.max_speed, self.params.max_speed);
    }

    /// The opening between the fingers (m).
    pub fn opening(&self, world: &PhysicsWorld) -> f64 {
        let w = world.bodies[self.wrist].position().inverse();
        let a = w * world.bodies[self.fingers[0]].translation();
        let b = w * world.bodies[self.fingers[1]].translation();
        (a.y - b.y).abs()
    }

    /// Whether each finger touches `object`: a Rapier contact point within
    /// [`CONTACT_DISTANCE`] (Rapier also keeps speculative contacts centimetres apart). While
    /// the object is held, both do: the hold stands for the fingers' grip (the fingers stop
    /// squeezing, so the solver may leave them a millimetre or two off its faces).
    pub fn contacts(&self, world: &PhysicsWorld, object: &Object) -> [bool; 2] {
        if self.attached.is_some() {
            return [true, true];
        }
        self.finger_colliders.map(|c| {
            world
                .narrow_phase
                .contact_pair(c, object.collider)
                .is_some_and(|p| {
                    p.manifolds()
                        .iter()
                        .flat_map(|m| &m.points)
                        .map(|pt| pt.dist)
                        .chain(
                            p.solver_manifolds()
                                .iter()
                                .flat_map(|m| &m.data.solver_contacts)
                                .map(|c| c.dist),
                        )
                        .any(|d| d <= CONTACT_DISTANCE)
                })
        })
    }

    /// Whether the object is held.
    pub fn holds(&self) -> bool {
        self.attached.is_some()
    }

    /// The force (N) and torque about the wrist's origin (N·m) that the wrist feels from the
    /// object, world frame: from the holding joint's impulses, or, when not held, from the
    /// fingers' contact impulses (each taken at its finger's centre).
    pub fn wrist_wrench(&self, world: &PhysicsWorld, object: &Object, dt: f64) -> (Vector, Vector) {
        let wrist = world.bodies[self.wrist].position();
        if let Some(h) = self.attached
            && let Some(j) = world.impulse_joints.get(h)
        {
            let frame = wrist.rotation * j.data.local_frame1.rotation;
            let f = Vector::new(j.impulses[0], j.impulses[1], j.impulses[2]) / dt;
            let t = Vector::new(j.impulses[3], j.impulses[4], j.impulses[5]) / dt;
            return (frame * f, frame * t);
        }
        let mut force = Vector::ZERO;
        let mut torque = Vector::ZERO;
        for (&c, &finger) in self.finger_colliders.iter().zip(&self.fingers) {
            if let Some(p) = world.narrow_phase.contact_pair(c, object.collider) {
                let f = p.total_impulse() / dt;
                let r = world.bodies[finger].translation() - wrist.translation;
                force += f;
                torque += r.cross(f);
            }
        }
        (force, torque)
    }

    /// Pushes the command to the finger motors and applies the attach rule.
    pub(crate) fn update(&mut self, world: &mut PhysicsWorld, object: Option<&Object>, dt: f64) {
        let friction = if self.slipping > 0.0 {
            self.slipping -= dt;
            0.0
        } else {
            1.0
        };
        for &c in &self.finger_colliders {
            world.colliders[c].set_friction(friction);
        }
        // While the hold joint carries the object, the fingers keep their place instead of
        // squeezing (their push would only load the joint); opening always acts.
        let finger_speed = if self.attached.is_some() && self.command <= 0.0 {
            0.0
        } else {
            self.command / 2.0
        };
        for &h in &self.joints {
            if let Some(j) = world.impulse_joints.get_mut(h, true) {
                j.data
                    .set_motor_velocity(JointAxis::LinX, finger_speed, 1.0e4);
            }
        }
        let Some(object) = object else { return };
        if self.command > 0.0 {
            self.release(world);
            self.firm_steps = 0;
            return;
        }
        if self.attached.is_some() || self.slipping > 0.0 {
            return;
        }
        let both = self.contacts(world, object).iter().all(|&c| c);
        let wrist = world.bodies[self.wrist].position().inverse();
        let still = self.fingers.iter().all(|&f| {
            let v = wrist.rotation * (world.bodies[f].linvel() - world.bodies[self.wrist].linvel());
            v.y.abs() < 0.2 * self.params.max_speed
        });
        if both && self.command < 0.0 && still {
            self.firm_steps += 1;
        } else {
            self.firm_steps = 0;
        }
        if self.firm_steps >= ATTACH_STEPS {
            let frame2 = world.bodies[object.body].position().inverse()
                * *world.bodies[self.wrist].position();
            let joint = FixedJointBuilder::new()
                .local_frame1(Pose::IDENTITY)
                .local_frame2(frame2)
                .contacts_enabled(false);
            self.attached = Some(
                world
                    .impulse_joints
                    .insert(self.wrist, object.body, joint, true),
            );
        }
    }

    /// A slip: the hold goes and the fingers lose their friction for half a second.
    pub(crate) fn slip(&mut self, world: &mut PhysicsWorld, pinched: bool) -> bool {
        let held = self.release(world);
        if held || pinched {
            self.slipping = 0.5;
        }
        held || pinched
    }

    /// Lets go of the object (the jaws opening, or a slip).
    pub(crate) fn release(&mut self, world: &mut PhysicsWorld) -> bool {
        self.firm_steps = 0;
        match self.attached.take() {
            Some(h) => {
                world.impulse_joints.remove(h, true);
                true
            }
            None => false,
        }
    }
}

impl Object {
    /// Places the object on the seabed at `seabed_depth`.
    pub(crate) fn build(
        params: ObjectParams,
        world: &mut PhysicsWorld,
        seabed_depth: f64,
    ) -> Result<Self, Error> {
        params.validate()?;
        let s = params.size;
        let m = params.mass;
        let inertia = Vector::new(
            m * (s[1] * s[1] + s[2] * s[2]) / 12.0,
            m * (s[0] * s[0] + s[2] * s[2]) / 12.0,
            m * (s[0] * s[0] + s[1] * s[1]) / 12.0,
        );
        let body = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(
                Vector::new(
                    params.position[0],
                    params.position[1],
                    seabed_depth - s[2] / 2.0,
                ),
                Rotation::from_rotation_z(params.yaw),
            ))
            .additional_mass_properties(MassProperties::new(Vector::ZERO, m, inertia))
            .can_sleep(false);
        let collider = ColliderBuilder::cuboid(s[0] / 2.0, s[1] / 2.0, s[2] / 2.0)
            .density(0.0)
            .friction(params.friction)
            .collision_groups(crate::groups::world());
        let (body, collider) = world.insert(body, collider);
        Ok(Self {
            params,
            body,
            collider,
        })
    }

    /// Weight, buoyancy and drag (the object is always under water).
    pub(crate) fn forces(&self, world: &mut PhysicsWorld, current: Vector, density: f64, g: f64) {
        let s = self.params.size;
        let volume = s[0] * s[1] * s[2];
        let b = &mut world.bodies[self.body];
        b.reset_forces(true);
        b.reset_torques(true);
        let net = self.params.mass * g - density * g * volume;
        let v = b.linvel() - current;
        // ½ρ·C_d·A with C_d = 1 on the largest face.
        let drag = 0.5 * density * s[0] * s[1].max(s[2]);
        b.add_force(Vector::new(0.0, 0.0, net) - v * v.length() * drag, true);
        let w = b.angvel();
        b.add_torque(-w * w.length() * 0.05, true);
    }

    /// The object's pose.
    pub fn pose(&self, world: &PhysicsWorld) -> Pose {
        *world.bodies[self.body].position()
    }
}
