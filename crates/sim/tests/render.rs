//! The camera's images: rendered from the true pose, the object where it lies, lit by the
//! lights only when they are on, deterministic from the seed.

use sim::{Scenario, Simulation, VehicleDescription};

fn world(seed: u64) -> Simulation {
    let mut s = Scenario::default_scenario().expect("default scenario");
    s.seed = seed;
    Simulation::of(s, &VehicleDescription::girona500_arm5e()).expect("world")
}

/// The vehicle 3 m above the seabed with the camera over the object.
fn over_object(sim: &mut Simulation, yaw: f64) {
    let o = sim.scenario().object.clone().expect("object");
    let depth = sim.scenario().seabed_depth - 3.0;
    let (s, c) = yaw.sin_cos();
    // The camera is 0.3 m forward of the centre.
    let at = [o.position[0] - 0.3 * c, o.position[1] - 0.3 * s, depth];
    sim.sim_mut()
        .set_vehicle(at, [0.0, 0.0, yaw], [0.0; 3], [0.0; 3]);
}

fn mean(p: &[u8]) -> f64 {
    p.iter().map(|&x| x as f64).sum::<f64>() / p.len() as f64
}

#[test]
fn the_object_shows_where_it_lies_and_turns_with_the_vehicle() {
    let mut sim = world(1);
    sim.set_lights(true);
    for yaw in [0.0, 1.0, 3.0] {
        over_object(&mut sim, yaw);
        let f = sim.render(0);
        assert_eq!((f.width, f.height, f.pixels.len()), (640, 480, 640 * 480));
        // The object (0.3 × 0.19 m, albedo 0.93) is at the image's centre: bright there.
        let at = |u: usize, v: usize| f.pixels[v * 640 + u];
        let centre = (0..9)
            .map(|k| at(316 + k % 3 * 4, 236 + k / 3 * 4) as f64)
            .sum::<f64>()
            / 9.0;
        assert!(centre > 200.0, "yaw {yaw}: the centre is {centre}");
        assert!(
            mean(&f.pixels) < 160.0,
            "yaw {yaw}: mean {}",
            mean(&f.pixels)
        );
    }
    if let Some(dir) = std::env::var_os("RAUVI_RENDER_DIR") {
        over_object(&mut sim, 0.5);
        let img = sim.render(0).image().expect("image");
        img.save(std::path::Path::new(&dir).join("over_object.png"))
            .expect("save");
    }
}

#[test]
fn the_lights_light_the_centre_and_without_them_the_image_is_dark() {
    let mut sim = world(1);
    over_object(&mut sim, 0.0);
    let dark = sim.render(0);
    sim.set_lights(true);
    let lit = sim.render(0);
    // Auto-exposure puts an image's mean at 90 (daylight at 12 m is within its range) unless
    // its highlights would clip: at most 0.5 % of the pixels above 250, the mean lower then.
    for f in [&lit, &dark] {
        let m = mean(&f.pixels);
        let clipped = f.pixels.iter().filter(|&&p| p > 250).count() as f64 / f.pixels.len() as f64;
        let bright = f.pixels.iter().filter(|&&p| p > 240).count() as f64 / f.pixels.len() as f64;
        assert!(clipped <= 0.006, "{clipped}");
        assert!(
            (m - sim::AUTO_EXPOSURE_MEAN).abs() < 3.0
                || (m < sim::AUTO_EXPOSURE_MEAN && bright >= 0.003),
            "mean {m}, {bright} of the pixels above 240"
        );
    }
    // The cone falls off: the corners are darker than the middle.
    let band = |f: &sim::Frame, v0: usize, u0: usize| {
        let mut s = 0.0;
        for v in v0..v0 + 40 {
            for u in u0..u0 + 40 {
                s += f.pixels[v * 640 + u] as f64;
            }
        }
        s / 1600.0
    };
    assert!(
        band(&lit, 0, 0) < 0.7 * band(&lit, 100, 100),
        "{} vs {}",
        band(&lit, 0, 0),
        band(&lit, 100, 100)
    );
    // Daylight has no cone: without the lights the corners are as bright as the middle.
    assert!(
        band(&dark, 0, 0) > 0.85 * band(&dark, 100, 100),
        "{} vs {}",
        band(&dark, 0, 0),
        band(&dark, 100, 100)
    );
    // 40 m down daylight is too weak for the exposure's range: dark without the lights.
    let mut s = Scenario::default_scenario().expect("default scenario");
    s.seabed_depth = 40.0;
    let mut deep = Simulation::of(s, &VehicleDescription::girona500_arm5e()).expect("world");
    over_object(&mut deep, 0.0);
    let dark = deep.render(0);
    deep.set_lights(true);
    let lit = deep.render(0);
    assert!(mean(&dark.pixels) < 30.0, "{}", mean(&dark.pixels));
    assert!(mean(&lit.pixels) > 60.0, "{}", mean(&lit.pixels));
}

#[test]
fn the_same_seed_renders_the_same_bytes_and_another_seed_differs() {
    let mut a = world(5);
    let mut b = world(5);
    let mut c = world(6);
    for s in [&mut a, &mut b, &mut c] {
        s.set_lights(true);
        over_object(s, 0.2);
    }
    let (fa, fb, fc) = (a.render(3), b.render(3), c.render(3));
    assert_eq!(fa.pixels, fb.pixels);
    let differ = fa
        .pixels
        .iter()
        .zip(&fc.pixels)
        .filter(|(x, y)| x != y)
        .count();
    assert!(differ > fa.pixels.len() / 2, "{differ}");
    // Another frame number, other noise.
    let fd = a.render(4);
    assert_ne!(fa.pixels, fd.pixels);
}

#[test]
fn recording_gives_frames_at_the_camera_rate() {
    let mut sim = world(1);
    sim.set_recording(true);
    for _ in 0..500 {
        sim.step();
    }
    // 1 s at 2 Hz: frames at 0 (the first step) and 0.5 s.
    let frames = sim.take_frames();
    assert_eq!(frames.iter().map(|f| f.seq).collect::<Vec<_>>(), [0, 1]);
    assert!(frames[1].stamp - frames[0].stamp == 500_000_000);
    sim.set_recording(false);
    for _ in 0..500 {
        sim.step();
    }
    assert!(sim.take_frames().is_empty());
}
