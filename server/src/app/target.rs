//! The target routes (gcs.md §1): `POST /api/target` (photo upload → GHD → template and part
//! boxes), `GET` / `DELETE /api/target`, `GET /api/target/template.png`, and
//! `POST /api/target/select {"candidate": ID}` (tap to track a person seen live, vision.md §4).
//!
//! The photo is decoded under limits, scaled down to `upload.analysis_max_pixels` and run
//! through GHD on a blocking thread ([`super::photo`]), at most `upload.concurrent` at once (one
//! more gets 503 `busy` before its body is read); only the finished target is installed on the
//! loop thread (`CoreRequest::InstallTarget` through [`crate::channels::AppSide::ask`]), so neither the executor nor the loop
//! runs a photo's vision, and the mission changes between two ticks. Any failure changes
//! nothing: the previous target (if any) stays.

use axum::extract::multipart::{Multipart, MultipartError, MultipartRejection};
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use opencv::prelude::*;
use pursuit_vision::acquire::{to_rect, xywh, AcquireError};
use pursuit_vision::ghd::Region;
use serde::{Deserialize, Serialize};

use super::error::{ApiError, JsonBody};
use super::photo::{self, PhotoError};
use super::AppState;
use crate::channels::LoopError;
use crate::pursuit::request::{CoreRequest, TargetSummary};
use crate::pursuit::{Acquirer, CoreError};

/// Where the current target came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TargetSource {
    /// A photo uploaded through `POST /api/target`.
    Upload,
    /// A person tapped in the live video (`POST /api/target/select`).
    Tap,
    /// A photo mailed to the station (gcs.md §3).
    Email,
}

/// The target as the API shows it (photo pixels).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TargetInfo {
    /// Where it came from.
    pub source: TargetSource,
    /// The sender, when the source is `email`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source_from: Option<String>,
    /// GHD's probability for the person (vision.md §2.3).
    pub confidence: f64,
    /// The template image: URL, size.
    pub template: TemplateInfo,
    /// Where the template was cut from, `[x, y, w, h]`.
    pub square: [i32; 4],
    /// GHD's part boxes, `[x, y, w, h]` each.
    pub parts: PartBoxes,
    /// The photo's person was placed into the built-in simulator's world.
    pub placed_in_sim: bool,
}

/// The template image of [`TargetInfo`].
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TemplateInfo {
    /// Where to fetch it.
    pub url: &'static str,
    /// Width, px.
    pub width: i32,
    /// Height, px.
    pub height: i32,
}

/// GHD's parts (vision.md §2.3) as boxes.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PartBoxes {
    /// Head.
    pub head: [i32; 4],
    /// Neck.
    pub neck: [i32; 4],
    /// Shoulders.
    pub shoulders: [i32; 4],
    /// Upper body.
    pub upper_body: [i32; 4],
    /// Lower body.
    pub lower_body: [i32; 4],
    /// The whole person.
    pub person: [i32; 4],
    /// The face, when a face explained the person.
    pub face: Option<[i32; 4]>,
}

fn region(r: &Region) -> [i32; 4] {
    xywh(to_rect(r))
}

impl TargetInfo {
    /// The API view of `t`.
    pub fn of(t: &TargetSummary, source: TargetSource) -> Self {
        let p = &t.parts;
        Self {
            source,
            source_from: None,
            confidence: t.probability,
            template: TemplateInfo {
                url: "/api/target/template.png",
                width: t.template_size.0,
                height: t.template_size.1,
            },
            square: xywh(t.square),
            parts: PartBoxes {
                head: region(&p.head),
                neck: region(&p.neck),
                shoulders: region(&p.shoulders),
                upper_body: region(&p.upper_body),
                lower_body: region(&p.lower_body),
                person: region(&p.person),
                face: p.face.as_ref().map(region),
            },
            placed_in_sim: false,
        }
    }
}

/// The multipart body of `POST /api/target`: the photo is the one part documented (other parts
/// are skipped, but a client has no reason to send them).
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PhotoUpload {
    /// The photo (JPEG or PNG): the first part with a file name, or the part named `photo`.
    #[schema(value_type = String, format = Binary)]
    pub photo: Vec<u8>,
}

/// `POST /api/target`: the first file part of a multipart body is the photo.
#[utoipa::path(post, path = "/api/target", tag = "target",
    request_body(content = PhotoUpload, content_type = "multipart/form-data"),
    responses(
        (status = 200, description = "The photo's person is the target now", body = TargetInfo),
        (status = 415, description = "Not an image; nothing changed", body = super::error::ErrorBody),
        (status = 422, description = "Corrupt image or no usable person; nothing changed", body = super::error::ErrorBody),
        (status = 500, description = "The image library failed; nothing changed", body = super::error::ErrorBody),
        (status = 503, description = "Other photos are being analysed (Retry-After), or the loop did not answer", body = super::error::ErrorBody,
            headers(("Retry-After" = u64, description = "Seconds"))),
    ))]
pub async fn upload(
    State(state): State<AppState>,
    multipart: Result<Multipart, MultipartRejection>,
) -> Result<Json<TargetInfo>, ApiError> {
    let mut multipart =
        multipart.map_err(|e| ApiError::new(e.status(), "bad_request", e.body_text()))?;
    let _permit =
        state.photos.clone().try_acquire_owned().map_err(|_| {
            ApiError::busy("other photos are being analysed: try again in a moment", 1)
        })?;
    let bytes = photo_part(&mut multipart).await?;
    let installed = state
        .target_from_photo(bytes, TargetSource::Upload, None)
        .await
        .map_err(|e| match e {
            PhotoTargetError::Photo(e) => photo_error(e),
            PhotoTargetError::Core(e) => core_error(e),
            PhotoTargetError::Loop(e) => ApiError::from(e),
            PhotoTargetError::Stopped => ApiError::unavailable("photo analysis stopped"),
        })?;
    Ok(Json(installed.info))
}

/// Why a photo did not become the target; nothing changed (the previous target stays).
#[derive(Debug, thiserror::Error)]
pub enum PhotoTargetError {
    /// Not an image, too large, corrupt.
    #[error(transparent)]
    Photo(#[from] PhotoError),
    /// GHD found no usable person.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The loop is busy or stopped.
    #[error(transparent)]
    Loop(#[from] LoopError),
    /// The blocking analysis task died (the station is stopping).
    #[error("photo analysis stopped")]
    Stopped,
}

/// A photo that became the target.
#[derive(Debug)]
pub struct Installed {
    /// The API's view (with the sender for a mailed photo).
    pub info: TargetInfo,
    /// The template cut from the photo.
    pub template: opencv::core::Mat,
    /// The photo as analysed (orientation, size), JPEG; the part boxes are in its pixels.
    pub jpeg: bytes::Bytes,
}

impl AppState {
    /// The one way a photo becomes the target, for uploads and mailed photos alike (gcs.md
    /// §3 "Photos run through GHD exactly like an upload"): decoded under the upload limits,
    /// scaled down and run through GHD on a blocking thread, installed on the loop thread
    /// between two ticks, kept for `GET /api/target/photo.jpg` and placed into the built-in
    /// simulator's world when configured. `from` is the sender of a mailed photo.
    pub async fn target_from_photo(
        &self,
        bytes: bytes::Bytes,
        source: TargetSource,
        from: Option<String>,
    ) -> Result<Installed, PhotoTargetError> {
        let limits = self.settings.upload;
        let (finder, cfg) = self.station.ask(CoreRequest::PhotoAnalyser).await?;
        let wants_sim = self.sim.is_some();
        let (target, photo, jpeg, for_sim) = tokio::task::spawn_blocking(move || {
            let photo = photo::decode(&bytes, &limits)?;
            let photo = photo::downscale(photo, limits.analysis_max_pixels)?;
            // Re-encoded as analysed (orientation, size), so the part boxes fit it; at 95,
            // OpenCV's default JPEG quality.
            let jpeg = crate::encode::jpeg(&photo, 95).map_err(PhotoError::Cv)?;
            let target = finder
                .photo_target(&photo, &cfg)
                .map_err(CoreError::Acquire)?;
            let for_sim = match wants_sim {
                true => Some((
                    photo.try_clone().map_err(PhotoError::Cv)?,
                    crate::sim_place::segmentation(&target),
                )),
                false => None,
            };
            Ok::<_, PhotoTargetError>((target, photo, jpeg, for_sim))
        })
        .await
        .map_err(|_| PhotoTargetError::Stopped)??;
        let installed = self
            .station
            .ask(|reply| CoreRequest::InstallTarget {
                target: Box::new(target),
                photo,
                reply,
            })
            .await?;
        let mut info = TargetInfo::of(&installed.summary, source);
        let template = installed.template.map_err(PhotoError::Cv)?;
        match &from {
            Some(sender) if source == TargetSource::Email => self.set_email_source(sender.clone()),
            _ => self.set_source(Some(source)),
        }
        info.source_from = from;
        let jpeg = bytes::Bytes::from(jpeg);
        self.set_photo(Some(jpeg.clone()));
        if let Some((photo, seg)) = for_sim {
            info.placed_in_sim =
                crate::sim_place::after_target(self.sim.as_ref(), photo, seg).await;
        }
        Ok(Installed {
            info,
            template,
            jpeg,
        })
    }
}

/// The bytes of the first part that carries a file name (or of the part named `photo`).
async fn photo_part(multipart: &mut Multipart) -> Result<bytes::Bytes, ApiError> {
    while let Some(field) = multipart.next_field().await.map_err(multipart_error)? {
        if field.file_name().is_some() || field.name() == Some("photo") {
            return field.bytes().await.map_err(multipart_error);
        }
    }
    Err(ApiError::new(
        StatusCode::BAD_REQUEST,
        "bad_request",
        "no file in the upload: send the photo as a multipart file part",
    ))
}

fn multipart_error(e: MultipartError) -> ApiError {
    let code = if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
        "too_large"
    } else {
        "bad_request"
    };
    ApiError::new(e.status(), code, e.body_text())
}

fn photo_error(e: PhotoError) -> ApiError {
    let (status, code) = match &e {
        PhotoError::NotAnImage => (StatusCode::UNSUPPORTED_MEDIA_TYPE, "not_an_image"),
        PhotoError::TooLarge { .. } => (StatusCode::PAYLOAD_TOO_LARGE, "image_too_large"),
        PhotoError::Corrupt(_) => (StatusCode::UNPROCESSABLE_ENTITY, "bad_image"),
        PhotoError::Cv(_) => (StatusCode::INTERNAL_SERVER_ERROR, "internal"),
    };
    ApiError::new(status, code, e.to_string())
}

fn core_error(e: CoreError) -> ApiError {
    match e {
        CoreError::Acquire(AcquireError::NoPerson | AcquireError::TooSmall(..)) => {
            ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "no_person", e.to_string())
        }
        CoreError::NoSuchCandidate(_) => ApiError::not_found(e.to_string()),
        _ => ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string()),
    }
}

fn no_target() -> ApiError {
    ApiError::not_found("no target: upload a photo with POST /api/target")
}

/// `GET /api/target`.
#[utoipa::path(get, path = "/api/target", tag = "target",
    responses(
        (status = 200, description = "The target", body = TargetInfo),
        (status = 404, description = "No target", body = super::error::ErrorBody),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn get(State(state): State<AppState>) -> Result<Json<TargetInfo>, ApiError> {
    let source = state.source().unwrap_or(TargetSource::Upload);
    let from = state.source_from();
    state
        .station
        .ask(CoreRequest::Target)
        .await?
        .map(|t| {
            Json(TargetInfo {
                source_from: from,
                ..TargetInfo::of(&t, source)
            })
        })
        .ok_or_else(no_target)
}

/// The answer of `DELETE /api/target`.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Cleared {
    /// Always `null`: there is no target now.
    pub target: Option<TargetInfo>,
}

/// `DELETE /api/target`: no template, nothing tracked.
#[utoipa::path(delete, path = "/api/target", tag = "target",
    responses(
        (status = 200, description = "No target now", body = Cleared),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn delete(State(state): State<AppState>) -> Result<Json<Cleared>, ApiError> {
    state.station.ask(CoreRequest::ClearTarget).await?;
    state.set_source(None);
    state.set_photo(None);
    crate::sim_place::after_clear(state.sim.as_ref()).await;
    Ok(Json(Cleared { target: None }))
}

/// `GET /api/target/template.png`.
#[utoipa::path(get, path = "/api/target/template.png", tag = "target",
    responses(
        (status = 200, description = "The template", content_type = "image/png", body = Vec<u8>),
        (status = 404, description = "No target", body = super::error::ErrorBody),
        (status = 500, description = "PNG encoding failed", body = super::error::ErrorBody),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn template_png(State(state): State<AppState>) -> Result<Response, ApiError> {
    let template = state
        .station
        .ask(CoreRequest::Template)
        .await?
        .ok_or_else(no_target)?;
    let png = crate::encode::png(&template)
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string()))?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        png,
    )
        .into_response())
}

/// `GET /api/target/photo.jpg`: the uploaded photo as decoded (the part boxes of
/// `GET /api/target` are in its pixels); 404 without an uploaded photo (a tapped target has
/// none).
#[utoipa::path(get, path = "/api/target/photo.jpg", tag = "target",
    responses(
        (status = 200, description = "The photo as decoded", content_type = "image/jpeg", body = Vec<u8>),
        (status = 404, description = "No uploaded photo", body = super::error::ErrorBody),
    ))]
pub async fn photo_jpg(State(state): State<AppState>) -> Result<Response, ApiError> {
    let jpeg = state
        .photo()
        .ok_or_else(|| ApiError::not_found("no target photo: upload one with POST /api/target"))?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/jpeg"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        jpeg,
    )
        .into_response())
}

/// Body of `POST /api/target/select`.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SelectBody {
    /// A candidate id from the telemetry's `candidates` (JSON Schema counts `3.0` as an integer,
    /// so it is taken too).
    #[serde(deserialize_with = "integral_u32")]
    #[schema(minimum = 0, maximum = 4_294_967_295_u32)]
    pub candidate: u32,
}

/// A `u32` written as an integer or as a float with no fraction (`3.0`).
fn integral_u32<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = f64::deserialize(d)?;
    if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) {
        Ok(v as u32)
    } else {
        Err(serde::de::Error::custom(format!(
            "candidate {v} is not an id (a whole number ≥ 0)"
        )))
    }
}

/// The answer of `POST /api/target/select`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct Tracking {
    /// The candidate now tracked.
    pub tracking: u32,
}

/// `POST /api/target/select`: track this candidate of the last acquisition; 404 when the last
/// acquisition did not report it.
#[utoipa::path(post, path = "/api/target/select", tag = "target", request_body = SelectBody,
    responses(
        (status = 200, description = "Tracking this candidate", body = Tracking),
        (status = 404, description = "The last acquisition did not report it", body = super::error::ErrorBody),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn select(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<SelectBody>,
) -> Result<Json<Tracking>, ApiError> {
    let candidate = body.candidate;
    state
        .station
        .ask(|reply| CoreRequest::Select { candidate, reply })
        .await?
        .map_err(core_error)?;
    state.set_source(Some(TargetSource::Tap));
    Ok(Json(Tracking {
        tracking: body.candidate,
    }))
}
