//! The small HUD drawn on the live video (gcs.md §2) and JPEG encoding for MJPEG.
//!
//! Two darkened strips keep the text readable on any scene: the top one shows
//! flight state, mode, altitude, battery, heading and speed; the bottom one link
//! quality or, when there is one, the most important alert in red. The pursuit
//! overlays (boxes, motion values) are drawn before, by
//! [`crate::pursuit::annotate`]; the loop task draws these strips on top.

use opencv::core::{Mat, Point, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

use crate::telemetry::Telemetry;

/// Height of each text strip, px (fits `FONT_SCALE` Hershey text at 640x360).
const STRIP_H: i32 = 22;
/// Brightness kept under a strip (0 = black).
const STRIP_DIM: f64 = 0.35;
/// Font scale of the HUD text (a 64-character line fits 640 px).
const FONT_SCALE: f64 = 0.45;
const WHITE: (f64, f64, f64) = (255.0, 255.0, 255.0);
const RED: (f64, f64, f64) = (60.0, 60.0, 255.0);

/// HUD and encoder failures (OpenCV errors on odd frame sizes or types).
#[derive(Debug, thiserror::Error)]
pub enum HudError {
    /// OpenCV refused an operation.
    #[error("opencv: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// Top line: state, mode, altitude, battery, heading, horizontal speed.
pub fn top_line(t: &Telemetry) -> String {
    let state = t.state.map_or("NO NAVDATA", |s| s.label());
    let mode = serde_json::to_value(t.mode)
        .ok()
        .and_then(|v| v.as_str().map(str::to_uppercase))
        .unwrap_or_default();
    let alt = t.navdata.alt_m.map_or("--".into(), |a| format!("{a:.2} m"));
    let bat = t.battery.map_or("--".into(), |b| format!("{b}%"));
    let hdg = t.heading_deg.map_or("--".into(), |h| format!("{h:03.0}"));
    let spd = match (t.navdata.vx, t.navdata.vy) {
        (Some(vx), Some(vy)) => format!("{:.1} m/s", vx.hypot(vy)),
        _ => "--".into(),
    };
    format!("{state}  {mode}  ALT {alt}  BAT {bat}  HDG {hdg}  SPD {spd}")
}

/// Bottom line: the first alert if any (and whether it is one), else link quality.
pub fn bottom_line(t: &Telemetry) -> (String, bool) {
    if let Some(alert) = t.alerts.first() {
        return (alert.to_uppercase(), true);
    }
    let nav = t
        .link
        .navdata_age_ms
        .map_or("--".into(), |a| format!("{a} ms"));
    let fps = t
        .link
        .video_fps
        .map_or("--".into(), |f| format!("{f:.0} fps"));
    let loss = t.link.loss_pct.map_or("--".into(), |l| format!("{l:.1}%"));
    (
        format!("LINK  navdata {nav}   video {fps}   loss {loss}"),
        false,
    )
}

/// Draws the HUD onto a BGR frame in place.
pub fn draw(frame: &mut Mat, t: &Telemetry) -> Result<(), HudError> {
    let (w, h) = (frame.cols(), frame.rows());
    if w < 1 || h < 2 * STRIP_H {
        return Ok(()); // too small to annotate; the video is still worth showing
    }
    let (bottom, is_alert) = bottom_line(t);
    strip(frame, 0, &top_line(t), WHITE)?;
    strip(
        frame,
        h - STRIP_H,
        &bottom,
        if is_alert { RED } else { WHITE },
    )
}

fn strip(frame: &mut Mat, y: i32, text: &str, (b, g, r): (f64, f64, f64)) -> Result<(), HudError> {
    let rect = Rect::new(0, y, frame.cols(), STRIP_H);
    {
        let mut roi = Mat::roi_mut(frame, rect)?;
        let src = roi.try_clone()?;
        src.convert_to(&mut roi, -1, STRIP_DIM, 0.0)?;
    }
    let origin = Point::new(6, y + STRIP_H - 7);
    let colour = Scalar::new(b, g, r, 0.0);
    imgproc::put_text(
        frame,
        text,
        origin,
        imgproc::FONT_HERSHEY_SIMPLEX,
        FONT_SCALE,
        colour,
        1,
        imgproc::LINE_AA,
        false,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::{FlightState, LinkTelemetry, NavTelemetry};
    use opencv::core::{Vec3b, Vector, CV_8UC3};
    use opencv::imgcodecs;

    fn grey_frame() -> Mat {
        Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(200.0)).unwrap()
    }

    fn telemetry() -> Telemetry {
        Telemetry {
            t: 3.0,
            state: Some(FlightState::Hovering),
            battery: Some(76),
            navdata: NavTelemetry {
                alt_m: Some(1.0),
                vx: Some(0.3),
                vy: Some(0.4),
                ..NavTelemetry::default()
            },
            heading_deg: Some(0.0),
            link: LinkTelemetry {
                navdata_age_ms: Some(12),
                video_fps: Some(29.6),
                loss_pct: Some(0.0),
            },
            ..Telemetry::default()
        }
    }

    #[test]
    fn lines_show_the_values() {
        let t = telemetry();
        assert_eq!(
            top_line(&t),
            "HOVERING  MANUAL  ALT 1.00 m  BAT 76%  HDG 000  SPD 0.5 m/s"
        );
        assert_eq!(
            bottom_line(&t),
            (
                "LINK  navdata 12 ms   video 30 fps   loss 0.0%".into(),
                false
            )
        );
        let none = Telemetry {
            alerts: vec!["no navdata from the drone".into()],
            ..Telemetry::default()
        };
        assert!(top_line(&none).starts_with("NO NAVDATA"));
        assert!(
            bottom_line(&none).1,
            "the missing-navdata alert replaces the link line"
        );
    }

    #[test]
    fn draw_darkens_the_strips_and_leaves_the_middle() {
        let mut frame = grey_frame();
        draw(&mut frame, &telemetry()).unwrap();
        let px = |y, x| *frame.at_2d::<Vec3b>(y, x).unwrap();
        assert_eq!(
            px(180, 320),
            Vec3b::from([200, 200, 200]),
            "middle untouched"
        );
        assert_eq!(px(1, 639), Vec3b::from([70, 70, 70]), "top strip dimmed");
        assert_eq!(
            px(358, 639),
            Vec3b::from([70, 70, 70]),
            "bottom strip dimmed"
        );
        let bright = (0..STRIP_H)
            .flat_map(|y| (0..300).map(move |x| (y, x)))
            .filter(|&(y, x)| px(y, x)[0] > 150)
            .count();
        assert!(
            bright > 50,
            "text drawn in the top strip ({bright} bright px)"
        );
    }

    #[test]
    fn tiny_frames_are_left_alone_and_jpeg_round_trips() {
        let mut tiny = Mat::new_rows_cols_with_default(10, 10, CV_8UC3, Scalar::all(9.0)).unwrap();
        draw(&mut tiny, &telemetry()).unwrap();
        let jpeg = crate::encode::jpeg(&grey_frame(), 80).unwrap();
        assert_eq!(&jpeg[..2], &[0xFF, 0xD8]);
        let back =
            imgcodecs::imdecode(&Vector::from_slice(&jpeg), imgcodecs::IMREAD_COLOR).unwrap();
        assert_eq!((back.cols(), back.rows()), (640, 360));
    }
}
