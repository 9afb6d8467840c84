//! A mission proved while Rust compiles, with an own catalog and parameters: a bad mission,
//! an unknown primitive or a missing parameter fails `cargo build`. Then it runs against a
//! vehicle that provides the own primitive. `cargo run -p rauvi --example mission_macro`

use std::time::Duration;

use rauvi::prelude::*;

/// Every primitive it is asked for is done at its next step.
#[derive(Default)]
struct SonarVehicle {
    running: Vec<TaskId>,
}

impl Architecture for SonarVehicle {
    fn name(&self) -> &str {
        "vehicle"
    }
    fn primitives(&self) -> Vec<String> {
        ["Vehicle", "Goto", "SonarScan", "Surface"]
            .map(String::from)
            .to_vec()
    }
    fn request(&mut self, _now: Nanos, request: Request) -> Result<(), String> {
        if let Request::Enable { task, .. } = request {
            self.running.push(task);
        }
        Ok(())
    }
    fn step(&mut self, _now: Nanos, ended: &mut Vec<(TaskId, Ended)>) {
        ended.extend(self.running.drain(..).map(|t| (t, Ended::Ok)));
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let embedded = rauvi::mission!(
        file = "examples/sonar/mission.mcl",
        catalog = "examples/sonar/catalog.toml",
        params = "examples/sonar/params.toml",
    );
    let net = embedded.certified()?;
    println!(
        "{}: {} tasks, proved again at start: {:?}",
        embedded.name,
        embedded.tasks,
        net.certificate().method()
    );
    // The catalog the architectures are checked against: the built-in one and the sonar.
    let mut catalog = Catalog::builtin()?;
    catalog.merge_toml(
        include_str!("sonar/catalog.toml"),
        "sonar/catalog.toml",
        None,
    )?;
    let domain = Domain::isolated("macro");
    let vehicle = spawn(
        domain.node("vehicle")?,
        SonarVehicle::default(),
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
