//! An own vehicle in a process of its own: this program starts itself again as the vehicle,
//! then runs the mission against it. The vehicle flies each `Goto` at 10 m/s, and stops when
//! its parent closes its standard input. `cargo run -p rauvi --example own_vehicle_process`

use std::io::Read;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rauvi::blackboard::PREFIX_ENV;
use rauvi::prelude::*;

struct Vehicle {
    at: [f64; 2],
    running: Vec<(TaskId, Nanos)>,
}

impl Architecture for Vehicle {
    fn name(&self) -> &str {
        "vehicle"
    }
    fn primitives(&self) -> Vec<String> {
        ["Vehicle", "Goto", "Surface"].map(String::from).to_vec()
    }
    fn request(&mut self, now: Nanos, request: Request) -> Result<(), String> {
        match request {
            Request::Enable {
                task,
                primitive,
                args,
            } => {
                let mut secs = 0.0;
                if primitive == "Goto" {
                    let [Arg::Number(x), Arg::Number(y)] = args[..] else {
                        return Err(format!("Goto takes two numbers, not {args:?}"));
                    };
                    secs = (x - self.at[0]).hypot(y - self.at[1]) / 10.0;
                    self.at = [x, y];
                }
                self.running.push((task, now + (secs * 1e9) as Nanos));
            }
            Request::Disable { task, .. } => self.running.retain(|(t, _)| *t != task),
            Request::Command { .. } => {}
        }
        Ok(())
    }
    fn step(&mut self, now: Nanos, ended: &mut Vec<(TaskId, Ended)>) {
        for (task, _) in self.running.extract_if(.., |(_, done)| *done <= now) {
            ended.push((task, Ended::Ok));
        }
    }
}

/// The child: the vehicle, until the parent closes our standard input.
fn vehicle() -> Result<(), Box<dyn std::error::Error>> {
    let domain = Domain::from_env()?;
    let vehicle = Vehicle {
        at: [0.0; 2],
        running: Vec::new(),
    };
    let mut driver = Driver::connect(domain.node("vehicle")?, vehicle)?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    std::thread::spawn(move || {
        let _ = std::io::stdin().read_to_end(&mut Vec::new());
        flag.store(true, Ordering::SeqCst);
    });
    driver.run(&Monotonic, Duration::from_millis(20), &|| {
        stop.load(Ordering::SeqCst)
    })?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if std::env::args().nth(1).as_deref() == Some("--vehicle") {
        return vehicle();
    }
    let catalog = Catalog::builtin()?;
    let src = "mission { Vehicle(ON); Goto(3.0, 4.0); Goto(3.0, 0.0); Surface() }";
    let net = compile_source(src, &catalog, &Default::default())
        .map_err(|d| rauvi::mcl::render(&d, "mission", src, false))?
        .net;
    let domain = Domain::isolated("ownprocess");
    let mut child = Command::new(std::env::current_exe()?)
        .arg("--vehicle")
        .env(PREFIX_ENV, domain.prefix())
        .stdin(Stdio::piped())
        .spawn()?;
    let link = ExecutiveLink::new(
        domain.node("mcs")?,
        &["vehicle"],
        Some(Duration::from_secs(2)),
    )?;
    let mut exec = Executive::new(
        &net,
        &catalog,
        link,
        Duration::from_secs(10),
        FaultPolicy::default(),
    )?;
    let clock = Monotonic;
    let t0 = clock.now();
    exec.start(t0)?;
    let outcome = exec.run(&clock, Some(t0 + 20 * SECOND))?;
    drop(child.stdin.take()); // the vehicle stops
    child.wait()?;
    let secs = (clock.now() - t0) as f64 / 1e9;
    println!("mission: {outcome:?} after {secs:.1} s (9 m at 10 m/s)");
    assert_eq!(outcome, Some(Outcome::Ok));
    Ok(())
}
