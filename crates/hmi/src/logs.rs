//! Logs: the list, an upload, and a log's replay (its timeline and the camera image at a time).

use super::*;

/// `GET /api/logs`: the logs of the `--logs` directory (runs and uploads), newest first.
pub(crate) async fn logs_list(State(server): State<Shared>) -> Response {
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
pub(crate) async fn logs_upload(State(server): State<Shared>, body: axum::body::Bytes) -> Response {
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
pub(crate) struct ReplayQuery {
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
pub(crate) async fn replay_timeline(
    State(server): State<Shared>,
    Query(q): Query<ReplayQuery>,
) -> Response {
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
pub(crate) async fn replay_image(
    State(server): State<Shared>,
    Query(q): Query<ReplayQuery>,
) -> Response {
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
