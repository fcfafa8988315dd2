//! `GET /api/map.png?size=N` (gcs.md §1): the trajectory map of drone.md §4.3 drawn by
//! `drone::mapping::render_png`.
//!
//! Drawing costs grow with the square of the side, so it never runs on the loop thread
//! (gcs.md §5 "nothing heavy on the loop thread"): the loop only copies what the map shows
//! (decimated path, pose, markers, route — a few kilobytes), and the drawing runs on a blocking
//! worker. The side is capped at `server.map_max_px`.

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use pursuit_drone::mapping::{render_png, MapError};
use serde::Deserialize;

use super::error::ApiError;
use super::AppState;
use crate::pursuit::request::CoreRequest;

/// Side of the map without `?size=`, px (drone.md §4.3: 250 × 250).
pub const DEFAULT_SIDE_PX: u32 = 250;
/// Path points drawn at most (the path is decimated evenly, drone.md §4.3).
const PATH_POINTS: usize = 2000;

/// `?size=N`.
#[derive(Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct MapQuery {
    /// Side, px (default 250; the range is the renderer's, capped at `server.map_max_px`).
    size: Option<u32>,
}

fn bad_size(detail: String) -> ApiError {
    ApiError::new(StatusCode::BAD_REQUEST, "bad_request", detail)
}

/// The map as PNG; a size outside the renderer's range or over the cap → 400.
#[utoipa::path(get, path = "/api/map.png", tag = "telemetry", params(MapQuery),
    responses(
        (status = 200, description = "The trajectory map (drone.md §4.3)", content_type = "image/png", body = Vec<u8>),
        (status = 400, description = "Size outside the range", body = super::error::ErrorBody),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn png(
    State(state): State<AppState>,
    query: Result<Query<MapQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query.map_err(|e| bad_size(e.body_text()))?;
    let side = q.size.unwrap_or(DEFAULT_SIDE_PX);
    let cap = state.settings.map_max_px;
    if side > cap {
        return Err(bad_size(format!(
            "map size {side} px is over the limit of {cap} px"
        )));
    }
    let snapshot = state
        .station
        .ask(|reply| CoreRequest::Map {
            points: PATH_POINTS,
            reply,
        })
        .await?;
    let png =
        tokio::task::spawn_blocking(move || render_png(&snapshot.cfg, &snapshot.scene(), side))
            .await
            .map_err(|_| ApiError::unavailable("map drawing stopped"))?
            .map_err(|e| match e {
                MapError::Size(_) => bad_size(e.to_string()),
                MapError::OpenCv(_) => {
                    ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string())
                }
            })?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        png,
    )
        .into_response())
}
