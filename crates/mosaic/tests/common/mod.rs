//! A survey rendered by the simulator along a lawnmower, with a navigation that drifts as
//! dead reckoning does (for the tests and the benchmark).

#![allow(dead_code)]

use mosaic::{Nav, Shot, Survey, Truth};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use sim::{Scenario, Simulation, VehicleDescription};

/// The pattern: the area (north min, east min, north max, east max; m), the altitude (m),
/// the tracks' spacing and the images' spacing along them (m).
#[derive(Clone, Copy, Debug)]
pub struct Pattern {
    pub area: [f64; 4],
    pub altitude: f64,
    pub track_spacing: f64,
    pub image_spacing: f64,
}

/// A 4 m × 4 m survey around the default world's object at 2 m altitude, four tracks 1 m
/// apart, images every 0.36 m.
pub const SMALL: Pattern = Pattern {
    area: [10.0, -6.0, 14.0, -2.0],
    altitude: 2.0,
    track_spacing: 1.0,
    image_spacing: 0.36,
};

/// Renders the survey of `pattern` in the default world seeded `seed` with sensor noise
/// `noise` (grey levels); with `drift`, the navigation's position walks by 1 cm per image
/// and 0.4 % of the distance, its heading 0.5° off.
pub fn survey(pattern: Pattern, seed: u64, noise: f64, drift: bool) -> Survey {
    let mut scenario = Scenario::default_scenario().expect("scenario");
    scenario.seed = seed;
    let mut d = VehicleDescription::girona500_arm5e();
    d.vehicle.camera.noise = noise;
    let camera = sim::camera_of(&d.vehicle.camera);
    let mut w = Simulation::of(scenario, &d).expect("world");
    w.set_lights(true);
    let depth = w.scenario().seabed_depth;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let step = Normal::new(0.0, 0.01).expect("σ");
    let mut err = [0.0f64; 2];
    let mut shots = Vec::new();
    let [n0, e0, n1, e1] = pattern.area;
    let tracks = ((e1 - e0) / pattern.track_spacing).round().max(1.0) as usize;
    let per_track = ((n1 - n0) / pattern.image_spacing).round().max(1.0) as usize;
    for track in 0..tracks {
        let east = e0 + pattern.track_spacing * (track as f64 + 0.5);
        let (from, to, yaw) = if track % 2 == 0 {
            (n0, n1, 0.0)
        } else {
            (n1, n0, std::f64::consts::PI)
        };
        for k in 0..=per_track {
            let north = from + (to - from) * k as f64 / per_track as f64;
            let n = shots.len() as f64;
            let rpy = [
                0.03 * (0.7 * n).sin(),
                0.02 * (0.5 * n).cos(),
                yaw + 0.01 * (0.3 * n).sin(),
            ];
            // The camera is 0.3 m ahead of the centre: the centre trails it.
            let pos = [north - 0.3 * yaw.cos(), east, depth - pattern.altitude];
            w.sim_mut().set_vehicle(pos, rpy, [0.0; 3], [0.0; 3]);
            let frame = w.render(shots.len() as u32);
            if drift {
                err[0] += step.sample(&mut rng) + 0.004 * pattern.image_spacing;
                err[1] += step.sample(&mut rng) - 0.002 * pattern.image_spacing;
            }
            let nav_pose = camera::Pose {
                position: [pos[0] + err[0], pos[1] + err[1], pos[2]],
                rpy: [
                    rpy[0],
                    rpy[1],
                    rpy[2] + if drift { 0.5f64.to_radians() } else { 0.0 },
                ],
            };
            // The σ a dead-reckoning filter would give: the random walk's and the bias's.
            let k = shots.len() as f64;
            let sigma = if drift {
                0.01 + 0.01 * k.sqrt() + 0.005 * k * pattern.image_spacing
            } else {
                0.01
            };
            shots.push(Shot {
                seq: frame.seq,
                stamp: frame.seq as u64 * 500_000_000,
                image: frame.image().expect("image"),
                nav: Some(Nav {
                    pose: nav_pose,
                    sigma: [sigma, sigma, 0.01],
                    altitude: Some(pattern.altitude / (rpy[0].cos() * rpy[1].cos())),
                }),
                truth: Some(Truth {
                    pose: camera::Pose { position: pos, rpy },
                    seabed_depth: depth,
                }),
            });
        }
    }
    let m = pattern.track_spacing / 2.0;
    Survey {
        camera,
        shots,
        area: Some(([n0 + m, n1 - m], [e0 + m, e1 - m])),
        warnings: Vec::new(),
    }
}
