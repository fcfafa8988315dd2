//! The pursuit law: heave → yaw → surge (drone.md §4.1).

use super::{ControlConfig, Motion, CHEST_RATIO, KNEE_UP_RATIO, UPPER_BODY_RATIO};

/// What the tracker sees of the target in one frame (symbols of drone.md §4.0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetObservation {
    /// T_x: centre of the target's upper body, px from the left.
    pub cx: f64,
    /// T_y: centre of the target's upper body, px from the top.
    pub cy: f64,
    /// h_T: height of the upper body in px (= k · side of the tracked square, k recorded at
    /// acquisition from the GHD upper-body box).
    pub h_px: f64,
    /// w: frame width, px.
    pub frame_w: f64,
    /// h: frame height, px.
    pub frame_h: f64,
}

/// The law's output and its intermediate terms (for the HUD, telemetry and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PursuitTerms {
    /// V_z ∈ [−½, ½].
    pub v_z: f64,
    /// R_γ ∈ [−½, ½].
    pub r_gamma: f64,
    /// s = clamp((D − C)/C, −1, 1).
    pub s: f64,
    /// D, distance to the target, m.
    pub distance_m: f64,
    /// C, clearance to keep, m.
    pub clearance_m: f64,
    /// u_z, u_γ, u_x.
    pub motion: Motion,
}

/// D = f · 0.276 H_T / h_T (§4.1): the upper body is 0.276 H_T tall. `None` when h_T is not a
/// positive size (no valid observation).
pub fn distance_m(focal_px: f64, target_height_m: f64, h_px: f64) -> Option<f64> {
    (h_px > 0.0 && h_px.is_finite()).then(|| focal_px * UPPER_BODY_RATIO * target_height_m / h_px)
}

/// C = H_T / (2 tan(ε_y/2)) · (2φ+1)/(3φ+1) with ε_y = 2 atan(h/2f) (§4.0, §4.1): the distance
/// at which the person from the knee up fills the frame height.
pub fn clearance_m(focal_px: f64, frame_h: f64, target_height_m: f64) -> f64 {
    let half_tan = frame_h / (2.0 * focal_px); // tan(ε_y / 2)
    target_height_m / (2.0 * half_tan) * KNEE_UP_RATIO
}

/// The pursuit law of §4.1 for a target seen in the frame, the drone at altitude `alt_m` (P_z)
/// and the target `target_height_m` (H_T) tall.
///
/// Heave: V_z = (P_T − min(P_z, 2P_T)) / (2P_T), u_z = 2V_z, P_T = 0.691 H_T.
/// Yaw: R_γ = 2 (2T_x/w − 1)(½ − |V_z|)², u_γ = 2R_γ (target right of centre → clockwise).
/// Surge (**reconstructed**, §4.1): u_x = 16 (½ − |R_γ|)² (½ − |V_z|)² · s,
/// s = clamp((D − C)/C, −1, 1) — zero while altitude or heading are far off, full when aligned
/// and far, negative when too close. An observation with no valid size gives s = 0 (no surge).
pub fn pursue(
    cfg: &ControlConfig,
    seen: &TargetObservation,
    alt_m: f64,
    target_height_m: f64,
) -> PursuitTerms {
    let p_t = CHEST_RATIO * target_height_m;
    let v_z = ((p_t - alt_m.min(2.0 * p_t)) / (2.0 * p_t)).clamp(-0.5, 0.5);
    let heave_slack = (0.5 - v_z.abs()).powi(2);
    let offset = (2.0 * seen.cx / seen.frame_w - 1.0).clamp(-1.0, 1.0);
    let r_gamma = 2.0 * offset * heave_slack;
    let clearance = clearance_m(cfg.focal_px, seen.frame_h, target_height_m);
    let distance = distance_m(cfg.focal_px, target_height_m, seen.h_px);
    let s = distance.map_or(0.0, |d| ((d - clearance) / clearance).clamp(-1.0, 1.0));
    let u_x = 16.0 * (0.5 - r_gamma.abs()).powi(2) * heave_slack * s;
    PursuitTerms {
        v_z,
        r_gamma,
        s,
        distance_m: distance.unwrap_or(f64::NAN),
        clearance_m: clearance,
        motion: Motion {
            u_z: 2.0 * v_z,
            u_gamma: 2.0 * r_gamma,
            u_x,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: f64 = 640.0;
    const H: f64 = 360.0;
    const HT: f64 = 1.75;

    fn cfg() -> ControlConfig {
        ControlConfig::default()
    }

    /// The chest height P_T of a 1.75 m person.
    fn p_t() -> f64 {
        CHEST_RATIO * HT
    }

    /// h_T in px that puts the target at distance `d` (inverse of D = f·0.276·H_T/h_T).
    fn h_at(d: f64) -> f64 {
        560.0 * UPPER_BODY_RATIO * HT / d
    }

    fn seen(cx: f64, h_px: f64) -> TargetObservation {
        TargetObservation {
            cx,
            cy: H / 2.0,
            h_px,
            frame_w: W,
            frame_h: H,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn distance_and_clearance_by_hand() {
        // D = 560 · 0.27639 · 1.75 / 100 = 2.7086 m.
        let d = distance_m(560.0, HT, 100.0).unwrap();
        assert!((d - 2.7086).abs() < 1e-3, "{d}");
        assert_eq!(distance_m(560.0, HT, 0.0), None);
        // tan(ε_y/2) = 360/1120; C = 1.75 / (2 · 0.32143) · 0.72361 = 1.9699 m.
        let c = clearance_m(560.0, H, HT);
        assert!((c - 1.9699).abs() < 1e-3, "{c}");
    }

    #[test]
    fn centred_at_desired_altitude_and_clearance_is_all_zero() {
        let c = clearance_m(560.0, H, HT);
        let t = pursue(&cfg(), &seen(W / 2.0, h_at(c)), p_t(), HT);
        assert!(close(t.motion.u_z, 0.0) && close(t.motion.u_gamma, 0.0));
        assert!(t.motion.u_x.abs() < 1e-9, "{:?}", t);
    }

    #[test]
    fn saturated_heave_suppresses_yaw_and_surge() {
        // Far too high (P_z ≥ 2 P_T): V_z = −½, u_z = −1; target far right and far away.
        let t = pursue(&cfg(), &seen(W, h_at(10.0)), 3.0 * p_t(), HT);
        assert!(close(t.v_z, -0.5) && close(t.motion.u_z, -1.0));
        assert!(close(t.motion.u_gamma, 0.0) && close(t.motion.u_x, 0.0));
        // On the ground (P_z = 0): V_z = ½, u_z = 1.
        let t = pursue(&cfg(), &seen(0.0, h_at(10.0)), 0.0, HT);
        assert!(close(t.motion.u_z, 1.0));
        assert!(close(t.motion.u_gamma, 0.0) && close(t.motion.u_x, 0.0));
    }

    #[test]
    fn half_heave_error_by_hand() {
        // P_z = 1.5 P_T: V_z = (P_T − 1.5P_T)/(2P_T) = −¼; target at 3/4 width: 2T_x/w − 1 = ½,
        // R_γ = 2 · ½ · (¼)² = 1/16; far (s = 1): u_x = 16 (7/16)² (¼)² = 49/256.
        let t = pursue(&cfg(), &seen(0.75 * W, h_at(100.0)), 1.5 * p_t(), HT);
        assert!(close(t.motion.u_z, -0.5));
        assert!(close(t.r_gamma, 1.0 / 16.0) && close(t.motion.u_gamma, 1.0 / 8.0));
        assert!(close(t.s, 1.0));
        assert!(close(t.motion.u_x, 49.0 / 256.0), "{}", t.motion.u_x);
    }

    #[test]
    fn heading_error_suppresses_surge() {
        // At the right edge at the right altitude: R_γ = 2 · 1 · ¼ = ½ → u_γ = 1, u_x = 0.
        let t = pursue(&cfg(), &seen(W, h_at(100.0)), p_t(), HT);
        assert!(close(t.motion.u_gamma, 1.0) && close(t.motion.u_x, 0.0));
        // Left edge: anticlockwise.
        let t = pursue(&cfg(), &seen(0.0, h_at(100.0)), p_t(), HT);
        assert!(close(t.motion.u_gamma, -1.0) && close(t.motion.u_x, 0.0));
        // Half way to the edge: R_γ = ¼, u_x = 16 (¼)² (½)² · 1 = ¼.
        let t = pursue(&cfg(), &seen(0.75 * W, h_at(100.0)), p_t(), HT);
        assert!(close(t.motion.u_gamma, 0.5) && close(t.motion.u_x, 0.25));
    }

    #[test]
    fn too_close_backs_off_and_far_goes_full() {
        let c = clearance_m(560.0, H, HT);
        let t = pursue(&cfg(), &seen(W / 2.0, h_at(c / 2.0)), p_t(), HT);
        assert!(close(t.s, -0.5) && close(t.motion.u_x, -0.5), "{t:?}");
        let t = pursue(&cfg(), &seen(W / 2.0, h_at(c / 10.0)), p_t(), HT);
        assert!(close(t.motion.u_x, -0.9));
        let t = pursue(&cfg(), &seen(W / 2.0, h_at(1.5 * c)), p_t(), HT);
        assert!(close(t.motion.u_x, 0.5));
        let t = pursue(&cfg(), &seen(W / 2.0, h_at(5.0 * c)), p_t(), HT);
        assert!(close(t.motion.u_x, 1.0), "capped at s = 1");
    }

    #[test]
    fn invalid_size_gives_no_surge() {
        let t = pursue(&cfg(), &seen(W / 2.0, 0.0), p_t(), HT);
        assert_eq!(t.motion.u_x, 0.0);
        assert!(t.distance_m.is_nan());
    }

    proptest::proptest! {
        #[test]
        fn outputs_stay_in_range(cx in -100.0..800.0f64, h in 0.0..400.0f64,
                                 alt in -1.0..10.0f64, ht in 1.2..2.2f64) {
            let t = pursue(&cfg(), &seen(cx, h), alt, ht);
            for u in [t.motion.u_z, t.motion.u_gamma, t.motion.u_x] {
                proptest::prop_assert!((-1.0..=1.0).contains(&u), "{t:?}");
            }
            let p = t.motion.to_pcmd(&cfg());
            proptest::prop_assert!(p.gaz.abs() <= 0.5 && p.yaw.abs() <= 0.5 && p.pitch.abs() <= 0.25);
        }
    }
}
