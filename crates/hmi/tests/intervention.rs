//! Target characterisation through the API, without a socket: clicks on a mosaic become the
//! paper's Fig. 4 XML byte for byte, the task's mission is instantiated and proved, and bad
//! clicks, tasks, mosaics and requests get a clear refusal. The box's rule is checked as a
//! property: any edge of a box, clicked either way, with any point of the opposite edge,
//! gives the same box.

use std::path::PathBuf;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use proptest::prelude::*;
use serde_json::{Value, json};
use tower::ServiceExt;

mod common;
use common::{clicks, golden, synthetic_mosaic};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn app_with(dir: Option<PathBuf>) -> axum::Router {
    hmi::router(hmi::Config {
        root: root(),
        mosaic: dir,
        token: None,
        logs: None,
        attach: None,
    })
}

fn mosaic(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rauvi-hmi-target-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    synthetic_mosaic(&dir);
    dir
}

async fn post(app: &axum::Router, body: &str) -> (StatusCode, Value) {
    common::post_text(app, "/api/intervention", body).await
}

#[tokio::test]
async fn clicks_on_the_mosaic_give_the_paper_s_xml_and_a_proved_mission() {
    let dir = mosaic("golden");
    let app = app_with(Some(dir.clone()));
    let mut body = clicks();
    body["task"] = json!("object_recovery");
    let (s, r) = post(&app, &body.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(r["xml"].as_str().expect("xml"), golden(&dir));
    // It reads back as the CLI reads it, to the same values.
    let i = mcl::hmi::parse_intervention("page", r["xml"].as_str().expect("as the API documents"))
        .expect("reads");
    assert_eq!(i.target_centroid_px, (299.45, 210.21));
    assert_eq!(i.grasp_length_px, 54.42);
    let v = &r["verification"];
    assert_eq!(v["compiled"], true, "{}", v["rendered"]);
    assert_eq!(v["proved"], true);
    assert_eq!(
        v["unbound"],
        json!([]),
        "the template's own parameters bind the rest"
    );
    // Bound from the pixels through the georeference: 20 − 210.21·0.004, −10 + 299.45·0.004.
    let src = r["mission"]["source"]
        .as_str()
        .expect("as the API documents");
    assert!(src.contains("Goto(19.1592, -8.8022)"), "{src}");
    assert!(
        src.starts_with("// Instantiated by the rauvi HMI (Object recovery)"),
        "{src}"
    );
    assert_eq!(r["readouts"]["centroid_m"], json!([19.1592, -8.8022]));
    assert_eq!(r["readouts"]["size_m"], json!([0.3418, 0.2154]));
    assert!(
        r["dot"]
            .as_str()
            .expect("as the API documents")
            .starts_with("digraph")
    );
    // The `.` form, for tools that want it.
    body["decimals"] = json!("point");
    let (s, r) = post(&app, &body.to_string()).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(
        r["xml"].as_str().expect("as the API documents"),
        golden(&dir)
            .lines()
            .map(|l| if l.contains("Appearance") {
                l.to_owned()
            } else {
                l.replace(',', ".")
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn the_library_s_visual_inspection_binds_four_viewpoints_around_the_target() {
    let dir = mosaic("inspect");
    let app = app_with(Some(dir.clone()));
    let tasks = common::get_json(&app, "/api/tasks").await;
    let ids: Vec<&str> = tasks["tasks"]
        .as_array()
        .expect("as the API documents")
        .iter()
        .map(|t| t["id"].as_str().expect("as the API documents"))
        .collect();
    assert_eq!(ids, ["object_recovery", "visual_inspection"]);
    let mut body = clicks();
    body["task"] = json!("visual_inspection");
    let (s, r) = post(&app, &body.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert!(
        r["xml"]
            .as_str()
            .expect("as the API documents")
            .contains("<Type>Visual inspection</Type>")
    );
    assert_eq!(
        r["verification"]["proved"], true,
        "{}",
        r["verification"]["rendered"]
    );
    assert_eq!(r["verification"]["unbound"], json!([]));
    let bound = r["mission"]["bound"]
        .as_array()
        .expect("as the API documents");
    for k in ["VIEW1_X", "VIEW2_Y", "VIEW4_X", "OBJECT_X"] {
        assert!(bound.contains(&json!(k)), "{k} bound: {bound:?}");
    }
    // The viewpoints are 1 m beyond the target's half-length (0.1709 m) from its centroid.
    let src = r["mission"]["source"]
        .as_str()
        .expect("as the API documents");
    let goto = |k: usize| -> (f64, f64) {
        let line = src
            .lines()
            .filter(|l| l.trim_start().starts_with("Goto("))
            .nth(k)
            .expect("a Goto");
        let args = line
            .trim()
            .trim_start_matches("Goto(")
            .trim_end_matches(");");
        let (a, b) = args.split_once(',').expect("as the API documents");
        (
            a.trim().parse().expect("as the API documents"),
            b.trim().parse().expect("as the API documents"),
        )
    };
    let centre = goto(0);
    for k in 1..=4 {
        let p = goto(k);
        let d = (p.0 - centre.0).hypot(p.1 - centre.1);
        assert!((d - 1.1709).abs() < 2e-4, "viewpoint {k} at {d} m");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn bad_clicks_tasks_and_mosaics_are_refused_with_the_reason() {
    let dir = mosaic("bad");
    let app = app_with(Some(dir.clone()));
    let case = |target: Value, grasp: Value, task: &str| {
        json!({ "task": task, "target": target, "grasp": grasp }).to_string()
    };
    let cases = [
        // a corner beyond the mosaic's right edge
        (case(json!([[550, 100], [620, 100], [560, 150]]), json!([[560, 100], [560, 150]]), "object_recovery"), StatusCode::BAD_REQUEST, "outside the mosaic"),
        // the opposite edge beyond the top: the box's corners 3 and 4 are
        (case(json!([[100, 20], [180, 20], [140, -30]]), json!([[140, 10], [140, 18]]), "object_recovery"), StatusCode::BAD_REQUEST, "outside the mosaic"),
        // three clicks on one line
        (case(json!([[100, 100], [200, 100], [300, 100]]), json!([[150, 90], [150, 110]]), "object_recovery"), StatusCode::BAD_REQUEST, "at least 2 px"),
        // twice the same corner
        (case(json!([[100, 100], [100, 100], [120, 140]]), json!([[150, 90], [150, 110]]), "object_recovery"), StatusCode::BAD_REQUEST, "at least 2 px"),
        // grasp points on one another
        (case(json!([[250, 200], [330, 170], [270, 250]]), json!([[290, 200], [290, 200]]), "object_recovery"), StatusCode::BAD_REQUEST, "grasp points are 0.00 px apart"),
        // a grasp point outside
        (case(json!([[250, 200], [330, 170], [270, 250]]), json!([[290, 200], [290, 900]]), "object_recovery"), StatusCode::BAD_REQUEST, "grasp point 2"),
        (case(json!([[250, 200], [330, 170], [270, 250]]), json!([[281, 174], [300, 225]]), "sculpture"), StatusCode::BAD_REQUEST, "no task `sculpture` in the library: one of object_recovery, visual_inspection"),
        (r#"{"task": "object_recovery", "target": [[1, 2]], "grasp": []}"#.to_owned(), StatusCode::BAD_REQUEST, "the request"),
        (r#"{"task": "object_recovery", "target": [[1, 2], [3, 4], [5, 6]], "grasp": [[1, 2], [3, 4]], "colour": 1}"#.to_owned(), StatusCode::BAD_REQUEST, "unknown field"),
        (r#"{"task": "object_recovery", "target": [["a", 2], [3, 4], [5, 6]], "grasp": [[1, 2], [3, 4]]}"#.to_owned(), StatusCode::BAD_REQUEST, "the request"),
        ("not json".to_owned(), StatusCode::BAD_REQUEST, "the request"),
        (r#"{"task": "object_recovery", "target": [[250, 200], [330, 170], [270, 250]], "grasp": [[281, 174], [300, 225]], "decimals": "dot"}"#.to_owned(), StatusCode::BAD_REQUEST, "decimals `dot`"),
        (r#"{"task": "object_recovery", "target": [[250, 200], [330, 170], [270, 250]], "grasp": [[281, 174], [300, 225]], "params": "TIMEOUT = ["}"#.to_owned(), StatusCode::BAD_REQUEST, "parameters params"),
    ];
    for (body, status, why) in cases {
        let (s, r) = post(&app, &body).await;
        assert_eq!(s, status, "{body}: {r}");
        let e = r["error"].as_str().expect("an error");
        assert!(e.contains(why), "{body}: `{e}` should say `{why}`");
    }
    // A wrongly typed parameter of the operator's: the mission does not compile, and says why.
    let (s, r) = post(
        &app,
        r#"{"task": "object_recovery", "target": [[250, 200], [330, 170], [270, 250]], "grasp": [[281, 174], [300, 225]], "params": "TIMEOUT = \"soon\""}"#,
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(r["verification"]["compiled"], false);
    assert!(
        r["verification"]["rendered"]
            .as_str()
            .expect("as the API documents")
            .contains("E0204"),
        "{r}"
    );
    // Not JSON at all.
    let r = app
        .clone()
        .oneshot(
            Request::post("/api/intervention")
                .body(Body::from("x"))
                .expect("as the API documents"),
        )
        .await
        .expect("as the API documents");
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    // No mosaic given, and a mosaic that is not a PNG.
    let (s, r) = post(&app_with(None), &{
        let mut b = clicks();
        b["task"] = json!("object_recovery");
        b.to_string()
    })
    .await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(
        r["error"]
            .as_str()
            .expect("as the API documents")
            .contains("--mosaic"),
        "{r}"
    );
    std::fs::write(dir.join("mosaic.png"), b"\x89PNG broken").expect("write");
    let (s, r) = post(&app, &{
        let mut b = clicks();
        b["task"] = json!("object_recovery");
        b.to_string()
    })
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{r}");
    assert!(
        r["error"]
            .as_str()
            .expect("as the API documents")
            .contains("mosaic.png"),
        "{r}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// A box drawn from any of its four edges, either way round, with the third click
    /// anywhere on the opposite edge, is the same box (to the XML's rounding).
    #[test]
    fn any_edge_of_a_box_clicked_either_way_gives_the_same_box(
        cx in 150.0..450.0f64, cy in 120.0..280.0f64,
        l in 10.0..120.0f64, w in 4.0..80.0f64,
        theta in -3.2..3.2f64, edge in 0usize..4, reverse: bool, t in 0.0..1.0f64,
    ) {
        let (s, c) = theta.sin_cos();
        let corner = |a: f64, b: f64| [cx + a * c - b * s, cy + a * s + b * c];
        let corners = [corner(-l / 2.0, -w / 2.0), corner(l / 2.0, -w / 2.0), corner(l / 2.0, w / 2.0), corner(-l / 2.0, w / 2.0)];
        let (mut a, mut b) = (corners[edge], corners[(edge + 1) % 4]);
        if reverse { std::mem::swap(&mut a, &mut b); }
        let (p, q) = (corners[(edge + 2) % 4], corners[(edge + 3) % 4]);
        let on_opposite = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
        let clicks = hmi::intervention::Clicks { target: [a, b, on_opposite], grasp: [[cx, cy], [cx + 5.0, cy]] };
        let bx = hmi::intervention::target_box(&clicks, 600, 400).expect("inside");
        prop_assert!((bx.centroid[0] - cx).abs() < 0.011 && (bx.centroid[1] - cy).abs() < 0.011, "{bx:?}");
        prop_assert!((bx.length - l.max(w)).abs() < 0.011 && (bx.width - l.min(w)).abs() < 0.011, "{bx:?}");
        // The long axis from up, clockwise, as a line (modulo 180°).
        let long = if l >= w { [c, s] } else { [-s, c] };
        let expected = long[0].atan2(-long[1]).to_degrees();
        let diff = (bx.orientation_deg - expected).rem_euclid(180.0);
        prop_assert!(diff.min(180.0 - diff) < 1e-3 || (l - w).abs() < 0.02, "{} vs {expected}", bx.orientation_deg);
        prop_assert!(bx.orientation_deg > -90.0 && bx.orientation_deg <= 90.0);
    }
}

#[tokio::test]
async fn an_hmi_xml_brought_by_the_operator_is_instantiated_or_refused_with_the_field() {
    let dir = mosaic("import");
    let app = app_with(Some(dir.clone()));
    let post = |xml: String| {
        let app = app.clone();
        async move {
            common::post_text(&app, "/api/instantiate", &json!({ "xml": xml }).to_string()).await
        }
    };
    // The XML the clicks wrote (decimal commas) gives the mission the clicks gave.
    let (s, r) = post(golden(&dir)).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(r["kind"], "Object recovery");
    assert_eq!(
        r["verification"]["proved"], true,
        "{}",
        r["verification"]["rendered"]
    );
    let src = r["mission"]["source"].as_str().expect("mission");
    assert!(src.contains("Goto(19.1592, -8.8022)"), "{src}");
    // A survey request.
    let survey = std::fs::read_to_string(root().join("missions/hmi/survey.xml")).expect("survey");
    let (s, r) = post(survey).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(r["kind"], "survey");
    assert_eq!(r["verification"]["proved"], true);
    // Refused, with where and why.
    let fig4 = std::fs::read_to_string(root().join("missions/paper/fig4_object_recovery.xml"))
        .expect("fig4");
    let cases = [
        (fig4, "outside the mosaic"),
        ("<Root><Target>".to_owned(), "malformed XML"),
        (
            golden(&dir).replace("<TargetWidth>53,84</TargetWidth>", ""),
            "missing field <Target/TargetWidth>",
        ),
        (
            golden(&dir).replace("<TargetWidth>53,84", "<TargetWidth>1,234,5"),
            "more than one decimal separator",
        ),
        (
            golden(&dir).replace("Object recovery", "Sculpture"),
            "no task of the library for `Sculpture`",
        ),
        (
            std::fs::read_to_string(root().join("missions/hmi/survey.xml"))
                .expect("survey")
                .replace("<Overlap>0.5", "<Overlap>2"),
            "Survey/Overlap",
        ),
    ];
    for (xml, why) in cases {
        let (s, r) = post(xml.clone()).await;
        assert_eq!(s, StatusCode::BAD_REQUEST, "{xml}: {r}");
        let e = r["error"].as_str().expect("error");
        assert!(e.contains(why), "`{e}` should say `{why}`");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn a_mosaic_uploaded_is_checked_kept_and_shown() {
    use base64::Engine as _;
    let b64 = |bytes: &[u8]| base64::engine::general_purpose::STANDARD.encode(bytes);
    let dir = mosaic("upload-src");
    let logs = std::env::temp_dir().join(format!("rauvi-hmi-upload-{}", std::process::id()));
    let app = hmi::router(hmi::Config {
        root: root(),
        mosaic: None,
        token: None,
        logs: Some(logs.clone()),
        attach: None,
    });
    let png = std::fs::read(dir.join("mosaic.png")).expect("png");
    let georef = std::fs::read_to_string(dir.join("georef.toml")).expect("georef");
    let upload = |png: String, georef: String| {
        let app = app.clone();
        async move {
            common::post_text(
                &app,
                "/api/mosaic/upload",
                &json!({ "png": png, "georef": georef }).to_string(),
            )
            .await
        }
    };
    let mut jpeg = Vec::new();
    image::DynamicImage::ImageLuma8(image::GrayImage::new(8, 8))
        .write_to(
            &mut std::io::Cursor::new(&mut jpeg),
            image::ImageFormat::Jpeg,
        )
        .expect("jpeg");
    let mut wide = Vec::new();
    image::DynamicImage::ImageLuma8(image::GrayImage::new(20_000, 1))
        .write_to(
            &mut std::io::Cursor::new(&mut wide),
            image::ImageFormat::Png,
        )
        .expect("png");
    let cases = [
        (
            b64(&png),
            "origin_north = 0.0\norigin_east = 0.0\nmetres_per_pixel = -1.0\n".to_owned(),
            "metres_per_pixel must be positive",
        ),
        (
            b64(&png),
            "origin = [1, 2]\n".to_owned(),
            "the uploaded georeference",
        ),
        ("@@@".to_owned(), georef.clone(), "not base64"),
        (b64(&jpeg), georef.clone(), "not PNG"),
        (b64(&png[..png.len() / 2]), georef.clone(), "the mosaic"),
        (b64(&wide), georef.clone(), "each side from 1 to 16384"),
    ];
    for (p, g, why) in cases {
        let (s, r) = upload(p, g).await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{r}");
        let e = r["error"].as_str().expect("error");
        assert!(e.contains(why), "`{e}` should say `{why}`");
    }
    let (s, _) = common::get_bytes(&app, "/api/mosaic").await;
    assert_eq!(s, StatusCode::NOT_FOUND, "nothing kept from the refusals");
    let (s, r) = upload(b64(&png), georef).await;
    assert_eq!(s, StatusCode::CREATED, "{r}");
    let info = common::get_json(&app, "/api/mosaic").await;
    assert_eq!(
        (info["width"].as_u64(), info["height"].as_u64()),
        (Some(600), Some(400)),
        "{info}"
    );
    // And the target is characterised on it as on the mosaic given on the command line.
    let mut body = clicks();
    body["task"] = json!("object_recovery");
    let (s, r) = common::post_text(&app, "/api/intervention", &body.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(r["xml"].as_str().expect("xml"), golden(&dir));
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(logs);
}
