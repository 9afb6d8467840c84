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
pub mod intervention;
pub mod live;
pub mod monitors;
pub mod replay;
pub mod survey;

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
        .route("/api/status", get(status))
        .route("/api/missions", get(missions))
        .route("/api/mission", get(mission))
        .route("/api/verify", post(verify))
        .route("/api/tasks", get(tasks))
        .route("/api/mosaic", get(mosaic_info))
        .route("/api/mosaic/build", post(mosaic_build))
        .route(
            "/api/mosaic/upload",
            post(mosaic_upload).layer(axum::extract::DefaultBodyLimit::max(MAX_UPLOAD)),
        )
        .route("/api/intervention", post(characterise))
        .route("/api/instantiate", post(import_xml))
        .route("/api/scenarios", get(scenarios))
        .route("/api/scenario", get(scenario_map))
        .route("/api/survey", post(survey_plan))
        .route("/api/run", get(run_status).post(run_start))
        .route("/api/run/command", post(run_command))
        .route("/api/run/events", get(run_events))
        .route(
            "/api/logs",
            get(logs_list)
                .post(logs_upload)
                .layer(axum::extract::DefaultBodyLimit::max(MAX_UPLOAD)),
        )
        .route("/api/replay", get(replay_timeline))
        .route("/api/replay/image", get(replay_image))
        .route("/files/mosaic/{*path}", get(mosaic_file))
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

/// `GET /api/status`: what this server has.
async fn status(State(server): State<Shared>) -> Response {
    let config = &server.config;
    axum::Json(json!({
        "version": env!("CARGO_PKG_VERSION"),
        "mosaic": server.mosaic_dir().map(|m| m.display().to_string()),
        "token": config.token.is_some(),
    }))
    .into_response()
}

/// `GET /api/missions`: the shipped missions (`missions/**/*.mcl`), relative to the root.
async fn missions(State(server): State<Shared>) -> Response {
    let config = &server.config;
    let mut found = Vec::new();
    collect_files(
        &config.root,
        &config.root.join("missions"),
        "mcl",
        &mut found,
    );
    found.sort();
    axum::Json(json!({ "missions": found })).into_response()
}

/// `GET /api/scenarios`: the shipped scenarios (`missions/scenarios/*.toml`).
async fn scenarios(State(server): State<Shared>) -> Response {
    let root = &server.config.root;
    let mut found = Vec::new();
    collect_files(root, &root.join("missions/scenarios"), "toml", &mut found);
    found.sort();
    axum::Json(json!({ "scenarios": found })).into_response()
}

fn collect_files(root: &Path, dir: &Path, ext: &str, out: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect_files(root, &p, ext, out);
        } else if p.extension().is_some_and(|x| x == ext)
            && let Ok(rel) = p.strip_prefix(root)
        {
            out.push(rel.to_string_lossy().replace('\\', "/"));
        }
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

#[derive(Deserialize)]
struct MissionQuery {
    path: String,
}

/// `GET /api/mission?path=missions/…mcl`: a shipped mission's source and its parameter file.
async fn mission(State(server): State<Shared>, Query(q): Query<MissionQuery>) -> Response {
    let config = &server.config;
    let missions = config.root.join("missions");
    let rel = q.path.strip_prefix("missions/").unwrap_or(&q.path);
    let Some(file) = confined(&missions, rel).filter(|p| p.extension().is_some_and(|x| x == "mcl"))
    else {
        return fail(
            StatusCode::NOT_FOUND,
            format!("no shipped mission {}", q.path),
        );
    };
    match std::fs::read_to_string(&file) {
        Ok(source) => {
            let params = std::fs::read_to_string(file.with_extension("params.toml")).ok();
            axum::Json(json!({ "path": q.path, "source": source, "params": params }))
                .into_response()
        }
        Err(e) => fail(StatusCode::NOT_FOUND, format!("{}: {e}", q.path)),
    }
}

/// `POST /api/verify`'s body.
#[derive(Deserialize)]
pub struct VerifyRequest {
    /// The mission's MCL source.
    pub source: String,
    /// Its parameters as the TOML of a `.params.toml` file, if any.
    #[serde(default)]
    pub params: Option<String>,
    /// The name diagnostics give the source.
    #[serde(default)]
    pub name: Option<String>,
}

/// What `POST /api/verify` answers.
#[derive(Serialize)]
pub struct VerifyReply {
    /// It compiled.
    pub compiled: bool,
    /// It is proved deadlock-free and properly terminating by construction.
    pub proved: bool,
    /// Places, transitions, arcs of the net.
    pub net: Option<[usize; 3]>,
    /// Primitives used, with their counts.
    pub primitives: BTreeMap<String, usize>,
    /// Parameters left unbound (such a mission verifies, but cannot run).
    pub unbound: Vec<String>,
    /// The certificate (`petri::Certificate`), as `rauvi-cli verify --json` gives it.
    pub certificate: Option<Value>,
    /// What leaves each loop.
    pub loops: Option<Value>,
    /// Errors and warnings, each with its code, message and place.
    pub diagnostics: Vec<Value>,
    /// The same, rendered as the command line shows them (no colour).
    pub rendered: String,
    /// The net as Graphviz DOT (`petri::export::to_dot`; places are `p{index}`).
    pub dot: Option<String>,
}

/// `POST /api/verify`: compile and prove a mission, as `rauvi-cli verify` does.
async fn verify(headers: HeaderMap, body: axum::body::Bytes) -> Response {
    let request: VerifyRequest = match json_body(
        &headers,
        &body,
        "send the mission as JSON: {\"source\": \"…\", \"params\": \"…\"}",
    ) {
        Ok(r) => r,
        Err(r) => return r,
    };
    match verify_mission(&request) {
        Ok(reply) => axum::Json(reply).into_response(),
        Err(why) => fail(StatusCode::BAD_REQUEST, why),
    }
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

/// The verification behind `POST /api/verify`; `Err` for input that is not a mission at
/// all (bad parameters, no catalog), `Ok` with `compiled: false` for a mission with errors.
pub fn verify_mission(request: &VerifyRequest) -> Result<VerifyReply, String> {
    const MAX_SOURCE: usize = 1 << 20;
    if request.source.len() > MAX_SOURCE {
        return Err(format!(
            "a mission of {} bytes: at most {MAX_SOURCE}",
            request.source.len()
        ));
    }
    let name = request.name.as_deref().unwrap_or("mission");
    let catalog = mcl::Catalog::builtin().map_err(|e| format!("the catalog: {e}"))?;
    let bindings = match &request.params {
        Some(text) => mcl::params_from_toml(text, "params")?,
        None => BTreeMap::new(),
    };
    Ok(reply(
        mcl::compile_source(&request.source, &catalog, &bindings),
        name,
        &request.source,
    ))
}

/// What `POST /api/verify` says of a compilation's outcome.
fn reply(
    outcome: Result<mcl::Compiled, Vec<mcl::Diagnostic>>,
    name: &str,
    source: &str,
) -> VerifyReply {
    let diagnostics = |d: &[mcl::Diagnostic]| -> Vec<Value> {
        d.iter()
            .map(|d| serde_json::to_value(d).unwrap_or(Value::Null))
            .collect()
    };
    match outcome {
        Ok(c) => {
            let net = &c.net;
            VerifyReply {
                compiled: true,
                proved: net.certificate().is_proved(),
                net: Some([
                    net.net().place_count(),
                    net.net().transition_count(),
                    net.net().arc_count(),
                ]),
                primitives: c.primitives.clone(),
                unbound: c.unbound().into_iter().map(str::to_owned).collect(),
                certificate: serde_json::to_value(net.certificate()).ok(),
                loops: serde_json::to_value(&c.loops).ok(),
                diagnostics: diagnostics(&c.warnings),
                rendered: mcl::render(&c.warnings, name, source, false),
                dot: Some(petri::export::to_dot(net.net())),
            }
        }
        Err(d) => VerifyReply {
            compiled: false,
            proved: false,
            net: None,
            primitives: BTreeMap::new(),
            unbound: Vec::new(),
            certificate: None,
            loops: None,
            diagnostics: diagnostics(&d),
            rendered: mcl::render(&d, name, source, false),
            dot: None,
        },
    }
}

/// `GET /files/mosaic/PATH`: a file of the `--mosaic` directory, nothing outside it.
async fn mosaic_file(
    State(server): State<Shared>,
    axum::extract::Path(path): axum::extract::Path<String>,
) -> Response {
    let Some(dir) = &server.mosaic_dir() else {
        return fail(StatusCode::NOT_FOUND, "no --mosaic directory was given");
    };
    let Some(file) = confined(dir, &path) else {
        return fail(
            StatusCode::NOT_FOUND,
            format!("no file {path} in the mosaic"),
        );
    };
    match std::fs::read(&file) {
        Ok(bytes) => {
            let mime = match file.extension().and_then(|x| x.to_str()) {
                Some("png") => "image/png",
                Some("json") => "application/json",
                Some("toml") => "text/plain; charset=utf-8",
                _ => "application/octet-stream",
            };
            ([(header::CONTENT_TYPE, mime)], bytes).into_response()
        }
        Err(_) => fail(
            StatusCode::NOT_FOUND,
            format!("no file {path} in the mosaic"),
        ),
    }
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

/// The mosaic of the `--mosaic` directory, decoded once and again when `mosaic.png` changes;
/// `Err` is the answer that says why there is none.
fn load_mosaic(server: &Server) -> Result<(Arc<image::GrayImage>, mcl::hmi::Georef), Response> {
    let Some(dir) = &server.mosaic_dir() else {
        return Err(fail(
            StatusCode::NOT_FOUND,
            "no mosaic: start the HMI with --mosaic DIR (a rauvi-cli mosaic directory)",
        ));
    };
    let png = dir.join("mosaic.png");
    let modified = std::fs::metadata(&png)
        .and_then(|m| m.modified())
        .map_err(|e| fail(StatusCode::NOT_FOUND, format!("{}: {e}", png.display())))?;
    let mut cache = server.mosaic.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(m) = cache
        .as_ref()
        .filter(|m| m.modified == modified && m.png == png)
    {
        return Ok((m.image.clone(), m.georef.clone()));
    }
    let bad = |why: String| fail(StatusCode::UNPROCESSABLE_ENTITY, why);
    let image = image::open(&png)
        .map_err(|e| bad(format!("the mosaic {}: {e}", png.display())))?
        .to_luma8();
    let georef_path = dir.join("georef.toml");
    let text = std::fs::read_to_string(&georef_path)
        .map_err(|e| bad(format!("the mosaic's {}: {e}", georef_path.display())))?;
    let georef = mcl::hmi::Georef::from_toml(&text, &georef_path.display().to_string())
        .map_err(|e| bad(e.to_string()))?;
    let m = Mosaic {
        png,
        modified,
        image: Arc::new(image),
        georef,
    };
    let out = (m.image.clone(), m.georef.clone());
    *cache = Some(m);
    Ok(out)
}

/// `GET /api/tasks`: the library of intervention tasks (`missions/library.toml`).
async fn tasks(State(server): State<Shared>) -> Response {
    match intervention::library(&server.config.root) {
        Ok(tasks) => axum::Json(json!({ "tasks": tasks })).into_response(),
        Err(why) => fail(StatusCode::INTERNAL_SERVER_ERROR, why),
    }
}

/// `GET /api/mosaic`: the mosaic's size and georeference, and where its image is.
async fn mosaic_info(State(server): State<Shared>) -> Response {
    blocking("the mosaic", StatusCode::OK, move || {
        load_mosaic(&server).map(|(image, georef)| {
            json!({
                "width": image.width(),
                "height": image.height(),
                "georef": georef,
                "image": "/files/mosaic/mosaic.png",
            })
        })
    })
    .await
}

/// `POST /api/intervention`'s body.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterventionRequest {
    /// The library task's `id`.
    pub task: String,
    /// The operator's clicks.
    #[serde(flatten)]
    pub clicks: intervention::Clicks,
    /// `comma` (the paper's form, the default) or `point`.
    #[serde(default)]
    pub decimals: Option<String>,
    /// The template's other parameters, as `.params.toml` text; they override its own
    /// parameter file's.
    #[serde(default)]
    pub params: Option<String>,
}

/// `POST /api/intervention`: the clicks become the target, the Fig. 4 XML and the task's
/// mission, instantiated, compiled and proved, with its net as DOT.
async fn characterise(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: InterventionRequest = match json_body(
        &headers,
        &body,
        "send the clicks as JSON: {\"task\": \"object_recovery\", \"target\": [[x, y], [x, y], [x, y]], \"grasp\": [[x, y], [x, y]]}",
    ) {
        Ok(r) => r,
        Err(r) => return r,
    };
    blocking("the intervention", StatusCode::OK, move || {
        characterise_blocking(&server, &request)
    })
    .await
}

fn characterise_blocking(
    server: &Server,
    request: &InterventionRequest,
) -> Result<Value, Response> {
    let bad = |why: String| fail(StatusCode::BAD_REQUEST, why);
    let decimals = match request.decimals.as_deref() {
        None | Some("comma") => mcl::hmi::Decimals::Comma,
        Some("point") => mcl::hmi::Decimals::Point,
        Some(other) => {
            return Err(bad(format!(
                "decimals `{other}`: `comma` (the paper's form) or `point`"
            )));
        }
    };
    let library = intervention::library(&server.config.root)
        .map_err(|why| fail(StatusCode::INTERNAL_SERVER_ERROR, why))?;
    let Some(task) = library.iter().find(|t| t.id == request.task) else {
        let ids: Vec<&str> = library.iter().map(|t| t.id.as_str()).collect();
        return Err(bad(format!(
            "no task `{}` in the library: one of {}",
            request.task,
            ids.join(", ")
        )));
    };
    let (image, georef) = load_mosaic(server)?;
    let target = intervention::target_box(&request.clicks, image.width(), image.height())
        .map_err(|e| bad(e.to_string()))?;
    let i = intervention::intervention(&task.kind, &target, &request.clicks, &image)
        .map_err(|e| bad(e.to_string()))?;
    let xml = mcl::hmi::write_intervention_as(&i, decimals);
    let template = server.config.root.join(&task.template);
    let values =
        intervention::values(&template, request.params.as_deref(), &i, &georef).map_err(bad)?;
    let (mission, bound, verification) =
        instantiate_template(&server.config.root, &task.template, &task.kind, &values)?;
    let dot = verification.dot.clone();
    let readouts = intervention::readouts(&target, &i, &georef);
    let mut warnings = Vec::new();
    if !readouts.appearance {
        warnings.push(
            "the target is too near the mosaic's edge to crop its appearance: the XML has none"
                .to_owned(),
        );
    }
    Ok(json!({
        "task": task,
        "xml": xml,
        "readouts": readouts,
        "warnings": warnings,
        "mission": { "template": task.template, "source": mission, "bound": bound },
        "verification": verification,
        "dot": dot,
    }))
}

/// `POST /api/run`: starts a run of the mission given (one at a time); 202 with its id.
async fn run_start(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: live::RunRequest = match json_body(
        &headers,
        &body,
        "send the run as JSON: {\"source\": \"mission { … }\", \"params\": \"…\", \"scenario\": \"missions/scenarios/….toml\", \"speed\": 10}",
    ) {
        Ok(r) => r,
        Err(r) => return r,
    };
    let logs = server.logs();
    let started =
        tokio::task::spawn_blocking(move || server.runs.start(&server.config.root, &logs, request))
            .await;
    match started {
        Ok(Ok(id)) => (StatusCode::ACCEPTED, axum::Json(json!({ "id": id }))).into_response(),
        Ok(Err(live::Refusal::Bad(why))) => fail(StatusCode::BAD_REQUEST, why),
        Ok(Err(live::Refusal::Busy(why))) => fail(StatusCode::CONFLICT, why),
        Ok(Err(live::Refusal::ReadOnly(why))) => fail(StatusCode::FORBIDDEN, why),
        Err(e) => fail(StatusCode::INTERNAL_SERVER_ERROR, format!("the run: {e}")),
    }
}

/// `GET /api/run`: the current or last run's state.
async fn run_status(State(server): State<Shared>) -> Response {
    axum::Json(server.runs.status()).into_response()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandRequest {
    command: String,
}

/// `POST /api/run/command`: `{"command": "pause" | "resume" | "abort"}` to the running mission.
async fn run_command(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: CommandRequest = match json_body(&headers, &body, "send {\"command\": \"pause\"}")
    {
        Ok(r) => r,
        Err(r) => return r,
    };
    let command = match request.command.as_str() {
        "pause" => live::Command::Pause,
        "resume" => live::Command::Resume,
        "abort" => live::Command::Abort,
        other => {
            return fail(
                StatusCode::BAD_REQUEST,
                format!("command `{other}`: pause, resume or abort"),
            );
        }
    };
    match server.runs.command(command) {
        Ok(id) => axum::Json(json!({ "id": id, "command": request.command })).into_response(),
        Err(live::Refusal::Busy(why) | live::Refusal::Bad(why)) => fail(StatusCode::CONFLICT, why),
        Err(live::Refusal::ReadOnly(why)) => fail(StatusCode::FORBIDDEN, why),
    }
}

/// `GET /api/run/events`: server-sent events — what happened so far, then live.
async fn run_events(State(server): State<Shared>) -> Response {
    use axum::response::sse::{Event, KeepAlive, Sse};
    use futures_util::StreamExt;
    let (first, rx) = server.runs.subscribe();
    let event = |m: &live::Message| -> Result<Event, std::convert::Infallible> {
        Ok(Event::default()
            .event(m.event)
            .id(m.n.to_string())
            .data(m.data.clone()))
    };
    let first = futures_util::stream::iter(first.iter().map(|m| event(m)).collect::<Vec<_>>());
    let live = futures_util::stream::unfold(rx, move |mut rx| async move {
        loop {
            match rx.recv().await {
                Ok(m) => return Some((event(&m), rx)),
                // A slow page misses messages (the next sample says where things are).
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => continue,
                Err(tokio::sync::broadcast::error::RecvError::Closed) => return None,
            }
        }
    });
    Sse::new(first.chain(live))
        .keep_alive(KeepAlive::default())
        .into_response()
}

/// `GET /api/logs`: the logs of the `--logs` directory (runs and uploads), newest first.
async fn logs_list(State(server): State<Shared>) -> Response {
    let dir = server.logs();
    let mut found: Vec<(SystemTime, Value)> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "mcap"))
                .filter_map(|e| {
                    let m = e.metadata().ok()?;
                    let modified = m.modified().ok()?;
                    Some((
                        modified,
                        json!({ "name": e.file_name().to_string_lossy(), "bytes": m.len() }),
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    let logs: Vec<Value> = found.into_iter().map(|(_, v)| v).collect();
    let names: Vec<&Value> = logs.iter().map(|l| &l["name"]).collect();
    axum::Json(json!({ "directory": dir.display().to_string(), "logs": logs, "names": names }))
        .into_response()
}

/// `POST /api/logs`: an MCAP log uploaded (the body, as is), kept if it reads as a run's.
async fn logs_upload(State(server): State<Shared>, body: axum::body::Bytes) -> Response {
    blocking(
        "the upload",
        StatusCode::CREATED,
        move || -> Result<Value, Response> {
            let replay = replay::read_bytes(&body, "the upload")
                .map_err(|e| fail(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()))?;
            let dir = server.logs();
            std::fs::create_dir_all(&dir).map_err(|e| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("{}: {e}", dir.display()),
                )
            })?;
            let stamp = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_millis());
            let name = format!("upload-{stamp}.mcap");
            std::fs::write(dir.join(&name), &body)
                .map_err(|e| fail(StatusCode::INTERNAL_SERVER_ERROR, format!("{name}: {e}")))?;
            Ok(json!({
                "name": name,
                "duration": replay.timeline.duration,
                "messages": replay.timeline.messages,
                "cut": replay.timeline.cut,
            }))
        },
    )
    .await
}

#[derive(Deserialize)]
struct ReplayQuery {
    log: String,
    #[serde(default)]
    i: Option<usize>,
}

/// The log `name` of the logs directory, read (once; again when its file changes).
fn open_replay(server: &Server, name: &str) -> Result<Arc<replay::Replay>, Response> {
    let dir = server.logs();
    let path = confined(&dir, name)
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .ok_or_else(|| {
            fail(
                StatusCode::NOT_FOUND,
                format!("no log {name} in {}", dir.display()),
            )
        })?;
    let modified = std::fs::metadata(&path)
        .and_then(|m| m.modified())
        .map_err(|e| fail(StatusCode::NOT_FOUND, format!("{name}: {e}")))?;
    let mut cache = server.replay.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((n, m, r)) = cache.as_ref()
        && n == name
        && *m == modified
    {
        return Ok(r.clone());
    }
    let r = Arc::new(
        replay::read(&path, name)
            .map_err(|e| fail(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()))?,
    );
    *cache = Some((name.to_owned(), modified, r.clone()));
    Ok(r)
}

/// `GET /api/replay?log=NAME`: the log's timeline.
async fn replay_timeline(State(server): State<Shared>, Query(q): Query<ReplayQuery>) -> Response {
    match tokio::task::spawn_blocking(move || open_replay(&server, &q.log)).await {
        Ok(Ok(r)) => axum::Json(&r.timeline).into_response(),
        Ok(Err(r)) => r,
        Err(e) => fail(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the replay: {e}"),
        ),
    }
}

/// `GET /api/replay/image?log=NAME&i=K`: the log's image K (JPEG).
async fn replay_image(State(server): State<Shared>, Query(q): Query<ReplayQuery>) -> Response {
    let Some(i) = q.i else {
        return fail(StatusCode::BAD_REQUEST, "which image: &i=K");
    };
    match tokio::task::spawn_blocking(move || open_replay(&server, &q.log)).await {
        Ok(Ok(r)) => match r.images.get(i) {
            Some(jpeg) => (
                [(header::CONTENT_TYPE, "image/jpeg")],
                jpeg.as_ref().clone(),
            )
                .into_response(),
            None => fail(
                StatusCode::NOT_FOUND,
                format!("the log has {} images; no image {i}", r.images.len()),
            ),
        },
        Ok(Err(r)) => r,
        Err(e) => fail(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the replay: {e}"),
        ),
    }
}

#[derive(Deserialize)]
struct ScenarioQuery {
    #[serde(default)]
    path: Option<String>,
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

fn scenario_of(root: &Path, rel: Option<&str>) -> Result<sim::Scenario, Response> {
    scenario_file(root, rel)
        .map(|f| f.scenario)
        .map_err(|why| fail(StatusCode::NOT_FOUND, why))
}

/// `GET /api/scenario?path=…`: the base map the survey is planned on.
async fn scenario_map(State(server): State<Shared>, Query(q): Query<ScenarioQuery>) -> Response {
    match scenario_of(&server.config.root, q.path.as_deref()) {
        Ok(s) => axum::Json(survey::base_map(&s)).into_response(),
        Err(r) => r,
    }
}

/// `POST /api/survey`: the plan of the drawn survey, its XML and `missions/survey.mcl`
/// instantiated from it, compiled and proved.
async fn survey_plan(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: survey::SurveyRequest = match json_body(
        &headers,
        &body,
        "send the survey as JSON: {\"area\": [north_min, east_min, north_max, east_max], \"altitude\": 2.5, \"overlap\": 0.5}",
    ) {
        Ok(r) => r,
        Err(r) => return r,
    };
    blocking(
        "the plan",
        StatusCode::OK,
        move || -> Result<Value, Response> {
            let root = &server.config.root;
            let scenario = scenario_of(root, request.scenario.as_deref())?;
            let vehicle = sim::VehicleDescription::girona500_arm5e();
            let (req, plan, warnings) = survey::plan(&request, &scenario, &vehicle)
                .map_err(|why| fail(StatusCode::BAD_REQUEST, why))?;
            let xml = mcl::hmi::write_survey(&req);
            let (mission, bound, verification) = survey_mission(root, &req)?;
            Ok(json!({
                "xml": xml,
                "plan": plan,
                "warnings": warnings,
                "mission": { "template": "missions/survey.mcl", "source": mission, "bound": bound },
                "verification": verification,
            }))
        },
    )
    .await
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BuildRequest {
    log: String,
}

/// `POST /api/mosaic/build {"log": NAME}`: the photo-mosaic of a survey's log of the logs
/// directory, as `rauvi-cli mosaic` builds it, written to `mosaic-STEM/` beside the log; it
/// becomes the mosaic the page shows. One build at a time (409).
async fn mosaic_build(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: BuildRequest =
        match json_body(&headers, &body, "send {\"log\": \"run-1-survey.mcap\"}") {
            Ok(r) => r,
            Err(r) => return r,
        };
    blocking(
        "the mosaic",
        StatusCode::OK,
        move || -> Result<Value, Response> {
            let Ok(_one) = server.building.try_lock() else {
                return Err(fail(
                    StatusCode::CONFLICT,
                    "a mosaic is being built: wait for it",
                ));
            };
            let logs = server.logs();
            let path = confined(&logs, &request.log)
                .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                .ok_or_else(|| {
                    fail(
                        StatusCode::NOT_FOUND,
                        format!("no log {} in {}", request.log, logs.display()),
                    )
                })?;
            let unusable = |why: String| fail(StatusCode::UNPROCESSABLE_ENTITY, why);
            let survey = mosaic::read_log(&path).map_err(|e| unusable(e.to_string()))?;
            let m = mosaic::build(&survey, &mosaic::Options::default(), &mut |_, _, _| {})
                .map_err(|e| unusable(e.to_string()))?;
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let dir = logs.join(format!("mosaic-{stem}"));
            let io = |e: std::io::Error| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("{}: {e}", dir.display()),
                )
            };
            std::fs::create_dir_all(&dir).map_err(io)?;
            m.image.save(dir.join("mosaic.png")).map_err(|e| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("the mosaic's image: {e}"),
                )
            })?;
            let georef = mcl::hmi::Georef {
                origin_north: m.origin[0],
                origin_east: m.origin[1],
                metres_per_pixel: m.metres_per_pixel,
                rotation_deg: 0.0,
            };
            let toml = toml::to_string(&georef).map_err(|e| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("the georeference: {e}"),
                )
            })?;
            std::fs::write(
                dir.join("georef.toml"),
                format!(
                    "# The georeference of the mosaic of {}, built by the rauvi HMI.\n{toml}",
                    request.log
                ),
            )
            .map_err(io)?;
            let report = serde_json::to_value(&m.report).unwrap_or_default();
            std::fs::write(
                dir.join("report.json"),
                serde_json::to_string_pretty(&report).unwrap_or_default(),
            )
            .map_err(io)?;
            *server.mosaic_dir.lock().unwrap_or_else(|p| p.into_inner()) = Some(dir.clone());
            Ok(json!({
                "directory": dir.display().to_string(),
                "width": m.image.width(),
                "height": m.image.height(),
                "metres_per_pixel": m.metres_per_pixel,
                "images": m.report.images,
                "key_images": m.report.key_images.len(),
                "residual_rms_px": m.report.residual_rms_px,
                "coverage": m.report.coverage,
                "warnings": m.report.warnings,
            }))
        },
    )
    .await
}

/// A template of the repository (`rel`) instantiated with `values` (only the parameters it
/// names), compiled and proved, as `rauvi-cli instantiate` does: the mission's source, the
/// parameters bound, and the verification of the result (or of the template, if it is the
/// template that does not compile).
fn instantiate_template(
    root: &Path,
    rel: &str,
    kind: &str,
    values: &BTreeMap<String, String>,
) -> Result<(String, Vec<String>, VerifyReply), Response> {
    let template = root.join(rel);
    let source = std::fs::read_to_string(&template).map_err(|e| {
        fail(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the template {}: {e}", template.display()),
        )
    })?;
    let catalog = mcl::Catalog::builtin().map_err(|e| {
        fail(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the catalog: {e}"),
        )
    })?;
    let header = format!("Instantiated by the rauvi HMI ({kind}) with template {rel}.");
    let name = format!("{rel} (instantiated)");
    Ok(
        match mcl::hmi::instantiate(&source, &header, values, &catalog) {
            Ok(done) => {
                let v = reply(Ok(done.compiled), &name, &done.source);
                (done.source, done.bound, v)
            }
            Err(mcl::hmi::InstantiateError::Template(d)) => {
                let v = reply(Err(d), rel, &source);
                (source, Vec::new(), v)
            }
            Err(mcl::hmi::InstantiateError::Result {
                source,
                diagnostics,
            }) => {
                let v = reply(Err(diagnostics), &name, &source);
                (source, Vec::new(), v)
            }
        },
    )
}

/// `missions/survey.mcl` instantiated for a survey request (its own parameter file for the
/// rest).
fn survey_mission(
    root: &Path,
    req: &mcl::hmi::SurveyRequest,
) -> Result<(String, Vec<String>, VerifyReply), Response> {
    let own = root.join("missions/survey.params.toml");
    let mut values = match std::fs::read_to_string(&own) {
        Ok(text) => mcl::params_from_toml(&text, "missions/survey.params.toml")
            .map_err(|why| fail(StatusCode::INTERNAL_SERVER_ERROR, why))?,
        Err(_) => BTreeMap::new(),
    };
    values.extend(mcl::hmi::survey_bindings(req));
    instantiate_template(root, "missions/survey.mcl", "survey", &values)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ImportRequest {
    /// A survey request or a Fig. 4 intervention.
    xml: String,
    /// The library task for an intervention (the one whose kind is the XML's Type if absent).
    #[serde(default)]
    task: Option<String>,
    /// The template's other parameters (`.params.toml` text).
    #[serde(default)]
    params: Option<String>,
}

/// `POST /api/instantiate`: an HMI XML brought by the operator (a survey request, or a Fig. 4
/// intervention on the mosaic shown) instantiated, compiled and proved, as
/// `rauvi-cli instantiate` does.
async fn import_xml(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: ImportRequest =
        match json_body(&headers, &body, "send {\"xml\": \"<Root>…</Root>\"}") {
            Ok(r) => r,
            Err(r) => return r,
        };
    blocking("the XML", StatusCode::OK, move || -> Result<Value, Response> {
        let bad = |why: String| fail(StatusCode::BAD_REQUEST, why);
        let root = &server.config.root;
        if request.xml.len() > 1 << 20 {
            return Err(bad(format!(
                "an XML of {} bytes: at most 1 MiB",
                request.xml.len()
            )));
        }
        if mcl::hmi::is_survey(&request.xml) {
            let req =
                mcl::hmi::parse_survey("the XML", &request.xml).map_err(|e| bad(e.to_string()))?;
            let (mission, bound, verification) = survey_mission(root, &req)?;
            return Ok(json!({
                "kind": "survey",
                "mission": { "template": "missions/survey.mcl", "source": mission, "bound": bound },
                "verification": verification,
            }));
        }
        let i = mcl::hmi::parse_intervention("the XML", &request.xml)
            .map_err(|e| bad(e.to_string()))?;
        let library = intervention::library(root)
            .map_err(|why| fail(StatusCode::INTERNAL_SERVER_ERROR, why))?;
        let task = match &request.task {
            Some(id) => library.iter().find(|t| &t.id == id),
            None => library
                .iter()
                .find(|t| t.kind.eq_ignore_ascii_case(i.kind.trim())),
        }
        .ok_or_else(|| {
            let kinds: Vec<&str> = library.iter().map(|t| t.kind.as_str()).collect();
            bad(format!(
                "no task of the library for `{}`: {} (or name one with \"task\")",
                request.task.as_deref().unwrap_or(&i.kind),
                kinds.join(", ")
            ))
        })?;
        let (image, georef) = load_mosaic(&server)?;
        for (what, p) in [
            ("the target's centroid", i.target_centroid_px),
            ("grasp point 1", i.grasp_points_px[0]),
            ("grasp point 2", i.grasp_points_px[1]),
        ] {
            if p.0 > f64::from(image.width()) || p.1 > f64::from(image.height()) {
                return Err(bad(format!(
                    "{what} at ({}, {}) px is outside the mosaic ({} × {} px)",
                    p.0,
                    p.1,
                    image.width(),
                    image.height()
                )));
            }
        }
        let template = root.join(&task.template);
        let values =
            intervention::values(&template, request.params.as_deref(), &i, &georef).map_err(bad)?;
        let (mission, bound, verification) =
            instantiate_template(root, &task.template, &task.kind, &values)?;
        let (n, e) = georef.to_world(i.target_centroid_px);
        Ok(json!({
            "kind": task.kind,
            "task": task,
            "target_m": [n, e],
            "mission": { "template": task.template, "source": mission, "bound": bound },
            "verification": verification,
        }))
    })
    .await
}

/// The largest mosaic side an upload may have (px).
pub const MAX_MOSAIC_SIDE: u32 = 16_384;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MosaicUpload {
    /// The mosaic's PNG, base64.
    png: String,
    /// Its georeference, as `georef.toml`'s text.
    georef: String,
}

/// `POST /api/mosaic/upload {png, georef}`: a mosaic made elsewhere (its PNG in base64 and
/// its `georef.toml`), checked — the image decodes, is grey or turns grey, at most
/// [`MAX_MOSAIC_SIDE`] a side; the georeference reads and is valid — kept under the logs
/// directory and shown.
async fn mosaic_upload(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    use base64::Engine as _;
    let request: MosaicUpload = match json_body(
        &headers,
        &body,
        "send {\"png\": \"BASE64\", \"georef\": \"origin_north = …\"}",
    ) {
        Ok(r) => r,
        Err(r) => return r,
    };
    blocking(
        "the upload",
        StatusCode::CREATED,
        move || -> Result<Value, Response> {
            let unusable = |why: String| fail(StatusCode::UNPROCESSABLE_ENTITY, why);
            let georef = mcl::hmi::Georef::from_toml(&request.georef, "the uploaded georeference")
                .map_err(|e| unusable(e.to_string()))?;
            let png = base64::engine::general_purpose::STANDARD
                .decode(request.png.trim())
                .map_err(|e| unusable(format!("the mosaic is not base64: {e}")))?;
            let format =
                image::guess_format(&png).map_err(|e| unusable(format!("the mosaic: {e}")))?;
            if format != image::ImageFormat::Png {
                return Err(unusable(format!("the mosaic is {format:?}, not PNG")));
            }
            let reader = image::ImageReader::with_format(
                std::io::Cursor::new(&png),
                image::ImageFormat::Png,
            );
            let (w, h) = reader
                .into_dimensions()
                .map_err(|e| unusable(format!("the mosaic: {e}")))?;
            if w == 0 || h == 0 || w > MAX_MOSAIC_SIDE || h > MAX_MOSAIC_SIDE {
                return Err(unusable(format!(
                    "the mosaic is {w} × {h} px: each side from 1 to {MAX_MOSAIC_SIDE}"
                )));
            }
            let image = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
                .map_err(|e| unusable(format!("the mosaic: {e}")))?
                .to_luma8();
            let stamp = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_millis());
            let dir = server.logs().join(format!("mosaic-upload-{stamp}"));
            let io = |e: String| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("{}: {e}", dir.display()),
                )
            };
            std::fs::create_dir_all(&dir).map_err(|e| io(e.to_string()))?;
            image
                .save(dir.join("mosaic.png"))
                .map_err(|e| io(e.to_string()))?;
            std::fs::write(dir.join("georef.toml"), &request.georef)
                .map_err(|e| io(e.to_string()))?;
            *server.mosaic_dir.lock().unwrap_or_else(|p| p.into_inner()) = Some(dir.clone());
            Ok(json!({
                "directory": dir.display().to_string(),
                "width": w,
                "height": h,
                "georef": georef,
            }))
        },
    )
    .await
}
