//! An HMI attached to the mission of a domain (`hmi::Attach`), against a stand-in for the
//! executive's side on real iceoryx2 services (`aal::ViewSender`): it asks for the story
//! while it knows no run, tells the view as it tells its own runs, fills a gap from the story
//! without telling anything twice, counts what does not read, starts nothing, refuses
//! commands read-only and sends them with `commands`. The whole path across hosts (a real
//! `node mcs`, Zenoh, the token) is the CLI's test
//! `an_hmi_on_the_surface_attaches_read_only_and_commands_only_with_the_operators_token`.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use runner::view::ViewMessage;
use serde_json::{Value, json};

mod common;

fn app(domain: &blackboard::Domain, commands: bool) -> axum::Router {
    hmi::router(hmi::Config {
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."),
        mosaic: None,
        token: None,
        logs: None,
        attach: Some(hmi::Attach {
            domain: domain.clone(),
            commands,
        }),
    })
}

fn message(seq: u64, event: &str, data: Value) -> ViewMessage {
    ViewMessage {
        from: 7,
        seq,
        event: event.into(),
        data,
    }
}

fn record(seq: u64, t: f64, kind: Value, line: &str) -> ViewMessage {
    let mut r = kind;
    r["t"] = json!((t * 1e9) as u64);
    message(seq, "record", json!({ "t": t, "record": r, "line": line }))
}

fn send(view: &aal::ViewSender, m: &ViewMessage) {
    view.send(&serde_json::to_vec(m).expect("JSON"))
        .expect("sent");
}

/// Waits until an observer asked for the story.
async fn asked(view: &aal::ViewSender) -> bool {
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        if view.asked().expect("asks") {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    false
}

async fn status_until(app: &axum::Router, done: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let s = common::get_json(app, "/api/run").await;
        if done(&s) || Instant::now() > deadline {
            return s;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_attached_hmi_tells_the_view_once_fills_a_gap_from_the_story_and_counts_garbage() {
    let domain = blackboard::Domain::isolated("hmiatt");
    let app = app(&domain, false);
    let view = aal::ViewSender::open(domain.node("mcs").expect("node")).expect("view");
    let st = common::get_json(&app, "/api/run").await;
    assert_eq!(st["attached"]["domain"], domain.prefix(), "{st}");
    assert_eq!(st["attached"]["commands"], false, "{st}");
    assert!(
        asked(&view).await,
        "no run known: the HMI asks for the story"
    );

    view.send(b"\xff not a message").expect("sent");
    let st = status_until(&app, |s| s["malformed"] == 1).await;
    assert_eq!(st["malformed"], 1, "{st}");

    let start = message(
        1,
        "start",
        json!({ "mission": "m.mcl", "dot": "digraph { p0 }", "start": [0.0, 0.0, 0.0], "recovery": [0.0, 0.0, 0.0], "object": null, "limit": 60.0 }),
    );
    let goto = json!({ "kind": "action", "task": 0, "verb": "enable", "call": "Goto(1, 0)" });
    let watch = json!({ "kind": "action", "task": 1, "verb": "enable", "call": "LowBattery(5)" });
    let ok =
        json!({ "kind": "event", "task": 0, "call": "Goto(1, 0)", "event": "ok", "reason": "" });
    let (r2, r3, r4) = (
        record(2, 1.0, goto, "start Goto(1, 0)"),
        record(3, 1.0, watch, "start LowBattery(5)"),
        record(4, 9.0, ok, "ok    Goto(1, 0)"),
    );
    send(&view, &start);
    send(&view, &r2);
    // r3 is lost on the way: r4 shows the gap, and the HMI asks for the story.
    send(&view, &r4);
    assert!(asked(&view).await, "a gap: the HMI asks for the story");
    let story = message(
        4,
        "story",
        serde_json::to_value([&start, &r2, &r3, &r4]).expect("JSON"),
    );
    send(&view, &story);
    send(
        &view,
        &message(
            5,
            "sample",
            json!({ "t": 9.5, "truth": [1.0, 0.0, 2.0, 0.0], "nav": null, "battery": 0.9, "lights": false, "active": ["LowBattery(5)"], "object": null }),
        ),
    );
    send(
        &view,
        &message(
            6,
            "end",
            json!({ "outcome": "ok", "duration": 10.0, "distance": 1.0 }),
        ),
    );
    let st = status_until(&app, |s| s["state"] == "ended").await;
    assert_eq!(st["outcome"], "ok", "{st}");

    let told = common::read_events(&app, |m| m.iter().any(|(e, _)| e == "end")).await;
    let lines: Vec<&str> = told
        .iter()
        .filter(|(e, _)| e == "record")
        .filter_map(|(_, d)| d["line"].as_str())
        .collect();
    for l in [
        "start Goto(1, 0)",
        "start LowBattery(5)",
        "ok    Goto(1, 0)",
    ] {
        assert_eq!(
            lines.iter().filter(|x| **x == l).count(),
            1,
            "{l} told once: {lines:?}"
        );
    }
    let starts: Vec<&Value> = told
        .iter()
        .filter(|(e, _)| e == "start")
        .map(|(_, d)| d)
        .collect();
    assert_eq!(starts.len(), 1, "{starts:?}");
    assert_eq!(starts[0]["dot"], "digraph { p0 }");
    assert!(
        told.iter()
            .any(|(e, d)| e == "monitors" && d.to_string().contains("LowBattery")),
        "the safety monitor, from the view's records: {told:?}"
    );
    assert!(told.iter().any(|(e, d)| e == "sample" && d["t"] == 9.5));

    // It starts nothing, and commands nothing without the token.
    let (s, r) = common::post_text(&app, "/api/run/command", r#"{"command": "abort"}"#).await;
    assert_eq!(s, StatusCode::FORBIDDEN, "{r}");
    assert!(
        r["error"].as_str().expect("why").contains("read-only"),
        "{r}"
    );
    let run = json!({ "source": "mission { Vehicle(ON) }" }).to_string();
    let (s, r) = common::post_text(&app, "/api/run", &run).await;
    assert_eq!(s, StatusCode::CONFLICT, "{r}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_the_token_an_attached_hmi_commands_the_executive_of_its_domain() {
    let domain = blackboard::Domain::isolated("hmiatc");
    let app = app(&domain, true);
    let mut elink =
        aal::ExecutiveLink::new(domain.node("mcs").expect("node"), &[], None).expect("link");
    let view = aal::ViewSender::open(domain.node("view").expect("node")).expect("view");
    send(
        &view,
        &message(1, "start", json!({ "mission": "m.mcl", "dot": "" })),
    );
    let st = status_until(&app, |s| s["state"] == "running").await;
    assert_eq!(st["attached"]["commands"], true, "{st}");
    let (s, r) = common::post_text(&app, "/api/run/command", r#"{"command": "pause"}"#).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut heard = Vec::new();
    while Instant::now() < deadline && heard.is_empty() {
        let mut out = Vec::new();
        let _ = elink.wait(Duration::from_millis(50), &mut out);
        heard.extend(
            out.into_iter()
                .filter(|i| matches!(i, aal::Incoming::Operator { .. })),
        );
    }
    assert!(
        matches!(
            heard.as_slice(),
            [aal::Incoming::Operator { who, command: mission::Command::Pause }] if who == "hmi"
        ),
        "{heard:?}"
    );
}
