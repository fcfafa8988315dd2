//! The annotation the station draws on every published frame, as the bench times
//! it: the tracked box in its tier's colour, then the station's HUD strips
//! ([`crate::hud::draw`], gcs.md §2) filled from this frame's control output.

use opencv::core::{Mat, Scalar};
use opencv::imgproc;
use pursuit_drone::control::Motion;
use pursuit_vision::tracker::TrackOutput;

use crate::hud::{self, HudError};
use crate::telemetry::{NavTelemetry, Telemetry};

/// Tier colours, BGR: tier 1 green, 2 yellow, 3 orange, no tier cyan, lost red.
pub fn tier_colour(out: &TrackOutput) -> Scalar {
    match (out.found, out.tier) {
        (false, _) => Scalar::new(0.0, 0.0, 255.0, 0.0),
        (true, Some(1)) => Scalar::new(0.0, 200.0, 0.0, 0.0),
        (true, Some(2)) => Scalar::new(0.0, 220.0, 255.0, 0.0),
        (true, Some(_)) => Scalar::new(0.0, 140.0, 255.0, 0.0),
        (true, None) => Scalar::new(255.0, 255.0, 0.0, 0.0),
    }
}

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
    let colour = tier_colour(&o.track);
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
