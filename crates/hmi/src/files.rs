//! The repository's files the page lists and reads: the server's status, the shipped
//! missions and scenarios, one mission's text, the task library.

use super::*;

/// `GET /api/status`: what this server has.
pub(crate) async fn status(State(server): State<Shared>) -> Response {
    let config = &server.config;
    axum::Json(json!({
        "version": env!("CARGO_PKG_VERSION"),
        "mosaic": server.mosaic_dir().map(|m| m.display().to_string()),
        "token": config.token.is_some(),
    }))
    .into_response()
}

/// `GET /api/missions`: the shipped missions (`missions/**/*.mcl`), relative to the root.
pub(crate) async fn missions(State(server): State<Shared>) -> Response {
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
pub(crate) async fn scenarios(State(server): State<Shared>) -> Response {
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

#[derive(Deserialize)]
pub(crate) struct MissionQuery {
    path: String,
}

/// `GET /api/mission?path=missions/…mcl`: a shipped mission's source and its parameter file.
pub(crate) async fn mission(
    State(server): State<Shared>,
    Query(q): Query<MissionQuery>,
) -> Response {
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

/// `GET /api/tasks`: the library of intervention tasks (`missions/library.toml`).
pub(crate) async fn tasks(State(server): State<Shared>) -> Response {
    match intervention::library(&server.config.root) {
        Ok(tasks) => axum::Json(json!({ "tasks": tasks })).into_response(),
        Err(why) => fail(StatusCode::INTERNAL_SERVER_ERROR, why),
    }
}
