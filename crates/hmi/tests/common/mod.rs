//! What the API test and the browser test share: a synthetic mosaic with a known box, the
//! clicks that outline it, and the Fig. 4 XML they must give, byte for byte; a JSON POST to
//! the router without a socket.

#![allow(dead_code)] // each test crate uses a part

use std::path::Path;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use tower::ServiceExt;

/// A short mission with the camera on: down to 2 m, 3 m north, up.
pub const CAMERA: &str = "mission { Vehicle(ON); AchieveAltitude(2); Lights(ON); Camera(ON); Goto(3, 0); Camera(OFF); Lights(OFF); Surface(); Vehicle(OFF) }";

/// The camera mission, held on station until 100 s, guarded by two safety monitors; in the
/// `water_leak` world (a leak at 120 s) `WaterLeakage()` becomes true and `AbortMission()`
/// surfaces the vehicle.
pub const GUARDED: &str = "mission {
  try {
    Vehicle(ON); AchieveAltitude(2); Lights(ON); Camera(ON); Goto(3, 0);
    parallel { StationKeeping() } or { Timeout(100) }
    Camera(OFF); Lights(OFF); Surface(); Vehicle(OFF)
  }
  catch { parallel { LowBattery(5) } or { WaterLeakage() } }
  do { AbortMission() }
}";

/// GETs `uri` on the router, without a socket; the status and the body.
pub async fn get_bytes(app: &axum::Router, uri: &str) -> (StatusCode, Vec<u8>) {
    let r = app
        .clone()
        .oneshot(Request::get(uri).body(Body::empty()).expect("request"))
        .await
        .expect("served");
    let status = r.status();
    let bytes = r.into_body().collect().await.expect("body").to_bytes();
    (status, bytes.to_vec())
}

/// GETs `uri` on the router, without a socket; the JSON answer.
pub async fn get_json(app: &axum::Router, uri: &str) -> Value {
    let r = app
        .clone()
        .oneshot(Request::get(uri).body(Body::empty()).expect("request"))
        .await
        .expect("served");
    let bytes = r.into_body().collect().await.expect("body").to_bytes();
    serde_json::from_slice(&bytes).expect("JSON")
}

/// Opens the run's event stream (`GET /api/run/events`) as a page would, without a socket;
/// its body, read frame by frame.
pub async fn open_events(app: &axum::Router) -> Body {
    let r = app
        .clone()
        .oneshot(
            Request::get("/api/run/events")
                .body(Body::empty())
                .expect("request"),
        )
        .await
        .expect("served");
    assert_eq!(r.status(), StatusCode::OK);
    r.into_body()
}

/// POSTs `body` as JSON to `uri` on the router, without a socket; the status and the JSON
/// answer.
pub async fn post_text(app: &axum::Router, uri: &str, body: &str) -> (StatusCode, Value) {
    let r = app
        .clone()
        .oneshot(
            Request::post(uri)
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from(body.to_owned()))
                .expect("request"),
        )
        .await
        .expect("served");
    let status = r.status();
    let bytes = r.into_body().collect().await.expect("body").to_bytes();
    (status, serde_json::from_slice(&bytes).expect("JSON"))
}

/// A 600 × 400 mosaic: a dark seabed with a bright box 85.44 × 53.84 px at (299.45, 210.21),
/// its long axis 69.44° from up, clockwise; and its georeference.
pub fn synthetic_mosaic(dir: &Path) {
    std::fs::create_dir_all(dir).expect("dir");
    let (c, axis) = ([299.45, 210.21], 69.444_f64.to_radians());
    let along = [axis.sin(), -axis.cos()];
    let across = [axis.cos(), axis.sin()];
    let img = image::GrayImage::from_fn(600, 400, |x, y| {
        let d = [f64::from(x) - c[0], f64::from(y) - c[1]];
        let u = d[0] * along[0] + d[1] * along[1];
        let v = d[0] * across[0] + d[1] * across[1];
        // a stripe inside, so the appearance has something to tell
        let inside = u.abs() <= 42.7 && v.abs() <= 26.9;
        image::Luma([if inside {
            if u > 20.0 { 150 } else { 210 }
        } else {
            40 + ((x * 7 + y * 13) % 11) as u8
        }])
    });
    img.save(dir.join("mosaic.png")).expect("png");
    std::fs::write(
        dir.join("georef.toml"),
        "origin_north = 20.0\norigin_east = -10.0\nmetres_per_pixel = 0.004\nrotation_deg = 0.0\n",
    )
    .expect("georef");
}

/// The clicks of the golden XML: two corners of the box's long edge, a point on the
/// opposite edge, and the grasp points across it.
pub fn clicks() -> Value {
    json!({
        "target": [[250, 200], [330, 170], [270, 250]],
        "grasp": [[281, 174], [300, 225]],
    })
}

/// The Fig. 4 XML those clicks give (the paper's form: decimal commas), but for the
/// appearance line.
pub const GOLDEN: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Root>
  <Intervention>
    <Type>Object recovery</Type>
  </Intervention>
  <Target>
    <TargetWidth>53,84</TargetWidth>
    <TargetHeight>85,44</TargetHeight>
    <TargetXCentroid>299,45</TargetXCentroid>
    <TargetYCentroid>210,21</TargetYCentroid>
    <TargetOrientation>69,444</TargetOrientation>
APPEARANCE  </Target>
  <Grasp>
    <GraspLength>54,42</GraspLength>
    <GraspP1x>281</GraspP1x>
    <GraspP1y>174</GraspP1y>
    <GraspP2x>300</GraspP2x>
    <GraspP2y>225</GraspP2y>
  </Grasp>
</Root>
"#;

/// The golden XML with the appearance the test crops itself from the mosaic.
pub fn golden(dir: &Path) -> String {
    let img = image::open(dir.join("mosaic.png")).expect("png").to_luma8();
    let a = vision::Appearance::sample(
        &img,
        [299.45, 210.21],
        69.444_f64.to_radians(),
        [85.44, 53.84],
    )
    .expect("inside");
    GOLDEN.replace(
        "APPEARANCE",
        &format!("    <TargetAppearance>{}</TargetAppearance>\n", a.encode()),
    )
}

/// The SSE messages of a body read so far: (event, data).
pub fn messages(text: &str) -> Vec<(String, Value)> {
    text.split("\n\n")
        .filter_map(|block| {
            let event = block.lines().find_map(|l| l.strip_prefix("event: "))?;
            let data = block.lines().find_map(|l| l.strip_prefix("data: "))?;
            Some((event.to_owned(), serde_json::from_str(data).ok()?))
        })
        .collect()
}

/// Reads the events stream until `until` holds of what came, or `limit` passes; then drops
/// it (the page goes away).
pub async fn read_events(
    app: &axum::Router,
    until: impl Fn(&[(String, Value)]) -> bool,
) -> Vec<(String, Value)> {
    let mut body = open_events(app).await;
    let mut text = String::new();
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        let m = messages(&text);
        if until(&m) {
            return m;
        }
        assert!(Instant::now() < deadline, "the events: {text}");
        match tokio::time::timeout(Duration::from_secs(5), body.frame()).await {
            Ok(Some(Ok(f))) => {
                if let Ok(d) = f.into_data() {
                    text.push_str(&String::from_utf8_lossy(&d));
                }
            }
            Ok(_) => return messages(&text),
            Err(_) => {}
        }
    }
}
