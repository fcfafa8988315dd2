//! The search route: validation and nearest waypoint (drone.md §4.4).

use crate::command::Waypoint;
use crate::mapping::MapPoint;

/// Why a route was refused (`PUT /api/waypoints` → 4xx, nothing changes).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// A coordinate or radius is NaN or infinite.
    #[error("waypoint {index} has a non-finite value")]
    NotFinite {
        /// Position in the route.
        index: usize,
    },
    /// A radius is not positive.
    #[error("waypoint {index} has radius {r} m; it must be > 0")]
    Radius {
        /// Position in the route.
        index: usize,
        /// The bad radius.
        r: f64,
    },
    /// More waypoints than the limit.
    #[error("route has {0} waypoints; at most {MAX_WAYPOINTS} are allowed")]
    TooLong(usize),
}

/// Upper bound on a route's length (bounded work per tick and per map drawing).
pub const MAX_WAYPOINTS: usize = 256;

/// Checks a route before it replaces the current one.
pub fn validate_route(route: &[Waypoint]) -> Result<(), RouteError> {
    if route.len() > MAX_WAYPOINTS {
        return Err(RouteError::TooLong(route.len()));
    }
    for (index, w) in route.iter().enumerate() {
        if !(w.x.is_finite() && w.y.is_finite() && w.r.is_finite()) {
            return Err(RouteError::NotFinite { index });
        }
        if w.r <= 0.0 {
            return Err(RouteError::Radius { index, r: w.r });
        }
    }
    Ok(())
}

/// Index of the waypoint nearest to `p` (the first of equals), `None` for an empty route.
pub fn nearest_waypoint(route: &[Waypoint], p: MapPoint) -> Option<usize> {
    route
        .iter()
        .map(|w| MapPoint::new(w.x, w.y).distance(p))
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(x: f64, y: f64) -> Waypoint {
        Waypoint { x, y, r: 0.3 }
    }

    #[test]
    fn nearest_is_by_distance() {
        let route = [wp(2.0, 2.0), wp(-2.0, 2.0), wp(-2.0, -2.0), wp(2.0, -2.0)];
        assert_eq!(nearest_waypoint(&route, MapPoint::new(-1.5, -3.0)), Some(2));
        assert_eq!(nearest_waypoint(&route, MapPoint::new(0.0, 0.0)), Some(0));
        assert_eq!(nearest_waypoint(&[], MapPoint::ORIGIN), None);
    }

    #[test]
    fn bad_routes_are_refused_with_the_index() {
        assert_eq!(validate_route(&[wp(0.0, 0.0)]), Ok(()));
        assert_eq!(validate_route(&[]), Ok(()));
        let bad_r = [
            wp(0.0, 0.0),
            Waypoint {
                x: 1.0,
                y: 1.0,
                r: 0.0,
            },
        ];
        assert_eq!(
            validate_route(&bad_r),
            Err(RouteError::Radius { index: 1, r: 0.0 })
        );
        let nan = [Waypoint {
            x: f64::NAN,
            y: 1.0,
            r: 1.0,
        }];
        assert_eq!(
            validate_route(&nan),
            Err(RouteError::NotFinite { index: 0 })
        );
        let long = vec![wp(0.0, 0.0); MAX_WAYPOINTS + 1];
        assert_eq!(
            validate_route(&long),
            Err(RouteError::TooLong(MAX_WAYPOINTS + 1))
        );
    }
}
