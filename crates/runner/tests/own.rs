//! The runner with an own set of architectures (issue #22, item 4): a fake vehicle and a
//! fake arm, each answering its primitives after a delay, drive a verified mission in one
//! process; the observer gets the records and the marking, the report has the timeline and
//! the safety measures, an MCAP log reads back with the mission's topics; the final actions
//! reach the architectures; a refusal, a primitive nobody provides and an architecture
//! that never answers end as they should.

use std::sync::{Arc, Mutex};

use aal::{Architecture, Ended, Request};
use blackboard::Domain;
use mission::TaskId;
use runner::own::{MissionConfig, run_architectures};
use runner::{Observer, Record, RecordKind, RunOutcome};

/// What an architecture was asked, for the test to read after the run.
type Asked = Arc<Mutex<Vec<String>>>;

/// Answers each enabled primitive ok after `delay` (ns), but those it refuses or never
/// answers; notes every request.
struct Fake {
    name: &'static str,
    primitives: &'static [&'static str],
    delay: u64,
    refuse: Option<&'static str>,
    /// Never answered (the leak alarm: a condition that never becomes true).
    silent: Vec<&'static str>,
    running: Vec<(TaskId, u64)>,
    asked: Asked,
}

impl Fake {
    fn new(name: &'static str, primitives: &'static [&'static str], asked: &Asked) -> Self {
        Self {
            name,
            primitives,
            delay: 50_000_000,
            refuse: None,
            silent: vec!["WaterLeakage"],
            running: Vec::new(),
            asked: asked.clone(),
        }
    }
}

impl Architecture for Fake {
    fn name(&self) -> &str {
        self.name
    }
    fn primitives(&self) -> Vec<String> {
        self.primitives.iter().map(|p| (*p).to_owned()).collect()
    }
    fn request(&mut self, now: u64, request: Request) -> Result<(), String> {
        let mut asked = self.asked.lock().unwrap_or_else(|p| p.into_inner());
        match request {
            Request::Enable {
                task, primitive, ..
            } => {
                asked.push(format!("enable {primitive}"));
                if self.refuse == Some(primitive.as_str()) {
                    return Err(format!("{primitive} refused by the test"));
                }
                if !self.silent.contains(&primitive.as_str()) {
                    self.running.push((task, now + self.delay));
                }
            }
            Request::Disable { task, primitive } => {
                asked.push(format!("disable {primitive}"));
                self.running.retain(|(t, _)| *t != task);
            }
            Request::Command {
                primitive, args, ..
            } => {
                let args: Vec<String> = args.iter().map(ToString::to_string).collect();
                asked.push(format!("command {primitive}({})", args.join(", ")));
            }
        }
        Ok(())
    }
    fn step(&mut self, now: u64, ended: &mut Vec<(TaskId, Ended)>) {
        for (task, _) in self.running.extract_if(.., |(_, done)| *done <= now) {
            ended.push((task, Ended::Ok));
        }
    }
}

const VEHICLE: &[&str] = &["Vehicle", "Goto", "Surface", "WaterLeakage", "Lights"];
const ARM: &[&str] = &["Manipulator", "Grasp"];

/// Keeps the records.
#[derive(Default)]
struct Kept {
    records: Vec<Record>,
    nets: usize,
}

impl Observer for Kept {
    fn mission(&mut self, _net: &petri::CertifiedNet, _t: u64) {
        self.nets += 1;
    }
    fn record(&mut self, r: &Record) {
        self.records.push(r.clone());
    }
}

fn compile(src: &str) -> (mcl::Catalog, petri::CertifiedNet) {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let net = mcl::compile_source(src, &catalog, &Default::default())
        .map_err(|d| mcl::render(&d, "test", src, false))
        .expect("compiles")
        .net;
    (catalog, net)
}

fn lines(kept: &Kept) -> Vec<String> {
    kept.records.iter().filter_map(Record::line).collect()
}

#[test]
fn an_own_vehicle_and_arm_drive_a_mission_with_records_report_and_log() {
    let src = "mission {
        try { Vehicle(ON); Manipulator(ON); Goto(2, 1); Grasp(); Surface(); Manipulator(OFF); Lights(OFF); Vehicle(OFF) }
        catch { WaterLeakage() } do { Surface() }
    }";
    let (catalog, net) = compile(src);
    let (va, aa) = (Asked::default(), Asked::default());
    let archs: Vec<Box<dyn Architecture + Send>> = vec![
        Box::new(Fake::new("vehicle", VEHICLE, &va)),
        Box::new(Fake::new("arm", ARM, &aa)),
    ];
    let log = std::env::temp_dir().join(format!("rauvi-own-{}.mcap", std::process::id()));
    let mut file = runner::log::McapLog::without_world(&log).expect("the log");
    let mut kept = Kept::default();
    let (report, back) = {
        let mut both = (&mut kept, &mut file);
        run_architectures(
            &net,
            &catalog,
            &Domain::isolated("own1"),
            archs,
            &MissionConfig::default(),
            &mut both,
        )
        .expect("runs")
    };
    assert_eq!(report.outcome, RunOutcome::Ok, "{}", report.text());
    assert!(report.safety_measures.is_none());
    assert_eq!(back.len(), 2, "the architectures come back");
    assert_eq!(kept.nets, 1, "the observer is told the net once");
    // The timeline: each action once, in order, each lasting the fake's 50 ms at least.
    let actions: Vec<&str> = report
        .timeline
        .iter()
        .filter(|s| s.template == "action")
        .map(|s| s.call.as_str())
        .collect();
    assert_eq!(
        actions,
        ["Goto(2, 1)", "Grasp()", "Surface()"],
        "{}",
        report.text()
    );
    for s in report.timeline.iter().filter(|s| s.template == "action") {
        assert!(s.end - s.start >= 0.05, "{s:?}");
    }
    // The records: the lines as the command line prints them, the marking, the end.
    let l = lines(&kept);
    for want in ["start Goto(2, 1)", "ok    Grasp()", "mission ok"] {
        assert!(l.iter().any(|x| x == want), "{want} in {l:?}");
    }
    assert!(
        kept.records
            .iter()
            .any(|r| matches!(r.kind, RecordKind::Marking { .. }))
    );
    // The final actions reached the architectures before the run ended.
    let v = va.lock().expect("asked").clone();
    // The last round: Vehicle(OFF) ends the try block, which stops the leak's monitor.
    let mut last: Vec<&str> = v.iter().rev().take(2).map(String::as_str).collect();
    last.sort_unstable();
    assert_eq!(
        last,
        ["command Vehicle(OFF)", "disable WaterLeakage"],
        "{v:?}"
    );
    let a = aa.lock().expect("asked").clone();
    assert!(a.iter().any(|x| x == "command Manipulator(OFF)"), "{a:?}");
    // The log: the mission's topics, no world's.
    let stats = file.finish(&report).expect("the log closes");
    assert!(stats.message_count > 10);
    let bytes = std::fs::read(&log).expect("the log");
    let mut topics = std::collections::BTreeSet::new();
    for m in mcap::MessageStream::new(&bytes).expect("MCAP") {
        topics.insert(m.expect("a message").channel.topic.clone());
    }
    for t in [
        "/mission/records",
        "/mission/log",
        "/mission/marking",
        "/mission/net",
        "/mission/report",
    ] {
        assert!(topics.contains(t), "{t} in {topics:?}");
    }
    assert!(!topics.contains("/vehicle/state"), "{topics:?}");
    let _ = std::fs::remove_file(log);
    // The report's JSON: the mission's fields, no world's.
    let json = serde_json::to_value(&report).expect("JSON");
    assert_eq!(json["outcome"], "ok");
    assert!(json.get("final_state").is_none(), "{json}");
}

#[test]
fn a_refusal_fails_the_mission_through_its_structure_and_says_why() {
    let (catalog, net) = compile(
        "mission { try { Vehicle(ON); Goto(2, 1) } catch { WaterLeakage() } do { Surface() } }",
    );
    let asked = Asked::default();
    let mut vehicle = Fake::new("vehicle", VEHICLE, &asked);
    vehicle.refuse = Some("Goto");
    let mut kept = Kept::default();
    let (report, _) = run_architectures(
        &net,
        &catalog,
        &Domain::isolated("own2"),
        vec![Box::new(vehicle)],
        &MissionConfig::default(),
        &mut kept,
    )
    .expect("runs");
    assert_eq!(report.outcome, RunOutcome::Fail, "{}", report.text());
    let l = lines(&kept);
    assert!(
        l.iter()
            .any(|x| x == "fail  Goto(2, 1): Goto refused by the test"),
        "{l:?}"
    );
}

#[test]
fn a_primitive_nobody_provides_stops_the_run_before_it_starts() {
    let (catalog, net) = compile("mission { Vehicle(ON); Grasp() }");
    let asked = Asked::default();
    let err = run_architectures(
        &net,
        &catalog,
        &Domain::isolated("own3"),
        vec![Box::new(Fake::new("vehicle", VEHICLE, &asked))],
        &MissionConfig::default(),
        &mut (),
    )
    .map(|_| ())
    .expect_err("no arm: Grasp has no architecture");
    let why = err.to_string();
    assert!(why.contains("arm") || why.contains("Grasp"), "{why}");
    assert!(
        asked.lock().expect("asked").is_empty(),
        "nothing was started"
    );
}

#[test]
fn an_architecture_that_never_answers_meets_the_time_limit_and_is_stopped() {
    let (catalog, net) = compile("mission { Vehicle(ON); Goto(2, 1) }");
    let asked = Asked::default();
    let mut vehicle = Fake::new("vehicle", VEHICLE, &asked);
    vehicle.silent.push("Goto");
    let config = MissionConfig {
        limit: 0.5,
        ..MissionConfig::default()
    };
    let (report, back) = run_architectures(
        &net,
        &catalog,
        &Domain::isolated("own4"),
        vec![Box::new(vehicle)],
        &config,
        &mut (),
    )
    .expect("runs");
    assert_eq!(report.outcome, RunOutcome::TimeLimit);
    assert_eq!(back.len(), 1, "stopped and given back");
    assert!(report.timeline.iter().any(|s| s.call == "Goto(2, 1)"));
}
