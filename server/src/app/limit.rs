//! Rate limits per client IP (gcs.md §5): a token bucket of `burst` requests refilled by one
//! every `refill_ms`, via tower_governor. The key is the peer address of the connection (the
//! server runs with `ConnectInfo`); a request without one (router tests) shares one bucket.
//! Over the limit → 429 `{"error": "rate_limited"}` with `Retry-After`.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};

use axum::body::Body;
use axum::extract::ConnectInfo;
use axum::http::{header, HeaderValue, Request, StatusCode};
use axum::response::{IntoResponse, Response};
use governor::middleware::NoOpMiddleware;
use tower_governor::governor::GovernorConfigBuilder;
use tower_governor::key_extractor::KeyExtractor;
use tower_governor::{GovernorError, GovernorLayer};

use super::error::ApiError;

/// The client's IP address, or the unspecified address without connection info.
#[derive(Debug, Clone, Copy)]
pub struct ClientIp;

impl KeyExtractor for ClientIp {
    type Key = IpAddr;

    fn extract<T>(&self, req: &Request<T>) -> Result<IpAddr, GovernorError> {
        Ok(req
            .extensions()
            .get::<ConnectInfo<SocketAddr>>()
            .map_or(IpAddr::V4(Ipv4Addr::UNSPECIFIED), |c| c.0.ip()))
    }
}

/// A rate-limit layer; clones share the buckets.
pub type Limiter = GovernorLayer<ClientIp, NoOpMiddleware, Body>;

/// A limiter of `burst` requests refilled by one every `refill_ms` (both at least 1).
pub fn layer(burst: u32, refill_ms: u64) -> Limiter {
    let config = GovernorConfigBuilder::default()
        .key_extractor(ClientIp)
        .per_millisecond(refill_ms.max(1))
        .burst_size(burst.max(1))
        .finish()
        .expect("burst and period are at least 1, so the quota is valid");
    GovernorLayer::new(config).error_handler(rejection)
}

fn rejection(e: GovernorError) -> Response {
    match e {
        GovernorError::TooManyRequests { wait_time, .. } => {
            let mut resp = ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                "rate_limited",
                format!("too many requests: retry in {wait_time} s"),
            )
            .into_response();
            resp.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(wait_time.max(1)));
            resp
        }
        other => ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            other.to_string(),
        )
        .into_response(),
    }
}
