//! The static browser UI (gcs.md §2): embedded from `web/` with rust-embed, or
//! served from a directory (`--web-dir`) while working on the UI. Public: it
//! shows the login screen first. Unknown `/api/...` paths get a JSON 404.

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use axum::extract::Extension;
use axum::http::{header, Uri};
use axum::response::{IntoResponse, Response};
use rust_embed::RustEmbed;

use super::error::ApiError;

#[derive(RustEmbed)]
#[folder = "../web/"]
struct Embedded;

/// Where the UI files come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WebUi {
    /// The copy of `web/` compiled into the binary.
    Embedded,
    /// A directory on disk (`--web-dir`).
    Dir(PathBuf),
}

/// Serves one UI file (`/` is `index.html`).
pub async fn serve(Extension(web): Extension<Arc<WebUi>>, uri: Uri) -> Response {
    let path = uri.path();
    if path.starts_with("/api/") || path == "/api" {
        return ApiError::not_found(format!("no route {path}")).into_response();
    }
    let rel = match path.trim_start_matches('/') {
        "" => "index.html",
        p => p,
    };
    match load(&web, rel).await {
        Some(body) => {
            let mime = mime_guess::from_path(rel).first_or_octet_stream();
            (
                [
                    (header::CONTENT_TYPE, mime.as_ref()),
                    (header::CACHE_CONTROL, "no-cache"),
                ],
                body,
            )
                .into_response()
        }
        None => ApiError::not_found(format!("no file {path}")).into_response(),
    }
}

async fn load(web: &WebUi, rel: &str) -> Option<Vec<u8>> {
    // Only plain components: no `..`, no absolute paths, nothing outside the UI.
    if !Path::new(rel)
        .components()
        .all(|c| matches!(c, Component::Normal(_)))
    {
        return None;
    }
    match web {
        WebUi::Embedded => Embedded::get(rel).map(|f| f.data.into_owned()),
        WebUi::Dir(dir) => tokio::fs::read(dir.join(rel)).await.ok(),
    }
}
