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
use crate::recorder::manifest::{valid_file_name, valid_id, Manifest, FILE_PATTERN, ID_PATTERN};
use crate::recorder::{storage, RecorderHandle};
use utoipa::openapi::Object;

use super::schema::string_matching;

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

/// The answer of `GET /api/recordings`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, utoipa::ToSchema)]
pub struct RecordingList {
    /// Every recording's manifest, oldest first.
    pub recordings: Vec<Manifest>,
    /// The id of the recording being written, if any.
    pub running: Option<String>,
}

/// `{id}` of the recording routes.
#[derive(serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Path)]
pub struct IdPath {
    /// A recording id: 1-64 of A-Z a-z 0-9 _ - (not starting with -).
    #[param(schema_with = id_schema)]
    pub id: String,
}

/// `{id}/{file}` of a file download.
#[derive(serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Path)]
pub struct FilePath {
    /// A recording id.
    #[param(schema_with = id_schema)]
    pub id: String,
    /// A file of its manifest: 1-64 of A-Z a-z 0-9 _ . - (no ..).
    #[param(schema_with = file_schema)]
    pub file: String,
}

fn id_schema() -> Object {
    string_matching(ID_PATTERN).build()
}

fn file_schema() -> Object {
    string_matching(FILE_PATTERN)
        .min_length(Some(1))
        .max_length(Some(64))
        .build()
}

/// `GET /api/recordings`: `{recordings: [manifest…], running}` oldest first.
#[utoipa::path(get, path = "/api/recordings", tag = "recordings",
    responses(
        (status = 200, description = "The recordings", body = RecordingList),
        (status = 503, description = "This station records nothing", body = super::error::ErrorBody),
    ))]
pub async fn list(State(state): State<AppState>) -> Result<Response, ApiError> {
    let rec = recorder(&state)?.clone();
    let root = rec.root().to_path_buf();
    let recordings = tokio::task::spawn_blocking(move || storage::list(&root))
        .await
        .map_err(|e| ApiError::unavailable(e.to_string()))?;
    let running = rec.running();
    Ok(Json(RecordingList {
        recordings,
        running,
    })
    .into_response())
}

/// `GET /api/recordings/{id}`: the manifest.
#[utoipa::path(get, path = "/api/recordings/{id}", tag = "recordings",
    params(IdPath),
    responses(
        (status = 200, description = "The manifest", body = Manifest),
        (status = 400, description = "Not a recording id", body = super::error::ErrorBody),
        (status = 404, description = "No such recording", body = super::error::ErrorBody),
        (status = 503, description = "This station records nothing", body = super::error::ErrorBody),
    ))]
pub async fn manifest(
    State(state): State<AppState>,
    path: Result<Path<IdPath>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(IdPath { id }) = path.map_err(|e| bad(&e.body_text()))?;
    let dir = folder(recorder(&state)?, &id)?;
    // A file read, like the listing's: on a blocking thread, not the executor.
    let m = tokio::task::spawn_blocking(move || Manifest::load(&dir))
        .await
        .map_err(|e| ApiError::unavailable(e.to_string()))?
        .map_err(|e| ApiError::not_found(e.to_string()))?;
    Ok(Json(m).into_response())
}

/// `GET /api/recordings/{id}/{file}`: the file, with Range support (206).
#[utoipa::path(get, path = "/api/recordings/{id}/{file}", tag = "recordings",
    params(FilePath),
    responses(
        (status = 200, description = "The file", content(
            ("video/mp4"), ("text/csv"), ("application/json"), ("image/png"),
            ("application/octet-stream"), ("application/x-ndjson"))),
        (status = 206, description = "The requested range"),
        (status = 416, description = "The range is outside the file"),
        (status = 400, description = "Not a recording id or file name", body = super::error::ErrorBody),
        (status = 404, description = "No such recording or file", body = super::error::ErrorBody),
        (status = 503, description = "This station records nothing", body = super::error::ErrorBody),
    ))]
pub async fn file(
    State(state): State<AppState>,
    path: Result<Path<FilePath>, PathRejection>,
    req: Request,
) -> Result<Response, ApiError> {
    let Path(FilePath { id, file: name }) = path.map_err(|e| bad(&e.body_text()))?;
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
#[utoipa::path(delete, path = "/api/recordings/{id}", tag = "recordings",
    params(IdPath),
    responses(
        (status = 204, description = "Deleted"),
        (status = 400, description = "Not a recording id", body = super::error::ErrorBody),
        (status = 404, description = "No such recording", body = super::error::ErrorBody),
        (status = 409, description = "It is being recorded", body = super::error::ErrorBody),
        (status = 503, description = "This station records nothing, or the folder could not be removed", body = super::error::ErrorBody),
    ))]
pub async fn delete(
    State(state): State<AppState>,
    path: Result<Path<IdPath>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(IdPath { id }) = path.map_err(|e| bad(&e.body_text()))?;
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
