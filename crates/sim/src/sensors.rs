//! Simulated sensors: what the architectures see (they never read ground truth).
//!
//! Every sensor has its own random stream (ChaCha8, seeded from the scenario's seed and the
//! sensor's index), so adding or removing one sensor does not change another's noise, and a
//! run is reproducible from its seed. Readings are stamped with the time they are true;
//! USBL fixes also say when they arrive (late by the acoustic travel time).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::world::VehicleTruth;

/// Rates, ranges and noise (σ, one standard deviation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// DVL rate (Hz).
    pub dvl_rate: f64,
    /// DVL noise: relative to speed (fraction) and absolute (m/s).
    pub dvl_sigma: [f64; 2],
    /// DVL bottom-lock altitude range (m).
    pub dvl_altitude: [f64; 2],
    /// σ of the DVL's scale-factor error (fraction), drawn once per run from the seed.
    pub dvl_scale_sigma: f64,
    /// σ of the AHRS heading bias (rad), drawn once per run: what makes dead reckoning drift.
    pub heading_bias_sigma: f64,
    /// Pressure depth rate (Hz) and σ (m).
    pub depth_rate: f64,
    /// Depth σ (m).
    pub depth_sigma: f64,
    /// AHRS rate (Hz).
    pub ahrs_rate: f64,
    /// AHRS σ: roll/pitch, yaw (rad).
    pub ahrs_sigma: [f64; 2],
    /// AHRS rate-gyro σ (rad/s).
    pub gyro_sigma: f64,
    /// USBL fix period (s).
    pub usbl_period: f64,
    /// USBL range σ (m) and bearing σ (rad).
    pub usbl_sigma: [f64; 2],
    /// Probability that a fix is lost.
    pub usbl_dropout: f64,
    /// Speed of sound (m/s).
    pub sound_speed: f64,
    /// Processing delay of a fix, on top of the travel time (s).
    pub usbl_latency: f64,
    /// GPS rate (Hz); a fix only while the antenna is out of the water.
    pub gps_rate: f64,
    /// GPS horizontal σ per axis (m; an SBAS-corrected receiver).
    pub gps_sigma: f64,
    /// Shallower than this (m) the antenna is out of the water.
    pub gps_depth: f64,
    /// Altimeter (echo sounder) rate (Hz), σ (m), maximum range (m).
    pub altimeter_rate: f64,
    /// Altimeter σ (m).
    pub altimeter_sigma: f64,
    /// Altimeter range (m).
    pub altimeter_range: f64,
    /// Safety sensors' rate (Hz): battery, leak, temperature.
    pub safety_rate: f64,
    /// Arm sensors' rate (Hz): encoders, jaw opening and contact, wrist force/torque.
    pub arm_rate: f64,
    /// Encoder σ (rad).
    pub encoder_sigma: f64,
    /// Wrist force σ (N).
    pub force_sigma: f64,
    /// Wrist torque σ (N·m).
    pub torque_sigma: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            dvl_rate: 5.0,
            dvl_sigma: [0.003, 0.003],
            dvl_altitude: [0.3, 30.0],
            dvl_scale_sigma: 0.002,
            heading_bias_sigma: 0.5f64.to_radians(),
            depth_rate: 10.0,
            depth_sigma: 0.02,
            ahrs_rate: 50.0,
            ahrs_sigma: [0.1f64.to_radians(), 0.5f64.to_radians()],
            gyro_sigma: 1.7e-5,
            usbl_period: 1.5,
            usbl_sigma: [0.01, 0.1f64.to_radians()],
            usbl_dropout: 0.05,
            sound_speed: 1500.0,
            usbl_latency: 0.2,
            gps_rate: 1.0,
            gps_sigma: 0.5,
            gps_depth: 0.5,
            altimeter_rate: 5.0,
            altimeter_sigma: 0.02,
            altimeter_range: 50.0,
            safety_rate: 1.0,
            arm_rate: 100.0,
            encoder_sigma: 0.001,
            force_sigma: 0.25,
            torque_sigma: 0.005,
        }
    }
}

/// One reading. `stamp`: when it is true (ns of simulated time).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "sensor", rename_all = "snake_case")]
pub enum Reading {
    /// Body velocity over the seabed; `valid` only with bottom lock.
    Dvl {
        /// When.
        stamp: u64,
        /// u, v, w (m/s).
        velocity: [f64; 3],
        /// Bottom lock.
        valid: bool,
    },
    /// Depth from pressure (m).
    Depth {
        /// When.
        stamp: u64,
        /// Depth.
        depth: f64,
    },
    /// Attitude and rates.
    Ahrs {
        /// When.
        stamp: u64,
        /// Roll, pitch, yaw (rad).
        rpy: [f64; 3],
        /// p, q, r (rad/s).
        rates: [f64; 3],
    },
    /// A USBL position fix, true at `stamp`, available at `arrival`.
    Usbl {
        /// When the vehicle was there.
        stamp: u64,
        /// When the fix reaches the vehicle.
        arrival: u64,
        /// NED position (m).
        position: [f64; 3],
    },
    /// Altitude above the seabed (m); `None` out of range.
    Altimeter {
        /// When.
        stamp: u64,
        /// Altitude.
        altitude: Option<f64>,
    },
    /// A GPS fix of the antenna (north, east; m), only at the surface.
    Gps {
        /// When.
        stamp: u64,
        /// North, east.
        position: [f64; 2],
    },
    /// Joint encoders, jaws, wrist force.
    Arm {
        /// When.
        stamp: u64,
        /// Joint angles (rad).
        joints: [f64; 4],
        /// Opening between the fingers (m).
        opening: f64,
        /// Each finger touches something graspable.
        contact: [bool; 2],
        /// Force on the wrist in the tool frame (N).
        force: [f64; 3],
        /// Torque about the wrist in the tool frame (N·m).
        torque: [f64; 3],
    },
    /// Battery, leak, internal temperature.
    Safety {
        /// When.
        stamp: u64,
        /// State of charge (0..1).
        battery: f64,
        /// Water inside.
        leak: bool,
        /// Internal temperature (°C).
        temperature: f64,
    },
}

impl Reading {
    /// When the architecture can have it (a USBL fix arrives late).
    pub fn available_at(&self) -> u64 {
        match *self {
            Reading::Usbl { arrival, .. } => arrival,
            Reading::Dvl { stamp, .. }
            | Reading::Depth { stamp, .. }
            | Reading::Ahrs { stamp, .. }
            | Reading::Altimeter { stamp, .. }
            | Reading::Gps { stamp, .. }
            | Reading::Arm { stamp, .. }
            | Reading::Safety { stamp, .. } => stamp,
        }
    }
}

/// The arm's true state (computed by the simulation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmTruth {
    /// Joint angles (rad).
    pub joints: [f64; 4],
    /// Jaw opening (m).
    pub opening: f64,
    /// Finger contacts.
    pub contact: [bool; 2],
    /// Wrist force in the tool frame (N).
    pub force: [f64; 3],
    /// Wrist torque in the tool frame (N·m).
    pub torque: [f64; 3],
}

/// What the sensors see of the world besides the vehicle.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Environment {
    /// Range below the vehicle to the seabed or whatever lies on it (m), if within the
    /// sensors' reach.
    pub altitude: Option<f64>,
    /// USBL available now (not in an outage window).
    pub usbl: bool,
    /// DVL working.
    pub dvl: bool,
    /// Battery state of charge.
    pub battery: f64,
    /// Leak.
    pub leak: bool,
    /// Internal temperature.
    pub temperature: f64,
    /// The arm, if there is one.
    pub arm: Option<ArmTruth>,
}

const N_SENSORS: usize = 9;

/// The sensor suite.
#[derive(Debug)]
pub struct Sensors {
    params: SensorParams,
    rngs: Vec<ChaCha8Rng>,
    next: [u64; N_SENSORS],
    in_flight: Vec<Reading>,
    /// DVL scale factor (1 + error) and AHRS heading bias, fixed for the run.
    dvl_scale: f64,
    heading_bias: f64,
}

fn period_ns(rate: f64) -> u64 {
    if rate > 0.0 && rate.is_finite() {
        (1e9 / rate).round() as u64
    } else {
        u64::MAX
    }
}

fn gauss(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    if sigma > 0.0 && sigma.is_finite() {
        Normal::new(0.0, sigma).map_or(0.0, |n| n.sample(rng))
    } else {
        0.0
    }
}

impl Sensors {
    /// The suite, seeded. (The camera's images are the renderer's, `crate::render`.)
    pub fn new(params: SensorParams, seed: u64) -> Self {
        let rngs: Vec<ChaCha8Rng> = (0..N_SENSORS as u64)
            .map(|i| {
                let mut r = ChaCha8Rng::seed_from_u64(seed);
                r.set_stream(i);
                r
            })
            .collect();
        // The biases come from their own stream, so that they do not shift any sensor's noise.
        let mut bias = ChaCha8Rng::seed_from_u64(seed);
        bias.set_stream(1000);
        let dvl_scale = 1.0 + gauss(&mut bias, params.dvl_scale_sigma);
        let heading_bias = gauss(&mut bias, params.heading_bias_sigma);
        Self {
            params,
            rngs,
            next: [0; N_SENSORS],
            in_flight: Vec::new(),
            dvl_scale,
            heading_bias,
        }
    }

    /// Whether the DVL or the altimeter samples at `now` (they need the range below).
    pub fn altitude_due(&self, now: u64) -> bool {
        now >= self.next[0] || now >= self.next[4]
    }

    /// Whether the arm's sensors sample at `now`.
    pub fn arm_due(&self, now: u64) -> bool {
        now >= self.next[7]
    }

    /// The parameters.
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    /// Samples every sensor due at `now` into `out`, and every USBL fix whose arrival time
    /// has come.
    pub fn sample(
        &mut self,
        now: u64,
        truth: &VehicleTruth,
        env: &Environment,
        out: &mut Vec<Reading>,
    ) {
        let p = &self.params;
        let periods = [
            period_ns(p.dvl_rate),
            period_ns(p.depth_rate),
            period_ns(p.ahrs_rate),
            (p.usbl_period * 1e9).round() as u64,
            period_ns(p.altimeter_rate),
            period_ns(p.safety_rate),
            // Slot 6 was the camera's detections (the images are rendered now): kept empty so
            // that the other sensors keep their noise streams.
            u64::MAX,
            period_ns(p.arm_rate),
            period_ns(p.gps_rate),
        ];
        let altitude = env.altitude;
        for (i, &period) in periods.iter().enumerate() {
            if period == u64::MAX || now < self.next[i] {
                continue;
            }
            self.next[i] = now + period;
            let rng = &mut self.rngs[i];
            match i {
                0 => {
                    let lock = env.dvl
                        && altitude
                            .is_some_and(|a| a >= p.dvl_altitude[0] && a <= p.dvl_altitude[1]);
                    let v = truth.body_velocity;
                    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    let sigma = p.dvl_sigma[0] * speed + p.dvl_sigma[1];
                    let k = self.dvl_scale;
                    let velocity = if lock {
                        [
                            k * v[0] + gauss(rng, sigma),
                            k * v[1] + gauss(rng, sigma),
                            k * v[2] + gauss(rng, sigma),
                        ]
                    } else {
                        [0.0; 3]
                    };
                    out.push(Reading::Dvl {
                        stamp: now,
                        velocity,
                        valid: lock,
                    });
                }
                1 => out.push(Reading::Depth {
                    stamp: now,
                    depth: truth.position[2] + gauss(rng, p.depth_sigma),
                }),
                2 => {
                    let r = truth.rpy;
                    let w = truth.body_rates;
                    let s = p.ahrs_sigma;
                    out.push(Reading::Ahrs {
                        stamp: now,
                        rpy: [
                            r[0] + gauss(rng, s[0]),
                            r[1] + gauss(rng, s[0]),
                            r[2] + self.heading_bias + gauss(rng, s[1]),
                        ],
                        rates: [
                            w[0] + gauss(rng, p.gyro_sigma),
                            w[1] + gauss(rng, p.gyro_sigma),
                            w[2] + gauss(rng, p.gyro_sigma),
                        ],
                    });
                }
                3 => {
                    // Keep the random sequence independent of outages: draw first.
                    let lost = rand::Rng::random::<f64>(rng) < p.usbl_dropout;
                    let x = truth.position;
                    let range = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                    let dr = gauss(rng, p.usbl_sigma[0]);
                    let lateral = [gauss(rng, p.usbl_sigma[1]), gauss(rng, p.usbl_sigma[1])];
                    if env.usbl && !lost {
                        // Range error along the line of sight, bearing errors across it.
                        let los = if range > 1e-6 {
                            [x[0] / range, x[1] / range, x[2] / range]
                        } else {
                            [0.0, 0.0, 1.0]
                        };
                        let (a, b) = perpendiculars(los);
                        let position = [
                            x[0] + los[0] * dr + range * (a[0] * lateral[0] + b[0] * lateral[1]),
                            x[1] + los[1] * dr + range * (a[1] * lateral[0] + b[1] * lateral[1]),
                            x[2] + los[2] * dr + range * (a[2] * lateral[0] + b[2] * lateral[1]),
                        ];
                        let travel = 2.0 * range / p.sound_speed + p.usbl_latency;
                        self.in_flight.push(Reading::Usbl {
                            stamp: now,
                            arrival: now + (travel * 1e9).round() as u64,
                            position,
                        });
                    }
                }
                4 => {
                    let a = altitude.filter(|&a| a >= 0.0 && a <= p.altimeter_range);
                    out.push(Reading::Altimeter {
                        stamp: now,
                        altitude: a.map(|a| a + gauss(rng, p.altimeter_sigma)),
                    });
                }
                5 => out.push(Reading::Safety {
                    stamp: now,
                    battery: env.battery,
                    leak: env.leak,
                    temperature: env.temperature,
                }),
                8 => {
                    // Draw first: the noise sequence does not depend on the dives.
                    let (n, e) = (gauss(rng, p.gps_sigma), gauss(rng, p.gps_sigma));
                    if truth.position[2] < p.gps_depth {
                        out.push(Reading::Gps {
                            stamp: now,
                            position: [truth.position[0] + n, truth.position[1] + e],
                        });
                    }
                }
                _ => {
                    if let Some(a) = env.arm {
                        out.push(Reading::Arm {
                            stamp: now,
                            joints: a.joints.map(|q| q + gauss(rng, p.encoder_sigma)),
                            opening: a.opening + gauss(rng, p.encoder_sigma * 0.05),
                            contact: a.contact,
                            force: a.force.map(|f| f + gauss(rng, p.force_sigma)),
                            torque: a.torque.map(|t| t + gauss(rng, p.torque_sigma)),
                        });
                    }
                }
            }
        }
        let mut i = 0;
        while i < self.in_flight.len() {
            if self.in_flight[i].available_at() <= now {
                out.push(self.in_flight.remove(i));
            } else {
                i += 1;
            }
        }
    }
}

/// Two unit vectors perpendicular to `v` and to each other.
fn perpendiculars(v: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if v[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |a: [f64; 3]| {
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [a[0] / n, a[1] / n, a[2] / n]
    };
    let a = norm(cross(v, helper));
    let b = cross(v, a);
    (a, b)
}
