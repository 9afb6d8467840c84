//! Planning from the page: the scenario's map, the survey plan of an area, the target
//! characterised on the mosaic (`POST /api/intervention`) and an intervention XML imported.

use super::*;
use crate::mosaics::load_mosaic;
use crate::verification::reply;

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
pub(crate) async fn characterise(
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

#[derive(Deserialize)]
pub(crate) struct ScenarioQuery {
    #[serde(default)]
    path: Option<String>,
}

fn scenario_of(root: &Path, rel: Option<&str>) -> Result<sim::Scenario, Response> {
    scenario_file(root, rel)
        .map(|f| f.scenario)
        .map_err(|why| fail(StatusCode::NOT_FOUND, why))
}

/// `GET /api/scenario?path=…`: the base map the survey is planned on.
pub(crate) async fn scenario_map(
    State(server): State<Shared>,
    Query(q): Query<ScenarioQuery>,
) -> Response {
    match scenario_of(&server.config.root, q.path.as_deref()) {
        Ok(s) => axum::Json(survey::base_map(&s)).into_response(),
        Err(r) => r,
    }
}

/// `POST /api/survey`: the plan of the drawn survey, its XML and `missions/survey.mcl`
/// instantiated from it, compiled and proved.
pub(crate) async fn survey_plan(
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
pub(crate) struct ImportRequest {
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
pub(crate) async fn import_xml(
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
