//! Drive a verified mission with an own vehicle, in one process: the vehicle answers each
//! primitive after 0.2 s. `cargo run -p rauvi --example own_vehicle`

use std::time::Duration;

use rauvi::prelude::*;

/// A vehicle that does every primitive in 0.2 s.
#[derive(Default)]
struct FakeVehicle {
    running: Vec<(TaskId, Nanos)>,
}

impl Architecture for FakeVehicle {
    fn name(&self) -> &str {
        "vehicle"
    }
    fn primitives(&self) -> Vec<String> {
        ["Vehicle", "Goto", "Surface", "WaterLeakage"]
            .map(String::from)
            .to_vec()
    }
    fn request(&mut self, now: Nanos, request: Request) -> Result<(), String> {
        match request {
            Request::Enable {
                task, primitive, ..
            } if primitive != "WaterLeakage" => self.running.push((task, now + SECOND / 5)),
            Request::Disable { task, .. } => self.running.retain(|(t, _)| *t != task),
            _ => {} // the leak alarm never fires; `Vehicle(ON)` needs nothing here
        }
        Ok(())
    }
    fn step(&mut self, now: Nanos, ended: &mut Vec<(TaskId, Ended)>) {
        for (task, _) in self.running.extract_if(.., |(_, done)| *done <= now) {
            ended.push((task, Ended::Ok));
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let catalog = Catalog::builtin()?;
    let src = "mission { try { Vehicle(ON); Goto(2.0, 1.0); Surface() } \
               catch { WaterLeakage() } do { Surface() } }";
    let net = compile_source(src, &catalog, &Default::default())
        .map_err(|d| rauvi::mcl::render(&d, "mission", src, false))?
        .net;
    let domain = Domain::isolated("ownvehicle");
    let vehicle = spawn(
        domain.node("vehicle")?,
        FakeVehicle::default(),
        Monotonic,
        Duration::from_millis(10),
    )?;
    let link = ExecutiveLink::new(domain.node("mcs")?, &["vehicle"], None)?;
    let mut exec = Executive::new(
        &net,
        &catalog,
        link,
        Duration::from_secs(5),
        FaultPolicy::default(),
    )?;
    let clock = Monotonic;
    exec.start(clock.now())?;
    let outcome = exec.run(&clock, Some(clock.now() + 10 * SECOND))?;
    vehicle.stop()?;
    println!("mission: {outcome:?}");
    assert_eq!(outcome, Some(Outcome::Ok));
    Ok(())
}
