//! The navigator: an extended Kalman filter on position (NED) and body velocity, with the
//! attitude from the AHRS as an input (as cola2 does on the Girona 500).
//!
//! - Prediction: `ṗ = R(φ,θ,ψ)·v_b`, `v̇_b = 0` plus process noise (a constant-velocity model).
//! - Updates: DVL (body velocity), depth, USBL (position) — each gated on its Mahalanobis
//!   distance (χ², 99.9 %): an outlier is counted and dropped.
//! - **Late USBL fixes**: every prediction and measurement of the last `history` seconds is
//!   kept with the state before it. A fix true at `t` is applied at `t`, and everything after it
//!   is replayed, so the fix corrects the past as it should and the present through the model.
//! - Modes: `DeadReckoning` ignores USBL fixes (the uncertainty grows); `Usbl` applies them.

use std::collections::VecDeque;

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::io::Measurement;
use mission::Nanos;

type V6 = SVector<f64, 6>;
type M6 = SMatrix<f64, 6, 6>;

/// Which position fixes the navigator uses.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Mode {
    /// DVL, depth and AHRS only.
    DeadReckoning,
    /// Also USBL fixes.
    Usbl,
}

impl Mode {
    /// The mode named by an MCL symbol: `DEAD_RECKONING` (or the paper's `DEAD_REACKONING`) or
    /// `USBL`.
    pub fn from_symbol(s: &str) -> Option<Self> {
        match s {
            "DEAD_RECKONING" | "DEAD_REACKONING" => Some(Mode::DeadReckoning),
            "USBL" => Some(Mode::Usbl),
            _ => None,
        }
    }
}

/// Noise figures the filter assumes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavigatorParams {
    /// Velocity random walk (m/s per √s).
    pub velocity_noise: f64,
    /// Position process noise (m per √s).
    pub position_noise: f64,
    /// DVL σ (m/s).
    pub dvl_sigma: f64,
    /// Depth σ (m).
    pub depth_sigma: f64,
    /// USBL σ at 1 m range (m) and per metre of range (m/m).
    pub usbl_sigma: [f64; 2],
    /// GPS horizontal σ per axis (m).
    pub gps_sigma: f64,
    /// How long measurements are kept for late fixes (s).
    pub history: f64,
    /// χ² gate (3 DOF: 16.27 is 99.9 %).
    pub gate_3dof: f64,
    /// χ² gate (2 DOF: 13.82 is 99.9 %).
    pub gate_2dof: f64,
    /// χ² gate (1 DOF: 10.83 is 99.9 %).
    pub gate_1dof: f64,
}

impl Default for NavigatorParams {
    fn default() -> Self {
        Self {
            velocity_noise: 0.15,
            position_noise: 0.01,
            dvl_sigma: 0.01,
            depth_sigma: 0.05,
            usbl_sigma: [0.05, 0.002],
            gps_sigma: 0.5,
            history: 10.0,
            gate_3dof: 16.27,
            gate_2dof: 13.82,
            gate_1dof: 10.83,
        }
    }
}

/// What the navigator publishes.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct NavState {
    /// Time of the estimate.
    pub stamp: Nanos,
    /// Position (NED, m).
    pub position: [f64; 3],
    /// Body velocity (m/s).
    pub velocity: [f64; 3],
    /// Roll, pitch, yaw (rad), from the AHRS.
    pub rpy: [f64; 3],
    /// Body rates (rad/s).
    pub rates: [f64; 3],
    /// Position standard deviations (m).
    pub position_sigma: [f64; 3],
    /// Altitude above the seabed (m), last seen.
    pub altitude: Option<f64>,
    /// The mode.
    pub mode: Mode,
    /// Whether the filter has been initialised (first depth and attitude seen).
    pub valid: bool,
}

#[derive(Clone, Copy, Debug)]
enum Event {
    /// Propagate to `to` with this attitude.
    Predict { to: Nanos, rotation: Matrix3<f64> },
    /// A measurement applied at its stamp.
    Update(Measurement),
}

#[derive(Clone, Copy, Debug)]
struct Snapshot {
    time: Nanos,
    x: V6,
    p: M6,
}

/// Counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct NavStats {
    /// Measurements applied.
    pub applied: u64,
    /// Measurements rejected by the gate.
    pub rejected: u64,
    /// USBL fixes ignored in dead reckoning.
    pub ignored: u64,
    /// USBL fixes older than the history.
    pub too_late: u64,
}

/// The EKF.
#[derive(Clone, Debug)]
pub struct Navigator {
    params: NavigatorParams,
    mode: Mode,
    x: V6,
    p: M6,
    time: Nanos,
    rotation: Matrix3<f64>,
    rpy: [f64; 3],
    rates: [f64; 3],
    altitude: Option<f64>,
    started: bool,
    /// The position has had an absolute fix (the start given, a GPS or USBL fix applied).
    fixed: bool,
    /// Events with the state before each.
    history: VecDeque<(Snapshot, Event)>,
    stats: NavStats,
}

/// Body to NED rotation for roll, pitch, yaw (ZYX: `Rz(ψ)·Ry(θ)·Rx(φ)`).
fn rotation(rpy: [f64; 3]) -> Matrix3<f64> {
    nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

impl Navigator {
    /// A navigator starting at `position` (e.g. the launch point: GPS at the surface) with
    /// σ `sigma` per axis.
    pub fn new(params: NavigatorParams, mode: Mode, position: [f64; 3], sigma: f64) -> Self {
        let mut p = M6::zeros();
        for i in 0..3 {
            p[(i, i)] = sigma * sigma;
            p[(i + 3, i + 3)] = 0.1;
        }
        let mut x = V6::zeros();
        x[0] = position[0];
        x[1] = position[1];
        x[2] = position[2];
        Self {
            params,
            mode,
            x,
            p,
            time: 0,
            rotation: Matrix3::identity(),
            rpy: [0.0; 3],
            rates: [0.0; 3],
            altitude: None,
            started: false,
            fixed: true,
            history: VecDeque::new(),
            stats: NavStats::default(),
        }
    }

    /// A navigator that does not know where it is until its first absolute fix: a GPS fix
    /// at the surface (or a USBL fix). Until then its estimate is not valid and its position
    /// σ is 10 km, so the primitives that need a position fail with `lost navigation`
    /// rather than use one. This is how a run starts: the architectures never see the
    /// simulator's truth.
    pub fn awaiting_fix(params: NavigatorParams, mode: Mode) -> Self {
        let mut n = Self::new(params, mode, [0.0; 3], 1e4);
        n.fixed = false;
        n
    }

    /// Switches mode.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Counters.
    pub fn stats(&self) -> NavStats {
        self.stats
    }

    /// Feeds one measurement (in arrival order).
    pub fn measure(&mut self, m: Measurement) {
        match m {
            Measurement::Ahrs { stamp, rpy, rates } => {
                self.propagate_to(stamp);
                self.rpy = rpy;
                self.rates = rates;
                self.rotation = rotation(rpy);
                self.started = true;
            }
            Measurement::Altitude { altitude, .. } => self.altitude = altitude,
            Measurement::Safety { .. } => {}
            Measurement::Usbl { stamp, .. } => {
                if self.mode == Mode::DeadReckoning {
                    self.stats.ignored += 1;
                } else if stamp >= self.time {
                    self.propagate_to(stamp);
                    self.record_and_apply(m);
                } else {
                    self.late(m);
                }
            }
            // GPS is used in either mode: it is the vehicle's own fix at the surface.
            Measurement::Dvl { stamp, .. }
            | Measurement::Depth { stamp, .. }
            | Measurement::Gps { stamp, .. } => {
                self.propagate_to(stamp.max(self.time));
                self.record_and_apply(m);
            }
        }
    }

    /// Propagates the estimate to `now` and returns it.
    pub fn estimate(&mut self, now: Nanos) -> NavState {
        self.propagate_to(now);
        NavState {
            stamp: self.time,
            position: [self.x[0], self.x[1], self.x[2]],
            velocity: [self.x[3], self.x[4], self.x[5]],
            rpy: self.rpy,
            rates: self.rates,
            position_sigma: [
                self.p[(0, 0)].sqrt(),
                self.p[(1, 1)].sqrt(),
                self.p[(2, 2)].sqrt(),
            ],
            altitude: self.altitude,
            mode: self.mode,
            valid: self.started && self.fixed,
        }
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            time: self.time,
            x: self.x,
            p: self.p,
        }
    }

    fn push(&mut self, event: Event) {
        let snap = self.snapshot();
        self.history.push_back((snap, event));
        let keep = (self.params.history * 1e9) as u64;
        while self
            .history
            .front()
            .is_some_and(|(s, _)| self.time.saturating_sub(s.time) > keep)
        {
            self.history.pop_front();
        }
    }

    fn propagate_to(&mut self, to: Nanos) {
        if to <= self.time {
            return;
        }
        let event = Event::Predict {
            to,
            rotation: self.rotation,
        };
        self.push(event);
        self.run(event);
    }

    fn record_and_apply(&mut self, m: Measurement) {
        self.push(Event::Update(m));
        self.run(Event::Update(m));
    }

    /// A fix older than the present: apply it where it belongs and replay what followed.
    fn late(&mut self, m: Measurement) {
        let stamp = m.stamp();
        // The last state at or before the fix's time.
        let Some(i) = self.history.iter().rposition(|(s, _)| s.time <= stamp) else {
            self.stats.too_late += 1;
            return;
        };
        let later: Vec<Event> = self.history.iter().skip(i).map(|(_, e)| *e).collect();
        let snap = self.history[i].0;
        self.history.truncate(i);
        self.time = snap.time;
        self.x = snap.x;
        self.p = snap.p;
        // Propagate to the fix's time with the attitude of that interval, apply it, replay.
        let rotation = match later.first() {
            Some(Event::Predict { rotation, .. }) => *rotation,
            _ => self.rotation,
        };
        let mut events = Vec::with_capacity(later.len() + 2);
        events.push(Event::Predict {
            to: stamp,
            rotation,
        });
        events.push(Event::Update(m));
        events.extend(later);
        for e in events {
            if let Event::Predict { to, .. } = e
                && to <= self.time
            {
                continue;
            }
            self.push(e);
            self.run(e);
        }
    }

    fn run(&mut self, event: Event) {
        match event {
            Event::Predict { to, rotation } => {
                let dt = (to - self.time) as f64 * 1e-9;
                self.time = to;
                let v = Vector3::new(self.x[3], self.x[4], self.x[5]);
                let dp = rotation * v * dt;
                self.x[0] += dp.x;
                self.x[1] += dp.y;
                self.x[2] += dp.z;
                let mut f = M6::identity();
                f.fixed_view_mut::<3, 3>(0, 3).copy_from(&(rotation * dt));
                let mut q = M6::zeros();
                let (qp, qv) = (self.params.position_noise, self.params.velocity_noise);
                for k in 0..3 {
                    q[(k, k)] = qp * qp * dt;
                    q[(k + 3, k + 3)] = qv * qv * dt;
                }
                self.p = f * self.p * f.transpose() + q;
            }
            Event::Update(m) => self.update(m),
        }
    }

    fn update(&mut self, m: Measurement) {
        match m {
            Measurement::Dvl { velocity, .. } => {
                let mut h = SMatrix::<f64, 3, 6>::zeros();
                h.fixed_view_mut::<3, 3>(0, 3)
                    .copy_from(&Matrix3::identity());
                let r = Matrix3::identity() * self.params.dvl_sigma.powi(2);
                let z = Vector3::from(velocity);
                self.correct(h, r, z);
            }
            Measurement::Usbl { position, .. } => {
                let range = Vector3::new(self.x[0], self.x[1], self.x[2]).norm();
                let s = self.params.usbl_sigma[0] + self.params.usbl_sigma[1] * range;
                let mut h = SMatrix::<f64, 3, 6>::zeros();
                h.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&Matrix3::identity());
                if self.correct(h, Matrix3::identity() * s * s, Vector3::from(position)) {
                    self.fixed = true;
                }
            }
            Measurement::Gps { position, .. } => {
                // Before the first fix the prior σ is 10 km: the fix sets the position.
                let mut h = SMatrix::<f64, 2, 6>::zeros();
                h[(0, 0)] = 1.0;
                h[(1, 1)] = 1.0;
                let r = SMatrix::<f64, 2, 2>::identity() * self.params.gps_sigma.powi(2);
                if self.correct(h, r, nalgebra::Vector2::from(position)) {
                    self.fixed = true;
                }
            }
            Measurement::Depth { depth, .. } => {
                let y = depth - self.x[2];
                let s = self.p[(2, 2)] + self.params.depth_sigma.powi(2);
                if y * y / s > self.params.gate_1dof && self.started {
                    self.stats.rejected += 1;
                    return;
                }
                let k = self.p.column(2) / s;
                self.x += k * y;
                let mut i_kh = M6::identity();
                for r in 0..6 {
                    i_kh[(r, 2)] -= k[r];
                }
                self.p = i_kh * self.p;
                self.stats.applied += 1;
            }
            Measurement::Ahrs { .. }
            | Measurement::Altitude { .. }
            | Measurement::Safety { .. } => {}
        }
    }

    /// A Kalman correction with measurement `z = h·x + noise(r)`, gated at 99.9 % for its
    /// dimension; whether it was applied.
    fn correct<const D: usize>(
        &mut self,
        h: SMatrix<f64, D, 6>,
        r: SMatrix<f64, D, D>,
        z: SVector<f64, D>,
    ) -> bool {
        let gate = match D {
            1 => self.params.gate_1dof,
            2 => self.params.gate_2dof,
            _ => self.params.gate_3dof,
        };
        let y = z - h * self.x;
        let s = h * self.p * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else {
            self.stats.rejected += 1;
            return false;
        };
        let d2 = (y.transpose() * s_inv * y)[0];
        if d2 > gate {
            self.stats.rejected += 1;
            return false;
        }
        let k = self.p * h.transpose() * s_inv;
        self.x += k * y;
        // Joseph form keeps P symmetric and positive.
        let i_kh = M6::identity() - k * h;
        self.p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
        self.stats.applied += 1;
        true
    }
}
