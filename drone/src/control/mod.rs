//! The pursuit control law and map navigation (drone.md §4.1, §4.3), pure and synchronous.
//!
//! Every output is a [`Motion`]: heave u_z, yaw u_γ and surge u_x in [−1, 1], each a fraction of
//! the autopilot cap; [`Motion::to_pcmd`] turns it into the PCMD values the link sends, because
//! the drone itself is configured with the (larger) manual maxima (§4.1).
//!
//! ```
//! use pursuit_drone::control::{pursue, ControlConfig, TargetObservation};
//!
//! let cfg = ControlConfig::default();
//! // A 1.75 m person, upper body centred in a 640x360 frame, 112 px tall: at f = 560 px,
//! // D = 560 · 0.276 · 1.75 / 112 ≈ 2.42 m, farther than the clearance C ≈ 1.97 m.
//! let seen = TargetObservation { cx: 320.0, cy: 180.0, h_px: 112.0, frame_w: 640.0, frame_h: 360.0 };
//! let terms = pursue(&cfg, &seen, 1.209, 1.75);
//! assert!(terms.motion.u_z.abs() < 1e-3, "at chest height: no heave");
//! assert_eq!(terms.motion.u_gamma, 0.0, "centred: no yaw");
//! let s = (terms.distance_m - terms.clearance_m) / terms.clearance_m;
//! assert!((terms.motion.u_x - s).abs() < 1e-3, "aligned: surge = s = (D − C)/C");
//! let pcmd = terms.motion.to_pcmd(&cfg);
//! assert!(pcmd.pitch < 0.0, "forward is negative pitch");
//! assert!((pcmd.pitch + terms.motion.u_x as f32 * 0.25).abs() < 1e-6, "0.75 m/s cap of 3 m/s");
//! ```

mod config;
mod height;
mod inputs;
mod navigate;
mod pursuit;

pub use config::ControlConfig;
pub use height::TargetHeight;
pub use inputs::FlightInputs;
pub use navigate::{navigate, wrap_deg, Navigation};
pub use pursuit::{clearance_m, distance_m, pursue, PursuitTerms, TargetObservation};

use serde::{Deserialize, Serialize};

/// The golden ratio φ (docs/architecture.md).
pub const PHI: f64 = 1.618_033_988_7;

/// Upper body height as a fraction of the person's height: φ/(3φ+1) ≈ 0.276 (§4.0).
pub const UPPER_BODY_RATIO: f64 = PHI / (3.0 * PHI + 1.0);

/// Height of the centre of the upper body (chest) as a fraction of the person's height:
/// (5/2)·φ/(3φ+1) ≈ 0.691 (§4.0). The desired altitude P_T of §4.1.
pub const CHEST_RATIO: f64 = 2.5 * UPPER_BODY_RATIO;

/// Fraction of the person (from the knee up) that must stay in view: (2φ+1)/(3φ+1) (§4.1 C).
pub const KNEE_UP_RATIO: f64 = (2.0 * PHI + 1.0) / (3.0 * PHI + 1.0);

/// Heave, yaw and surge, each in [−1, 1] as a fraction of the autopilot cap (§4.1). Serialised
/// as the telemetry `motion` object (gcs.md §1.1).
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Motion {
    /// Heave (positive = up).
    pub u_z: f64,
    /// Yaw (positive = clockwise).
    pub u_gamma: f64,
    /// Surge (positive = forward).
    pub u_x: f64,
}

impl Motion {
    /// No motion.
    pub const ZERO: Self = Self {
        u_z: 0.0,
        u_gamma: 0.0,
        u_x: 0.0,
    };

    /// The PCMD values for this motion (§4.1): the drone runs with the manual maxima, so the
    /// autopilot caps scale each axis: gaz = u_z · 0.5/1.0, yaw = u_γ · 60/120,
    /// pitch = −u_x · 0.75/3.0 (negative pitch = forward), roll = 0. Inputs are clamped to
    /// [−1, 1] first, so the caps always hold.
    pub fn to_pcmd(&self, cfg: &ControlConfig) -> Pcmd {
        let scale = |u: f64, cap: f64, max: f64| (u.clamp(-1.0, 1.0) * cap / max) as f32;
        Pcmd {
            roll: 0.0,
            pitch: -scale(self.u_x, cfg.surge_cap_mps, cfg.drone_max_speed_mps),
            gaz: scale(self.u_z, cfg.heave_cap_mps, cfg.drone_max_vz_mps),
            yaw: scale(self.u_gamma, cfg.yaw_cap_dps, cfg.drone_max_yaw_dps),
        }
    }
}

/// The four PCMD values (drone.md §1.1), each in [−1, 1] of the drone's configured maximum:
/// roll positive = right, pitch negative = forward, gaz positive = up, yaw positive = clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pcmd {
    /// Fraction of max tilt, positive = right.
    pub roll: f32,
    /// Fraction of max tilt, negative = nose down = forward.
    pub pitch: f32,
    /// Fraction of max vertical speed, positive = up.
    pub gaz: f32,
    /// Fraction of max yaw rate, positive = clockwise.
    pub yaw: f32,
}

impl Pcmd {
    /// All zero (still a "move" PCMD; a hover is PCMD flag 0, chosen by the caller).
    pub const ZERO: Self = Self {
        roll: 0.0,
        pitch: 0.0,
        gaz: 0.0,
        yaw: 0.0,
    };

    /// Each value clamped to [−1, 1].
    pub fn clamped(self) -> Self {
        let c = |v: f32| v.clamp(-1.0, 1.0);
        Self {
            roll: c(self.roll),
            pitch: c(self.pitch),
            gaz: c(self.gaz),
            yaw: c(self.yaw),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_ratios_match_the_spec_values() {
        assert!((UPPER_BODY_RATIO - 0.276).abs() < 5e-4);
        assert!((CHEST_RATIO - 0.691).abs() < 5e-4);
        assert!((KNEE_UP_RATIO - 0.7236).abs() < 5e-4);
    }

    #[test]
    fn pcmd_conventions_and_caps() {
        let cfg = ControlConfig::default();
        let full = Motion {
            u_z: 1.0,
            u_gamma: 1.0,
            u_x: 1.0,
        }
        .to_pcmd(&cfg);
        // Up = +gaz, clockwise = +yaw, forward = −pitch; caps 0.5/1.0, 60/120, 0.75/3.0.
        assert_eq!(
            full,
            Pcmd {
                roll: 0.0,
                pitch: -0.25,
                gaz: 0.5,
                yaw: 0.5
            }
        );
        let back = Motion {
            u_z: -1.0,
            u_gamma: -1.0,
            u_x: -1.0,
        }
        .to_pcmd(&cfg);
        assert_eq!(
            back,
            Pcmd {
                roll: 0.0,
                pitch: 0.25,
                gaz: -0.5,
                yaw: -0.5
            }
        );
        let beyond = Motion {
            u_z: 7.0,
            u_gamma: -9.0,
            u_x: 3.0,
        }
        .to_pcmd(&cfg);
        assert_eq!(beyond, full.with_yaw(-0.5));
        assert_eq!(Motion::ZERO.to_pcmd(&cfg), Pcmd::ZERO);
    }

    impl Pcmd {
        fn with_yaw(self, yaw: f32) -> Self {
            Self { yaw, ..self }
        }
    }
}
