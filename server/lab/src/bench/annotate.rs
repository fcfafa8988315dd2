//! The annotation the station draws on every published frame, as the bench times
//! it: the tracked box in its tier's colour, then the station's HUD strips
//! ([`pursuit_server::hud::draw`], gcs.md §2) filled from this frame's control output.

use opencv::core::Mat;
use opencv::imgproc;
use pursuit_drone::control::Motion;
use pursuit_vision::tracker::TrackOutput;

use pursuit_server::hud::{self, HudError};
use pursuit_server::pursuit::annotate::tier_colour;
use pursuit_server::telemetry::{NavTelemetry, Telemetry};

/// What the annotation shows for one frame.
pub struct Overlay {
    /// Tracker output.
    pub track: TrackOutput,
    /// Control output.
    pub motion: Motion,
    /// Altitude, m.
    pub alt_m: f64,
    /// Heading, degrees.
    pub psi_deg: f64,
}

/// Draw the tracked box and the HUD onto `frame` in place.
pub fn annotate(frame: &mut Mat, o: &Overlay) -> Result<(), HudError> {
    let colour = tier_colour(o.track.found, o.track.tier);
    imgproc::rectangle(frame, o.track.bbox, colour, 2, imgproc::LINE_8, 0)?;
    let t = Telemetry {
        battery: Some(100),
        navdata: NavTelemetry {
            alt_m: Some(o.alt_m),
            ..NavTelemetry::default()
        },
        heading_deg: Some(o.psi_deg.rem_euclid(360.0)),
        motion: o.motion,
        ..Telemetry::default()
    };
    hud::draw(frame, &t)
}
