//! `POST /api/calibration/{start,sample,finish}` (gcs.md §1, drone.md §4.2): focal-length
//! recovery from the calibration template seen at known steps.
//!
//! `start` opens a session; every `sample {"delta_mm": 50}` measures the template's red square
//! in the link's latest raw frame (`vision::depth::detect_template`, on a blocking thread) and
//! records it with the distance moved since the previous sample (ignored for the first);
//! `finish` computes f = mean h_i h_{i−1} ΔD / (H |h_i − h_{i−1}|) and hands it to the flight
//! logic (the pursuit law's D = f H / h). A sample that fails (no template, planes not
//! parallel) is refused and not recorded; `finish` without a usable step changes nothing.

use axum::extract::State;
use axum::http::StatusCode;
use axum::Json;
use pursuit_vision::colour::ColourConfig;
use pursuit_vision::depth::{detect_template, recover_focal_length, CalibrationSample};
use serde::{Deserialize, Serialize};

use super::error::{ApiError, JsonBody};
use super::AppState;
use crate::pursuit::request::CoreRequest;

fn conflict() -> ApiError {
    ApiError::new(
        StatusCode::CONFLICT,
        "no_calibration",
        "no calibration in progress: POST /api/calibration/start first",
    )
}

fn unprocessable(detail: String) -> ApiError {
    ApiError::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        "calibration_failed",
        detail,
    )
}

/// Samples so far, and the one just measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Progress {
    /// Samples recorded in this calibration.
    pub samples: usize,
    /// Side of the red square in the sample just taken, px (not after `start`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size_px: Option<f64>,
}

/// The recovered focal length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Calibrated {
    /// f, px: the flight logic's depth D = f H / h uses it from now on.
    pub focal_px: f64,
    /// Samples it came from.
    pub samples: usize,
}

/// `POST /api/calibration/start`: forgets earlier samples.
#[utoipa::path(post, path = "/api/calibration/start", tag = "calibration",
    request_body(content = serde_json::Value, description = "`{}` or empty", content_type = "application/json"),
    responses((status = 200, description = "A new calibration is open", body = Progress)))]
pub async fn start(State(state): State<AppState>) -> Json<Progress> {
    state.shared().calibration = Some(Vec::new());
    Json(Progress {
        samples: 0,
        size_px: None,
    })
}

/// `{"delta_mm": 50}`: distance moved since the previous sample, mm.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SampleBody {
    /// Moved since the previous sample, mm (ignored for the first; 0 when left out).
    #[serde(default)]
    delta_mm: f64,
}

/// `POST /api/calibration/sample`: measures the template in the latest frame.
#[utoipa::path(post, path = "/api/calibration/sample", tag = "calibration", request_body = SampleBody,
    responses(
        (status = 200, description = "Measured and recorded", body = Progress),
        (status = 409, description = "No calibration open", body = super::error::ErrorBody),
        (status = 422, description = "No usable template in the frame; nothing recorded", body = super::error::ErrorBody),
        (status = 503, description = "No video frame yet", body = super::error::ErrorBody),
    ))]
pub async fn sample(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<SampleBody>,
) -> Result<Json<Progress>, ApiError> {
    if state.shared().calibration.is_none() {
        return Err(conflict());
    }
    if !body.delta_mm.is_finite() {
        return Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            "bad_request",
            "delta_mm must be a finite number",
        ));
    }
    let frame = state
        .station
        .frames
        .borrow()
        .clone()
        .ok_or_else(|| ApiError::unavailable("no video frame yet"))?;
    let depth = state.settings.depth.clone();
    let measured = tokio::task::spawn_blocking(move || {
        detect_template(&frame.bgr, &depth, &ColourConfig::default())
    })
    .await
    .map_err(|_| ApiError::unavailable("measurement stopped"))?
    .map_err(|e| unprocessable(e.to_string()))?;
    let size_px = measured.red.side_px;
    let mut shared = state.shared();
    let samples = shared.calibration.as_mut().ok_or_else(conflict)?;
    samples.push(CalibrationSample {
        size_px,
        moved_mm: body.delta_mm,
    });
    Ok(Json(Progress {
        samples: samples.len(),
        size_px: Some(size_px),
    }))
}

/// `POST /api/calibration/finish`: f from the samples; the flight logic uses it from now on.
#[utoipa::path(post, path = "/api/calibration/finish", tag = "calibration",
    request_body(content = serde_json::Value, description = "`{}` or empty", content_type = "application/json"),
    responses(
        (status = 200, description = "f recovered and in use", body = Calibrated),
        (status = 409, description = "No calibration open", body = super::error::ErrorBody),
        (status = 422, description = "No usable step among the samples; nothing changed", body = super::error::ErrorBody),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn finish(State(state): State<AppState>) -> Result<Json<Calibrated>, ApiError> {
    let samples = state.shared().calibration.clone().ok_or_else(conflict)?;
    let focal_px = recover_focal_length(&samples, &state.settings.depth)
        .map_err(|e| unprocessable(e.to_string()))?;
    state
        .station
        .ask(|reply| CoreRequest::SetFocalPx { focal_px, reply })
        .await?;
    state.shared().calibration = None;
    Ok(Json(Calibrated {
        focal_px,
        samples: samples.len(),
    }))
}
