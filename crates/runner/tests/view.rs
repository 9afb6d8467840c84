//! The mission's live view (`runner::view::ViewPublisher`) of a real run on real iceoryx2
//! services, read as an attached HMI reads it (`aal::ViewReceiver`): the start with the net's
//! drawing, the records with their lines, samples, the end with its outcome, numbered in
//! order; an ask answered with the story so far.

use blackboard::Domain;
use runner::view::{ViewMessage, ViewPublisher};
use runner::{RunConfig, RunOutcome};
use serde_json::json;
use sim::{Scenario, VehicleDescription};

const MISSION: &str = "mission { Vehicle(ON); AchieveAltitude(2); Surface(); Vehicle(OFF) }";

#[test]
fn a_run_publishes_its_view_in_order_and_answers_an_ask_with_its_story() {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let compiled = mcl::compile_source(MISSION, &catalog, &Default::default()).expect("compiles");
    let domain = Domain::isolated("runview");
    let mut view = ViewPublisher::open(&domain, json!({ "mission": "view.mcl" })).expect("view");
    let mut watcher = aal::ViewReceiver::open(domain.node("hmi").expect("node")).expect("watcher");
    // Asked before the run: answered at its first sample, with what it has by then.
    watcher.ask().expect("ask");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut got = Vec::new();
            loop {
                let done = stop.load(std::sync::atomic::Ordering::Relaxed);
                got.extend(watcher.receive().expect("receive"));
                if done {
                    return got;
                }
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        })
    };
    let config = RunConfig::new(
        Scenario::default_scenario().expect("default"),
        VehicleDescription::girona500_arm5e(),
    );
    let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut view).expect("runs");
    assert_eq!(report.outcome, RunOutcome::Ok);
    assert!(view.errors().is_empty(), "{:?}", view.errors());
    std::thread::sleep(std::time::Duration::from_millis(50));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let got: Vec<ViewMessage> = reader
        .join()
        .expect("reader")
        .iter()
        .map(|b| ViewMessage::parse(b).expect("every message reads"))
        .collect();

    let (stories, live): (Vec<&ViewMessage>, Vec<&ViewMessage>) =
        got.iter().partition(|m| m.event == "story");
    assert!(!live.is_empty());
    assert!(live.iter().all(|m| m.from == live[0].from));
    assert!(
        live.windows(2).all(|w| w[1].seq == w[0].seq + 1),
        "numbered in order, none lost: {:?}",
        live.iter().map(|m| m.seq).collect::<Vec<_>>()
    );
    assert_eq!(live[0].event, "start");
    assert_eq!(live[0].data["mission"], "view.mcl");
    assert!(
        live[0].data["dot"]
            .as_str()
            .is_some_and(|d| d.starts_with("digraph"))
    );
    let lines: Vec<&str> = live
        .iter()
        .filter_map(|m| m.data["line"].as_str())
        .collect();
    assert!(lines.contains(&"start AchieveAltitude(2)"), "{lines:?}");
    assert!(lines.iter().any(|l| l.contains("Surface()")), "{lines:?}");
    assert!(live.iter().any(|m| m.event == "sample"));
    let end = live.last().expect("an end");
    assert_eq!(end.event, "end");
    assert_eq!(end.data["outcome"], "ok");
    // The fired transitions are not on the view; the marking is.
    assert!(live.iter().all(|m| m.data["record"]["kind"] != "fired"));
    assert!(live.iter().any(|m| m.data["record"]["kind"] == "marking"));

    // The story: once, holding the start, numbered up to the last message it holds.
    assert_eq!(stories.len(), 1, "one ask, one story");
    let story = stories[0].clone().unfold().expect("the story reads");
    assert_eq!(story[0].event, "start");
    assert_eq!(story[0].seq, 1);
    assert_eq!(stories[0].seq, story.last().expect("held").seq, "{story:?}");
}
