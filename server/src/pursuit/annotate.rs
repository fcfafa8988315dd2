//! The pursuit overlays on the live video (gcs.md §2): the tracked box in its tier colour,
//! the people seen with their ids and scores, and a HUD line with u_z / u_γ / u_x.
//!
//! [`present`] is the loop task's whole drawing step: these overlays, then the station's HUD
//! strips (state, battery, link, [`crate::hud`]) on top. `pursuit bench pipeline` times the
//! same call, so its `annotate` figure is the station's.

use opencv::core::{Mat, Point, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;
use pursuit_vision::acquire::ScoredCandidate;

use super::core::{Step, Tracked};
use crate::hud;
use crate::telemetry::Telemetry;

/// The one table of tracked-box colours (BGR) — the live overlay, the UI (through
/// `/api/ui-config`), the bench and `pursuit track` all draw with it: tier 1 stable green,
/// tier 2 unstable yellow, tier 3 temporary orange, a box from a tracker without tiers (the
/// OpenCV baselines) cyan; a lost target's last box red.
pub fn tier_colour(found: bool, tier: Option<u8>) -> Scalar {
    match (found, tier) {
        (false, _) => Scalar::new(60.0, 60.0, 255.0, 0.0),
        (true, Some(1)) => Scalar::new(80.0, 220.0, 80.0, 0.0),
        (true, Some(2)) => Scalar::new(40.0, 220.0, 230.0, 0.0),
        (true, Some(_)) => Scalar::new(30.0, 140.0, 255.0, 0.0),
        (true, None) => Scalar::new(255.0, 255.0, 0.0, 0.0),
    }
}

/// Candidates that pass the acquisition test are drawn white, the others grey.
fn candidate_colour(c: &ScoredCandidate) -> Scalar {
    if c.score.passes {
        Scalar::all(255.0)
    } else {
        Scalar::all(150.0)
    }
}

/// Row of the HUD line: above the station's 22 px bottom strip.
const HUD_ROW_FROM_BOTTOM: i32 = 30;
const FONT_SCALE: f64 = 0.45;

/// The HUD line: motion values, and distance when the target is seen.
pub fn hud_line(step: &Step) -> String {
    let m = step.tick.motion;
    let mut line = format!(
        "u_z {:+.2}  u_g {:+.2}  u_x {:+.2}",
        m.u_z, m.u_gamma, m.u_x
    );
    if let Some(t) = step.tick.target {
        line.push_str(&format!("  D {:.1} m", t.distance_m));
    }
    line
}

/// The frame the station shows and records: the overlays of `step` on a copy of `frame`,
/// then, when `strips` is given, the station HUD strips drawn from it. A HUD that cannot be
/// drawn leaves the overlays (the video goes on without it).
pub fn present(frame: &Mat, step: &Step, strips: Option<&Telemetry>) -> Result<Mat, opencv::Error> {
    let mut out = draw(frame, step)?;
    if let Some(t) = strips {
        if let Err(e) = hud::draw(&mut out, t) {
            tracing::debug!("HUD not drawn: {e}");
        }
    }
    Ok(out)
}

/// A copy of `frame` with the overlays of `step`.
pub fn draw(frame: &Mat, step: &Step) -> Result<Mat, opencv::Error> {
    let mut out = frame.try_clone()?;
    for c in &step.candidates {
        let label = format!("#{} {:.2}", c.id, c.score.p);
        labelled_box(&mut out, c.person, &label, candidate_colour(c), 1)?;
    }
    if let Some(t) = &step.tracked {
        tracked_box(&mut out, t)?;
    }
    let row = out.rows() - HUD_ROW_FROM_BOTTOM;
    if row > 0 {
        text(
            &mut out,
            &hud_line(step),
            Point::new(6, row),
            Scalar::all(255.0),
        )?;
    }
    Ok(out)
}

fn tracked_box(out: &mut Mat, t: &Tracked) -> Result<(), opencv::Error> {
    let label = match t.tier {
        Some(tier) if t.found => format!("T{tier} {:.2}", t.p),
        _ => "LOST".to_string(),
    };
    labelled_box(out, t.bbox, &label, tier_colour(t.found, t.tier), 2)
}

fn labelled_box(
    out: &mut Mat,
    r: Rect,
    label: &str,
    colour: Scalar,
    thickness: i32,
) -> Result<(), opencv::Error> {
    imgproc::rectangle(out, r, colour, thickness, imgproc::LINE_8, 0)?;
    text(out, label, Point::new(r.x, (r.y - 4).max(10)), colour)
}

fn text(out: &mut Mat, s: &str, at: Point, colour: Scalar) -> Result<(), opencv::Error> {
    imgproc::put_text(
        out,
        s,
        at,
        imgproc::FONT_HERSHEY_SIMPLEX,
        FONT_SCALE,
        colour,
        1,
        imgproc::LINE_AA,
        false,
    )
}
