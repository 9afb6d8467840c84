//! The whole loop through the API, as the page drives it: a survey planned around the
//! default world's object, run in the simulator, its mosaic built from the log, the target
//! outlined on that mosaic where the object is drawn (the clicks an operator would make, from
//! the world's truth through the mosaic's georeference), and the intervention written and
//! proved — no coordinate typed by hand.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use serde_json::json;

mod common;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn survey_run_mosaic_target_and_intervention_from_the_api() {
    let logs = std::env::temp_dir().join(format!("rauvi-hmi-loop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&logs);
    let app = hmi::router(hmi::Config {
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."),
        mosaic: None,
        token: None,
        logs: Some(logs.clone()),
        attach: None,
    });
    let plan = json!({ "area": [10.5, -5.5, 13.5, -2.5], "altitude": 2.5, "overlap": 0.5 });
    let (s, r) = common::post_text(&app, "/api/survey", &plan.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    let source = r["mission"]["source"].as_str().expect("the survey mission");
    let run = json!({ "source": source, "speed": 1000, "name": "survey.mcl" });
    let (s, r) = common::post_text(&app, "/api/run", &run.to_string()).await;
    assert_eq!(s, StatusCode::ACCEPTED, "{r}");
    let deadline = Instant::now() + Duration::from_secs(600);
    let end = loop {
        let s = common::get_json(&app, "/api/run").await;
        if s["state"] == "ended" || s["state"] == "failed" {
            break s;
        }
        assert!(Instant::now() < deadline, "the survey: {s}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert_eq!(end["outcome"], "ok", "{end}");
    let log = PathBuf::from(end["log"].as_str().expect("log"));
    let name = log
        .file_name()
        .expect("name")
        .to_string_lossy()
        .into_owned();
    // No mosaic yet; then one, built from the survey's log.
    let (s, _) = common::get_bytes(&app, "/api/mosaic").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    let (s, built) = common::post_text(
        &app,
        "/api/mosaic/build",
        &json!({ "log": name }).to_string(),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{built}");
    eprintln!("the survey's mosaic: {built}");
    let info = common::get_json(&app, "/api/mosaic").await;
    let g: mcl::hmi::Georef = serde_json::from_value(info["georef"].clone()).expect("georef");
    // The object of the default world, 0.3 × 0.19 m at (12, −4), heading −15.2551°: the
    // corners an operator clicks on its drawing (its long edge, then the far side).
    let scenario = sim::Scenario::default_scenario().expect("scenario");
    let o = scenario.object.expect("an object");
    let (s, c) = o.yaw.sin_cos();
    let corner = |a: f64, b: f64| {
        let (n, e) = (o.position[0] + a * c - b * s, o.position[1] + a * s + b * c);
        let p = g.to_pixel(n, e);
        json!([p.0.round(), p.1.round()])
    };
    let (l, w) = (o.size[0] / 2.0, o.size[1] / 2.0);
    let clicks = json!({
        "task": "object_recovery",
        "target": [corner(-l, -w), corner(l, -w), corner(0.0, w)],
        "grasp": [corner(0.0, -w), corner(0.0, w)],
    });
    let (s, r) = common::post_text(&app, "/api/intervention", &clicks.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(
        r["verification"]["proved"], true,
        "{}",
        r["verification"]["rendered"]
    );
    assert_eq!(r["verification"]["unbound"], json!([]));
    // The intervention's target is where the object is, to the clicks' pixel.
    let at = &r["readouts"]["centroid_m"];
    let off = (at[0].as_f64().expect("n") - o.position[0])
        .hypot(at[1].as_f64().expect("e") - o.position[1]);
    assert!(off < 3.0 * g.metres_per_pixel, "{off} m off: {r}");
    assert!(
        r["xml"]
            .as_str()
            .expect("xml")
            .contains("<TargetAppearance>")
    );
    let _ = std::fs::remove_dir_all(logs);
}
