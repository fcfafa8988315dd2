//! People in a scenario: look, height and scripted walking path (issue 4 items 1–2).

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The person's part in the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The person to find and follow (at most one per scenario).
    Target,
    /// Anyone else.
    #[default]
    Distractor,
}

/// What happens when a non-looping path ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AfterEnd {
    /// Stand at the last waypoint.
    #[default]
    Stay,
    /// Leave the world (no longer rendered).
    Vanish,
}

/// One person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonSpec {
    /// Name used in logs and ground truth.
    pub name: String,
    /// Target or distractor.
    #[serde(default)]
    pub role: Role,
    /// Photo id in the persons folder (laid out like `shared/data/persons/ccp`:
    /// `photos/<id>.jpg`, `masks/<id>.png`). When the folder or the id is missing the person
    /// gets a generated look instead, so scenarios run without the research-use photos.
    #[serde(default)]
    pub photo: Option<String>,
    /// Any photo file, cut out with GrabCut (or with `mask_file` when given).
    #[serde(default)]
    pub photo_file: Option<PathBuf>,
    /// Mask for `photo_file` (white = person).
    #[serde(default)]
    pub mask_file: Option<PathBuf>,
    /// Seed of the generated look (clothing colours and pattern); defaults to the person's index.
    #[serde(default)]
    pub look_seed: Option<u64>,
    /// Height, head top to soles (m).
    #[serde(default = "default_height")]
    pub height_m: f64,
    /// Walking speed (m/s) for legs without their own speed.
    #[serde(default = "default_speed")]
    pub speed_mps: f64,
    /// Time the person enters the world at the first waypoint (s).
    #[serde(default)]
    pub start_s: f64,
    /// Walk back to the first waypoint and repeat.
    #[serde(default)]
    pub loop_path: bool,
    /// What a non-looping person does at the end of the path.
    #[serde(default)]
    pub after_end: AfterEnd,
    /// Waypoints (at least one; a single waypoint is a person standing still).
    pub path: Vec<Waypoint>,
}

fn default_height() -> f64 {
    1.75
}

fn default_speed() -> f64 {
    1.2
}

/// A waypoint of a walking path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// North (m).
    pub x: f64,
    /// East (m).
    pub y: f64,
    /// Pause on arrival (s).
    #[serde(default)]
    pub pause_s: f64,
    /// Speed of the leg that ends here (m/s); defaults to the person's speed.
    #[serde(default)]
    pub speed_mps: Option<f64>,
}

impl Waypoint {
    /// A waypoint without pause or speed override.
    pub fn at(x: f64, y: f64) -> Waypoint {
        Waypoint {
            x,
            y,
            pause_s: 0.0,
            speed_mps: None,
        }
    }
}

impl PersonSpec {
    /// A person with defaults walking `path`.
    pub fn walking(name: &str, role: Role, path: Vec<Waypoint>) -> PersonSpec {
        PersonSpec {
            name: name.to_string(),
            role,
            photo: None,
            photo_file: None,
            mask_file: None,
            look_seed: None,
            height_m: default_height(),
            speed_mps: default_speed(),
            start_s: 0.0,
            loop_path: false,
            after_end: AfterEnd::Stay,
            path,
        }
    }
}
