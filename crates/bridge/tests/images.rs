//! The camera's frames across processes: the simulator's node publishes them on iceoryx2's
//! `rauvi/sim/images` (shared memory, zero-copy), the vehicle's wire driver receives them
//! with their header, byte for byte what the simulator rendered (the same world stepped in
//! this process renders the same bytes).

use std::sync::{Arc, Mutex};

use bridge::SimDrivers;
use bridge::ipc::{SimNodeTask, WireVehicleIo};
use runtime::{Periodic, Release};
use sim::{Scenario, Simulation, VehicleDescription};
use vehicle::VehicleIo;

#[test]
fn frames_cross_the_wire_whole_and_in_order() {
    let domain = blackboard::Domain::isolated("images");
    let world = || {
        let s = Scenario::default_scenario().expect("default");
        Simulation::of(s, &VehicleDescription::girona500_arm5e()).expect("world")
    };
    let shared = Arc::new(Mutex::new(SimDrivers::new(world())));
    let mut sim = SimNodeTask::new(shared.clone(), domain.node("sim").expect("node")).expect("sim");
    let clock = Arc::new(runtime::Elapsed::new());
    let mut io = WireVehicleIo::new(domain.node("vehicle_io").expect("node"), clock).expect("io");
    // The same world in this process, for the bytes the frames must have.
    let mut local = world();
    io.set_camera(true);
    local.set_recording(true);
    let period = sim.period();
    let mut images = Vec::new();
    let mut expected = Vec::new();
    for tick in 0..1200u64 {
        sim.step(&Release {
            at: (tick + 1) * period,
            tick,
            period,
        });
        local.step();
        expected.extend(local.take_frames());
        io.images(&mut images);
    }
    // 2.4 s at 2 Hz, the camera switched on over the wire before the first step.
    assert_eq!(images.len(), 5, "{} frames", images.len());
    assert_eq!(expected.len(), 5);
    for (i, f) in images.iter().zip(&expected) {
        assert_eq!((i.stamp, i.width, i.height), (f.stamp, 640, 480));
        assert!(i.pixels == f.pixels, "the frame at {} differs", i.stamp);
    }
}
