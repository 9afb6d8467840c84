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
    // The object 0.3 m forward and 0.2 m to starboard of the camera's axis.
    let camera = CameraModel::default().position;
    scenario.start = [
        object.position[0] - camera[0] - 0.3,
        object.position[1] - 0.2,
        scenario.seabed_depth - altitude,
    ];
    scenario.current = [0.0; 3];
    let mut sim = Simulation::new(scenario, VehicleParams::girona500(), None).expect("sim");
    sim.set_lights(true);
    let mut placed = Vec::new();
    for _ in 0..500 {
        let truth = sim.sim().vehicle();
        let alt = sim.scenario().seabed_depth - truth.position[2];
        let readings = sim.step().to_vec();
        for r in &readings {
            if let Reading::Camera {
                detection: Some(d), ..
            } = r
            {
                let b = CameraModel::default().on_seabed(d.centroid, alt);
                let yaw = truth.rpy[2];
                let world = [
                    truth.position[0] + yaw.cos() * b[0] - yaw.sin() * b[1],
                    truth.position[1] + yaw.sin() * b[0] + yaw.cos() * b[1],
                ];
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
