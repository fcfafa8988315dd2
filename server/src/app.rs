//! The axum app (gcs.md §1): routes, authentication layer, body limits.
//!
//! Public: `GET /api/health`, `POST /api/login` and the static UI. Everything
//! else passes [`session::require_auth`] first (gcs.md §5). Handlers live in
//! small modules, one per concern; they only talk to the station task through
//! [`crate::channels::AppSide`].

mod error;
mod flight;
mod session;
mod status;
mod ui;
mod video;
mod ws;

use std::sync::Arc;

use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::Router;

pub use error::ApiError;
pub use ui::WebUi;

use crate::auth::Auth;
use crate::channels::AppSide;

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The token and sessions.
    pub auth: Arc<Auth>,
    /// The station task's consumer ends.
    pub station: AppSide,
    /// Navdata age above which `/api/health` reports the link down, ms.
    pub stale_ms: u64,
}

/// Builds the router; `body_limit` caps every request body, bytes.
pub fn router(state: AppState, web: WebUi, body_limit: usize) -> Router {
    let protected = Router::new()
        .route("/api/logout", post(session::logout))
        .route("/api/state", get(status::state))
        .route("/api/flight/{action}", post(flight::flight))
        .route("/api/snapshot.jpg", get(video::snapshot))
        .route("/video.mjpeg", get(video::mjpeg))
        .route("/ws", get(ws::upgrade))
        .route_layer(axum::middleware::from_fn_with_state(
            state.auth.clone(),
            session::require_auth,
        ));
    Router::new()
        .route("/api/health", get(status::health))
        .route("/api/login", post(session::login))
        .merge(protected)
        .fallback(ui::serve)
        .layer(axum::Extension(Arc::new(web)))
        .layer(DefaultBodyLimit::max(body_limit))
        .with_state(state)
}

#[cfg(test)]
mod tests;
