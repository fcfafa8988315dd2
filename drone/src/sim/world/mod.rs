//! The simulated world the camera sees (drone.md §3): scenarios, people,
//! rendering, ground truth and recording.
//!
//! Rendering is a pure function of (scenario, seed, time, camera pose): see [`World`].
//! Conventions (drone.md §4.0): map frame X north, Y east, Z up, origin at the take-off
//! point; headings clockwise from north. Image boxes are 0-based `[x, y, w, h]` except in
//! recorded `groundtruth_rect.txt` files, which use the tracking data's 1-based convention.

mod body;
mod camera;
mod cutout;
mod error;
pub mod given;
mod lookalike;
pub mod placement;
mod pose;
mod record;
mod render;
pub mod scenario;
mod sprite;
mod texture;
mod truth;
mod walk;
pub mod wander;

pub use cutout::{grabcut_mask, refined_mask};
pub use error::WorldError;
pub use lookalike::{garment_mask, mirrored, rotate_hue, ROTATIONS_DEG};
pub use placement::{place_photo, PlaceOptions, PlacedPerson, Segmentation};
pub use pose::{CameraMotion, CameraPose};
pub use record::{gt_line, path_pose, record_sequence, RecordOptions, SequenceMeta, GT_CONVENTION};
pub use render::{World, BOTTOM_SIZE, FRONT_SIZE};
pub use scenario::Scenario;
pub use truth::{FrameTruth, PersonTruth};
