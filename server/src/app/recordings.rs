//! `/api/recordings` (gcs.md §4): the list with manifest data, one manifest, a file download
//! with HTTP Range (tower-http's `ServeFile`), and delete (409 for the running recording).
//! Ids and file names pass [`valid_id`] / [`valid_file_name`] before any path is built, so
//! no request can name anything outside the recordings folder.

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, Request, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use tower::ServiceExt;
use tower_http::services::ServeFile;

use super::error::ApiError;
use super::AppState;
use crate::recorder::manifest::{valid_file_name, valid_id, Manifest};
use crate::recorder::{storage, RecorderHandle};

fn recorder(state: &AppState) -> Result<&RecorderHandle, ApiError> {
    state
        .recordings
        .as_ref()
        .ok_or_else(|| ApiError::unavailable("this station records nothing"))
}

fn bad(detail: &str) -> ApiError {
    ApiError::new(StatusCode::BAD_REQUEST, "bad_request", detail)
}

/// A recording's folder after checking the id.
fn folder(rec: &RecorderHandle, id: &str) -> Result<std::path::PathBuf, ApiError> {
    if !valid_id(id) {
        return Err(bad("a recording id is 1-64 of A-Z a-z 0-9 _ -"));
    }
    let dir = rec.root().join(id);
    if !dir.join(crate::recorder::manifest::MANIFEST).is_file() {
        return Err(ApiError::not_found(format!("no recording {id}")));
    }
    Ok(dir)
}

/// `GET /api/recordings`: `{recordings: [manifest…], running}` oldest first.
pub async fn list(State(state): State<AppState>) -> Result<Response, ApiError> {
    let rec = recorder(&state)?.clone();
    let root = rec.root().to_path_buf();
    let list = tokio::task::spawn_blocking(move || storage::list(&root))
        .await
        .map_err(|e| ApiError::unavailable(e.to_string()))?;
    Ok(Json(serde_json::json!({ "recordings": list, "running": rec.running() })).into_response())
}

/// `GET /api/recordings/{id}`: the manifest.
pub async fn manifest(
    State(state): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(|e| bad(&e.body_text()))?;
    let dir = folder(recorder(&state)?, &id)?;
    let m = Manifest::load(&dir).map_err(|e| ApiError::not_found(e.to_string()))?;
    Ok(Json(m).into_response())
}

/// `GET /api/recordings/{id}/{file}`: the file, with Range support (206).
pub async fn file(
    State(state): State<AppState>,
    path: Result<Path<(String, String)>, PathRejection>,
    req: Request,
) -> Result<Response, ApiError> {
    let Path((id, name)) = path.map_err(|e| bad(&e.body_text()))?;
    let dir = folder(recorder(&state)?, &id)?;
    if !valid_file_name(&name) {
        return Err(bad("a file name is 1-64 of A-Z a-z 0-9 _ . - (no ..)"));
    }
    let file = dir.join(&name);
    if !file.is_file() {
        return Err(ApiError::not_found(format!("no file {name} in {id}")));
    }
    match ServeFile::new(file).oneshot(req).await {
        Ok(resp) => Ok(resp.into_response()),
        Err(e) => Err(ApiError::unavailable(e.to_string())),
    }
}

/// `DELETE /api/recordings/{id}`: 204, or 409 while it is being recorded.
pub async fn delete(
    State(state): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(|e| bad(&e.body_text()))?;
    let rec = recorder(&state)?;
    let dir = folder(rec, &id)?;
    if rec.running().as_deref() == Some(id.as_str()) {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            "conflict",
            format!("recording {id} is running; stop it first"),
        ));
    }
    tokio::fs::remove_dir_all(&dir)
        .await
        .map_err(|e| ApiError::unavailable(format!("cannot delete {id}: {e}")))?;
    Ok(StatusCode::NO_CONTENT.into_response())
}
