//! Same origin only for what changes state (gcs.md §5 "Same origin").
//!
//! Cookies ignore ports, and SameSite=Strict does not stop a page on the same host (another
//! port) from sending the operator's cookie: only the request's `Origin` tells. So every
//! request but a plain read, and every WebSocket upgrade, must come from the station's own
//! origin — `Origin`'s host and port equal the `Host` the station was reached at, or one of
//! the configured extra origins — else 403 `cross_origin`. Without an `Origin` header, a
//! browser's `Sec-Fetch-Site: same-origin` is accepted; a request with neither is no browser's
//! (browsers send `Origin` on every non-GET request and WebSocket handshake), so it passes
//! only with `Authorization: Bearer` (scripts and tests are users too; `require_auth` then
//! checks the token).
//!
//! Command bodies must be JSON ([`require_json`]): a form or `text/plain` body, which a page
//! can send cross-site without a preflight, is refused with 415 before anything runs.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;

/// The origins besides the station's own that may change state.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct OriginPolicy {
    /// Extra allowed origins, normalised (`scheme://host[:port]`, lower case, no slash).
    extra: Vec<String>,
}

impl OriginPolicy {
    /// A policy that also allows `extra` (e.g. `https://gcs.example.org`).
    pub fn new(extra: &[String]) -> Self {
        Self {
            extra: extra.iter().map(|o| normalise(o)).collect(),
        }
    }

    /// Whether a request with these headers may change state.
    pub fn allows(&self, headers: &HeaderMap) -> Result<(), &'static str> {
        let text = |name| headers.get(name).and_then(|v| v.to_str().ok());
        match text(header::ORIGIN) {
            Some(origin) => {
                let origin = normalise(origin);
                if self.extra.contains(&origin) {
                    return Ok(());
                }
                let own = text(header::HOST).map(|h| h.to_ascii_lowercase());
                match (authority(&origin), own) {
                    (Some(a), Some(host)) if same_authority(a, &host) => Ok(()),
                    _ => Err("the request comes from another origin"),
                }
            }
            None => match headers.get("sec-fetch-site").and_then(|v| v.to_str().ok()) {
                Some("same-origin") => Ok(()),
                Some(_) => Err("the request comes from another site"),
                None if has_bearer(headers) => Ok(()),
                None => Err("a browser request without Origin"),
            },
        }
    }
}

fn normalise(origin: &str) -> String {
    origin.trim().trim_end_matches('/').to_ascii_lowercase()
}

/// `host[:port]` of `scheme://host[:port]`; `None` for `null` and other opaque origins.
fn authority(origin: &str) -> Option<&str> {
    let (scheme, rest) = origin.split_once("://")?;
    matches!(scheme, "http" | "https").then_some(rest)
}

/// Whether the origin's authority is the `Host` (a default port may be written or not).
fn same_authority(origin: &str, host: &str) -> bool {
    let strip = |a: &str| {
        a.strip_suffix(":80")
            .or_else(|| a.strip_suffix(":443"))
            .unwrap_or(a)
            .to_owned()
    };
    origin == host || strip(origin) == strip(host)
}

fn has_bearer(headers: &HeaderMap) -> bool {
    headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("Bearer "))
}

/// Whether `req` is a plain read (no state change; a WebSocket upgrade is not plain).
fn is_plain_read(req: &Request) -> bool {
    let read = matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS);
    read && !req.headers().contains_key(header::UPGRADE)
}

/// Middleware: state changes and WebSocket upgrades only from the station's own origin.
pub async fn same_origin(
    State(policy): State<Arc<OriginPolicy>>,
    req: Request,
    next: Next,
) -> Response {
    if is_plain_read(&req) {
        return next.run(req).await;
    }
    match policy.allows(req.headers()) {
        Ok(()) => next.run(req).await,
        Err(why) => {
            tracing::warn!(
                "refused {} {} from origin {:?}: {why}",
                req.method(),
                req.uri().path(),
                req.headers().get(header::ORIGIN)
            );
            ApiError::new(
                StatusCode::FORBIDDEN,
                "cross_origin",
                format!("{why}: state changes only from the station's own page or with Authorization: Bearer"),
            )
            .into_response()
        }
    }
}

/// Middleware: the body (even an empty one) must be declared `application/json`.
pub async fn require_json(req: Request, next: Next) -> Response {
    let json = req
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"));
    if json {
        next.run(req).await
    } else {
        ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "json_required",
            "send the command as Content-Type: application/json (an action without fields as {})",
        )
        .into_response()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn headers(pairs: &[(&'static str, &'static str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, HeaderValue::from_static(v));
        }
        h
    }

    #[test]
    fn own_origin_passes_other_ports_and_sites_do_not() {
        let p = OriginPolicy::default();
        let own = headers(&[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:8080"),
        ]);
        assert!(p.allows(&own).is_ok());
        let tls = headers(&[("host", "gcs.local"), ("origin", "https://gcs.local:443")]);
        assert!(p.allows(&tls).is_ok());
        for origin in [
            "http://127.0.0.1:9999",
            "http://evil.example",
            "null",
            "file://",
        ] {
            let mut h = headers(&[("host", "127.0.0.1:8080")]);
            h.insert("origin", HeaderValue::from_str(origin).unwrap());
            assert!(p.allows(&h).is_err(), "{origin}");
        }
    }

    #[test]
    fn without_origin_only_same_origin_fetches_or_bearer_clients_pass() {
        let p = OriginPolicy::default();
        assert!(p
            .allows(&headers(&[("sec-fetch-site", "same-origin")]))
            .is_ok());
        assert!(p
            .allows(&headers(&[("sec-fetch-site", "same-site")]))
            .is_err());
        assert!(p.allows(&headers(&[("authorization", "Bearer x")])).is_ok());
        assert!(p
            .allows(&headers(&[("cookie", "pursuit_session=1")]))
            .is_err());
        let cross_with_bearer = headers(&[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:9999"),
            ("authorization", "Bearer x"),
        ]);
        assert!(p.allows(&cross_with_bearer).is_err(), "Origin decides");
    }

    #[test]
    fn configured_extra_origins_pass() {
        let p = OriginPolicy::new(&["https://GCS.example.org/".to_owned()]);
        let h = headers(&[
            ("host", "10.0.0.2:8080"),
            ("origin", "https://gcs.example.org"),
        ]);
        assert!(p.allows(&h).is_ok());
    }
}
