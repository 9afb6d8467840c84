//! What the tests share: the simulator's readings as a vehicle driver gives them, and the
//! allocator for the simulated vehicle's thrusters.

use sim::{Reading, VehicleParams};
use vehicle::{Allocator, CameraTarget, Measurement, ThrusterModel};

/// A reading as the driver's measurement (`None` for what the vehicle does not read).
pub fn measurement(r: &Reading) -> Option<Measurement> {
    Some(match *r {
        Reading::Dvl {
            stamp,
            velocity,
            valid: true,
        } => Measurement::Dvl { stamp, velocity },
        Reading::Depth { stamp, depth } => Measurement::Depth { stamp, depth },
        Reading::Ahrs { stamp, rpy, rates } => Measurement::Ahrs { stamp, rpy, rates },
        Reading::Usbl {
            stamp, position, ..
        } => Measurement::Usbl { stamp, position },
        Reading::Altimeter { stamp, altitude } => Measurement::Altitude { stamp, altitude },
        Reading::Safety {
            stamp,
            battery,
            leak,
            temperature,
        } => Measurement::Safety {
            stamp,
            battery,
            leak,
            temperature,
        },
        Reading::Camera { stamp, detection } => Measurement::Camera {
            stamp,
            target: detection.map(|d| CameraTarget {
                centroid: d.centroid,
                size: d.size,
                orientation: d.orientation,
            }),
        },
        _ => return None,
    })
}

/// The allocator for `p`'s thrusters.
pub fn allocator(p: &VehicleParams) -> Allocator {
    Allocator::new(
        p.thrusters
            .iter()
            .map(|t| ThrusterModel {
                position: t.position,
                direction: t.direction,
                max_thrust: t.max_thrust(),
            })
            .collect(),
    )
}
