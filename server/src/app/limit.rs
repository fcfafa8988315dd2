//! Rate limits (gcs.md §5): token buckets of `burst` requests refilled by one every
//! `refill_ms`.
//!
//! - Login is limited per client IP (tower_governor; the server runs with `ConnectInfo`, a
//!   request without it — router tests — shares one bucket): there is no session yet.
//! - Everything else is limited per authenticated client ([`Client`]: one bucket per session,
//!   one for the bearer token), and only AFTER authentication: an unauthenticated flood gets
//!   401 and never drains an operator's bucket. Command routes check the bucket when they
//!   submit ([`CommandLimiter::check`]), so land-now and emergency, which take the priority
//!   path, are never limited; the other state-changing routes pass [`limit_client`].
//!
//! Over the limit → 429 `{"error": "rate_limited"}` with `Retry-After`.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::num::NonZeroU32;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::extract::{ConnectInfo, Request, State};
use axum::http::StatusCode;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use governor::clock::{Clock, DefaultClock};
use governor::middleware::NoOpMiddleware;
use governor::{DefaultKeyedRateLimiter, Quota, RateLimiter};
use tower_governor::governor::GovernorConfigBuilder;
use tower_governor::key_extractor::KeyExtractor;
use tower_governor::{GovernorError, GovernorLayer};

use super::error::ApiError;
use crate::auth::Client;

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

/// The login limit layer (per IP); clones share the buckets.
pub type LoginLimiter = GovernorLayer<ClientIp, NoOpMiddleware, Body>;

/// A login limiter of `burst` requests refilled by one every `refill_ms` (both at least 1).
pub fn login_layer(burst: u32, refill_ms: u64) -> LoginLimiter {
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
        GovernorError::TooManyRequests { wait_time, .. } => too_many(wait_time).into_response(),
        other => ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            other.to_string(),
        )
        .into_response(),
    }
}

/// 429 with `Retry-After: wait_s` (at least 1).
fn too_many(wait_s: u64) -> Response {
    ApiError::rate_limited(wait_s).into_response()
}

/// One bucket per authenticated client.
pub struct CommandLimiter {
    buckets: DefaultKeyedRateLimiter<String>,
}

/// Refused by [`CommandLimiter::check`]: retry after this many seconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limited(pub u64);

impl IntoResponse for Limited {
    fn into_response(self) -> Response {
        too_many(self.0)
    }
}

impl CommandLimiter {
    /// Buckets of `burst` requests refilled by one every `refill_ms` (both at least 1).
    pub fn new(burst: u32, refill_ms: u64) -> Self {
        let period = Duration::from_millis(refill_ms.max(1));
        let quota = Quota::with_period(period)
            .expect("the period is at least 1 ms")
            .allow_burst(NonZeroU32::new(burst.max(1)).expect("at least 1"));
        Self {
            buckets: RateLimiter::keyed(quota),
        }
    }

    /// Takes one request from `client`'s bucket.
    pub fn check(&self, client: &Client) -> Result<(), Limited> {
        let key = match client {
            Client::Bearer => String::from("bearer"),
            Client::Session(id) => format!("session:{id}"),
            Client::Mail(from) => format!("mail:{from}"),
        };
        self.buckets.check_key(&key).map_err(|not_until| {
            let wait = not_until.wait_time_from(DefaultClock::default().now());
            Limited(wait.as_secs_f64().ceil() as u64)
        })?;
        if self.buckets.len() > MAX_BUCKETS {
            self.buckets.retain_recent();
        }
        Ok(())
    }
}

/// Buckets kept before the full ones are forgotten (sessions are capped well below).
const MAX_BUCKETS: usize = 1024;

/// Middleware: one request from the authenticated client's bucket (after `require_auth`).
pub async fn limit_client(
    State(limiter): State<Arc<CommandLimiter>>,
    req: Request,
    next: Next,
) -> Response {
    let Some(client) = req.extensions().get::<Client>().cloned() else {
        return ApiError::unauthorized("not authenticated").into_response();
    };
    match limiter.check(&client) {
        Ok(()) => next.run(req).await,
        Err(limited) => limited.into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_client_has_its_own_bucket() {
        let limiter = CommandLimiter::new(2, 60_000);
        let a = Client::Session("a".into());
        let b = Client::Session("b".into());
        assert!(limiter.check(&a).is_ok());
        assert!(limiter.check(&a).is_ok());
        let Err(Limited(wait)) = limiter.check(&a) else {
            panic!("a third request within the minute is refused")
        };
        assert!(wait >= 1);
        assert!(limiter.check(&b).is_ok(), "another session is not affected");
        assert!(limiter.check(&Client::Bearer).is_ok());
    }
}
