//! `GET /api/openapi.json` (gcs.md §1): the hand-written OpenAPI 3 description of every route,
//! embedded in the binary. A test checks that every routed path is in it.

use axum::http::header;
use axum::response::IntoResponse;

/// The document.
pub const OPENAPI_JSON: &str = include_str!("openapi.json");

/// Serves the document.
pub async fn serve() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI_JSON)
}
