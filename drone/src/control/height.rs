//! The smoothed, clamped target-height update (drone.md §4.1).

use super::{ControlConfig, CHEST_RATIO};

/// The running estimate of the target's height H_T.
///
/// The source equation nudges H_T by where the chest appears vertically in the frame: when the
/// drone is above the assumed chest height but the chest still appears above the centre, the
/// person is taller than assumed (and the converse). It is applied at most once per
/// [`ControlConfig::height_update_period_ms`] so that frame-to-frame jitter does not feed back
/// into the heave set point, and clamped to `[target_height_min_m, target_height_max_m]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetHeight {
    height_m: f64,
    last_update_ms: Option<u64>,
}

impl TargetHeight {
    /// Starts from the configured default height (clamped).
    pub fn new(cfg: &ControlConfig) -> Self {
        Self {
            height_m: cfg
                .target_height_m
                .clamp(cfg.target_height_min_m, cfg.target_height_max_m),
            last_update_ms: None,
        }
    }

    /// The current H_T, m.
    pub fn height_m(&self) -> f64 {
        self.height_m
    }

    /// Applies the §4.1 update for the chest seen at row `t_y` of a frame `frame_h` tall with the
    /// drone at `alt_m`: δ = P_z − 0.691 H_T; if δ > 0 and T_y < h/2, H_T ← H_T + δ(½ − T_y/h);
    /// if δ < 0 and T_y > h/2, H_T ← H_T − δ(½ − T_y/h). Returns whether H_T was updated (not
    /// within the period of the last update, and the condition held).
    pub fn update(
        &mut self,
        cfg: &ControlConfig,
        now_ms: u64,
        alt_m: f64,
        t_y: f64,
        frame_h: f64,
    ) -> bool {
        if self
            .last_update_ms
            .is_some_and(|t| now_ms.saturating_sub(t) < cfg.height_update_period_ms)
        {
            return false;
        }
        let delta = alt_m - CHEST_RATIO * self.height_m;
        let rise = 0.5 - t_y / frame_h;
        let step = if delta > 0.0 && rise > 0.0 {
            delta * rise
        } else if delta < 0.0 && rise < 0.0 {
            -delta * rise
        } else {
            return false;
        };
        self.height_m =
            (self.height_m + step).clamp(cfg.target_height_min_m, cfg.target_height_max_m);
        self.last_update_ms = Some(now_ms);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taller_person_raises_the_estimate_by_hand() {
        let cfg = ControlConfig::default();
        let mut h = TargetHeight::new(&cfg);
        // P_z = 1.5, P_T = 0.69098 · 1.75 = 1.20922, δ = 0.29078; T_y = 90 of 360: ½ − ¼ = ¼.
        assert!(h.update(&cfg, 0, 1.5, 90.0, 360.0));
        let expected = 1.75 + (1.5 - CHEST_RATIO * 1.75) * 0.25;
        assert!((h.height_m() - expected).abs() < 1e-12, "{}", h.height_m());
    }

    #[test]
    fn shorter_person_lowers_the_estimate() {
        let cfg = ControlConfig::default();
        let mut h = TargetHeight::new(&cfg);
        // Drone below the chest, chest seen below the centre: δ = 1.0 − 1.20922 < 0,
        // ½ − 270/360 = −¼ → H_T ← 1.75 − (−0.20922)(−¼) = 1.6977.
        assert!(h.update(&cfg, 0, 1.0, 270.0, 360.0));
        assert!((h.height_m() - (1.75 - (1.0 - CHEST_RATIO * 1.75) * -0.25)).abs() < 1e-12);
        assert!(h.height_m() < 1.75);
    }

    #[test]
    fn no_update_when_the_view_is_consistent() {
        let cfg = ControlConfig::default();
        let mut h = TargetHeight::new(&cfg);
        // Drone above the chest and the chest seen below the centre: as expected, no change.
        assert!(!h.update(&cfg, 0, 1.5, 270.0, 360.0));
        assert!(!h.update(&cfg, 0, 1.0, 90.0, 360.0));
        assert_eq!(h.height_m(), 1.75);
    }

    #[test]
    fn at_most_once_a_second_and_clamped() {
        let cfg = ControlConfig::default();
        let mut h = TargetHeight::new(&cfg);
        assert!(h.update(&cfg, 1000, 5.0, 0.0, 360.0));
        assert_eq!(h.height_m(), 2.2, "clamped to the upper bound");
        assert!(
            !h.update(&cfg, 1999, 0.0, 360.0, 360.0),
            "within the period"
        );
        assert!(h.update(&cfg, 2000, 0.0, 360.0, 360.0));
        assert!(h.update(&cfg, 3000, 0.0, 360.0, 360.0));
        assert_eq!(h.height_m(), 1.2, "clamped to the lower bound");
    }
}
