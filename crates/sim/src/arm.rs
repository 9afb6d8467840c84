//! The manipulator: an ARM 5E-class 4-DOF arm as a Rapier multibody rooted at the vehicle.
//!
//! Kinematics follow the DH table (KDL convention: `T_i = Rz(θ_i + offset_i)·Tz(d_i)·Tx(a_i)·
//! Rx(α_i)`). Each link body's frame is the DH frame just after its joint's rotation and `d`
//! (`F_{i−1}·Rz(θ_i + offset_i)·Tz(d_i)`), so the Rapier joint angle is the DH joint variable
//! `θ_i` itself. Joints are velocity-commanded, like the real arm's driver: commands are
//! clamped to the joint's speed limit, and a non-zero command below the minimum speed is
//! raised to it (the dead band of the ARM 5E driver); Rapier's joint limits hold the range.

use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Error;

/// One joint and the link it moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointParams {
    /// Its name.
    pub name: String,
    /// DH `a` (m).
    pub a: f64,
    /// DH `α` (rad).
    pub alpha: f64,
    /// DH `d` (m).
    pub d: f64,
    /// DH `θ` offset (rad).
    pub theta_offset: f64,
    /// Lower and upper limit of `θ` (rad).
    pub limits: [f64; 2],
    /// Speed limit (rad/s).
    pub max_speed: f64,
    /// Smallest non-zero speed the actuator runs at (rad/s; the dead band).
    pub min_speed: f64,
    /// Most torque the actuator gives (N·m).
    pub max_torque: f64,
    /// The moving link's mass in air (kg).
    pub link_mass: f64,
    /// The moving link's radius, for its capsule (m).
    pub link_radius: f64,
}

/// The arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// Where the arm's base frame is in the vehicle's body frame (m).
    pub mount_position: [f64; 3],
    /// Its orientation (roll, pitch, yaw; rad).
    pub mount_rpy: [f64; 3],
    /// The joints, base to tip.
    pub joints: Vec<JointParams>,
    /// Quadratic drag of each link per unit length (N·s²/m³: `½ρ·C_d·diameter`).
    pub link_drag: f64,
    /// Initial joint angles (rad).
    pub initial: Vec<f64>,
}

fn joint(
    name: &str,
    a: f64,
    alpha: f64,
    d: f64,
    offset_deg: f64,
    limits_deg: [f64; 2],
    mass: f64,
) -> JointParams {
    JointParams {
        name: name.to_owned(),
        a,
        alpha,
        d,
        theta_offset: offset_deg.to_radians(),
        limits: [limits_deg[0].to_radians(), limits_deg[1].to_radians()],
        max_speed: 0.5,
        min_speed: 0.06,
        max_torque: 60.0,
        link_mass: mass,
        link_radius: 0.04,
    }
}

impl ArmParams {
    /// The light-weight ARM 5E (DH from UJI's driver and UWSim's `g500ARM5.urdf`), mounted
    /// under the bow. Link masses are estimates (about 14 kg in all); links are neutrally
    /// buoyant, so the arm does not change the vehicle's trim.
    pub fn arm5e() -> Self {
        use std::f64::consts::FRAC_PI_2;
        Self {
            mount_position: [0.6, 0.0, 0.35],
            mount_rpy: [0.0, 0.0, 0.0],
            joints: vec![
                joint("slew", 0.08052, FRAC_PI_2, 0.0, 0.0, [-90.0, 30.0], 2.0),
                joint("shoulder", 0.44278, 0.0, 0.0, 7.98, [0.0, 90.0], 5.0),
                joint("elbow", -0.083, FRAC_PI_2, 0.0, 113.0, [0.0, 120.0], 2.0),
                joint("jaw_rotate", 0.0, 0.0, 0.49938, 0.0, [-180.0, 180.0], 5.0),
            ],
            link_drag: 0.5 * 1000.0 * 1.0 * 0.08,
            initial: vec![0.0, 0.1, 0.1, 0.0],
        }
    }

    /// Checks the description; names the bad field.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: String, why: &str| {
            Err(Error::Params {
                field,
                why: why.to_owned(),
            })
        };
        if self.joints.is_empty() {
            return bad("arm.joints".into(), "needs at least one joint");
        }
        if self.initial.len() != self.joints.len() {
            return bad("arm.initial".into(), "needs one angle per joint");
        }
        for (i, j) in self.joints.iter().enumerate() {
            let f = format!("arm.joints[{i}] ({})", j.name);
            let all = [
                j.a,
                j.alpha,
                j.d,
                j.theta_offset,
                j.limits[0],
                j.limits[1],
                j.max_speed,
                j.min_speed,
                j.max_torque,
                j.link_mass,
                j.link_radius,
            ];
            if all.iter().any(|x| !x.is_finite()) {
                return bad(f, "has a value that is not a finite number");
            }
            if j.limits[0] >= j.limits[1] {
                return bad(f, "needs limits [lower, upper] with lower < upper");
            }
            if !(j.max_speed > 0.0 && j.min_speed >= 0.0 && j.min_speed <= j.max_speed) {
                return bad(f, "needs 0 ≤ min_speed ≤ max_speed and max_speed > 0");
            }
            if !(j.max_torque > 0.0 && j.link_mass > 0.0 && j.link_radius > 0.0) {
                return bad(f, "needs positive max_torque, link_mass and link_radius");
            }
            if !(j.limits[0]..=j.limits[1]).contains(&self.initial[i]) {
                return bad(format!("arm.initial[{i}]"), "is outside the joint's limits");
            }
        }
        Ok(())
    }
}

/// DH step `Rz(θ + offset)·Tz(d)` (into the link's frame).
pub fn joint_transform(j: &JointParams, theta: f64) -> Pose {
    Pose::from_parts(
        Vector::new(0.0, 0.0, 0.0),
        Rotation::from_rotation_z(theta + j.theta_offset),
    ) * Pose::from_translation(Vector::new(0.0, 0.0, j.d))
}

/// DH step `Tx(a)·Rx(α)` (from the link's frame to the next joint's frame).
pub fn link_transform(j: &JointParams) -> Pose {
    Pose::from_translation(Vector::new(j.a, 0.0, 0.0))
        * Pose::from_parts(Vector::ZERO, Rotation::from_rotation_x(j.alpha))
}

/// Rotation taking the joint frame's X (Rapier's revolute axis) to Z (the DH joint axis).
fn x_to_z() -> Rotation {
    Rotation::from_rotation_y(-std::f64::consts::FRAC_PI_2)
}

/// The simulated arm: link bodies, joint handles, commands.
#[derive(Debug)]
pub struct Arm {
    pub(crate) params: ArmParams,
    pub(crate) links: Vec<RigidBodyHandle>,
    pub(crate) joints: Vec<MultibodyJointHandle>,
    /// Joint-local frames (in parent, in child) used to read angles.
    frames: Vec<(Pose, Pose)>,
    parents: Vec<RigidBodyHandle>,
    commands: Vec<f64>,
}

/// Segment of link `j` in its own frame: from its joint's point to the next joint's origin.
fn segment(j: &JointParams) -> (Vector, Vector) {
    (Vector::new(0.0, 0.0, -j.d), Vector::new(j.a, 0.0, 0.0))
}

impl Arm {
    /// Builds the arm on `vehicle` (a body of `world`) at its initial angles.
    pub(crate) fn build(
        params: ArmParams,
        world: &mut PhysicsWorld,
        vehicle: RigidBodyHandle,
    ) -> Result<Self, Error> {
        params.validate()?;
        let vpose = *world.bodies[vehicle].position();
        let r = params.mount_rpy;
        let mount = Pose::from_parts(
            Vector::from(params.mount_position),
            Rotation::from_euler(rapier3d_f64::glamx::EulerRot::ZYX, r[2], r[1], r[0]),
        );
        let mut parent = vehicle;
        // The frame of the parent at which the next joint sits, in the parent's local frame.
        let mut parent_joint_local = mount;
        let mut frame = vpose * mount; // F_{i-1} in the world
        let mut links = Vec::new();
        let mut joints = Vec::new();
        let mut frames = Vec::new();
        let mut parents = Vec::new();
        for (i, j) in params.joints.iter().enumerate() {
            let link_pose = frame * joint_transform(j, params.initial[i]);
            let (p0, p1) = segment(j);
            let length = (p1 - p0).length().max(1e-3);
            let com = (p0 + p1) * 0.5;
            // A solid cylinder's inertia, about its centre, along the segment (approximate).
            let m = j.link_mass;
            let rr = j.link_radius;
            let ia = 0.5 * m * rr * rr;
            let it = m * (3.0 * rr * rr + length * length) / 12.0;
            let body = RigidBodyBuilder::dynamic()
                .pose(link_pose)
                .additional_mass_properties(MassProperties::new(
                    com,
                    m,
                    Vector::new(it.max(ia), it.max(ia), it.max(ia)),
                ))
                .can_sleep(false);
            let collider = if length > 2.0 * rr {
                ColliderBuilder::capsule_from_endpoints(p0, p1, rr)
            } else {
                ColliderBuilder::ball(rr)
            }
            .density(0.0)
            .friction(0.7);
            let (link, _) = world.insert(body, collider.collision_groups(crate::groups::arm()));
            let local1 = Pose::from_parts(
                parent_joint_local.translation,
                parent_joint_local.rotation * x_to_z(),
            );
            let local2_pose = joint_transform(j, 0.0).inverse();
            let local2 = Pose::from_parts(local2_pose.translation, local2_pose.rotation * x_to_z());
            let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(local1)
                .local_frame2(local2)
                .limits(JointAxis::AngX, j.limits)
                .motor_velocity(JointAxis::AngX, 0.0, 1.0e4)
                .motor_max_force(JointAxis::AngX, j.max_torque)
                .contacts_enabled(false)
                .build();
            let handle = world
                .multibody_joints
                .insert(parent, link, data, true)
                .ok_or_else(|| Error::Params {
                    field: format!("arm.joints[{i}]"),
                    why: "could not be added to the multibody (a loop?)".into(),
                })?;
            links.push(link);
            joints.push(handle);
            frames.push((local1, local2));
            parents.push(parent);
            parent = link;
            parent_joint_local = link_transform(j);
            frame = link_pose * link_transform(j);
        }
        // The multibody starts from zero joint coordinates: move it to the initial angles.
        let PhysicsWorld {
            multibody_joints,
            bodies,
            ..
        } = world;
        for (&h, &q) in joints.iter().zip(&params.initial) {
            if let Some((mb, id)) = multibody_joints.get_mut(h)
                && let Some(link) = mb.link_mut(id)
            {
                link.joint.apply_displacement(&[q]);
            }
        }
        if let Some(&h) = joints.first()
            && let Some((mb, _)) = multibody_joints.get_mut(h)
        {
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, true);
        }
        let n = params.joints.len();
        Ok(Self {
            params,
            links,
            joints,
            frames,
            parents,
            commands: vec![0.0; n],
        })
    }

    /// Velocity commands (rad/s), one per joint: clamped to the speed limit, raised to the
    /// minimum speed when non-zero and below it (NaN counts as 0).
    pub fn set_velocities(&mut self, speeds: &[f64]) -> Result<(), Error> {
        if speeds.len() != self.params.joints.len() {
            return Err(Error::Params {
                field: "arm velocity commands".into(),
                why: format!(
                    "{} commands for {} joints",
                    speeds.len(),
                    self.params.joints.len()
                ),
            });
        }
        for ((c, &s), j) in self
            .commands
            .iter_mut()
            .zip(speeds)
            .zip(&self.params.joints)
        {
            let s = if s.is_nan() { 0.0 } else { s };
            let mag = s.abs().min(j.max_speed);
            let mag = if mag > 0.0 && mag < j.min_speed {
                j.min_speed
            } else {
                mag
            };
            *c = mag.copysign(s);
        }
        Ok(())
    }

    /// The commanded speeds after clamping and the dead band.
    pub fn commands(&self) -> &[f64] {
        &self.commands
    }

    /// Pushes the commands into the multibody's joint motors.
    pub(crate) fn apply(&self, world: &mut PhysicsWorld) {
        for (&h, &c) in self.joints.iter().zip(&self.commands) {
            if let Some((mb, id)) = world.multibody_joints.get_mut(h)
                && let Some(link) = mb.link_mut(id)
            {
                link.joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, c, 1.0e4);
            }
        }
    }

    /// Joint angles (rad), from the bodies' poses.
    pub fn angles(&self, world: &PhysicsWorld) -> Vec<f64> {
        self.frames
            .iter()
            .zip(&self.parents)
            .zip(&self.links)
            .map(|(((f1, f2), &p), &c)| {
                let r1 = world.bodies[p].rotation() * f1.rotation;
                let r2 = world.bodies[c].rotation() * f2.rotation;
                let rel = r1.inverse() * r2;
                let rel = if rel.w < 0.0 { -rel } else { rel };
                2.0 * rel.x.atan2(rel.w)
            })
            .collect()
    }

    /// World pose of the tool frame (the last DH frame).
    pub fn tool_pose(&self, world: &PhysicsWorld) -> Pose {
        let last = self.params.joints.len() - 1;
        let link = self.links[last];
        *world.bodies[link].position() * link_transform(&self.params.joints[last])
    }

    /// Forward kinematics from the DH table alone: the tool frame in the vehicle's body frame.
    pub fn forward_kinematics(params: &ArmParams, angles: &[f64]) -> Pose {
        let r = params.mount_rpy;
        let mut pose = Pose::from_parts(
            Vector::from(params.mount_position),
            Rotation::from_euler(rapier3d_f64::glamx::EulerRot::ZYX, r[2], r[1], r[0]),
        );
        for (j, &q) in params.joints.iter().zip(angles) {
            pose = pose * joint_transform(j, q) * link_transform(j);
        }
        pose
    }

    /// Quadratic drag on the links for the water velocity `current` (world).
    pub(crate) fn drag(&self, world: &mut PhysicsWorld, current: Vector) {
        for (&h, j) in self.links.iter().zip(&self.params.joints) {
            let (p0, p1) = segment(j);
            let length = (p1 - p0).length();
            let b = &world.bodies[h];
            let com = b.position() * ((p0 + p1) * 0.5);
            let v = b.velocity_at_point(com) - current;
            let f = -v * v.length() * self.params.link_drag * length;
            world.bodies[h].add_force_at_point(f, com, true);
        }
    }
}
