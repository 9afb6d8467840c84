//! Survey planning through the API, without a socket: the base map of a scenario; the plan of
//! the shipped survey request's area (the lawnmower the Survey primitive flies, its figures),
//! its XML reading back to the same request, and missions/survey.mcl instantiated from it and
//! proved; an obstacle inside the area at the altitude is warned of; bad areas, altitudes,
//! overlaps and scenarios refused with the reason.

use std::path::PathBuf;

use axum::http::StatusCode;
use serde_json::json;

mod common;

fn app() -> axum::Router {
    hmi::router(hmi::Config {
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."),
        mosaic: None,
        token: None,
        logs: None,
        attach: None,
    })
}

#[tokio::test]
async fn the_shipped_survey_area_is_planned_written_and_proved() {
    let app = app();
    let map = common::get_json(&app, "/api/scenario").await;
    assert_eq!(map["start"][0], 0.0, "{map}");
    assert!(
        map["north"][1].as_f64().expect("north") >= 12.0,
        "the default world's area: {map}"
    );
    let body = json!({ "area": [8, -7, 16, -1], "altitude": 2.5, "overlap": 0.5 });
    let (s, r) = common::post_text(&app, "/api/survey", &body.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    let xml = r["xml"].as_str().expect("xml");
    let request = mcl::hmi::parse_survey("page", xml).expect("reads");
    assert_eq!(
        (
            request.north,
            request.east,
            request.altitude,
            request.overlap
        ),
        ([8.0, 16.0], [-7.0, -1.0], 2.5, 0.5)
    );
    let plan = &r["plan"];
    // Tracks along the 8 m north side, across the 6 m east side: as many as the footprint's
    // width less the overlap needs, each from edge to edge.
    let tracks = plan["track_count"].as_u64().expect("tracks") as f64;
    let across = plan["footprint"][1].as_f64().expect("footprint");
    assert_eq!(tracks, (6.0 / (across * 0.5)).ceil(), "{plan}");
    let pattern = plan["pattern_m"].as_f64().expect("length");
    assert!(
        (pattern - (tracks * 8.0 + (6.0 - 6.0 / tracks))).abs() < 0.1,
        "{plan}"
    );
    let corners = plan["tracks"].as_array().expect("corners");
    assert_eq!(corners.len() as f64, 2.0 * tracks, "{plan}");
    for c in corners {
        let (n, e) = (c[0].as_f64().expect("n"), c[1].as_f64().expect("e"));
        assert!(
            (8.0..=16.0).contains(&n) && (-7.0..=-1.0).contains(&e),
            "{c}"
        );
    }
    let duration = plan["duration_s"].as_f64().expect("duration");
    assert!(duration > pattern / 0.3, "{plan}");
    assert!(plan["energy_wh"].as_f64().expect("energy") > 0.0);
    let v = &r["verification"];
    assert_eq!(v["proved"], true, "{}", v["rendered"]);
    assert_eq!(v["unbound"], json!([]));
    let src = r["mission"]["source"].as_str().expect("mission");
    assert!(src.contains("Survey(8, -7, 16, -1, 2.5, 0.5)"), "{src}");
    assert_eq!(r["warnings"], json!([]));
}

#[tokio::test]
async fn bad_surveys_are_refused_with_the_reason() {
    let app = app();
    let cases = [
        (
            json!({ "area": [16, -7, 8, -1], "altitude": 2.5, "overlap": 0.5 }),
            StatusCode::BAD_REQUEST,
            "NorthMax",
        ),
        (
            json!({ "area": [8, -1, 16, -1], "altitude": 2.5, "overlap": 0.5 }),
            StatusCode::BAD_REQUEST,
            "EastMax",
        ),
        (
            json!({ "area": [8, -7, 16, -1], "altitude": 0, "overlap": 0.5 }),
            StatusCode::BAD_REQUEST,
            "Altitude",
        ),
        (
            json!({ "area": [8, -7, 16, -1], "altitude": 2.5, "overlap": 0.95 }),
            StatusCode::BAD_REQUEST,
            "Overlap",
        ),
        (
            json!({ "area": [8, -7, 16], "altitude": 2.5, "overlap": 0.5 }),
            StatusCode::BAD_REQUEST,
            "the request",
        ),
        (
            json!({ "area": [8, -7, 16, -1], "altitude": 2.5, "overlap": 0.5, "scenario": "missions/scenarios/../x.toml" }),
            StatusCode::NOT_FOUND,
            "no shipped scenario",
        ),
        (
            json!({ "area": [8, -7, 16, -1], "altitude": 2.5, "overlap": 0.5, "speed": 1 }),
            StatusCode::BAD_REQUEST,
            "unknown field",
        ),
    ];
    for (body, status, why) in cases {
        let (s, r) = common::post_text(&app, "/api/survey", &body.to_string()).await;
        assert_eq!(s, status, "{body}: {r}");
        let e = r["error"].as_str().expect("error");
        assert!(e.contains(why), "{body}: `{e}` should say `{why}`");
    }
    // Far outside the scenario's area: planned, with a warning.
    let body = json!({ "area": [500, 500, 520, 510], "altitude": 2.5, "overlap": 0.5 });
    let (s, r) = common::post_text(&app, "/api/survey", &body.to_string()).await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert!(
        r["warnings"][0]
            .as_str()
            .expect("warning")
            .contains("beyond the scenario"),
        "{r}"
    );
}

#[test]
fn an_obstacle_standing_into_the_altitude_is_warned_of() {
    let mut s = sim::Scenario::default_scenario().expect("scenario");
    // A 2 m tall rock in the middle of the area (the obstacle type is the simulator's own:
    // built as a scenario file would give it).
    let depth = s.seabed_depth;
    s.obstacles.push(
        serde_json::from_value(
            json!({ "position": [12.0, -4.0, depth - 1.0], "size": [1.0, 1.0, 2.0] }),
        )
        .expect("an obstacle"),
    );
    let r = hmi::survey::SurveyRequest {
        area: [8.0, -7.0, 16.0, -1.0],
        altitude: 2.0,
        overlap: 0.5,
        scenario: None,
    };
    let (_, _, warnings) =
        hmi::survey::plan(&r, &s, &sim::VehicleDescription::girona500_arm5e()).expect("plans");
    assert!(
        warnings.iter().any(|w| w.contains("obstacle")),
        "{warnings:?}"
    );
    let map = hmi::survey::base_map(&s);
    assert_eq!(map["obstacles"][0]["size"][2], 2.0);
}
