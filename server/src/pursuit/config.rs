//! The pursuit loop's settings, one typed section per library (gcs.md §1.2 aggregation).

use pursuit_drone::autopilot::FlightConfig;
use pursuit_vision::acquire::AcquireConfig;
use pursuit_vision::ghd::GhdConfig;
use pursuit_vision::ttt::AdaptiveConfig;
use serde::{Deserialize, Serialize};

/// Every tunable of one mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PursuitConfig {
    /// While no target is locked, GHD acquisition runs on one frame in this many (vision is
    /// expensive: a GHD call costs ≈ 45 ms, one and a half frames of the ≈ 30 fps video,
    /// while tracking runs on every frame).
    pub acquire_every_frames: u32,
    /// A locked target missing for this many consecutive frames is searched for again by
    /// acquisition (every `acquire_every_frames`) while the tracker keeps searching too, so a
    /// person lost behind an occluder is re-acquired (drone.md §4.4 search mode).
    pub reacquire_after_lost_frames: u32,
    /// A tracker output below this combined probability P is a guess (TTT's `coast`
    /// windows fail the detection test, vision.md §3.1: P ≥ T₂ = 0.8): the tracker keeps
    /// following it, but the pilot counts the target as not seen and acquisition searches
    /// again, so the drone never chases a stale box (drone.md §4.7). `None`: trust every
    /// found box.
    pub chase_min_p: Option<f64>,
    /// While a target is tracked and seen, acquisition re-runs on one frame in this many,
    /// and a match overlapping the tracked box re-seeds the tracker at the match's size and
    /// k (vision.md §4: the matched region becomes the tracker's template). Why: in closed
    /// loop the person's size changes with the pursuit, and a tracker whose square does not
    /// follow it biases D = f · 0.276 H_T / h_T (drone.md §4.1) so the drone falls behind;
    /// the fresh match also pulls a drifting box back onto the person (the standby mission's
    /// distance error, `pursuit mission --scenario drone/scenarios/standby.toml`, is what it
    /// keeps down). `None`: never refresh.
    pub refresh_every_frames: Option<u32>,
    /// The refresh runs on a thread of its own (`pursuit::ghd_worker`): the loop hands it a
    /// copy of the frame and tracks on; the result is applied on a later tracked frame,
    /// moved by the track's motion since its frame. Why: a GHD call (≈ 45 ms on a live
    /// frame with the whole-frame face search of [`GhdConfig::cut_cnn_frames`]) on the
    /// loop's thread would hold back that frame's PCMD; `pursuit bench latency` gives the frame→PCMD figures.
    /// false: the refresh runs on the frame it falls due on, before its PCMD.
    pub refresh_async: bool,
    /// Acquisition while searching runs on the same GHD thread (`pursuit::ghd_worker`): the
    /// loop hands it a copy of one frame in `acquire_every_frames` and goes on; the acquired
    /// person is locked on in that frame and tracked into the current one. Why: as for the
    /// refresh, GHD on the loop's thread would hold back the PCMDs (and the video) while
    /// searching. false: acquisition runs on its frame, before its PCMD.
    pub acquire_async: bool,
    /// While a target is tracked, the people of the last GHD run (the acquisition that locked
    /// on, then each refresh) stay in the frame's candidates for this many frames after the
    /// result lands, so the user can tap another person to track without clearing the
    /// target first (gcs.md §2, tap to track). Why a short time: the boxes are where the
    /// people stood in GHD's frame (a frame or two older: a call takes ≈ 45 ms), and a
    /// person walking at a typical 1.4 m/s moves 0.7 m, more than a body width, in half a
    /// second (15 frames of the drone's ≈ 30 fps video, drone.md §1.3); the page keeps a box
    /// greyed and tappable for 2.5 s
    /// after its last report, and the core keeps it selectable for as long. 0: none while
    /// tracking.
    pub candidates_while_tracking_frames: u32,
    /// The range k = h_T / side of the tracked square (drone.md §4.0–4.1) is clamped to at
    /// acquisition. Why: the template is the largest square centred in the upper body, and
    /// by the body model the upper body is 0.276 H_T tall (drone.md §4.0) and about as wide
    /// (shoulders ≈ 0.25 H_T — an anthropometric estimate, not from the spec), so the square's side is the upper body's height or a little less and k
    /// lies near [1, 1.25]. GHD's upper-body box on a live 640x360 frame is noisier: in the
    /// standby mission it gave k ≈ 1.5 with the matched square already the upper body's
    /// height (truth), so D read 30 % short and the drone fell behind.
    pub k_range: [f64; 2],
    /// Human detector on live frames (vision.md §2): `ghd-cut-cnn` with MTCNN faces over the
    /// whole frame and the cut's colour models from its seeds alone
    /// ([`GhdConfig::cut_cnn_frames`], vision.md §4.1).
    pub ghd: GhdConfig,
    /// Human detector on the target's photo: `ghd-cut-cnn`, MTCNN faces over the whole
    /// photo (see `StationGhd` for why the two are separate settings).
    pub photo_ghd: GhdConfig,
    /// Acquisition test (vision.md §4): [`AcquireConfig::station`], the spec's test at nine
    /// scales, 8 colour bins a channel and a least colour overlap.
    pub acquire: AcquireConfig,
    /// The tracker, the adaptive TTT (vision.md §3.5): `ttt-adaptive-bgr` by default, the
    /// best benchmark variant (see `pursuit_vision::ttt::variants::closed_loop`).
    pub ttt: AdaptiveConfig,
    /// Flight logic (drone.md §4).
    pub flight: FlightConfig,
}

impl Default for PursuitConfig {
    fn default() -> Self {
        Self {
            acquire_every_frames: 5,
            reacquire_after_lost_frames: 30,
            chase_min_p: Some(0.8),
            refresh_every_frames: Some(30),
            refresh_async: true,
            acquire_async: true,
            candidates_while_tracking_frames: 15,
            k_range: [1.0, 1.25],
            ghd: GhdConfig::cut_cnn_frames(),
            photo_ghd: GhdConfig::cut_cnn(),
            acquire: AcquireConfig::station(),
            ttt: pursuit_vision::ttt::variants::closed_loop(),
            flight: FlightConfig::default(),
        }
    }
}
