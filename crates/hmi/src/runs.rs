//! A run from the page: start one, its status, the operator's commands, its event stream.

use super::*;

/// `POST /api/run`: starts a run of the mission given (one at a time); 202 with its id.
pub(crate) async fn run_start(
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
pub(crate) async fn run_status(State(server): State<Shared>) -> Response {
    axum::Json(server.runs.status()).into_response()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CommandRequest {
    command: String,
}

/// `POST /api/run/command`: `{"command": "pause" | "resume" | "abort"}` to the running mission.
pub(crate) async fn run_command(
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
pub(crate) async fn run_events(State(server): State<Shared>) -> Response {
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
