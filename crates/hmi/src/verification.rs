//! `POST /api/verify`: a mission compiled and proved as `rauvi-cli verify` does, with its
//! diagnostics, certificate and loop report.

use super::*;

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
pub(crate) async fn verify(headers: HeaderMap, body: axum::body::Bytes) -> Response {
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
pub(crate) fn reply(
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
