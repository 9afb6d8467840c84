//! The vehicle's camera model is the simulator's camera, from one vehicle description: the
//! object found in the rendered frames by the vision's detector and placed on the seabed with
//! `CameraModel::on_seabed` lands where the object is, for the Girona 500's camera and for
//! another mount, image size and field of view.

use sim::{CameraParams, Scenario, Simulation, VehicleParams};
use vehicle::CameraModel;

#[test]
fn the_camera_model_is_the_simulators_camera() {
    // The architecture's default (its unit tests') is the built-in vehicle's camera.
    assert_eq!(
        bridge::camera_model(&VehicleParams::girona500().camera),
        CameraModel::default()
    );
}

/// How far from the object each detection in the simulated `camera`'s rendered frames (the
/// `vision` detector, as `SearchObject` runs it) is placed by `model`, the vehicle tilted
/// (roll 0.08, pitch 0.1, yaw 0.4 rad) 2.5 m above the seabed with the object 0.2 m forward
/// of the camera and 0.15 m to starboard, all of it in view (a model that ignored roll and
/// pitch was 0.17 m off, seen).
fn placement_errors(camera: &CameraParams, model: &CameraModel) -> Vec<f64> {
    let mut scenario = Scenario::default_scenario().expect("default");
    let object = scenario.object.clone().expect("object");
    let altitude = 2.5;
    let rpy: [f64; 3] = [0.08, 0.1, 0.4];
    let (fwd, stb) = (camera.position[0] + 0.2, camera.position[1] + 0.15);
    let (c, s) = (rpy[2].cos(), rpy[2].sin());
    let start = [
        object.position[0] - (c * fwd - s * stb),
        object.position[1] - (s * fwd + c * stb),
        scenario.seabed_depth - altitude,
    ];
    scenario.start = start;
    scenario.current = [0.0; 3];
    let mut vehicle = VehicleParams::girona500();
    vehicle.camera = CameraParams {
        rate: 20.0,
        ..camera.clone()
    };
    let mut sim = Simulation::new(scenario, vehicle, None).expect("sim");
    sim.sim_mut().set_vehicle(start, rpy, [0.0; 3], [0.0; 3]);
    sim.set_lights(true);
    sim.set_recording(true);
    let seabed = sim.scenario().seabed_depth;
    let top = seabed - object.size[2];
    let f = camera::Intrinsics::from_hfov(
        camera.resolution[0] as u32,
        camera.resolution[1] as u32,
        camera.hfov,
        camera.distortion,
    )
    .f;
    let mut errors = Vec::new();
    for _ in 0..250 {
        let truth = sim.sim().vehicle();
        sim.step();
        for frame in sim.take_frames() {
            let image = frame.image().expect("an image");
            // The expected size from the true range to the top (what the altitude gives).
            let range =
                (top - truth.position[2]) / (rpy[0].cos() * rpy[1].cos()) - camera.position[2];
            let scale = f / range;
            let found = vision::find(
                &image,
                [object.size[0] * scale, object.size[1] * scale],
                None,
                &vision::Options::default(),
            );
            let Some(d) = found.first() else { continue };
            let p = model
                .on_seabed(d.centroid, truth.position, truth.rpy, top)
                .expect("the ray meets the seabed");
            errors.push((p[0] - object.position[0]).hypot(p[1] - object.position[1]));
        }
    }
    assert!(errors.len() > 5, "{} detections", errors.len());
    errors
}

#[test]
fn a_detection_is_placed_where_the_object_is() {
    let camera = VehicleParams::girona500().camera;
    for e in placement_errors(&camera, &bridge::camera_model(&camera)) {
        assert!(e < 0.05, "placed {e:.3} m from the object");
    }
}

#[test]
fn another_camera_in_the_description_moves_the_simulator_and_the_model_together() {
    // Mounted further forward and to starboard, a larger image, a 50° field of view.
    let camera = CameraParams {
        position: [0.45, 0.05, 0.45],
        resolution: [800.0, 600.0],
        hfov: 50f64.to_radians(),
        ..sim::CameraParams::default()
    };
    for e in placement_errors(&camera, &bridge::camera_model(&camera)) {
        assert!(e < 0.05, "placed {e:.3} m from the object");
    }
    // The built-in model on that camera's detections is off: both must follow the
    // description.
    let wrong = placement_errors(&camera, &CameraModel::default());
    let mean = wrong.iter().sum::<f64>() / wrong.len() as f64;
    assert!(mean > 0.1, "the built-in model is only {mean:.3} m off");
}
