//! `GET /video.mjpeg` and `GET /api/snapshot.jpg` (gcs.md §1).
//!
//! Each viewer gets its own stream over the latest-JPEG `watch`: when the
//! viewer is slow the stream is simply polled less often and sees only the
//! newest frame then — frames are skipped, the producer is never slowed. A stream ends when
//! its session ends (logout, expiry) and when the station stops (gcs.md §5).

use std::convert::Infallible;

use axum::body::Body;
use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::Extension;
use bytes::Bytes;
use futures::stream::{self, Stream, StreamExt};
use tokio::sync::watch;

use super::error::ApiError;
use super::AppState;
use crate::auth::Client;

/// Multipart boundary of the MJPEG stream.
pub const BOUNDARY: &str = "pursuitframe";

/// The annotated live video as `multipart/x-mixed-replace`.
#[utoipa::path(get, path = "/video.mjpeg", tag = "video",
    responses((status = 200, description = "One JPEG part per frame, until the session or the station ends",
        content_type = "multipart/x-mixed-replace")))]
pub async fn mjpeg(
    State(state): State<AppState>,
    Extension(client): Extension<Client>,
) -> Response {
    let mut rx = state.station.video.clone();
    rx.mark_changed(); // the current frame goes out at once
    let content_type = format!("multipart/x-mixed-replace; boundary={BOUNDARY}");
    let headers = [
        (header::CONTENT_TYPE, content_type),
        (header::CACHE_CONTROL, "no-cache, no-store".into()),
    ];
    let ends = async move { state.stream_ends(&client).await };
    let body = Body::from_stream(parts(rx).take_until(Box::pin(ends)));
    (headers, body).into_response()
}

/// One multipart part per frame the viewer is ready for; ends when the producer goes away.
fn parts(rx: watch::Receiver<Option<Bytes>>) -> impl Stream<Item = Result<Bytes, Infallible>> {
    stream::unfold(rx, |mut rx| async move {
        loop {
            rx.changed().await.ok()?;
            let frame = rx.borrow_and_update().clone();
            if let Some(jpeg) = frame {
                let head = format!(
                    "--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\r\n",
                    jpeg.len()
                );
                let chunks = [Bytes::from(head), jpeg, Bytes::from_static(b"\r\n")];
                return Some((stream::iter(chunks.map(Ok)), rx));
            }
        }
    })
    .flatten()
}

/// The latest annotated frame; 503 before the first one.
#[utoipa::path(get, path = "/api/snapshot.jpg", tag = "video",
    responses(
        (status = 200, description = "The latest annotated frame", content_type = "image/jpeg", body = Vec<u8>),
        (status = 503, description = "No video frame yet", body = super::error::ErrorBody),
    ))]
pub async fn snapshot(State(state): State<AppState>) -> Result<Response, ApiError> {
    let frame = state.station.video.borrow().clone();
    let jpeg = frame.ok_or_else(|| ApiError::unavailable("no video frame yet"))?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/jpeg"),
            (header::CACHE_CONTROL, "no-cache, no-store"),
        ],
        jpeg,
    )
        .into_response())
}
