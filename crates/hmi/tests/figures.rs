//! A figure of docs/hmi.md, measured here and reported, not asserted (the machines are
//! shared): the server's CPU per connected page during a live run. The same run (same world,
//! same seed, same pace) goes twice, first watched by no page, then by 64 pages reading
//! the events stream; the difference of the process' CPU time over the pages is one page's
//! share. Alone in its test binary so that no other test's run is counted.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use http_body_util::BodyExt;
use serde_json::json;

mod common;

/// The process' user + system CPU time (s), from /proc/self/stat (Linux).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// One run of the short mission at 20×, with `pages` pages reading its events to its end;
/// the CPU seconds and wall seconds it took, and the bytes one page received.
async fn watched(app: &axum::Router, pages: usize) -> (f64, f64, usize) {
    let cpu0 = cpu_seconds().unwrap_or(0.0);
    let t0 = Instant::now();
    let run = json!({ "source": common::CAMERA, "speed": 20 });
    let (s, r) = common::post_text(app, "/api/run", &run.to_string()).await;
    assert_eq!(s, StatusCode::ACCEPTED, "{r}");
    let mut readers = Vec::new();
    for _ in 0..pages {
        let app = app.clone();
        readers.push(tokio::spawn(async move {
            let mut body = common::open_events(&app).await;
            let mut bytes = 0usize;
            let mut text = String::new();
            while let Ok(Some(Ok(f))) =
                tokio::time::timeout(Duration::from_secs(30), body.frame()).await
            {
                if let Ok(d) = f.into_data() {
                    bytes += d.len();
                    text.push_str(&String::from_utf8_lossy(&d));
                    if text.contains("event: end") {
                        break;
                    }
                    if text.len() > 4096 {
                        text.drain(..text.len() - 64);
                    }
                }
            }
            bytes
        }));
    }
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let s = common::get_json(app, "/api/run").await;
        if s["state"] == "ended" {
            assert_eq!(s["outcome"], "ok", "{s}");
            break;
        }
        assert!(Instant::now() < deadline, "{s}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let mut bytes = 0;
    for r in readers {
        bytes = r.await.expect("a page");
    }
    let cpu = cpu_seconds().unwrap_or(0.0) - cpu0;
    (cpu, t0.elapsed().as_secs_f64(), bytes)
}

/// Pages reading at once in the second run: enough for their share to stand out of the
/// run's own CPU.
const PAGES: usize = 64;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn figures_server_cpu_per_connected_page() {
    let logs = std::env::temp_dir().join(format!("rauvi-hmi-figures-{}", std::process::id()));
    let app = hmi::router(hmi::Config {
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."),
        mosaic: None,
        token: None,
        logs: Some(logs.clone()),
        attach: None,
    });
    let (cpu0, wall0, _) = watched(&app, 0).await;
    let (cpu_n, wall_n, bytes) = watched(&app, PAGES).await;
    assert!(bytes > 0, "the pages were told the run");
    let per_page = (cpu_n - cpu0) / PAGES as f64;
    eprintln!(
        "figure: a run at 20x: {cpu0:.2} s CPU over {wall0:.1} s with no page, {cpu_n:.2} s over {wall_n:.1} s with {PAGES} pages: {:.1} ms CPU per page per second of run ({:.2} % of a core), {:.0} kB/s to each page",
        1000.0 * per_page / wall_n,
        100.0 * per_page / wall_n,
        bytes as f64 / 1e3 / wall_n
    );
    let _ = std::fs::remove_dir_all(logs);
}
