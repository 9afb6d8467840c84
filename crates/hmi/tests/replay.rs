//! Replay through the API, without a socket: a run's log (made by a run started through the
//! API, with the camera on) is listed, read into its timeline — the track, the lines, the
//! marking, the images as JPEG — and scrubbed in Chromium to a given time; bad logs (not
//! MCAP, MCAP but not a run's, outside the directory, an image that is not there) are refused
//! with the reason; a log cut short is read up to where it ends, and said so.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use tower::ServiceExt;

mod common;

fn app(logs: &Path) -> axum::Router {
    hmi::router(hmi::Config {
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."),
        mosaic: None,
        token: None,
        logs: Some(logs.to_owned()),
        attach: None,
    })
}

/// Runs the guarded camera mission in the leak world through the API at full speed; the
/// name of its log.
async fn a_run_log(app: &axum::Router) -> String {
    let run = json!({
        "source": common::GUARDED,
        "speed": 1000,
        "name": "guarded.mcl",
        "scenario": "missions/scenarios/water_leak.toml",
    });
    let (s, r) = common::post_text(app, "/api/run", &run.to_string()).await;
    assert_eq!(s, StatusCode::ACCEPTED, "{r}");
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let s = common::get_json(app, "/api/run").await;
        if s["state"] == "ended" {
            assert_eq!(s["outcome"], "ok", "{s}");
            let log = PathBuf::from(s["log"].as_str().expect("log"));
            return log
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned();
        }
        assert!(Instant::now() < deadline, "the run: {s}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn get(app: &axum::Router, uri: &str) -> (StatusCode, Vec<u8>) {
    common::get_bytes(app, uri).await
}

async fn upload(app: &axum::Router, bytes: Vec<u8>) -> (StatusCode, Value) {
    let r = app
        .clone()
        .oneshot(
            Request::post("/api/logs")
                .header(header::CONTENT_TYPE, "application/octet-stream")
                .body(Body::from(bytes))
                .expect("request"),
        )
        .await
        .expect("served");
    let s = r.status();
    let b = r.into_body().collect().await.expect("body").to_bytes();
    (s, serde_json::from_slice(&b).expect("JSON"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_s_log_is_replayed_and_bad_logs_are_refused() {
    let dir = std::env::temp_dir().join(format!("rauvi-hmi-replay-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let app = app(&dir);
    let name = a_run_log(&app).await;
    let logs = common::get_json(&app, "/api/logs").await;
    assert_eq!(logs["logs"][0]["name"], json!(name), "{logs}");
    let tl = common::get_json(&app, &format!("/api/replay?log={name}")).await;
    let duration = tl["duration"].as_f64().expect("duration");
    assert!(duration > 30.0, "{duration}");
    let track = tl["track"].as_array().expect("track");
    assert!(track.len() > 100);
    // It went 3 m north and came back up.
    let north = track
        .iter()
        .map(|p| p["position"][0].as_f64().expect("n"))
        .fold(f64::MIN, f64::max);
    assert!(north > 2.5, "{north}");
    let lines: Vec<&str> = tl["lines"]
        .as_array()
        .expect("lines")
        .iter()
        .filter_map(|l| l["value"].as_str())
        .collect();
    assert!(lines.contains(&"start Goto(3, 0)"), "{lines:?}");
    assert_eq!(lines.last(), Some(&"mission ok"));
    // The leak is told before the monitor that saw it.
    let at = |l: &str| lines.iter().position(|x| *x == l);
    assert!(
        at("FAULT leak injected") < at("ok    WaterLeakage()"),
        "{lines:?}"
    );
    assert!(at("FAULT leak injected").is_some(), "{lines:?}");
    assert!(lines.contains(&"start AbortMission()"), "{lines:?}");
    // The marking names the net's places by index, and the log has the net they index.
    let marking = tl["marking"].as_array().expect("marking");
    assert!(!marking.is_empty());
    let dot = tl["net"].as_str().expect("the net's DOT in the log");
    for m in marking {
        let ids = m["ids"].as_array().expect("ids");
        assert_eq!(ids.len(), m["places"].as_array().expect("places").len());
        for id in ids {
            let place = format!("p{} ", id.as_u64().expect("an index"));
            assert!(dot.contains(&place), "{place} not in the net");
        }
    }
    // The safety monitors: both watched from the start; the leak makes WaterLeakage() true
    // (at the leak's time or just after), and LowBattery(5) is stopped by the abort.
    let monitors = tl["monitors"].as_array().expect("monitors");
    let first = &monitors.first().expect("monitors started")["value"]["watches"];
    assert_eq!(first[0]["call"], "LowBattery(5)", "{first}");
    assert_eq!(first[0]["state"], "watching");
    let last = &monitors.last().expect("a last readout")["value"];
    assert_eq!(
        last["leak_at"].as_f64().map(f64::round),
        Some(120.0),
        "{last}"
    );
    let watch = |call: &str| {
        last["watches"]
            .as_array()
            .expect("watches")
            .iter()
            .find(|w| w["call"] == call)
            .unwrap_or_else(|| panic!("{call} in {last}"))
            .clone()
    };
    let leak = watch("WaterLeakage()");
    assert_eq!(leak["state"], "true", "{leak}");
    let at = leak["at"].as_f64().expect("at");
    assert!((120.0..121.0).contains(&at), "{at}");
    assert_eq!(watch("LowBattery(5)")["state"], "stopped");
    assert_eq!(tl["report"]["outcome"], "ok");
    assert!(tl["cut"].is_null());
    let images = tl["images"].as_array().expect("images").len();
    assert!(images >= 5, "{images} images");
    let (s, jpeg) = get(&app, &format!("/api/replay/image?log={name}&i=0")).await;
    assert_eq!(s, StatusCode::OK);
    assert!(jpeg.starts_with(&[0xFF, 0xD8]), "a JPEG");
    let (s, b) = get(&app, &format!("/api/replay/image?log={name}&i={images}")).await;
    assert_eq!(s, StatusCode::NOT_FOUND, "{}", String::from_utf8_lossy(&b));
    for uri in [
        "/api/replay?log=../Cargo.toml",
        "/api/replay?log=%2e%2e%2fsecret.mcap",
        "/api/replay?log=none.mcap",
    ] {
        let (s, _) = get(&app, uri).await;
        assert_eq!(s, StatusCode::NOT_FOUND, "{uri}");
    }
    // Uploads: not MCAP; MCAP without a run in it; a log cut in half (read up to its end).
    let (s, r) = upload(&app, b"not a log".to_vec()).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{r}");
    assert!(
        r["error"].as_str().expect("e").contains("not an MCAP file"),
        "{r}"
    );
    let bytes = std::fs::read(dir.join(&name)).expect("the log");
    let (s, r) = upload(&app, bytes[..bytes.len() / 2].to_vec()).await;
    assert_eq!(s, StatusCode::CREATED, "{r}");
    assert!(r["cut"].is_string(), "said cut short: {r}");
    let half = common::get_json(
        &app,
        &format!("/api/replay?log={}", r["name"].as_str().expect("name")),
    )
    .await;
    assert!(half["duration"].as_f64().expect("d") < duration);
    let mut empty = Vec::new();
    {
        let mut w = mcap::Writer::new(std::io::Cursor::new(&mut empty)).expect("writer");
        w.finish().expect("finish");
    }
    let (s, r) = upload(&app, empty).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{r}");
    assert!(
        r["error"]
            .as_str()
            .expect("e")
            .contains("not a rauvi run's log"),
        "{r}"
    );
    let _ = std::fs::remove_dir_all(dir);
}
