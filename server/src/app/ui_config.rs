//! `GET /api/ui-config` (gcs.md §2 "one source of truth"): what the browser UI would otherwise
//! have to copy from the Rust side — the key table (drone.md §4.5, from [`Key::ALL`]), the
//! map's size and the camera's field of view (drone.md §4.3, from the mission's
//! configuration), the video frame size, the stick timeout and the tier colours of the video
//! overlay ([`annotate::tier_colour`]).

use axum::extract::State;
use axum::Json;
use opencv::core::Scalar;
use pursuit_drone::manual::{Key, KeyEffect};
use pursuit_drone::mapping;
use pursuit_drone::video::{DISPLAY_HEIGHT, DISPLAY_WIDTH};
use serde::Serialize;

use super::error::ApiError;
use super::AppState;
use crate::pursuit::annotate;
use crate::pursuit::request::CoreRequest;

/// One key of the table.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
pub struct KeyInfo {
    /// Station key name (`POST /api/key`).
    pub key: String,
    /// What it does.
    pub help: &'static str,
    /// Held motion (repeats while held) rather than a one-shot action.
    pub motion: bool,
}

/// The map settings the canvas needs.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
pub struct MapInfo {
    /// Side of the square map, m.
    pub size_m: f64,
    /// Horizontal field of view of the front camera, degrees.
    pub fov_deg: f64,
    /// Length of the drawn FOV lines, m.
    pub fov_line_m: f64,
    /// Go-to arrival radius, m (the default waypoint radius in the editor).
    pub arrival_radius_m: f64,
}

/// The whole answer.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
pub struct UiConfig {
    /// The key table, in help order.
    pub keys: Vec<KeyInfo>,
    /// The map.
    pub map: MapInfo,
    /// Video frame size `[w, h]`, px (candidate and target boxes are in these pixels).
    pub frame: [i32; 2],
    /// A stick position not refreshed within this many ms counts as released.
    pub stick_timeout_ms: u64,
    /// CSS colours of the tracked box by tier: `"1"`, `"2"`, `"3"`, `"lost"`.
    pub tiers: serde_json::Value,
}

/// `#rrggbb` of an OpenCV BGR colour.
fn css(c: Scalar) -> String {
    let ch = |v: f64| v.clamp(0.0, 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", ch(c[2]), ch(c[1]), ch(c[0]))
}

/// The key table of drone.md §4.5.
pub fn keys() -> Vec<KeyInfo> {
    Key::ALL
        .iter()
        .map(|&k| KeyInfo {
            key: k.to_string(),
            help: k.help(),
            motion: matches!(k.effect(false), KeyEffect::Motion(..)),
        })
        .collect()
}

/// `GET /api/ui-config`.
#[utoipa::path(get, path = "/api/ui-config", tag = "station",
    responses(
        (status = 200, description = "What the UI reads from the station", body = UiConfig),
        (status = 503, description = "The loop did not answer", body = super::error::ErrorBody),
    ))]
pub async fn get(State(state): State<AppState>) -> Result<Json<UiConfig>, ApiError> {
    let cfg = state.station.ask(CoreRequest::FlightConfig).await?;
    let map = MapInfo {
        size_m: cfg.map.size_m,
        fov_deg: mapping::horizontal_fov_deg(f64::from(DISPLAY_WIDTH), cfg.control.focal_px),
        fov_line_m: cfg.map.fov_line_m,
        arrival_radius_m: cfg.control.arrival_radius_m,
    };
    let manual = cfg.manual;
    let tiers = serde_json::json!({
        "1": css(annotate::tier_colour(true, Some(1))),
        "2": css(annotate::tier_colour(true, Some(2))),
        "3": css(annotate::tier_colour(true, Some(3))),
        "lost": css(annotate::tier_colour(false, None)),
    });
    Ok(Json(UiConfig {
        keys: keys(),
        map,
        frame: [DISPLAY_WIDTH, DISPLAY_HEIGHT],
        stick_timeout_ms: manual.stick_timeout_ms,
        tiers,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tier_colours_are_css_rgb_of_the_overlay() {
        assert_eq!(css(Scalar::new(80.0, 220.0, 80.0, 0.0)), "#50dc50");
        assert_eq!(css(Scalar::new(255.0, 0.0, 10.0, 0.0)), "#0a00ff");
    }

    #[test]
    fn key_table_covers_every_key() {
        let k = keys();
        assert_eq!(k.len(), Key::ALL.len());
        assert!(k.iter().any(|k| k.key == "W" && k.motion));
        assert!(k.iter().any(|k| k.key == "Esc" && !k.motion));
    }
}
