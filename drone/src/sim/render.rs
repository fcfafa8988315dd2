//! What the cameras see. The 3D world itself is [`super::world`] (drone.md
//! §3); this module turns the drone's body state into a camera pose and
//! composes the 640x360 stream of the selected channel: the front camera, or
//! the 320x240 bottom camera in the top-left corner of a black 640x360 frame,
//! as the real drone sends it (drone.md §3).

use super::dynamics::Body;
use super::world::{CameraPose, FrameTruth, Scenario, World, WorldError, BOTTOM_SIZE};
use crate::video::{DISPLAY_HEIGHT, DISPLAY_WIDTH};
use opencv::core::{Mat, Rect, Scalar, CV_8UC3};
use opencv::prelude::*;
use std::path::Path;

/// The front camera's pose for a body state (camera at the body's origin).
pub fn camera_pose(body: &Body) -> CameraPose {
    CameraPose {
        x: body.x,
        y: body.y,
        z: body.z,
        yaw_deg: body.yaw.to_degrees(),
        pitch_deg: body.pitch.to_degrees(),
        roll_deg: body.roll.to_degrees(),
    }
}

/// Renders the stream frames.
pub struct Renderer {
    world: World,
    frame: Mat,
    bottom: Mat,
}

impl Renderer {
    /// A renderer for `scenario`, with people photos from `persons_dir`.
    pub fn new(scenario: &Scenario, persons_dir: Option<&Path>) -> Result<Self, WorldError> {
        let world = World::new(scenario, persons_dir)?;
        let frame = Mat::new_rows_cols_with_default(
            DISPLAY_HEIGHT,
            DISPLAY_WIDTH,
            CV_8UC3,
            Scalar::all(0.0),
        )?;
        Ok(Renderer {
            world,
            frame,
            bottom: Mat::default(),
        })
    }

    /// The world being rendered.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, to change it between frames (placed people).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Ground truth of the front camera at (`t`, `pose`): free right after
    /// [`Renderer::render`] of the front channel with the same inputs (it reuses that
    /// render's id buffer), a private render otherwise.
    pub fn truth(&self, t: f64, pose: &CameraPose) -> FrameTruth {
        self.world.truth(t, pose)
    }

    /// The 640x360 frame at simulated time `t` for `channel` (1 bottom, else front).
    pub fn render(&mut self, t: f64, pose: &CameraPose, channel: u8) -> Result<&Mat, WorldError> {
        if channel == 1 {
            self.world.render_bottom(t, pose, &mut self.bottom)?;
            self.frame
                .set_to(&Scalar::all(0.0), &opencv::core::no_array())?;
            let mut roi = Mat::roi_mut(
                &mut self.frame,
                Rect::new(0, 0, BOTTOM_SIZE.0, BOTTOM_SIZE.1),
            )?;
            self.bottom.copy_to(&mut roi)?;
        } else {
            self.world.render_front(t, pose, &mut self.frame)?;
        }
        Ok(&self.frame)
    }
}
