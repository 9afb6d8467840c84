//! The HMI's handlers without a socket: the page, the missions, verification of a good and a
//! broken mission, the mosaic's files and what lies outside them, the access token.

use std::path::PathBuf;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use serde_json::Value;
use tower::ServiceExt;

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A mosaic directory with one file, and a secret beside it.
fn mosaic_dir(name: &str) -> PathBuf {
    let base = std::env::temp_dir().join(format!("rauvi-hmi-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(base.join("mosaic")).expect("dir");
    std::fs::write(
        base.join("mosaic/georef.toml"),
        "metres_per_pixel = 0.004\n",
    )
    .expect("write");
    std::fs::write(base.join("secret.txt"), "not for the page").expect("write");
    base
}

fn config(mosaic: Option<PathBuf>, token: Option<&str>) -> hmi::Config {
    hmi::Config {
        root: root(),
        mosaic,
        token: token.map(str::to_owned),
        logs: None,
        attach: None,
    }
}

async fn get(app: &axum::Router, uri: &str) -> (StatusCode, Vec<u8>) {
    common::get_bytes(app, uri).await
}

async fn post_json(app: &axum::Router, uri: &str, body: &Value) -> (StatusCode, Value) {
    common::post_text(app, uri, &body.to_string()).await
}

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).expect("JSON")
}

#[tokio::test]
async fn the_page_and_its_assets_are_served_from_the_binary() {
    let app = hmi::router(config(None, None));
    let (s, body) = get(&app, "/").await;
    assert_eq!(s, StatusCode::OK);
    assert!(String::from_utf8_lossy(&body).contains("<title>rauvi HMI</title>"));
    let (s, body) = get(&app, "/assets/app.js").await;
    assert_eq!(s, StatusCode::OK);
    assert!(String::from_utf8_lossy(&body).contains("/api/verify"));
    let (s, _) = get(&app, "/assets/nothing.js").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    let (s, body) = get(&app, "/no/such/page").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(json(&body)["error"].is_string());
}

#[tokio::test]
async fn the_shipped_missions_are_listed_and_read() {
    let app = hmi::router(config(None, None));
    let (s, body) = get(&app, "/api/missions").await;
    assert_eq!(s, StatusCode::OK);
    let list = json(&body)["missions"].clone();
    let names: Vec<&str> = list
        .as_array()
        .expect("a list")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(names.contains(&"missions/object_recovery.mcl"), "{names:?}");
    assert!(names.contains(&"missions/survey.mcl"), "{names:?}");
    let (s, body) = get(&app, "/api/mission?path=missions/object_recovery.mcl").await;
    assert_eq!(s, StatusCode::OK);
    let m = json(&body);
    assert!(
        m["source"]
            .as_str()
            .expect("source")
            .contains("SearchObject")
    );
    assert!(m["params"].as_str().expect("params").contains("OBJECT_X"));
    // Not a mission, or outside the missions.
    for bad in [
        "missions/hmi/object_recovery.xml",
        "missions/../Cargo.toml",
        "../Cargo.toml",
        "/etc/passwd",
    ] {
        let (s, _) = get(&app, &format!("/api/mission?path={bad}")).await;
        assert_eq!(s, StatusCode::NOT_FOUND, "{bad}");
    }
}

#[tokio::test]
async fn a_mission_is_verified_and_a_broken_one_gets_its_diagnostics() {
    let app = hmi::router(config(None, None));
    let src = std::fs::read_to_string(root().join("missions/object_recovery.mcl")).expect("read");
    let params =
        std::fs::read_to_string(root().join("missions/object_recovery.params.toml")).expect("read");
    let (s, r) = post_json(
        &app,
        "/api/verify",
        &serde_json::json!({ "source": src, "params": params }),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{r}");
    assert_eq!(r["compiled"], true);
    assert_eq!(r["proved"], true, "{r}");
    assert!(r["net"][0].as_u64().expect("places") > 10);
    assert!(r["unbound"].as_array().expect("list").is_empty(), "{r}");
    assert!(r["primitives"]["SearchObject"].as_u64().is_some(), "{r}");
    // Without its parameters it still proves, and says what is unbound.
    let (_, r) = post_json(&app, "/api/verify", &serde_json::json!({ "source": src })).await;
    assert_eq!(r["proved"], true);
    assert!(
        r["unbound"]
            .as_array()
            .expect("list")
            .iter()
            .any(|v| v == "OBJECT_X"),
        "{r}"
    );
    // A misspelt primitive: not compiled, with the code and where.
    let broken = "mission M { Goto(1, 2); Srface(); }";
    let (s, r) = post_json(
        &app,
        "/api/verify",
        &serde_json::json!({ "source": broken, "name": "broken.mcl" }),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(r["compiled"], false);
    assert!(
        !r["diagnostics"].as_array().expect("list").is_empty(),
        "{r}"
    );
    assert!(
        r["rendered"].as_str().expect("text").contains("broken.mcl"),
        "{r}"
    );
    // Not JSON, not a request, bad parameters: clear errors.
    let raw = app
        .clone()
        .oneshot(
            Request::post("/api/verify")
                .header(header::CONTENT_TYPE, "text/plain")
                .body(Body::from("mission M {}"))
                .expect("request"),
        )
        .await
        .expect("served");
    assert_eq!(raw.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    let (s, r) = post_json(&app, "/api/verify", &serde_json::json!({ "text": 1 })).await;
    assert_eq!(s, StatusCode::BAD_REQUEST);
    assert!(r["error"].as_str().expect("why").contains("source"), "{r}");
    let (s, r) = post_json(
        &app,
        "/api/verify",
        &serde_json::json!({ "source": src, "params": "OBJECT_X = [" }),
    )
    .await;
    assert_eq!(s, StatusCode::BAD_REQUEST);
    assert!(r["error"].as_str().expect("why").contains("params"), "{r}");
}

#[tokio::test]
async fn files_come_only_from_the_mosaic_directory() {
    let base = mosaic_dir("files");
    let app = hmi::router(config(Some(base.join("mosaic")), None));
    let (s, body) = get(&app, "/files/mosaic/georef.toml").await;
    assert_eq!(s, StatusCode::OK);
    assert!(String::from_utf8_lossy(&body).contains("metres_per_pixel"));
    // Path traversal, plain and encoded: never the file beside the directory.
    for bad in [
        "/files/mosaic/../secret.txt",
        "/files/mosaic/%2e%2e/secret.txt",
        "/files/mosaic/%2E%2E%2Fsecret.txt",
        "/files/mosaic/..%2fsecret.txt",
        "/files/mosaic/%2fetc%2fpasswd",
        "/files/mosaic//etc/passwd",
        "/files/mosaic/missing.png",
    ] {
        let (s, body) = get(&app, bad).await;
        assert!(
            s == StatusCode::NOT_FOUND
                || s == StatusCode::FORBIDDEN
                || s == StatusCode::BAD_REQUEST,
            "{bad}: {s}"
        );
        assert!(
            !String::from_utf8_lossy(&body).contains("not for the page"),
            "{bad}"
        );
    }
    // No --mosaic: nothing.
    let none = hmi::router(config(None, None));
    let (s, _) = get(&none, "/files/mosaic/georef.toml").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    let _ = std::fs::remove_dir_all(&base);
}

#[tokio::test]
async fn with_a_token_every_request_but_the_page_needs_it() {
    let token = "0123456789abcdef-token";
    let app = hmi::router(config(None, Some(token)));
    let (s, _) = get(&app, "/").await;
    assert_eq!(
        s,
        StatusCode::OK,
        "the page itself, which reads the token from its address"
    );
    let (s, body) = get(&app, "/api/status").await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    assert!(
        json(&body)["error"]
            .as_str()
            .expect("why")
            .contains("token")
    );
    let (s, _) = get(&app, "/api/status?token=wrong-token-of-16+").await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, _) = get(&app, &format!("/api/status?token={token}")).await;
    assert_eq!(s, StatusCode::OK);
    let r = app
        .clone()
        .oneshot(
            Request::get("/api/missions")
                .header(header::AUTHORIZATION, format!("Bearer {token}"))
                .body(Body::empty())
                .expect("request"),
        )
        .await
        .expect("served");
    assert_eq!(r.status(), StatusCode::OK);
}

#[test]
fn loopback_by_default_and_a_token_for_any_other_address() {
    let lo = "127.0.0.1:8080".parse().expect("addr");
    let any = "0.0.0.0:8080".parse().expect("addr");
    assert!(matches!(hmi::check_listen(lo, None), Ok(None)));
    assert!(matches!(
        hmi::check_listen(any, None),
        Err(hmi::Error::Exposed(_))
    ));
    assert!(matches!(
        hmi::check_listen(any, Some("short")),
        Err(hmi::Error::WeakToken)
    ));
    let warned = hmi::check_listen(any, Some("0123456789abcdef")).expect("allowed");
    assert!(warned.expect("a warning").contains("beyond this machine"));
}

#[tokio::test]
async fn the_server_answers_on_a_loopback_socket() {
    // The same router on a real socket (loopback, a free port), asked over HTTP/1.1.
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr");
    let server = tokio::spawn(async move {
        axum::serve(listener, hmi::router(config(None, None)))
            .await
            .expect("serve");
    });
    let mut stream = tokio::net::TcpStream::connect(addr).await.expect("connect");
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    stream
        .write_all(b"GET /api/status HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")
        .await
        .expect("write");
    let mut reply = String::new();
    stream.read_to_string(&mut reply).await.expect("read");
    assert!(reply.starts_with("HTTP/1.1 200"), "{reply}");
    assert!(reply.contains("\"version\""), "{reply}");
    server.abort();
}
