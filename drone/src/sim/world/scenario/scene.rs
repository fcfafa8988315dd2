//! The static parts of a scenario: world extent and looks, drone start, camera realism,
//! lighting and occluders (issue 4 items 1 and 3).

use serde::{Deserialize, Serialize};

/// World extent and the procedural looks of ground and backdrop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldSpec {
    /// Extent north × east (m), centred on the take-off point (drone.md §4.0 map origin).
    pub size_m: [f64; 2],
    /// Ground texture.
    pub ground: GroundKind,
    /// What stands along the world's edge.
    pub backdrop: BackdropKind,
    /// Backdrop height (m).
    pub backdrop_height_m: f64,
}

impl Default for WorldSpec {
    fn default() -> Self {
        WorldSpec {
            size_m: [40.0, 40.0],
            ground: GroundKind::Grass,
            backdrop: BackdropKind::Buildings,
            backdrop_height_m: 8.0,
        }
    }
}

/// Procedural ground textures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundKind {
    /// Mown grass with patches.
    Grass,
    /// Grey asphalt with fine grain and painted lines.
    Asphalt,
    /// Square concrete pavers with varied tone and grout lines.
    Paving,
    /// Beige gravel.
    Gravel,
    /// Indoor floor tiles (a hall).
    Floor,
}

/// Procedural backdrops along the world's edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackdropKind {
    /// Building facades with windows, of varied height and colour.
    Buildings,
    /// A tree line with an irregular top.
    Trees,
    /// Indoor walls with doors and a dado line.
    Hall,
    /// A wooden fence with bushes behind.
    Fence,
}

/// Where the drone starts (drone.md §3; the simulator core applies it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DroneStart {
    /// North (m).
    pub x: f64,
    /// East (m).
    pub y: f64,
    /// Height of the surface the drone stands on (m; e.g. 1.0 for a platform).
    pub z: f64,
    /// Heading, clockwise from north (degrees).
    pub yaw_deg: f64,
}

impl Default for DroneStart {
    fn default() -> Self {
        DroneStart {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            yaw_deg: 0.0,
        }
    }
}

/// Camera realism (issue 4 item 3). Mild noise, blur and auto-exposure are on by default;
/// the lens distortion is off by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Front camera focal length (px at 640x360; drone.md §3: 560).
    pub focal_px: f64,
    /// Bottom camera focal length (px at 320x240; 64° diagonal field of view → 320).
    pub bottom_focal_px: f64,
    /// Sensor noise standard deviation (8-bit grey levels); 0 = off.
    pub noise_sigma: f64,
    /// Exposure time (ms) that turns the drone's rotation into motion blur; 0 = no blur.
    pub exposure_ms: f64,
    /// Strength of the auto-exposure (0 = fixed exposure, 1 = full compensation).
    pub auto_exposure: f64,
    /// Mean luma the auto-exposure aims at (0–255).
    pub exposure_target: f64,
    /// Apply the radial lens distortion below.
    pub distortion: bool,
    /// Radial distortion k1 (public calibration of the real front camera).
    pub k1: f64,
    /// Radial distortion k2.
    pub k2: f64,
    /// Light walking motion of people (bob and stride sway).
    pub walking_motion: bool,
    /// H.264 bitrate of the video stream (kbit/s; the real drone uses 1000–4000).
    pub bitrate_kbps: u32,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            focal_px: 560.0,
            bottom_focal_px: 320.0,
            noise_sigma: 2.0,
            exposure_ms: 8.0,
            auto_exposure: 0.5,
            exposure_target: 115.0,
            distortion: false,
            k1: -0.5266,
            k2: 0.2744,
            walking_motion: true,
            bitrate_kbps: 2000,
        }
    }
}

/// Lighting over time and space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightingSpec {
    /// Global brightness and colour cast keyframes, linearly interpolated, held after the last.
    pub keys: Vec<LightKey>,
    /// Direction the sunlight comes from (degrees clockwise from north); shades box faces.
    pub sun_azimuth_deg: f64,
    /// Sunlit or shaded ground regions that also brighten or darken people inside them.
    pub regions: Vec<LightRegion>,
}

impl Default for LightingSpec {
    fn default() -> Self {
        LightingSpec {
            keys: vec![LightKey::default()],
            sun_azimuth_deg: 200.0,
            regions: Vec::new(),
        }
    }
}

/// One lighting keyframe.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightKey {
    /// Time (s of the simulated clock).
    pub t_s: f64,
    /// Global brightness multiplier (1 = as textured).
    pub brightness: f64,
    /// Colour cast as red, green, blue multipliers.
    pub cast: [f64; 3],
}

impl Default for LightKey {
    fn default() -> Self {
        LightKey {
            t_s: 0.0,
            brightness: 1.0,
            cast: [1.0, 1.0, 1.0],
        }
    }
}

/// A rectangular ground region in sun (factor > 1) or shade (factor < 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightRegion {
    /// Centre north (m).
    pub x: f64,
    /// Centre east (m).
    pub y: f64,
    /// Extent along the region's own axes (m).
    pub size_m: [f64; 2],
    /// Rotation of the region, clockwise from north (degrees).
    #[serde(default)]
    pub yaw_deg: f64,
    /// Brightness multiplier inside.
    pub factor: f64,
}

/// An occluder: an oriented box standing on the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OccluderSpec {
    /// What it is (sets the default material).
    pub kind: OccluderKind,
    /// Centre north (m).
    pub x: f64,
    /// Centre east (m).
    pub y: f64,
    /// Width (along the rotated east axis), depth (along the rotated north axis), height (m).
    pub size_m: [f64; 3],
    /// Rotation, clockwise from north (degrees).
    #[serde(default)]
    pub yaw_deg: f64,
    /// Surface texture; defaults by kind (wall → brick, pillar → concrete, box → cardboard).
    #[serde(default)]
    pub material: Option<Material>,
}

/// Kinds of occluder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OccluderKind {
    /// A thin, long wall.
    Wall,
    /// A pillar.
    Pillar,
    /// A box or crate.
    Box,
}

/// Procedural surface materials for occluders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Material {
    /// Grey concrete.
    Concrete,
    /// Red-brown brick courses.
    Brick,
    /// Wooden planks.
    Wood,
    /// Brown cardboard with tape.
    Cardboard,
    /// Plain painted white.
    White,
}

impl OccluderSpec {
    /// The material, or the kind's default.
    pub fn material(&self) -> Material {
        self.material.unwrap_or(match self.kind {
            OccluderKind::Wall => Material::Brick,
            OccluderKind::Pillar => Material::Concrete,
            OccluderKind::Box => Material::Cardboard,
        })
    }
}

/// Plain mission data for `pursuit mission` (issue 9), e.g. the search patrol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct MissionSpec {
    /// Patrol waypoints (north, east; m), flown in order.
    pub patrol: Vec<[f64; 2]>,
    /// Patrol altitude (m).
    pub altitude_m: Option<f64>,
}
