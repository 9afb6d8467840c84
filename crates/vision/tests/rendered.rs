//! The detector on the simulator's rendered frames: what `SearchObject` sees.

use sim::{Scenario, Simulation, VehicleParams};
use vision::{Appearance, Options, find, headless};

/// The frames of one second with the camera `altitude` m above the object's top, offset
/// (north, east) in the world, at 10 Hz.
fn above_object(altitude: f64, lights: bool, offset: [f64; 2]) -> Vec<image::GrayImage> {
    let mut s = Scenario::default_scenario().expect("default");
    let o = s
        .object
        .clone()
        .expect("the default scenario has an object");
    let mut v = VehicleParams::girona500();
    v.camera.rate = 10.0;
    let cam = v.camera.position;
    s.start = [
        o.position[0] - cam[0] + offset[0],
        o.position[1] + offset[1],
        s.seabed_depth - o.size[2] - altitude - cam[2],
    ];
    s.current = [0.0; 3];
    let mut sim = Simulation::new(s, v, None).expect("valid");
    sim.set_lights(lights);
    sim.set_recording(true);
    let mut out = Vec::new();
    for _ in 0..500 {
        sim.step();
        out.extend(sim.take_frames().iter().filter_map(sim::Frame::image));
    }
    out
}

/// The object's expected length and width in pixels `range` m below the camera.
fn expected(range: f64) -> [f64; 2] {
    let p = VehicleParams::girona500().camera;
    let f = 320.0 / (p.hfov / 2.0).tan();
    [f * 0.3 / range, f * 0.19 / range]
}

#[test]
fn the_lit_target_below_is_found_with_its_size_and_orientation() {
    let frames = above_object(1.2, true, [0.0, 0.0]);
    assert_eq!(frames.len(), 10, "10 Hz");
    let e = expected(1.2);
    let found: Vec<_> = frames
        .iter()
        .filter_map(|f| find(f, e, None, &Options::default()).into_iter().next())
        .collect();
    assert_eq!(found.len(), 10, "seen in every frame");
    for c in &found {
        // Right below the camera (the vehicle sways a little in a second).
        assert!((c.centroid[0] - 320.0).abs() < 15.0, "{c:?}");
        assert!((c.centroid[1] - 240.0).abs() < 15.0, "{c:?}");
        // The bright top inside its dark outline: a little smaller than the box.
        assert!(
            c.size[0] / e[0] > 0.8 && c.size[0] / e[0] < 1.05,
            "{c:?} vs {e:?}"
        );
        assert!(
            c.size[1] / e[1] > 0.75 && c.size[1] / e[1] < 1.05,
            "{c:?} vs {e:?}"
        );
        // The object's heading −0.26625 rad, the vehicle's 0.
        assert!(headless(c.axis + 0.26625).abs() < 0.03, "{c:?}");
    }
    // Off centre to starboard: the centroid moves right.
    let side = above_object(1.2, true, [0.0, -0.4]);
    for f in &side {
        let c = &find(f, e, None, &Options::default())[0];
        assert!(c.centroid[0] > 400.0, "{c:?}");
    }
    // Out of the field of view 3 m aside: nothing of its size.
    for f in above_object(1.2, true, [0.0, 3.0]) {
        assert!(find(&f, e, None, &Options::default()).is_empty());
    }
}

#[test]
fn the_appearance_cropped_from_one_view_matches_another() {
    // One view from 2 m, another from 1.2 m and to one side: the grids agree.
    let high = above_object(2.0, true, [0.0, 0.0]);
    let c = &find(&high[0], expected(2.0), None, &Options::default())[0];
    let a = Appearance::sample(&high[0], c.centroid, c.axis, c.size).expect("in the image");
    let low = above_object(1.2, true, [0.2, -0.3]);
    let seen = find(&low[0], expected(1.2), Some(&a), &Options::default());
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert!(seen[0].score.expect("scored") > 0.8, "{seen:?}");
}
