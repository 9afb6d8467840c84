//! The operator's HMI (issue #16, `docs/hmi.md`): one web page, embedded in the binary, and
//! the JSON API behind it, served by axum. This first part has what every later page needs:
//! the shipped missions, a mission verified as `rauvi-cli verify` does (diagnostics, the
//! certificate), the survey's mosaic files, and the server's rules — loopback unless told
//! otherwise, an access token on any other address, files only from the page's own assets
//! and the directories given on the command line.
//!
//! Target characterisation ([`intervention`]): the operator's clicks on the mosaic become the
//! target's box and grasp points, the Fig. 4 XML, and a task of the library instantiated,
//! compiled and proved.
//!
//! The router is a plain [`axum::Router`]: tests drive it without a socket
//! (`tower::ServiceExt::oneshot`), `rauvi-cli hmi` serves it on one.

#![deny(unsafe_code)]

mod attach;
mod files;
pub mod intervention;
pub mod live;
mod logs;
pub mod monitors;
mod mosaics;
mod planning;
pub mod replay;
mod runs;
pub mod survey;
mod verification;

pub use mosaics::MAX_MOSAIC_SIDE;
pub use planning::InterventionRequest;
pub use verification::{VerifyReply, VerifyRequest, verify_mission};

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

use axum::Router;
use axum::body::Body;
use axum::extract::{Query, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// The page's files (`crates/hmi/web/`), in the binary.
#[derive(rust_embed::Embed)]
#[folder = "web/"]
struct Assets;

/// What the server serves.
#[derive(Clone, Debug, Default)]
pub struct Config {
    /// The directory the shipped missions are under (`DIR/missions/…`): the repository.
    pub root: PathBuf,
    /// A `rauvi-cli mosaic` directory, served under `/files/mosaic/`.
    pub mosaic: Option<PathBuf>,
    /// The access token every API and file request must carry (`Authorization: Bearer T`
    /// or `?token=T`); required when listening on anything but loopback.
    pub token: Option<String>,
    /// Where the runs started from the page write their MCAP logs (the system's temporary
    /// directory, `rauvi-hmi-runs/`, if not given).
    pub logs: Option<PathBuf>,
    /// Attached to the mission of a domain (`rauvi-cli hmi --attach`): the run panel shows
    /// that mission's live view and starts nothing.
    pub attach: Option<Attach>,
}

/// A mission running elsewhere that the HMI follows.
#[derive(Clone, Debug)]
pub struct Attach {
    /// The domain whose executive publishes the view (this host's, or one a Zenoh gateway
    /// joins to the executive's host).
    pub domain: blackboard::Domain,
    /// Whether the operator's commands go (the HMI was given the operator's access token);
    /// read-only otherwise.
    pub commands: bool,
}

/// Why the server does not start.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Another address than loopback without a token.
    #[error(
        "listening on {0} serves the HMI to the network: give an access token (--token), or listen on 127.0.0.1"
    )]
    Exposed(SocketAddr),
    /// The token is too short to guard anything.
    #[error("the access token must have at least 16 characters")]
    WeakToken,
    /// The socket.
    #[error("cannot listen on {0}: {1}")]
    Listen(SocketAddr, std::io::Error),
}

/// Checks the address and token before serving; `Ok(Some(warning))` when the page is served
/// beyond this machine.
pub fn check_listen(addr: SocketAddr, token: Option<&str>) -> Result<Option<String>, Error> {
    if let Some(t) = token
        && t.chars().count() < 16
    {
        return Err(Error::WeakToken);
    }
    if addr.ip().is_loopback() {
        return Ok(None);
    }
    match token {
        None => Err(Error::Exposed(addr)),
        Some(_) => Ok(Some(format!(
            "warning: the HMI listens on {addr}, beyond this machine; every request needs the access token"
        ))),
    }
}

/// The HMI's routes over `config`.
pub fn router(config: Config) -> Router {
    let state = Arc::new(Server {
        mosaic_dir: Mutex::new(config.mosaic.clone()),
        building: Mutex::new(()),
        config,
        mosaic: Mutex::new(None),
        runs: live::Runs::new(),
        replay: Mutex::new(None),
    });
    if let Some(a) = &state.config.attach
        && let Err(
            live::Refusal::Bad(why) | live::Refusal::Busy(why) | live::Refusal::ReadOnly(why),
        ) = state.runs.attach(a.domain.clone(), a.commands)
    {
        eprintln!("warning: the HMI could not attach: {why}");
    }
    let guarded = Router::new()
        .route("/api/status", get(files::status))
        .route("/api/missions", get(files::missions))
        .route("/api/mission", get(files::mission))
        .route("/api/verify", post(verification::verify))
        .route("/api/tasks", get(files::tasks))
        .route("/api/mosaic", get(mosaics::mosaic_info))
        .route("/api/mosaic/build", post(mosaics::mosaic_build))
        .route(
            "/api/mosaic/upload",
            post(mosaics::mosaic_upload).layer(axum::extract::DefaultBodyLimit::max(MAX_UPLOAD)),
        )
        .route("/api/intervention", post(planning::characterise))
        .route("/api/instantiate", post(planning::import_xml))
        .route("/api/scenarios", get(files::scenarios))
        .route("/api/scenario", get(planning::scenario_map))
        .route("/api/survey", post(planning::survey_plan))
        .route("/api/run", get(runs::run_status).post(runs::run_start))
        .route("/api/run/command", post(runs::run_command))
        .route("/api/run/events", get(runs::run_events))
        .route(
            "/api/logs",
            get(logs::logs_list)
                .post(logs::logs_upload)
                .layer(axum::extract::DefaultBodyLimit::max(MAX_UPLOAD)),
        )
        .route("/api/replay", get(logs::replay_timeline))
        .route("/api/replay/image", get(logs::replay_image))
        .route("/files/mosaic/{*path}", get(mosaics::mosaic_file))
        .route_layer(middleware::from_fn_with_state(state.clone(), guard));
    Router::new()
        .route("/", get(index))
        .route("/assets/{*path}", get(asset))
        .merge(guarded)
        .fallback(not_found)
        .with_state(state)
}

/// Serves [`router`] on `addr` until Ctrl-C.
pub async fn serve(addr: SocketAddr, config: Config) -> Result<(), Error> {
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| Error::Listen(addr, e))?;
    axum::serve(listener, router(config))
        .with_graceful_shutdown(async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await
        .map_err(|e| Error::Listen(addr, e))
}

/// The server's state: its configuration and the mosaic, decoded once (again when its file
/// changes).
struct Server {
    config: Config,
    /// The mosaic directory shown: `--mosaic`, or the last one built from the page.
    mosaic_dir: Mutex<Option<PathBuf>>,
    /// A mosaic is being built (one at a time).
    building: Mutex<()>,
    mosaic: Mutex<Option<Mosaic>>,
    runs: live::Runs,
    /// The log last opened for replay: its name, its file's time, what it holds.
    replay: Mutex<Option<(String, SystemTime, Arc<replay::Replay>)>>,
}

/// The largest log a page may upload (bytes).
pub const MAX_UPLOAD: usize = 1 << 30;

impl Server {
    fn mosaic_dir(&self) -> Option<PathBuf> {
        self.mosaic_dir
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    fn logs(&self) -> PathBuf {
        self.config
            .logs
            .clone()
            .unwrap_or_else(|| std::env::temp_dir().join("rauvi-hmi-runs"))
    }
}

/// The `--mosaic` directory's image and georeference.
struct Mosaic {
    png: PathBuf,
    modified: SystemTime,
    image: Arc<image::GrayImage>,
    georef: mcl::hmi::Georef,
}

type Shared = Arc<Server>;

/// An error as the API answers it: a status and `{"error": why}`.
fn fail(status: StatusCode, why: impl Into<String>) -> Response {
    (status, axum::Json(json!({ "error": why.into() }))).into_response()
}

async fn not_found() -> Response {
    fail(StatusCode::NOT_FOUND, "no such page or endpoint")
}

/// The token check of the API and the files.
async fn guard(State(server): State<Shared>, request: Request, next: Next) -> Response {
    let Some(token) = &server.config.token else {
        return next.run(request).await;
    };
    let bearer = request
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    let query = request.uri().query().and_then(|q| {
        q.split('&')
            .find_map(|kv| kv.strip_prefix("token="))
            .map(str::to_owned)
    });
    let given = bearer.map(str::to_owned).or(query);
    if given.is_some_and(|g| aal::same_secret(g.as_bytes(), token.as_bytes())) {
        next.run(request).await
    } else {
        fail(
            StatusCode::UNAUTHORIZED,
            "this HMI needs its access token (Authorization: Bearer …, or ?token=…)",
        )
    }
}

async fn index() -> Response {
    asset_response("index.html")
}

async fn asset(axum::extract::Path(path): axum::extract::Path<String>) -> Response {
    asset_response(&path)
}

fn asset_response(path: &str) -> Response {
    match Assets::get(path) {
        Some(file) => {
            let mime = match path.rsplit('.').next() {
                Some("html") => "text/html; charset=utf-8",
                Some("js") => "text/javascript; charset=utf-8",
                Some("css") => "text/css; charset=utf-8",
                Some("svg") => "image/svg+xml",
                Some("png") => "image/png",
                _ => "application/octet-stream",
            };
            let mut r = Response::new(Body::from(file.data.into_owned()));
            r.headers_mut()
                .insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
            r
        }
        None => fail(StatusCode::NOT_FOUND, format!("no asset {path}")),
    }
}

/// A path given by a client, made safe: only plain names (no `..`, no root, no prefix),
/// joined under `base`, and still under it once links are resolved. `None` otherwise.
pub fn confined(base: &Path, rel: &str) -> Option<PathBuf> {
    let rel = Path::new(rel);
    if rel.as_os_str().is_empty() || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        return None;
    }
    let base = base.canonicalize().ok()?;
    let full = base.join(rel).canonicalize().ok()?;
    full.starts_with(&base).then_some(full)
}

/// A JSON request's body, or the answer that refuses it (415 without a JSON content type,
/// 400 when it does not read).
fn json_body<T: serde::de::DeserializeOwned>(
    headers: &HeaderMap,
    body: &[u8],
    hint: &str,
) -> Result<T, Response> {
    let json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json"));
    if !json {
        return Err(fail(StatusCode::UNSUPPORTED_MEDIA_TYPE, hint));
    }
    serde_json::from_slice(body)
        .map_err(|e| fail(StatusCode::BAD_REQUEST, format!("the request: {e}")))
}

/// Runs `work` off the async runtime (it reads files, decodes images, compiles, builds
/// mosaics) and answers its JSON with `status`, or the answer it refused with; `what` names
/// it if the work itself panicked.
async fn blocking<T: Serialize + Send + 'static>(
    what: &'static str,
    status: StatusCode,
    work: impl FnOnce() -> Result<T, Response> + Send + 'static,
) -> Response {
    match tokio::task::spawn_blocking(work).await {
        Ok(Ok(v)) => (status, axum::Json(v)).into_response(),
        Ok(Err(r)) => r,
        Err(e) => fail(StatusCode::INTERNAL_SERVER_ERROR, format!("{what}: {e}")),
    }
}

/// A shipped scenario file (`missions/scenarios/….toml`, confined) or the built-in one
/// (with no parameters); `Err` says why not.
pub(crate) fn scenario_file(
    root: &Path,
    rel: Option<&str>,
) -> Result<runner::ScenarioFile, String> {
    let Some(rel) = rel.filter(|r| !r.is_empty()) else {
        return Ok(runner::ScenarioFile {
            scenario: sim::Scenario::default_scenario().map_err(|e| e.to_string())?,
            params: BTreeMap::new(),
        });
    };
    let scenarios = root.join("missions/scenarios");
    let path = rel
        .strip_prefix("missions/scenarios/")
        .and_then(|r| confined(&scenarios, r))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .ok_or_else(|| format!("no shipped scenario {rel}"))?;
    let text = std::fs::read_to_string(&path).map_err(|e| format!("the scenario {rel}: {e}"))?;
    runner::ScenarioFile::parse(&text, rel).map_err(|e| e.to_string())
}
