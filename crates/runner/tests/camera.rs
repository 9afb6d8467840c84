//! The vehicle's camera model agrees with the simulator's camera: a detection placed on the
//! seabed with `CameraModel::on_seabed` lands where the object is.

use sim::{Reading, Scenario, SensorParams, Simulation, VehicleParams};
use vehicle::CameraModel;

#[test]
fn the_camera_model_is_the_simulators_camera() {
    let c = CameraModel::default();
    let s = SensorParams::default();
    assert_eq!(c.position, sim::scenario::CAMERA_POSITION);
    assert_eq!(c.resolution, s.camera_resolution);
    assert!((c.hfov - s.camera_hfov).abs() < 1e-12);
}

#[test]
fn a_detection_is_placed_where_the_object_is() {
    let mut scenario = Scenario::default_scenario().expect("default");
    let object = scenario.object.clone().expect("object");
    let altitude = 1.3;
    // The vehicle tilted (roll 0.08, pitch 0.1, yaw 0.4 rad), the object 0.3 m forward of
    // the camera and 0.2 m to starboard: a model that ignored roll and pitch was 0.17 m off
    // (seen).
    let camera = CameraModel::default().position;
    let rpy: [f64; 3] = [0.08, 0.1, 0.4];
    let (fwd, stb) = (camera[0] + 0.3, 0.2);
    let (c, s) = (rpy[2].cos(), rpy[2].sin());
    let start = [
        object.position[0] - (c * fwd - s * stb),
        object.position[1] - (s * fwd + c * stb),
        scenario.seabed_depth - altitude,
    ];
    scenario.start = start;
    scenario.current = [0.0; 3];
    let mut sim = Simulation::new(scenario, VehicleParams::girona500(), None).expect("sim");
    sim.sim_mut().set_vehicle(start, rpy, [0.0; 3], [0.0; 3]);
    sim.set_lights(true);
    let seabed = sim.scenario().seabed_depth;
    let mut placed = Vec::new();
    for _ in 0..500 {
        let truth = sim.sim().vehicle();
        let readings = sim.step().to_vec();
        for r in &readings {
            if let Reading::Camera {
                detection: Some(d), ..
            } = r
            {
                let world = CameraModel::default()
                    .on_seabed(d.centroid, truth.position, truth.rpy, seabed)
                    .expect("the ray meets the seabed");
                placed.push(world);
            }
        }
    }
    assert!(placed.len() > 5, "{} detections", placed.len());
    for p in &placed {
        let e = (p[0] - object.position[0]).hypot(p[1] - object.position[1]);
        assert!(
            e < 0.05,
            "placed at {p:?}, the object is at {:?}: {e:.3} m",
            object.position
        );
    }
}
