//! Drive a verified mission with an own vehicle, in one process: the vehicle answers each
//! primitive after 0.2 s; the runner links it, plays the mission, and reports.
//! `cargo run -p rauvi --example own_vehicle`

use rauvi::prelude::*;

/// A vehicle that does every primitive in 0.2 s (its leak alarm never goes off).
#[derive(Default)]
struct FakeVehicle(Vec<(TaskId, Nanos)>);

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
            } if primitive != "WaterLeakage" => self.0.push((task, now + SECOND / 5)),
            Request::Disable { task, .. } => self.0.retain(|(t, _)| *t != task),
            _ => {}
        }
        Ok(())
    }
    fn step(&mut self, now: Nanos, ended: &mut Vec<(TaskId, Ended)>) {
        ended.extend(
            self.0
                .extract_if(.., |(_, at)| *at <= now)
                .map(|(t, _)| (t, Ended::Ok)),
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let catalog = Catalog::builtin()?;
    let src = "mission { try { Vehicle(ON); Goto(2.0, 1.0); Surface() } \
               catch { WaterLeakage() } do { Surface() } }";
    let net = compile_source(src, &catalog, &Default::default())
        .map_err(|d| rauvi::mcl::render(&d, "mission", src, false))?
        .net;
    let vehicle: Vec<Box<dyn Architecture + Send>> = vec![Box::new(FakeVehicle::default())];
    let domain = Domain::isolated("ownvehicle");
    let (report, _) = run_architectures(
        &net,
        &catalog,
        &domain,
        vehicle,
        &MissionConfig::default(),
        &mut (),
    )?;
    print!("{}", report.text());
    println!("mission: {:?}", report.outcome);
    assert_eq!(report.outcome, RunOutcome::Ok);
    Ok(())
}
