//! Controllers: cascaded position → velocity → force loops for surge, sway, heave and yaw,
//! a pitch hold on the heave pair (roll is passively stable; pitch is too, but the arm's
//! drag in a current tilts the vehicle by 10° against its metacentric stiffness alone), and
//! the thruster allocation.

use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::navigator::NavState;

/// One thruster as the allocator sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThrusterModel {
    /// Position in the body frame (m).
    pub position: [f64; 3],
    /// Direction of positive thrust (unit).
    pub direction: [f64; 3],
    /// Thrust at full command (N).
    pub max_thrust: f64,
}

/// Maps a body wrench (X, Y, Z, K, M, N) to thruster commands.
#[derive(Clone, Debug)]
pub struct Allocator {
    thrusters: Vec<ThrusterModel>,
    /// Pseudo-inverse of the 6×n configuration matrix.
    pinv: nalgebra::DMatrix<f64>,
}

impl Allocator {
    /// The allocator for these thrusters.
    pub fn new(thrusters: Vec<ThrusterModel>) -> Self {
        let n = thrusters.len();
        let mut b = nalgebra::DMatrix::<f64>::zeros(6, n);
        for (j, t) in thrusters.iter().enumerate() {
            let d = Vector3::from(t.direction);
            let r = Vector3::from(t.position);
            let m = r.cross(&d);
            for i in 0..3 {
                b[(i, j)] = d[i];
                b[(i + 3, j)] = m[i];
            }
        }
        let pinv = b
            .clone()
            .pseudo_inverse(1e-9)
            .unwrap_or_else(|_| nalgebra::DMatrix::zeros(n, 6));
        Self { thrusters, pinv }
    }

    /// Thrusts (N) for the wrench; roll and pitch moments asked are zero. The vertical part
    /// (heave, with zero roll and pitch) comes first: the horizontal part (surge, sway,
    /// yaw) is scaled down until no thruster saturates, so a hard turn never costs depth
    /// (a vehicle carrying an object sank while turning when everything was scaled
    /// together). A vertical demand beyond the thrusters is itself scaled, keeping its
    /// direction.
    pub fn thrusts(&self, wrench: [f64; 6]) -> Vec<f64> {
        let part = |keep: [bool; 6]| {
            let mut w = wrench;
            for (x, k) in w.iter_mut().zip(keep) {
                if !k {
                    *x = 0.0;
                }
            }
            &self.pinv * nalgebra::DVector::from_column_slice(&w)
        };
        let mut vertical = part([false, false, true, true, true, false]);
        let horizontal = part([true, true, false, false, false, true]);
        // The vertical part alone within the limits.
        let mut scale: f64 = 1.0;
        for (ti, m) in vertical.iter().zip(&self.thrusters) {
            if ti.abs() > m.max_thrust {
                scale = scale.min(m.max_thrust / ti.abs());
            }
        }
        vertical *= scale;
        // The largest share s ∈ [0, 1] of the horizontal part that fits beside it.
        let mut s: f64 = 1.0;
        for ((v, h), m) in vertical.iter().zip(horizontal.iter()).zip(&self.thrusters) {
            let room = if *h > 0.0 {
                m.max_thrust - v
            } else {
                -m.max_thrust - v
            };
            if (v + h).abs() > m.max_thrust && h.abs() > 0.0 {
                s = s.min((room / h).max(0.0));
            }
        }
        vertical
            .iter()
            .zip(horizontal.iter())
            .map(|(v, h)| v + s * h)
            .collect()
    }

    /// Number of thrusters.
    pub fn len(&self) -> usize {
        self.thrusters.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.thrusters.is_empty()
    }

    /// Commands in [−1, 1] for the thrusts (inverse of `thrust = max·|cmd|·cmd`).
    pub fn commands(&self, thrusts: &[f64]) -> Vec<f64> {
        thrusts
            .iter()
            .zip(&self.thrusters)
            .map(|(t, m)| (t.abs() / m.max_thrust).sqrt().min(1.0).copysign(*t))
            .collect()
    }
}

/// Gains and limits of the cascades.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// Position → velocity gain (1/s) for surge/sway, heave, yaw.
    pub kp_position: [f64; 3],
    /// Velocity → force gain (N·s/m; N·m·s/rad for yaw) for surge, sway, heave, yaw.
    pub kp_velocity: [f64; 4],
    /// Velocity loop integral gains (N/m; N·m/rad), same order.
    pub ki_velocity: [f64; 4],
    /// Velocity limits (m/s, m/s, m/s, rad/s).
    pub max_velocity: [f64; 4],
    /// Damping the feed-forward cancels: quadratic (surge, sway, heave, yaw).
    pub quadratic_damping: [f64; 4],
    /// Linear damping for the feed-forward (surge, sway, heave, yaw).
    pub linear_damping: [f64; 4],
    /// Integral limit (N, N·m).
    pub integral_limit: f64,
    /// Pitch hold (level) through the heave pair whenever heave is controlled: stiffness
    /// (N·m/rad), damping (N·m·s/rad), integral gain (N·m/(rad·s)); zeros turn it off.
    pub pitch: [f64; 3],
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            kp_position: [0.4, 0.5, 0.8],
            kp_velocity: [200.0, 200.0, 250.0, 60.0],
            ki_velocity: [40.0, 40.0, 50.0, 10.0],
            max_velocity: [0.6, 0.4, 0.3, 0.3],
            quadratic_damping: [148.0, 148.0, 148.0, 180.0],
            linear_damping: [0.0, 0.0, 0.0, 130.0],
            integral_limit: 120.0,
            pitch: [300.0, 100.0, 100.0],
        }
    }
}

/// What the vehicle should do on each axis.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Setpoint {
    /// Hold or go to a value (north/east: m; depth: m; yaw: rad).
    Position(f64),
    /// Move at this velocity (m/s, rad/s).
    Velocity(f64),
    /// Nothing on this axis (zero force).
    Off,
}

/// The goal of the cascades.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Goal {
    /// North and east: both positions (station, waypoint), or body velocities (surge, sway)
    /// when `horizontal_velocity` is set.
    pub north_east: Option<[f64; 2]>,
    /// Body surge and sway velocities, used when `north_east` is `None`.
    pub horizontal_velocity: [f64; 2],
    /// Heave: depth (m) or velocity.
    pub depth: Setpoint,
    /// Yaw: heading (rad) or rate.
    pub yaw: Setpoint,
}

impl Goal {
    /// Nothing: all forces zero.
    pub fn idle() -> Self {
        Self {
            north_east: None,
            horizontal_velocity: [0.0; 2],
            depth: Setpoint::Off,
            yaw: Setpoint::Off,
        }
    }
}

fn wrap(a: f64) -> f64 {
    let t = (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
    t - std::f64::consts::PI
}

/// The cascaded controller.
#[derive(Clone, Debug)]
pub struct Controller {
    params: ControlParams,
    integral: SVector<f64, 4>,
    /// The pitch hold's integral (N·m).
    pitch_integral: f64,
    /// The heading at the last step: the surge and sway integrals, a world-fixed
    /// disturbance seen in the body frame, turn with the vehicle.
    last_yaw: Option<f64>,
}

impl Controller {
    /// A controller with these gains.
    pub fn new(params: ControlParams) -> Self {
        Self {
            params,
            integral: SVector::zeros(),
            pitch_integral: 0.0,
            last_yaw: None,
        }
    }

    /// Forgets the integrators (when a new primitive takes over).
    pub fn reset(&mut self) {
        self.integral = SVector::zeros();
        self.pitch_integral = 0.0;
    }

    /// The body wrench (X, Y, Z, K, M, N) for `goal` given the navigation, over `dt` s.
    pub fn wrench(&mut self, goal: &Goal, nav: &NavState, dt: f64) -> [f64; 6] {
        let p = &self.params;
        let yaw = nav.rpy[2];
        if let Some(last) = self.last_yaw.replace(yaw) {
            let (sd, cd) = (yaw - last).sin_cos();
            let (ix, iy) = (self.integral[0], self.integral[1]);
            self.integral[0] = cd * ix + sd * iy;
            self.integral[1] = -sd * ix + cd * iy;
        }
        let (s, c) = yaw.sin_cos();
        // Velocity references: surge, sway, heave (body), yaw rate.
        let mut vref = [0.0; 4];
        let mut active = [false; 4];
        match goal.north_east {
            Some([n, e]) => {
                let dn = n - nav.position[0];
                let de = e - nav.position[1];
                // World error into the body frame (yaw only: roll and pitch are small).
                let ex = c * dn + s * de;
                let ey = -s * dn + c * de;
                vref[0] = p.kp_position[0] * ex;
                vref[1] = p.kp_position[0] * ey;
                active[0] = true;
                active[1] = true;
            }
            None => {
                vref[0] = goal.horizontal_velocity[0];
                vref[1] = goal.horizontal_velocity[1];
                active[0] = true;
                active[1] = true;
            }
        }
        match goal.depth {
            Setpoint::Position(d) => {
                vref[2] = p.kp_position[1] * (d - nav.position[2]);
                active[2] = true;
            }
            Setpoint::Velocity(w) => {
                vref[2] = w;
                active[2] = true;
            }
            Setpoint::Off => {}
        }
        match goal.yaw {
            Setpoint::Position(h) => {
                vref[3] = p.kp_position[2] * wrap(h - yaw);
                active[3] = true;
            }
            Setpoint::Velocity(r) => {
                vref[3] = r;
                active[3] = true;
            }
            Setpoint::Off => {}
        }
        let v = [
            nav.velocity[0],
            nav.velocity[1],
            nav.velocity[2],
            nav.rates[2],
        ];
        let mut force = [0.0; 4];
        for k in 0..4 {
            if !active[k] {
                self.integral[k] = 0.0;
                continue;
            }
            let r = vref[k].clamp(-p.max_velocity[k], p.max_velocity[k]);
            let e = r - v[k];
            self.integral[k] = (self.integral[k] + p.ki_velocity[k] * e * dt)
                .clamp(-p.integral_limit, p.integral_limit);
            let feedforward = p.linear_damping[k] * r + p.quadratic_damping[k] * r.abs() * r;
            force[k] = feedforward + p.kp_velocity[k] * e + self.integral[k];
        }
        // Level, while the heave pair is in use (at the surface it is not).
        let [kp, kd, ki] = p.pitch;
        let pitch = if active[2] {
            let theta = nav.rpy[1];
            self.pitch_integral =
                (self.pitch_integral - ki * theta * dt).clamp(-p.integral_limit, p.integral_limit);
            -kp * theta - kd * nav.rates[1] + self.pitch_integral
        } else {
            self.pitch_integral = 0.0;
            0.0
        };
        [force[0], force[1], force[2], 0.0, pitch, force[3]]
    }
}
