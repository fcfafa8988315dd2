//! `GET /api/map.png?size=N` (gcs.md §1): the trajectory map of drone.md §4.3 drawn by
//! `drone::mapping::render_png` from the mission's state on the loop thread.

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use pursuit_drone::mapping::{render_png, MapError};
use pursuit_drone::video::DISPLAY_WIDTH;
use serde::Deserialize;

use super::error::ApiError;
use super::AppState;

/// Side of the map without `?size=`, px (drone.md §4.3: 250 × 250).
pub const DEFAULT_SIDE_PX: u32 = 250;
/// Path points drawn at most (the path is decimated evenly, drone.md §4.3).
const PATH_POINTS: usize = 2000;

/// `?size=N`.
#[derive(Deserialize)]
pub struct MapQuery {
    size: Option<u32>,
}

/// The map as PNG; a size outside the renderer's range → 400.
pub async fn png(
    State(state): State<AppState>,
    query: Result<Query<MapQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) =
        query.map_err(|e| ApiError::new(StatusCode::BAD_REQUEST, "bad_request", e.body_text()))?;
    let side = q.size.unwrap_or(DEFAULT_SIDE_PX);
    let png = state
        .station
        .with_core(move |core, _| {
            let pilot = core.pilot();
            let path = pilot.trajectory().decimated(PATH_POINTS);
            let scene = pilot.map_scene(&path, f64::from(DISPLAY_WIDTH));
            render_png(&pilot.config().map, &scene, side)
        })
        .await?
        .map_err(|e| match e {
            MapError::Size(_) => {
                ApiError::new(StatusCode::BAD_REQUEST, "bad_request", e.to_string())
            }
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
