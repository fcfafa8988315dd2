//! The axum app (gcs.md §1): routes, authentication layer, body limits.
//!
//! Every route is one row of `route_table`: method, path, [`Access`], [`BodyKind`], handler.
//! Public: `GET /api/health`, `POST /api/login` and the static UI. Everything
//! else passes `session::require_auth` first (gcs.md §5). In order, a request meets:
//! 1. `origin::same_origin` (every route): state changes and WebSocket upgrades only from
//!    the station's own origin or a bearer-token client;
//! 2. login only: a per-IP rate limit;
//! 3. authentication, which names the [`Client`];
//! 4. a JSON body where the route takes one (`origin::require_json`);
//! 5. the per-client rate limit (`limit`): as a layer on [`Access::Command`] routes, at
//!    submission on [`Access::Control`] routes, so land-now and emergency (the priority path)
//!    are never limited;
//! 6. a request timeout on everything but the streams.
//!
//! Every answer carries the security headers of [`security_headers`]. Request bodies are capped
//! at `body_limit_bytes`, the photo upload at `upload.max_bytes`. Handlers live in small
//! modules, one per concern; they only talk to the pursuit loop through
//! [`crate::channels::AppSide`]. The OpenAPI document served at `/api/openapi.json` is generated
//! from the handlers' types and this table ([`openapi`]).

mod calibration;
mod control;
mod error;
mod flight;
mod limit;
mod map;
pub mod openapi;
mod origin;
pub(crate) mod photo;
mod recordings;
mod schema;
mod session;
mod status;
mod target;
mod ui;
mod ui_config;
mod video;
mod ws;

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use axum::extract::DefaultBodyLimit;
use axum::http::{header, HeaderName, HeaderValue, Method, StatusCode};
use axum::routing::{delete, get, post, put, MethodRouter};
use axum::Router;
use pursuit_drone::command::Command;
use pursuit_vision::depth::{CalibrationSample, DepthConfig};
use tokio::sync::{watch, Semaphore};
use tower_http::set_header::SetResponseHeaderLayer;
use tower_http::timeout::TimeoutLayer;

pub use error::ApiError;
pub use origin::OriginPolicy;
pub use target::{Installed, PartBoxes, PhotoTargetError, PhotoUpload, TargetInfo, TargetSource};
pub use ui::WebUi;

use crate::auth::{Auth, Client};
use crate::channels::AppSide;
use crate::config::{RateLimitConfig, ServerConfig, UploadConfig};
use crate::recorder::RecorderHandle;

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
    /// Served over TLS (session cookies are `Secure`).
    pub tls: bool,
    /// Messages a second one WebSocket may send (burst: twice as many); over it the
    /// connection is closed with a policy code.
    pub ws_messages_per_s: u32,
    /// The map's largest side, px (drawing costs grow with its square).
    pub map_max_px: u32,
}

/// What the handlers change between requests (besides the loop).
#[derive(Debug, Default)]
struct Shared {
    source: Option<TargetSource>,
    source_from: Option<String>,
    photo: Option<bytes::Bytes>,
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
    /// Per-client command buckets.
    limiter: Arc<limit::CommandLimiter>,
    /// Photo analyses running at once (decode + GHD off the loop, gcs.md §5).
    photos: Arc<Semaphore>,
    /// Becomes true when the station shuts down: open streams end.
    shutdown: watch::Receiver<bool>,
    /// The recorder (gcs.md §4), when the station runs one.
    pub recordings: Option<RecorderHandle>,
    /// Placement of target photos into the in-process simulator, when enabled.
    pub sim: Option<crate::sim_place::SimPlacer>,
    shared: Arc<Mutex<Shared>>,
}

impl AppState {
    /// State for a router over `station` with the limits of `cfg`; streams end when
    /// `shutdown` becomes true.
    pub fn new(
        auth: Arc<Auth>,
        station: AppSide,
        settings: AppSettings,
        cfg: &ServerConfig,
        shutdown: watch::Receiver<bool>,
    ) -> Self {
        let RateLimitConfig {
            command_burst,
            command_refill_ms,
            ..
        } = cfg.rate_limit;
        Self {
            auth,
            station,
            settings: Arc::new(settings),
            limiter: Arc::new(limit::CommandLimiter::new(command_burst, command_refill_ms)),
            photos: Arc::new(Semaphore::new(cfg.upload.concurrent.max(1))),
            shutdown,
            recordings: None,
            sim: None,
            shared: Arc::default(),
        }
    }

    /// Submits `client`'s commands: land-now and emergency at once on the priority path,
    /// the others after one request from the client's bucket.
    pub fn submit(&self, client: &Client, cmds: Vec<Command>) -> Result<(), ApiError> {
        if let Client::Mail(from) = client {
            // Mail has no request log of its own: the sender is the audit trail.
            tracing::info!("commands from mail of {from}: {cmds:?}");
        }
        let ordinary = cmds
            .iter()
            .any(|c| !crate::pursuit::priority::is_priority(c));
        if ordinary {
            if let Err(limited) = self.limiter.check(client) {
                // The priority commands among them still go through.
                let urgent = cmds
                    .into_iter()
                    .filter(crate::pursuit::priority::is_priority)
                    .collect();
                self.station.submit(urgent)?;
                return Err(ApiError::rate_limited(limited.0));
            }
        }
        Ok(self.station.submit(cmds)?)
    }

    /// Resolves when `client` must stop streaming: its session ended or the station stops.
    pub async fn stream_ends(&self, client: &Client) {
        let mut shutdown = self.shutdown.clone();
        // A dropped stop sender (no station behind the app) never ends a stream.
        tokio::select! {
            () = self.auth.ended(client) => {}
            Ok(_) = shutdown.wait_for(|s| *s) => {}
        }
    }

    /// The same state with the recorder behind `/api/recordings`.
    pub fn with_recordings(mut self, recorder: RecorderHandle) -> Self {
        self.recordings = Some(recorder);
        self
    }

    /// This state with target photos placed into the simulator through `sim`.
    pub fn with_sim(mut self, sim: Option<crate::sim_place::SimPlacer>) -> Self {
        self.sim = sim;
        self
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

    /// The current target came from a mail of `from` (gcs.md §3).
    fn set_email_source(&self, from: String) {
        let mut shared = self.shared();
        shared.source = Some(TargetSource::Email);
        shared.source_from = Some(from);
    }

    fn photo(&self) -> Option<bytes::Bytes> {
        self.shared().photo.clone()
    }

    fn set_photo(&self, photo: Option<bytes::Bytes>) {
        self.shared().photo = photo;
    }
}

/// Who may call a route (gcs.md §5) and which rate limit applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// No authentication (health).
    Public,
    /// No authentication, login rate limit (per IP).
    Login,
    /// Authentication.
    Read,
    /// Authentication, a long-lived stream or a large download (no request timeout).
    Stream,
    /// Authentication and the per-client rate limit as a layer.
    Command,
    /// Authentication; the per-client limit is applied when the commands are submitted, so
    /// the priority commands are never limited ([`AppState::submit`]).
    Control,
}

/// What a route's request body must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// No body is read.
    None,
    /// `application/json` (also for an action without fields: `{}`).
    Json,
    /// `multipart/form-data` (the photo upload).
    Multipart,
}

/// One route: method, path (axum syntax, which is also OpenAPI's), access, body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Route {
    /// HTTP method.
    pub method: Method,
    /// Path.
    pub path: &'static str,
    /// Access class.
    pub access: Access,
    /// Request body.
    pub body: BodyKind,
}

impl Route {
    /// Whether `origin::same_origin` checks this route's requests: every non-GET, and the
    /// WebSocket upgrade (a GET that opens a channel which changes state).
    pub fn changes_state(&self) -> bool {
        self.method != Method::GET || self.path == WS_PATH
    }
}

type Handler = MethodRouter<AppState>;

/// The WebSocket route: a GET, but its upgrade opens a channel that changes state, so it
/// passes the same-origin check like a state change.
pub const WS_PATH: &str = "/ws";

/// Every route with its handler (the static UI is the fallback, public).
fn route_table(upload_limit: usize) -> Vec<(Route, Handler)> {
    use Access::{Command, Control, Login, Public, Read, Stream};
    use BodyKind::{Json, Multipart, None};
    let r = |method: Method, path, access, body, h: Handler| {
        let route = Route {
            method,
            path,
            access,
            body,
        };
        (route, h)
    };
    let upload = post(target::upload).layer(DefaultBodyLimit::max(upload_limit));
    vec![
        r(
            Method::GET,
            "/api/health",
            Public,
            None,
            get(status::health),
        ),
        r(
            Method::POST,
            "/api/login",
            Login,
            Json,
            post(session::login),
        ),
        r(
            Method::POST,
            "/api/logout",
            Command,
            Json,
            post(session::logout),
        ),
        r(
            Method::GET,
            "/api/openapi.json",
            Read,
            None,
            get(openapi::serve),
        ),
        r(Method::GET, "/api/state", Read, None, get(status::state)),
        r(
            Method::GET,
            "/api/snapshot.jpg",
            Read,
            None,
            get(video::snapshot),
        ),
        r(Method::GET, "/video.mjpeg", Stream, None, get(video::mjpeg)),
        r(Method::GET, WS_PATH, Stream, None, get(ws::upgrade)),
        r(Method::GET, "/api/map.png", Read, None, get(map::png)),
        r(
            Method::POST,
            "/api/flight/{action}",
            Control,
            Json,
            post(flight::flight),
        ),
        r(
            Method::POST,
            "/api/command",
            Control,
            Json,
            post(control::text),
        ),
        r(Method::POST, "/api/key", Control, Json, post(control::key)),
        r(
            Method::POST,
            "/api/move",
            Control,
            Json,
            post(control::move_by),
        ),
        r(
            Method::POST,
            "/api/goto",
            Control,
            Json,
            post(control::goto),
        ),
        r(
            Method::PUT,
            "/api/waypoints",
            Control,
            Json,
            put(control::waypoints),
        ),
        r(
            Method::POST,
            "/api/autopilot",
            Control,
            Json,
            post(control::autopilot),
        ),
        r(Method::GET, "/api/target", Read, None, get(target::get)),
        r(Method::POST, "/api/target", Command, Multipart, upload),
        r(
            Method::DELETE,
            "/api/target",
            Command,
            None,
            delete(target::delete),
        ),
        r(
            Method::GET,
            "/api/target/template.png",
            Read,
            None,
            get(target::template_png),
        ),
        r(
            Method::GET,
            "/api/target/photo.jpg",
            Read,
            None,
            get(target::photo_jpg),
        ),
        r(
            Method::GET,
            "/api/ui-config",
            Read,
            None,
            get(ui_config::get),
        ),
        r(
            Method::POST,
            "/api/target/select",
            Command,
            Json,
            post(target::select),
        ),
        r(
            Method::GET,
            "/api/recordings",
            Read,
            None,
            get(recordings::list),
        ),
        r(
            Method::GET,
            "/api/recordings/{id}",
            Read,
            None,
            get(recordings::manifest),
        ),
        r(
            Method::DELETE,
            "/api/recordings/{id}",
            Command,
            None,
            delete(recordings::delete),
        ),
        r(
            Method::GET,
            "/api/recordings/{id}/{file}",
            Stream,
            None,
            get(recordings::file),
        ),
        r(
            Method::POST,
            "/api/calibration/start",
            Command,
            Json,
            post(calibration::start),
        ),
        r(
            Method::POST,
            "/api/calibration/sample",
            Command,
            Json,
            post(calibration::sample),
        ),
        r(
            Method::POST,
            "/api/calibration/finish",
            Command,
            Json,
            post(calibration::finish),
        ),
    ]
}

/// Every route (without handlers), for documentation checks and tests.
pub fn routes() -> Vec<Route> {
    route_table(0).into_iter().map(|(r, _)| r).collect()
}

/// The content security policy of every answer: the UI's own scripts, styles and media only;
/// images may also be `data:`/`blob:` (a photo previewed before upload), connections only to
/// the station (REST and its WebSocket); never framed.
pub const CSP: &str = "default-src 'self'; img-src 'self' data: blob:; media-src 'self' blob:; \
connect-src 'self'; style-src 'self'; script-src 'self'; object-src 'none'; base-uri 'none'; \
form-action 'self'; frame-ancestors 'none'";

/// The security headers set on every answer that has none of its own (gcs.md §5).
pub fn security_headers() -> [(HeaderName, HeaderValue); 4] {
    [
        (
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CSP),
        ),
        (
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ),
        (header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY")),
        (
            header::REFERRER_POLICY,
            HeaderValue::from_static("no-referrer"),
        ),
    ]
}

/// Builds the router with the origin, body, rate and time limits of `cfg`.
pub fn router(state: AppState, web: WebUi, cfg: &ServerConfig) -> Router {
    let RateLimitConfig {
        login_burst,
        login_refill_ms,
        ..
    } = cfg.rate_limit;
    let login = limit::login_layer(login_burst, login_refill_ms);
    let auth = axum::middleware::from_fn_with_state(state.auth.clone(), session::require_auth);
    let per_client =
        axum::middleware::from_fn_with_state(state.limiter.clone(), limit::limit_client);
    let json = axum::middleware::from_fn(origin::require_json);
    let timeout = TimeoutLayer::with_status_code(
        StatusCode::REQUEST_TIMEOUT,
        Duration::from_millis(cfg.limits.request_timeout_ms.max(1)),
    );
    let mut router = Router::new();
    for (route, handler) in route_table(cfg.upload.max_bytes) {
        // route_layer wraps: the layer added last runs first.
        let handler = match route.body {
            BodyKind::Json => handler.route_layer(json.clone()),
            BodyKind::None | BodyKind::Multipart => handler,
        };
        let handler = match route.access {
            Access::Public => handler,
            Access::Login => handler.route_layer(login.clone()),
            Access::Read | Access::Stream | Access::Control => handler.route_layer(auth.clone()),
            Access::Command => handler
                .route_layer(per_client.clone())
                .route_layer(auth.clone()),
        };
        let handler = match route.access {
            Access::Stream => handler,
            _ => handler.route_layer(timeout),
        };
        router = router.route(route.path, handler);
    }
    let origins = Arc::new(OriginPolicy::new(&cfg.allowed_origins));
    let mut router = router
        .fallback(ui::serve)
        .layer(axum::middleware::from_fn_with_state(
            origins,
            origin::same_origin,
        ))
        .layer(axum::Extension(Arc::new(web)))
        .layer(DefaultBodyLimit::max(cfg.body_limit_bytes));
    for (name, value) in security_headers() {
        router = router.layer(SetResponseHeaderLayer::if_not_present(name, value));
    }
    router
        .layer(tower_http::trace::TraceLayer::new_for_http())
        .with_state(state)
}

#[cfg(test)]
mod tests;
