//! Runs started through the API, without a socket: one at a time (a second is refused with
//! 409 while the first goes), bad runs refused with the reason, commands without a run
//! refused; the events stream tells the story to a page that connects late; a page that goes
//! away mid-run changes nothing (the run ends, its MCAP log is complete); pause holds the
//! mission's next step until resume; abort ends it aborted.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use serde_json::{Value, json};

mod common;

/// A short mission: down to 2 m altitude, 4 m north, up (about 100 s simulated).
const SHORT: &str =
    "mission { Vehicle(ON); AchieveAltitude(2); Goto(4, 0); Surface(); Vehicle(OFF) }";

fn app(logs: &std::path::Path) -> axum::Router {
    hmi::router(hmi::Config {
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."),
        mosaic: None,
        token: None,
        logs: Some(logs.to_owned()),
        attach: None,
    })
}

fn logs(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rauvi-hmi-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Polls `GET /api/run` until `done` says so (a simulated run takes seconds).
async fn wait_for(app: &axum::Router, what: &str, done: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        let s = common::get_json(app, "/api/run").await;
        if done(&s) {
            return s;
        }
        assert!(Instant::now() < deadline, "waited for {what}: {s}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_run_at_a_time_paused_resumed_and_its_log_complete_after_the_page_left() {
    let dir = logs("pause");
    let app = app(&dir);
    // Nothing to command yet.
    let (s, r) = common::post_text(&app, "/api/run/command", r#"{"command": "pause"}"#).await;
    assert_eq!(s, StatusCode::CONFLICT, "{r}");
    assert!(
        r["error"]
            .as_str()
            .expect("error")
            .contains("no mission is running")
    );
    let run = json!({ "source": SHORT, "speed": 20, "name": "short.mcl" }).to_string();
    let (s, r) = common::post_text(&app, "/api/run", &run).await;
    assert_eq!(s, StatusCode::ACCEPTED, "{r}");
    assert_eq!(r["id"], 1);
    // A second run while the first goes.
    let (s, r) = common::post_text(&app, "/api/run", &run).await;
    assert_eq!(s, StatusCode::CONFLICT, "{r}");
    assert!(
        r["error"]
            .as_str()
            .expect("error")
            .contains("one run at a time"),
        "{r}"
    );
    // A page reads until the vehicle heads north, then goes away.
    let seen = common::read_events(&app, |m| {
        m.iter()
            .any(|(e, d)| e == "record" && d["line"] == "start Goto(4, 0)")
    })
    .await;
    assert_eq!(seen[0].0, "start");
    assert!(seen.iter().any(|(e, _)| e == "sample"));
    let (s, _) = common::post_text(&app, "/api/run/command", r#"{"command": "pause"}"#).await;
    assert_eq!(s, StatusCode::OK);
    let paused = wait_for(&app, "the pause", |s| s["paused"] == true).await;
    // Paused: the primitives run on, but no transition fires, so nothing new starts.
    tokio::time::sleep(Duration::from_secs(4)).await;
    let late = common::read_events(&app, |m| {
        m.iter().any(|(e, d)| e == "sample" && d["paused"] == true)
            && m.iter()
                .any(|(e, d)| e == "record" && d["line"] == "note  operator hmi: Pause")
    })
    .await;
    let lines: Vec<&str> = late
        .iter()
        .filter(|(e, _)| e == "record")
        .filter_map(|(_, d)| d["line"].as_str())
        .collect();
    assert!(lines.contains(&"note  operator hmi: Pause"), "{lines:?}");
    assert!(
        !lines.contains(&"start Surface()"),
        "nothing starts while paused ({paused}): {lines:?}"
    );
    let (s, _) = common::post_text(&app, "/api/run/command", r#"{"command": "resume"}"#).await;
    assert_eq!(s, StatusCode::OK);
    let end = wait_for(&app, "the end", |s| s["state"] == "ended").await;
    assert_eq!(end["outcome"], "ok", "{end}");
    // The late page was told the whole story, numbered, once each.
    let all = common::read_events(&app, |m| m.iter().any(|(e, _)| e == "end")).await;
    let ns: Vec<u64> = all.iter().filter_map(|(_, d)| d["n"].as_u64()).collect();
    assert!(ns.windows(2).all(|w| w[0] < w[1]), "{ns:?}");
    let lines: Vec<&str> = all.iter().filter_map(|(_, d)| d["line"].as_str()).collect();
    let at = |l: &str| lines.iter().position(|x| *x == l).unwrap_or(usize::MAX);
    assert!(
        at("note  operator hmi: Resume") < at("start Surface()"),
        "{lines:?}"
    );
    assert_eq!(lines.last(), Some(&"mission ok"));
    // The log is whole: MCAP's magic at both ends, and what the end message counted.
    let (_, last) = all.last().expect("the end");
    let log = PathBuf::from(last["log"].as_str().expect("log"));
    let bytes = std::fs::read(&log).expect("the log");
    assert!(bytes.starts_with(b"\x89MCAP0\r\n") && bytes.ends_with(b"\x89MCAP0\r\n"));
    assert!(
        last["log_messages"].as_u64().expect("count") > 1000,
        "{last}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn abort_ends_the_mission_aborted_and_bad_runs_say_why() {
    let dir = logs("abort");
    let app = app(&dir);
    let bad = [
        (json!({ "source": "mission { Goto(1, ) }" }), "E0"),
        (
            json!({ "source": "mission { Goto(X, 1) }" }),
            "unbound parameters X",
        ),
        (json!({ "source": SHORT, "speed": 0 }), "speed 0"),
        (json!({ "source": SHORT, "limit": 1e9 }), "limit"),
        (
            json!({ "source": SHORT, "scenario": "missions/scenarios/../../Cargo.toml" }),
            "no shipped scenario",
        ),
        (
            json!({ "source": SHORT, "scenario": "missions/scenarios/none.toml" }),
            "no shipped scenario",
        ),
        (
            json!({ "source": SHORT, "params": "X = [" }),
            "parameters params",
        ),
        (json!({ "source": SHORT, "colour": 1 }), "unknown field"),
    ];
    for (body, why) in bad {
        let (s, r) = common::post_text(&app, "/api/run", &body.to_string()).await;
        assert_eq!(s, StatusCode::BAD_REQUEST, "{body}: {r}");
        let e = r["error"].as_str().expect("error");
        assert!(e.contains(why), "{body}: `{e}` should say `{why}`");
    }
    let (s, r) = common::post_text(&app, "/api/run/command", r#"{"command": "jump"}"#).await;
    assert_eq!(s, StatusCode::BAD_REQUEST, "{r}");
    let run =
        json!({ "source": SHORT, "speed": 20, "scenario": "missions/scenarios/nominal.toml" });
    let (s, r) = common::post_text(&app, "/api/run", &run.to_string()).await;
    assert_eq!(s, StatusCode::ACCEPTED, "{r}");
    wait_for(&app, "some time", |s| {
        s["t"].as_f64().is_some_and(|t| t > 5.0)
    })
    .await;
    let (s, _) = common::post_text(&app, "/api/run/command", r#"{"command": "abort"}"#).await;
    assert_eq!(s, StatusCode::OK);
    let end = wait_for(&app, "the end", |s| s["state"] == "ended").await;
    assert_eq!(end["outcome"], "aborted", "{end}");
    assert!(end["t"].as_f64().expect("t") < 60.0, "{end}");
    // A new run may start once it has ended.
    let (s, r) = common::post_text(
        &app,
        "/api/run",
        &json!({ "source": "mission { True() }" }).to_string(),
    )
    .await;
    assert_eq!(s, StatusCode::ACCEPTED, "{r}");
    let end = wait_for(&app, "the end", |s| s["state"] == "ended" && s["id"] == 2).await;
    assert_eq!(end["outcome"], "ok", "{end}");
    let _ = std::fs::remove_dir_all(dir);
}
