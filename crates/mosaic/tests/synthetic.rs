//! The mosaic of a survey rendered by the simulator along a lawnmower, with a navigation
//! that drifts as dead reckoning does: the registration against the true poses, against the
//! navigation alone, with and without sensor noise; the same input gives the same bytes.

use mosaic::{Nav, Options, Shot, Survey, Truth};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use sim::{Scenario, Simulation, VehicleDescription};

/// A 4 m × 4 m survey around the default world's object at 2 m altitude, images every
/// 0.35 m, four tracks 1 m apart; the navigation drifts by a random walk of 1 cm per image
/// and 0.4 % of the distance, its heading 0.5° off.
fn survey(seed: u64, noise: f64, drift: bool) -> Survey {
    let mut scenario = Scenario::default_scenario().expect("scenario");
    scenario.seed = seed;
    let mut d = VehicleDescription::girona500_arm5e();
    d.vehicle.camera.noise = noise;
    let camera = sim::render::camera_of(&d.vehicle.camera);
    let mut w = Simulation::of(scenario, &d).expect("world");
    w.set_lights(true);
    let depth = w.scenario().seabed_depth;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let step = Normal::new(0.0, 0.01).expect("σ");
    let mut err = [0.0f64; 2];
    let mut shots = Vec::new();
    let mut travelled = 0.0;
    for track in 0..4 {
        let east = -5.5 + track as f64;
        let (from, to, yaw) = if track % 2 == 0 {
            (10.0, 14.0, 0.0)
        } else {
            (14.0, 10.0, std::f64::consts::PI)
        };
        for k in 0..=11 {
            let north = from + (to - from) * k as f64 / 11.0;
            let n = shots.len() as f64;
            let rpy = [
                0.03 * (0.7 * n).sin(),
                0.02 * (0.5 * n).cos(),
                yaw + 0.01 * (0.3 * n).sin(),
            ];
            // The camera is 0.3 m ahead of the centre: the centre trails it.
            let pos = [north - 0.3 * yaw.cos(), east, depth - 2.0];
            w.sim_mut().set_vehicle(pos, rpy, [0.0; 3], [0.0; 3]);
            let frame = w.render(shots.len() as u32);
            travelled += 0.36;
            if drift {
                err[0] += step.sample(&mut rng) + 0.004 * 0.36;
                err[1] += step.sample(&mut rng) - 0.002 * 0.36;
            }
            let nav_pose = camera::Pose {
                position: [pos[0] + err[0], pos[1] + err[1], pos[2]],
                rpy: [
                    rpy[0],
                    rpy[1],
                    rpy[2] + if drift { 0.5f64.to_radians() } else { 0.0 },
                ],
            };
            let sigma = if drift {
                0.01 + 0.01 * (shots.len() as f64).sqrt()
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
                    altitude: Some(2.0 / (rpy[0].cos() * rpy[1].cos())),
                }),
                truth: Some(Truth {
                    pose: camera::Pose { position: pos, rpy },
                    seabed_depth: depth,
                }),
            });
        }
    }
    assert!(travelled > 15.0);
    Survey {
        camera,
        shots,
        area: Some(([10.5, 13.5], [-5.5, -2.5])),
        warnings: Vec::new(),
    }
}

fn build(s: &Survey, navigation_only: bool) -> mosaic::Mosaic {
    let o = Options {
        navigation_only,
        ..Options::default()
    };
    mosaic::build(s, &o, &mut |_, _, _| {}).expect("a mosaic")
}

#[test]
fn registration_beats_the_drifting_navigation_and_is_subpixel_without_noise() {
    for (noise, bound) in [(0.0, 1.0), (2.0, 2.0)] {
        let s = survey(3, noise, true);
        let m = build(&s, false);
        let nav = build(&s, true);
        let q = m.report.quality.clone().expect("truth");
        let qn = nav.report.quality.clone().expect("truth");
        eprintln!(
            "noise {noise}: registration {:.2} px, navigation alone {:.2} px; {} of {} pairs, {:?} by navigation only; placement {:?}",
            q.registration_rms_px,
            qn.registration_rms_px,
            m.report.pairs_accepted,
            m.report.pairs_tried,
            m.report.navigation_only,
            q.placement
        );
        assert!(
            q.registration_rms_px <= bound,
            "noise {noise}: {:.2} px",
            q.registration_rms_px
        );
        assert!(
            qn.registration_rms_px >= 3.0 * q.registration_rms_px,
            "noise {noise}: {:.2} px against {:.2} px by the navigation alone",
            q.registration_rms_px,
            qn.registration_rms_px
        );
        assert!(
            m.report.coverage.expect("area") >= 0.95,
            "{:?}",
            m.report.coverage
        );
        assert!(
            m.report.navigation_only.is_empty(),
            "{:?}",
            m.report.navigation_only
        );
    }
}

#[test]
fn the_same_survey_gives_the_same_mosaic_and_another_seed_another() {
    let a = build(&survey(5, 2.0, true), false);
    let b = build(&survey(5, 2.0, true), false);
    assert_eq!(a.image.as_raw(), b.image.as_raw());
    assert_eq!(a.origin, b.origin);
    let c = build(&survey(6, 2.0, true), false);
    assert_ne!(a.image.as_raw(), c.image.as_raw());
}

#[test]
fn a_textureless_image_falls_back_to_the_navigation_and_is_named() {
    let mut s = survey(3, 2.0, false);
    // One image flat grey (a featureless patch): no pair of it is accepted.
    let seq = s.shots[14].seq;
    for p in s.shots[14].image.pixels_mut() {
        p[0] = 90;
    }
    let m = build(&s, false);
    assert!(
        m.report.navigation_only.contains(&seq),
        "{:?}",
        m.report.navigation_only
    );
    assert!(
        m.report
            .warnings
            .iter()
            .any(|w| w.contains("placed by the navigation only") && w.contains(&seq.to_string())),
        "{:?}",
        m.report.warnings
    );
}
