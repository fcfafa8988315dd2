//! Login, logout and the authentication layer (gcs.md §5).
//!
//! The layer puts the request's [`Client`] into its extensions, for the per-client rate limit
//! and for streams that must close when their session ends. The session cookie is `Secure`
//! when the station serves TLS.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::header::AUTHORIZATION;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Json;
use axum_extra::extract::cookie::{Cookie, CookieJar, SameSite};
use serde::{Deserialize, Serialize};

use super::error::{ApiError, JsonBody};
use super::AppState;
use crate::auth::{Auth, Client, SESSION_COOKIE};

/// Body of `POST /api/login`.
#[derive(Deserialize, utoipa::ToSchema)]
pub struct LoginBody {
    /// The station's access token.
    token: String,
}

/// `{"ok": true}`: login or logout done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct Done {
    /// Always `true`.
    pub ok: bool,
}

/// `POST /api/login {"token"}`: a session cookie for the right token, 401 and no cookie otherwise.
#[utoipa::path(post, path = "/api/login", tag = "session", request_body = LoginBody,
    responses(
        (status = 200, description = "Logged in; the session cookie is set", body = Done),
        (status = 401, description = "Wrong token", body = super::error::ErrorBody),
    ))]
pub async fn login(
    State(state): State<AppState>,
    jar: CookieJar,
    JsonBody(body): JsonBody<LoginBody>,
) -> Result<(CookieJar, Json<Done>), ApiError> {
    let id = state
        .auth
        .login(&body.token)
        .ok_or_else(|| ApiError::unauthorized("wrong token"))?;
    let cookie = Cookie::build((SESSION_COOKIE, id))
        .http_only(true)
        .same_site(SameSite::Strict)
        .secure(state.settings.tls)
        .path("/");
    Ok((jar.add(cookie), Json(Done { ok: true })))
}

/// `POST /api/logout`: ends the session (its WebSockets and video streams close) and clears
/// the cookie.
#[utoipa::path(post, path = "/api/logout", tag = "session",
    request_body(content = serde_json::Value, description = "`{}`", content_type = "application/json"),
    responses((status = 200, description = "Logged out; the cookie is cleared", body = Done)))]
pub async fn logout(State(state): State<AppState>, jar: CookieJar) -> impl IntoResponse {
    if let Some(c) = jar.get(SESSION_COOKIE) {
        state.auth.logout(c.value());
    }
    (
        jar.remove(Cookie::build(SESSION_COOKIE).path("/")),
        Json(Done { ok: true }),
    )
}

/// Lets a request through with a valid `Authorization: Bearer` token or session cookie; 401 otherwise.
pub async fn require_auth(
    State(auth): State<Arc<Auth>>,
    jar: CookieJar,
    mut req: Request,
    next: Next,
) -> Response {
    let bearer = req
        .headers()
        .get(AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    let session = jar.get(SESSION_COOKIE).map(|c| c.value());
    if let Some(client) = auth.identify(bearer, session) {
        req.extensions_mut().insert::<Client>(client);
        next.run(req).await
    } else {
        ApiError::unauthorized(
            "log in with the access token (POST /api/login) or send Authorization: Bearer",
        )
        .into_response()
    }
}
