//! What the cameras see. The 3D world itself is `sim::world` (drone.md §3);
//! this module turns the drone's body state into camera poses and composes
//! the 640x360 stream for the selected channel (front, or the 320x240 bottom
//! camera in the top-left corner, as the real drone does, drone.md §3).

use super::dynamics::Body;
use crate::video::{DISPLAY_HEIGHT, DISPLAY_WIDTH};
use opencv::core::{Mat, Point, Rect, Scalar, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;

/// Camera pose handed to the renderer (same fields as `world::CameraPose`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// North, m.
    pub x: f64,
    /// East, m.
    pub y: f64,
    /// Camera altitude, m.
    pub z: f64,
    /// Heading, degrees clockwise from north.
    pub yaw_deg: f64,
    /// Pitch, degrees nose up.
    pub pitch_deg: f64,
    /// Roll, degrees right wing down.
    pub roll_deg: f64,
}

impl Pose {
    /// The front camera's pose for a body state.
    pub fn of(body: &Body) -> Pose {
        Pose {
            x: body.x,
            y: body.y,
            z: body.z,
            yaw_deg: body.yaw.to_degrees(),
            pitch_deg: body.pitch.to_degrees(),
            roll_deg: body.roll.to_degrees(),
        }
    }
}

/// Renders the stream frames.
pub struct Renderer {
    frame: Mat,
}

impl Renderer {
    /// A renderer for the default scene.
    pub fn new() -> Result<Self, opencv::Error> {
        let frame = Mat::new_rows_cols_with_default(
            DISPLAY_HEIGHT,
            DISPLAY_WIDTH,
            CV_8UC3,
            Scalar::all(0.0),
        )?;
        Ok(Renderer { frame })
    }

    /// The 640x360 frame at simulated time `t` for `channel` (0 front, 1 bottom).
    pub fn render(&mut self, _t: f64, pose: &Pose, channel: u8) -> Result<&Mat, opencv::Error> {
        if channel == 1 {
            self.frame
                .set_to(&Scalar::all(0.0), &opencv::core::no_array())?;
            let mut roi = Mat::roi_mut(&mut self.frame, Rect::new(0, 0, 320, 240))?;
            roi.set_to(
                &Scalar::new(60.0, 110.0, 90.0, 0.0),
                &opencv::core::no_array(),
            )?;
        } else {
            test_scene(&mut self.frame, pose)?;
        }
        Ok(&self.frame)
    }
}

/// Sky over ground with the horizon moved by pitch and roll, and stripes that
/// move with the heading: a stand-in until the world renderer is wired in.
fn test_scene(frame: &mut Mat, pose: &Pose) -> Result<(), opencv::Error> {
    let f = 560.0;
    frame.set_to(
        &Scalar::new(200.0, 160.0, 110.0, 0.0),
        &opencv::core::no_array(),
    )?;
    let cy = f64::from(DISPLAY_HEIGHT) / 2.0 - f * pose.pitch_deg.to_radians().tan();
    let tilt = f64::from(DISPLAY_WIDTH) / 2.0 * pose.roll_deg.to_radians().tan();
    let pts = [
        Point::new(0, (cy + tilt) as i32),
        Point::new(DISPLAY_WIDTH, (cy - tilt) as i32),
        Point::new(DISPLAY_WIDTH, DISPLAY_HEIGHT),
        Point::new(0, DISPLAY_HEIGHT),
    ];
    let poly = opencv::core::Vector::<Point>::from_slice(&pts);
    imgproc::fill_convex_poly(
        frame,
        &poly,
        Scalar::new(70.0, 120.0, 90.0, 0.0),
        imgproc::LINE_8,
        0,
    )?;
    let offset = (pose.yaw_deg * 10.0).rem_euclid(80.0) as i32;
    for k in -1..9 {
        let x = k * 80 - offset;
        imgproc::rectangle(
            frame,
            Rect::new(x, (cy as i32) - 60, 20, 60),
            Scalar::new(40.0, 40.0, 160.0, 0.0),
            -1,
            imgproc::LINE_8,
            0,
        )?;
    }
    Ok(())
}
