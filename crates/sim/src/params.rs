//! The vehicle description: mass, inertia, hydrodynamic coefficients, thrusters.
//!
//! Defaults: the Girona 500 lumped model of UWSim (`dynamics_g500.yaml`, see
//! `../shared/reference/vehicle-and-arm.md`), with thruster positions from the Stonefish
//! geometric model. Frames: NED world (x north, y east, z down); body frame x forward, y
//! starboard, z down, **origin at the centre of gravity** (the coefficients are taken about
//! it).

use serde::{Deserialize, Serialize};

/// One thruster.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrusterParams {
    /// Its name.
    pub name: String,
    /// Position in the body frame (m).
    pub position: [f64; 3],
    /// Direction of positive thrust in the body frame (unit vector).
    pub direction: [f64; 3],
    /// Thrust = `k·|u|·u` with `u = rpm_per_command · cmd`, `cmd ∈ [−1, 1]` (N).
    pub k: f64,
    /// Propeller speed per unit command.
    pub rpm_per_command: f64,
    /// First-order time constant of the thrust (s).
    pub time_constant: f64,
}

impl ThrusterParams {
    /// Thrust at full command (N).
    pub fn max_thrust(&self) -> f64 {
        self.k * self.rpm_per_command * self.rpm_per_command
    }
}

/// How the vehicle's buoyancy is set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Buoyancy {
    /// Displaced volume chosen so that buoyancy equals weight (a trimmed vehicle).
    Neutral,
    /// Buoyancy minus weight (N, positive floats up).
    Net(f64),
    /// The displaced volume (m³).
    Volume(f64),
}

/// The vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Dry mass (kg).
    pub mass: f64,
    /// Principal inertia about the centre of gravity (kg·m²).
    pub inertia: [f64; 3],
    /// Added mass, diagonal (surge, sway, heave: kg; roll, pitch, yaw: kg·m²).
    pub added_mass: [f64; 6],
    /// Linear damping, diagonal (N·s/m, N·m·s/rad).
    pub linear_damping: [f64; 6],
    /// Quadratic damping, diagonal (N·s²/m², N·m·s²/rad²).
    pub quadratic_damping: [f64; 6],
    /// Centre of buoyancy in the body frame (m; z negative = above the centre of gravity).
    pub centre_of_buoyancy: [f64; 3],
    /// Buoyancy.
    pub buoyancy: Buoyancy,
    /// Half extents of the hull's collision box (m).
    pub hull_half_extents: [f64; 3],
    /// Radius of the sphere whose submerged fraction scales buoyancy at the surface (m).
    pub surface_radius: f64,
    /// Heave damping while the hull crosses the surface (N·s/m): the energy that waves
    /// radiated by a floating body carry away, which the deep-water coefficients lack.
    pub surface_heave_damping: f64,
    /// Thrusters.
    pub thrusters: Vec<ThrusterParams>,
    /// The downward camera (the Girona 500's if absent).
    #[serde(default)]
    pub camera: CameraParams,
}

/// The downward-looking pinhole camera as mounted on the vehicle: the simulator renders its
/// detections from it and the vehicle architecture places them on the seabed with the same
/// figures (`bridge::camera_model`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraParams {
    /// Its position in the body frame (m); its optical axis is the body's z (down), the
    /// image's u starboard, v aft.
    pub position: [f64; 3],
    /// Image size (px): width, height.
    pub resolution: [f64; 2],
    /// Horizontal field of view (rad).
    pub hfov: f64,
    /// Radial distortion k1, k2 of normalised image coordinates (none by default).
    #[serde(default)]
    pub distortion: [f64; 2],
    /// Frames per second while it records images (Hz).
    #[serde(default = "default_image_rate")]
    pub rate: f64,
    /// Sensor noise, σ in grey levels of 8 bits.
    #[serde(default = "default_image_noise")]
    pub noise: f64,
    /// The lights' cone: half power at this angle off the optical axis (rad).
    #[serde(default = "default_light_half_angle")]
    pub light_half_angle: f64,
}

fn default_image_rate() -> f64 {
    2.0
}

fn default_image_noise() -> f64 {
    2.0
}

fn default_light_half_angle() -> f64 {
    40f64.to_radians()
}

impl Default for CameraParams {
    /// The Girona 500's camera: under the hull, forward of the centre, 640 × 480, 70°,
    /// 2 images a second.
    fn default() -> Self {
        Self {
            position: [0.3, 0.0, 0.5],
            resolution: [640.0, 480.0],
            hfov: 70f64.to_radians(),
            distortion: [0.0, 0.0],
            rate: default_image_rate(),
            noise: default_image_noise(),
            light_half_angle: default_light_half_angle(),
        }
    }
}

/// The world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterParams {
    /// Water density (kg/m³).
    pub density: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl Default for WaterParams {
    fn default() -> Self {
        Self {
            density: 1000.0,
            gravity: 9.81,
        }
    }
}

fn thruster(name: &str, position: [f64; 3], direction: [f64; 3]) -> ThrusterParams {
    ThrusterParams {
        name: name.to_owned(),
        position,
        direction,
        k: 6.835e-5,
        rpm_per_command: 1500.0,
        time_constant: 0.2,
    }
}

impl VehicleParams {
    /// Girona 500 (UWSim lumped model; Stonefish thruster positions).
    pub fn girona500() -> Self {
        Self {
            mass: 98.0,
            inertia: [8.0, 8.0, 8.0],
            added_mass: [49.0, 49.0, 49.0, 0.0, 0.0, 0.0],
            linear_damping: [0.0, 0.0, 0.0, 130.0, 130.0, 130.0],
            quadratic_damping: [148.0, 148.0, 148.0, 180.0, 180.0, 180.0],
            centre_of_buoyancy: [0.0, 0.0, -0.15],
            buoyancy: Buoyancy::Neutral,
            hull_half_extents: [0.75, 0.5, 0.5],
            surface_radius: 0.3,
            surface_heave_damping: 600.0,
            thrusters: vec![
                thruster("surge_port", [-0.3297, -0.2587, -0.021], [1.0, 0.0, 0.0]),
                thruster(
                    "surge_starboard",
                    [-0.3297, 0.2587, -0.021],
                    [1.0, 0.0, 0.0],
                ),
                thruster("heave_bow", [0.5347, 0.0, -0.3137], [0.0, 0.0, 1.0]),
                thruster("heave_stern", [-0.5827, 0.0, -0.3137], [0.0, 0.0, 1.0]),
                thruster("sway", [-0.0627, 0.0307, -0.021], [0.0, 1.0, 0.0]),
            ],
            camera: CameraParams::default(),
        }
    }

    /// The displaced volume (m³).
    pub fn volume(&self, water: &WaterParams) -> f64 {
        match self.buoyancy {
            Buoyancy::Neutral => self.mass / water.density,
            Buoyancy::Net(net) => {
                (self.mass * water.gravity + net) / (water.density * water.gravity)
            }
            Buoyancy::Volume(v) => v,
        }
    }

    /// Checks that the description can be simulated; says which field is wrong and why.
    pub fn validate(&self) -> Result<(), crate::Error> {
        let bad = |field: &str, why: &str| {
            Err(crate::Error::Params {
                field: field.to_owned(),
                why: why.to_owned(),
            })
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return bad("mass", "must be a positive number");
        }
        if !finite(&self.inertia) || self.inertia.iter().any(|&i| i <= 0.0) {
            return bad("inertia", "must be three positive numbers");
        }
        for (name, v) in [
            ("added_mass", &self.added_mass),
            ("linear_damping", &self.linear_damping),
            ("quadratic_damping", &self.quadratic_damping),
        ] {
            if !finite(v) || v.iter().any(|&x| x < 0.0) {
                return bad(name, "must be six numbers ≥ 0");
            }
        }
        if !finite(&self.centre_of_buoyancy) {
            return bad("centre_of_buoyancy", "must be finite");
        }
        let v = self.volume(&WaterParams::default());
        if !(v.is_finite() && v > 0.0) {
            return bad("buoyancy", "gives a displaced volume ≤ 0");
        }
        if !finite(&self.hull_half_extents) || self.hull_half_extents.iter().any(|&h| h <= 0.0) {
            return bad("hull_half_extents", "must be three positive numbers");
        }
        if !(self.surface_radius.is_finite() && self.surface_radius > 0.0) {
            return bad("surface_radius", "must be positive");
        }
        if !(self.surface_heave_damping.is_finite() && self.surface_heave_damping >= 0.0) {
            return bad("surface_heave_damping", "must be ≥ 0");
        }
        let c = &self.camera;
        if !finite(&c.position) {
            return bad("camera.position", "must be finite");
        }
        if !finite(&c.resolution) || c.resolution.iter().any(|&r| r < 1.0) {
            return bad("camera.resolution", "must be two sizes of at least 1 px");
        }
        if !(c.hfov.is_finite() && c.hfov > 0.0 && c.hfov < std::f64::consts::PI) {
            return bad("camera.hfov", "must be between 0 and π rad");
        }
        if c.resolution.iter().any(|&r| r > 8192.0 || r.fract() != 0.0) {
            return bad("camera.resolution", "must be whole pixels, at most 8192");
        }
        if !finite(&c.distortion) || c.distortion.iter().any(|k| k.abs() > 1.0) {
            return bad("camera.distortion", "must be two coefficients within ±1");
        }
        if !(c.rate.is_finite() && c.rate > 0.0 && c.rate <= 30.0) {
            return bad("camera.rate", "must be a rate in (0, 30] Hz");
        }
        if !(c.noise.is_finite() && c.noise >= 0.0) {
            return bad("camera.noise", "must be ≥ 0 (grey levels)");
        }
        if !(c.light_half_angle.is_finite() && c.light_half_angle > 0.0) {
            return bad("camera.light_half_angle", "must be a positive angle (rad)");
        }
        for (i, t) in self.thrusters.iter().enumerate() {
            let field = format!("thrusters[{i}] ({})", t.name);
            let norm = t.direction.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !finite(&t.position) || (norm - 1.0).abs() >= 1e-6 || norm.is_nan() {
                return bad(&field, "needs a finite position and a unit direction");
            }
            let positive = |x: f64| x.is_finite() && x > 0.0;
            if !(positive(t.k)
                && positive(t.rpm_per_command)
                && t.time_constant.is_finite()
                && t.time_constant >= 0.0)
            {
                return bad(
                    &field,
                    "needs k > 0, rpm_per_command > 0, time_constant ≥ 0",
                );
            }
        }
        Ok(())
    }

    /// Reads a vehicle description (TOML); every field is required.
    pub fn from_toml(text: &str) -> Result<Self, crate::Error> {
        let p: Self = toml::from_str(text).map_err(|e| crate::Error::Toml {
            what: "vehicle description",
            detail: e.to_string(),
        })?;
        p.validate()?;
        Ok(p)
    }
}

/// A vehicle description file: the vehicle, and its arm and jaws if it carries them.
/// (Sensor rates and noise live in the scenario, which is where they change: water turbidity,
/// USBL quality.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleDescription {
    /// The vehicle.
    pub vehicle: VehicleParams,
    /// The manipulator.
    #[serde(default)]
    pub arm: Option<crate::arm::ArmParams>,
    /// Its jaws (only with an arm).
    #[serde(default)]
    pub jaws: Option<crate::grasp::JawParams>,
}

/// The shipped description of the Girona 500 with the ARM 5E (`missions/vehicles/girona500.toml`).
pub const GIRONA500_TOML: &str = include_str!("../../../missions/vehicles/girona500.toml");

impl VehicleDescription {
    /// Girona 500 with the ARM 5E and its jaws (the built-in defaults).
    pub fn girona500_arm5e() -> Self {
        Self {
            vehicle: VehicleParams::girona500(),
            arm: Some(crate::arm::ArmParams::arm5e()),
            jaws: Some(crate::grasp::JawParams::default()),
        }
    }

    /// Reads and checks a description (TOML).
    pub fn from_toml(text: &str) -> Result<Self, crate::Error> {
        let d: Self = toml::from_str(text).map_err(|e| crate::Error::Toml {
            what: "vehicle description",
            detail: e.to_string(),
        })?;
        d.vehicle.validate()?;
        if let Some(a) = &d.arm {
            a.validate()?;
        }
        if d.jaws.is_some() && d.arm.is_none() {
            return Err(crate::Error::Params {
                field: "jaws".into(),
                why: "need an arm".into(),
            });
        }
        Ok(d)
    }
}
