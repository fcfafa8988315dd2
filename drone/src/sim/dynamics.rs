//! Rigid-body flight dynamics of the simulated quadrotor (drone.md §3 "Flight
//! dynamics"), stepped at a fixed 200 Hz on the simulated clock.
//!
//! Frames: world x = north, y = east, z = up (m); heading ψ clockwise from
//! north (drone.md §4.0). Body velocities: forward and right (navdata vy
//! positive = moving right, the convention shared with the link, INTERFACES.md).

use serde::{Deserialize, Serialize};

/// Internal physics step (drone.md §3: "~200 Hz internal step").
pub const STEP_S: f64 = 0.005;
/// Gravity, m/s².
const G: f64 = 9.81;

/// Physical tunables of the airframe and its on-board controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DynamicsConfig {
    /// Linear drag, 1/s. With the firmware default euler_angle_max 0.25 rad this
    /// gives a top speed g·tan(0.25)/0.835 ≈ 3 m/s at full tilt (drone.md §3).
    pub drag_per_s: f64,
    /// Time constant of the attitude loop (tilt follows the command), s.
    pub attitude_tau_s: f64,
    /// Time constant of the vertical-speed loop, s.
    pub vertical_tau_s: f64,
    /// Hover: time constant with which the optical-flow loop brakes the
    /// horizontal velocity to zero, s.
    pub hover_brake_tau_s: f64,
    /// Hover drift: standard deviation of the random horizontal acceleration,
    /// m/s² (drone.md §3 "small drift (configurable noise)"); 0 = perfect hold.
    pub hover_drift_mps2: f64,
}

impl Default for DynamicsConfig {
    fn default() -> Self {
        DynamicsConfig {
            drag_per_s: 0.835,
            attitude_tau_s: 0.12,
            vertical_tau_s: 0.2,
            hover_brake_tau_s: 0.4,
            hover_drift_mps2: 0.02,
        }
    }
}

/// What the on-board controller is asked to do during one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Setpoint {
    /// Target pitch, rad (negative = nose down = accelerate forward).
    pub pitch: f64,
    /// Target roll, rad (positive = right wing down = accelerate right).
    pub roll: f64,
    /// Target vertical speed, m/s (positive up).
    pub vz: f64,
    /// Target yaw rate, rad/s (positive clockwise).
    pub yaw_rate: f64,
    /// Hold position (hover): brake horizontal motion instead of tilting.
    pub hold: bool,
}

/// What pushes the airframe besides its own controller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// Random horizontal acceleration (north, east; m/s²) applied while holding
    /// (the hover drift of drone.md §3).
    pub drift: (f64, f64),
    /// Wind velocity (north, east; m/s): drag acts on the velocity relative to the
    /// air, so a hovering drone whose optical-flow loop brakes against it drifts
    /// downwind (issue 4 item 8 "wind drift").
    pub wind: (f64, f64),
}

/// State of the airframe.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Body {
    /// North, m.
    pub x: f64,
    /// East, m.
    pub y: f64,
    /// Altitude above the floor, m.
    pub z: f64,
    /// North velocity, m/s.
    pub vn: f64,
    /// East velocity, m/s.
    pub ve: f64,
    /// Vertical velocity, m/s (up).
    pub vz: f64,
    /// Heading, rad, clockwise from north.
    pub yaw: f64,
    /// Pitch, rad (nose up positive, as navdata θ).
    pub pitch: f64,
    /// Roll, rad (right wing down positive, as navdata φ).
    pub roll: f64,
}

impl Body {
    /// Velocity in the body frame: (forward, right), m/s.
    pub fn body_velocity(&self) -> (f64, f64) {
        let (s, c) = self.yaw.sin_cos();
        (c * self.vn + s * self.ve, -s * self.vn + c * self.ve)
    }

    /// Advance one fixed step. `max_tilt` bounds the hover brake; `floor` is the
    /// height the drone rests on; `env` is the drift and wind.
    pub fn step(
        &mut self,
        sp: &Setpoint,
        cfg: &DynamicsConfig,
        max_tilt: f64,
        floor: f64,
        env: Disturbance,
    ) {
        let dt = STEP_S;
        let (pitch_sp, roll_sp) = if sp.hold {
            self.brake_attitude(cfg, max_tilt)
        } else {
            (sp.pitch, sp.roll)
        };
        let a = (dt / cfg.attitude_tau_s.max(dt)).min(1.0);
        self.pitch += (pitch_sp - self.pitch) * a;
        self.roll += (roll_sp - self.roll) * a;
        // Tilt → horizontal acceleration in the body frame, then to north/east.
        let fwd = G * (-self.pitch).tan();
        let right = G * self.roll.tan();
        let (s, c) = self.yaw.sin_cos();
        let (mut an, mut ae) = (c * fwd - s * right, s * fwd + c * right);
        if sp.hold {
            an += env.drift.0;
            ae += env.drift.1;
        }
        self.vn += (an - cfg.drag_per_s * (self.vn - env.wind.0)) * dt;
        self.ve += (ae - cfg.drag_per_s * (self.ve - env.wind.1)) * dt;
        let b = (dt / cfg.vertical_tau_s.max(dt)).min(1.0);
        self.vz += (sp.vz - self.vz) * b;
        self.x += self.vn * dt;
        self.y += self.ve * dt;
        self.z += self.vz * dt;
        if self.z <= floor {
            self.z = floor;
            self.vz = self.vz.max(0.0);
        }
        self.yaw = wrap_pi(self.yaw + sp.yaw_rate * dt);
    }

    /// Attitude that brakes the horizontal velocity with time constant
    /// `hover_brake_tau_s` (inverse of the tilt → acceleration map), bounded.
    fn brake_attitude(&self, cfg: &DynamicsConfig, max_tilt: f64) -> (f64, f64) {
        let (fwd, right) = self.body_velocity();
        let tau = cfg.hover_brake_tau_s.max(STEP_S);
        let pitch = (fwd / tau / G).atan().clamp(-max_tilt, max_tilt);
        let roll = (-right / tau / G).atan().clamp(-max_tilt, max_tilt);
        (pitch, roll)
    }

    /// Sit on the floor with motors off: no motion, level.
    pub fn rest(&mut self, floor: f64) {
        *self = Body {
            x: self.x,
            y: self.y,
            z: floor,
            yaw: self.yaw,
            ..Body::default()
        };
    }
}

/// Wrap an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + std::f64::consts::TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fly(sp: Setpoint, seconds: f64) -> Body {
        let mut b = Body {
            z: 1.0,
            ..Body::default()
        };
        for _ in 0..(seconds / STEP_S) as usize {
            b.step(
                &sp,
                &DynamicsConfig::default(),
                0.25,
                0.0,
                Disturbance::default(),
            );
        }
        b
    }

    #[test]
    fn full_forward_tilt_reaches_about_three_metres_per_second() {
        let b = fly(
            Setpoint {
                pitch: -0.25,
                ..Setpoint::default()
            },
            10.0,
        );
        let (fwd, right) = b.body_velocity();
        assert!((fwd - 3.0).abs() < 0.15, "top speed {fwd}");
        assert!(right.abs() < 1e-9);
        assert!(b.x > 20.0 && b.y.abs() < 1e-9);
    }

    #[test]
    fn roll_right_moves_east_when_heading_north() {
        let b = fly(
            Setpoint {
                roll: 0.1,
                ..Setpoint::default()
            },
            2.0,
        );
        assert!(b.y > 0.5 && b.body_velocity().1 > 0.0);
    }

    #[test]
    fn heading_east_forward_moves_east() {
        let mut b = Body {
            z: 1.0,
            yaw: std::f64::consts::FRAC_PI_2,
            ..Body::default()
        };
        for _ in 0..400 {
            b.step(
                &Setpoint {
                    pitch: -0.2,
                    ..Setpoint::default()
                },
                &DynamicsConfig::default(),
                0.25,
                0.0,
                Disturbance::default(),
            );
        }
        assert!(b.y > 1.0 && b.x.abs() < 1e-6);
    }

    #[test]
    fn wind_pushes_a_holding_drone_downwind() {
        let hold = Setpoint {
            hold: true,
            ..Setpoint::default()
        };
        let env = Disturbance {
            wind: (-4.0, 0.0), // 4 m/s from the north
            ..Disturbance::default()
        };
        let mut b = Body {
            z: 1.0,
            ..Body::default()
        };
        for _ in 0..2000 {
            b.step(&hold, &DynamicsConfig::default(), 0.25, 0.0, env);
        }
        // 10 s: the brake loop holds the drone to a fraction of the wind speed.
        assert!(b.x < -2.0 && b.y.abs() < 1e-9, "{b:?}");
        assert!(b.vn < 0.0 && b.vn > -4.0);
    }

    #[test]
    fn hold_brakes_to_a_stop() {
        let mut b = Body {
            z: 1.0,
            vn: 2.0,
            ve: -1.0,
            ..Body::default()
        };
        for _ in 0..1000 {
            b.step(
                &Setpoint {
                    hold: true,
                    ..Setpoint::default()
                },
                &DynamicsConfig::default(),
                0.25,
                0.0,
                Disturbance::default(),
            );
        }
        assert!(b.vn.abs() < 0.05 && b.ve.abs() < 0.05, "{b:?}");
    }

    #[test]
    fn floor_stops_descent_and_yaw_wraps() {
        let b = fly(
            Setpoint {
                vz: -1.0,
                yaw_rate: 1.0,
                ..Setpoint::default()
            },
            4.0,
        );
        assert_eq!(b.z, 0.0);
        assert!(b.yaw > -std::f64::consts::PI && b.yaw <= std::f64::consts::PI);
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }
}
