//! The vehicle's primitives, one unit per file, and their list: the dispatch
//! ([`VehiclePrimitive`]) and the catalog entries ([`PRIMITIVES`](crate::PRIMITIVES)) both
//! come from it.

mod abort_mission;
mod achieve_altitude;
mod camera;
mod goto;
mod heart_beat;
mod keep_altitude;
mod lights;
mod low_battery;
mod mode;
mod search_object;
mod station_keeping;
mod surface;
mod surface_on_lost_link;
mod survey;
mod vehicle;
mod water_leakage;

use crate::context::Cx;

aal::primitives! {
    /// A running vehicle primitive (commands run at once and are not kept).
    pub(crate) enum VehiclePrimitive for Cx<'_> {
        Vehicle(vehicle::Vehicle),
        Mode(mode::Mode),
        Lights(lights::Lights),
        Camera(camera::Camera),
        HeartBeat(heart_beat::HeartBeat),
        AchieveAltitude(achieve_altitude::AchieveAltitude),
        KeepAltitude(keep_altitude::KeepAltitude),
        Goto(goto::Goto),
        SearchObject(search_object::SearchObject),
        Survey(survey::Survey),
        StationKeeping(station_keeping::StationKeeping),
        Surface(surface::Surface),
        LowBattery(low_battery::LowBattery),
        WaterLeakage(water_leakage::WaterLeakage),
        SurfaceOnLostLink(surface_on_lost_link::SurfaceOnLostLink),
        AbortMission(abort_mission::AbortMission),
    }
}

/// A switch's argument.
/// Why a command with an argument it does not take is refused (the executive reports the
/// failure; the command's own net does not wait for it, so it counts as unexpected).
fn no_command(name: &str, arg: Option<&str>) -> String {
    format!(
        "the vehicle has no command {name}({})",
        arg.unwrap_or_default()
    )
}
