//! The axum app (gcs.md §1): routes, authentication layer, body limits.
//!
//! Every route is one row of [`route_table`]: method, path, [`Access`], handler.
//! Public: `GET /api/health`, `POST /api/login` and the static UI. Everything
//! else passes [`session::require_auth`] first (gcs.md §5). Login and every
//! command route (POST/PUT/DELETE) pass a per-client-IP rate limit ([`limit`]).
//! Request bodies are capped at `body_limit_bytes`, the photo upload at
//! `upload.max_bytes`. Handlers live in small modules, one per concern; they only
//! talk to the pursuit loop through [`crate::channels::AppSide`]. The routes are
//! documented by the hand-written OpenAPI file served at `/api/openapi.json`.

mod calibration;
mod control;
mod error;
mod flight;
mod limit;
mod map;
mod openapi;
pub(crate) mod photo;
mod session;
mod status;
mod target;
mod ui;
mod video;
mod ws;

use std::sync::{Arc, Mutex, PoisonError};

use axum::extract::DefaultBodyLimit;
use axum::http::Method;
use axum::routing::{delete, get, post, put, MethodRouter};
use axum::Router;
use pursuit_vision::depth::{CalibrationSample, DepthConfig};

pub use error::ApiError;
pub use target::{PartBoxes, TargetInfo, TargetSource};
pub use ui::WebUi;

use crate::auth::Auth;
use crate::channels::AppSide;
use crate::config::{RateLimitConfig, ServerConfig, UploadConfig};

/// Settings the handlers read.
#[derive(Debug, Clone, PartialEq)]
pub struct AppSettings {
    /// Navdata age above which `/api/health` reports the link down, ms.
    pub stale_ms: u64,
    /// Period of the trajectory deltas on `/ws`, ms.
    pub trajectory_ms: u64,
    /// Photo upload limits.
    pub upload: UploadConfig,
    /// Depth calibration (drone.md §4.2).
    pub depth: DepthConfig,
}

/// What the handlers change between requests (besides the loop).
#[derive(Debug, Default)]
struct Shared {
    source: Option<TargetSource>,
    source_from: Option<String>,
    calibration: Option<Vec<CalibrationSample>>,
}

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The token and sessions.
    pub auth: Arc<Auth>,
    /// The loop's consumer ends.
    pub station: AppSide,
    /// Settings.
    pub settings: Arc<AppSettings>,
    shared: Arc<Mutex<Shared>>,
}

impl AppState {
    /// State for a router over `station`.
    pub fn new(auth: Arc<Auth>, station: AppSide, settings: AppSettings) -> Self {
        Self {
            auth,
            station,
            settings: Arc::new(settings),
            shared: Arc::default(),
        }
    }

    fn shared(&self) -> std::sync::MutexGuard<'_, Shared> {
        // A handler that panicked mid-update left nothing half-written worth refusing.
        self.shared.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn source(&self) -> Option<TargetSource> {
        self.shared().source
    }

    fn set_source(&self, source: Option<TargetSource>) {
        let mut shared = self.shared();
        shared.source = source;
        shared.source_from = None;
    }

    fn source_from(&self) -> Option<String> {
        self.shared().source_from.clone()
    }

    /// The current target came from a mail of `from` (gcs.md §3; set by the mail module).
    pub fn set_email_source(&self, from: String) {
        let mut shared = self.shared();
        shared.source = Some(TargetSource::Email);
        shared.source_from = Some(from);
    }
}

/// Who may call a route (gcs.md §5) and which rate limit applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// No authentication (health).
    Public,
    /// No authentication, login rate limit.
    Login,
    /// Authentication.
    Read,
    /// Authentication and the command rate limit.
    Command,
}

/// One route: method, path (axum syntax, which is also OpenAPI's), access.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Route {
    /// HTTP method.
    pub method: Method,
    /// Path.
    pub path: &'static str,
    /// Access class.
    pub access: Access,
}

type Handler = MethodRouter<AppState>;

/// Every route with its handler (the static UI is the fallback, public).
fn route_table(upload_limit: usize) -> Vec<(Route, Handler)> {
    use Access::{Command, Login, Public, Read};
    let r = |method: Method, path, access, h: Handler| {
        (
            Route {
                method,
                path,
                access,
            },
            h,
        )
    };
    vec![
        r(Method::GET, "/api/health", Public, get(status::health)),
        r(Method::POST, "/api/login", Login, post(session::login)),
        r(Method::POST, "/api/logout", Command, post(session::logout)),
        r(Method::GET, "/api/openapi.json", Read, get(openapi::serve)),
        r(Method::GET, "/api/state", Read, get(status::state)),
        r(Method::GET, "/api/snapshot.jpg", Read, get(video::snapshot)),
        r(Method::GET, "/video.mjpeg", Read, get(video::mjpeg)),
        r(Method::GET, "/ws", Read, get(ws::upgrade)),
        r(Method::GET, "/api/map.png", Read, get(map::png)),
        r(
            Method::POST,
            "/api/flight/{action}",
            Command,
            post(flight::flight),
        ),
        r(Method::POST, "/api/command", Command, post(control::text)),
        r(Method::POST, "/api/key", Command, post(control::key)),
        r(Method::POST, "/api/move", Command, post(control::move_by)),
        r(Method::POST, "/api/goto", Command, post(control::goto)),
        r(
            Method::PUT,
            "/api/waypoints",
            Command,
            put(control::waypoints),
        ),
        r(
            Method::POST,
            "/api/autopilot",
            Command,
            post(control::autopilot),
        ),
        r(Method::GET, "/api/target", Read, get(target::get)),
        r(
            Method::POST,
            "/api/target",
            Command,
            post(target::upload).layer(DefaultBodyLimit::max(upload_limit)),
        ),
        r(
            Method::DELETE,
            "/api/target",
            Command,
            delete(target::delete),
        ),
        r(
            Method::GET,
            "/api/target/template.png",
            Read,
            get(target::template_png),
        ),
        r(
            Method::POST,
            "/api/target/select",
            Command,
            post(target::select),
        ),
        r(
            Method::POST,
            "/api/calibration/start",
            Command,
            post(calibration::start),
        ),
        r(
            Method::POST,
            "/api/calibration/sample",
            Command,
            post(calibration::sample),
        ),
        r(
            Method::POST,
            "/api/calibration/finish",
            Command,
            post(calibration::finish),
        ),
    ]
}

/// Every route (without handlers), for documentation checks and tests.
pub fn routes() -> Vec<Route> {
    route_table(0).into_iter().map(|(r, _)| r).collect()
}

/// Builds the router with the body and rate limits of `cfg`.
pub fn router(state: AppState, web: WebUi, cfg: &ServerConfig) -> Router {
    let RateLimitConfig {
        login_burst,
        login_refill_ms,
        command_burst,
        command_refill_ms,
    } = cfg.rate_limit;
    let login = limit::layer(login_burst, login_refill_ms);
    let commands = limit::layer(command_burst, command_refill_ms);
    let auth = axum::middleware::from_fn_with_state(state.auth.clone(), session::require_auth);
    let mut router = Router::new();
    for (route, handler) in route_table(cfg.upload.max_bytes) {
        let handler = match route.access {
            Access::Public => handler,
            Access::Login => handler.route_layer(login.clone()),
            Access::Read => handler.route_layer(auth.clone()),
            Access::Command => handler
                .route_layer(auth.clone())
                .route_layer(commands.clone()),
        };
        router = router.route(route.path, handler);
    }
    router
        .fallback(ui::serve)
        .layer(axum::Extension(Arc::new(web)))
        .layer(DefaultBodyLimit::max(cfg.body_limit_bytes))
        .with_state(state)
}

#[cfg(test)]
mod tests;
