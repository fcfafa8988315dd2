//! The flight state machine, battery and input handling of the simulated drone
//! (drone.md §1.1 REF/PCMD semantics, §1.2 ctrl_state values, §3 behaviour).

use super::dynamics::{Body, Disturbance, DynamicsConfig, Setpoint, STEP_S};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Take-off ends this close to the hover height, m.
const TAKEOFF_TOLERANCE_M: f64 = 0.03;

/// Flight tunables; the `control:*` ones start at the firmware defaults and are
/// changed at run time by AT*CONFIG (drone.md §1.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FlightConfig {
    /// `control:euler_angle_max`, rad: tilt at PCMD ±1 (firmware default 0.25).
    pub euler_angle_max: f64,
    /// `control:control_vz_max`, mm/s: vertical speed at gaz ±1 (default 700).
    pub control_vz_max: f64,
    /// `control:control_yaw`, rad/s: yaw rate at yaw ±1 (default 1.75).
    pub control_yaw: f64,
    /// `control:altitude_max`, mm (default 3000).
    pub altitude_max: f64,
    /// Hover height reached by take-off, m (drone.md §3: "climbs to ~1 m").
    pub takeoff_altitude_m: f64,
    /// Climb speed during take-off, m/s.
    pub takeoff_speed: f64,
    /// Descent speed while landing, m/s.
    pub landing_speed: f64,
    /// Battery at start, %.
    pub battery_start_pct: f64,
    /// Flight time from 100 % to 0 %, s (drone.md §3: "drains over ~12 min of flight").
    pub battery_flight_s: f64,
    /// Drain while landed, as a fraction of the flight drain (electronics only).
    pub battery_idle_fraction: f64,
    /// Half the side of the square surface a drone starting above the ground stands on
    /// (a 1 m table by default, drone.md §4.4 sentry), m. Over it the ultrasound measures
    /// from its top; beyond it, from the ground, so a drone leaving the table sees its
    /// altitude jump by the table's height, as the real one does.
    pub platform_half_side_m: f64,
    /// Airframe dynamics.
    pub dynamics: DynamicsConfig,
}

impl Default for FlightConfig {
    fn default() -> Self {
        FlightConfig {
            euler_angle_max: 0.25,
            control_vz_max: 700.0,
            control_yaw: 1.75,
            altitude_max: 3000.0,
            takeoff_altitude_m: 1.0,
            takeoff_speed: 0.8,
            landing_speed: 0.5,
            battery_start_pct: 100.0,
            battery_flight_s: 720.0,
            battery_idle_fraction: 0.05,
            platform_half_side_m: 0.5,
            dynamics: DynamicsConfig::default(),
        }
    }
}

/// Flight phase; maps to navdata ctrl_state major (drone.md §1.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Phase {
    /// On the ground, motors off (major 2).
    Landed,
    /// Climbing to the take-off altitude (major 6).
    TakingOff,
    /// Flying: holding position (major 4) or following PCMD (major 3).
    Airborne,
    /// Descending to land (major 8).
    Landing,
}

/// A PCMD set point as fractions in [−1, 1] (drone.md §1.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pcmd {
    /// Fraction of max tilt, positive = right.
    pub roll: f32,
    /// Fraction of max tilt, negative = forward.
    pub pitch: f32,
    /// Fraction of max vertical speed, positive = up.
    pub gaz: f32,
    /// Fraction of max yaw rate, positive = clockwise.
    pub yaw: f32,
}

/// Flight state: phase, body, battery, latest inputs.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Tunables (partly changed by AT*CONFIG).
    pub cfg: FlightConfig,
    /// The airframe.
    pub body: Body,
    /// Current phase.
    pub phase: Phase,
    /// Emergency state (REF bit 8 toggle, drone.md §1.1): motors cut.
    pub emergency: bool,
    /// Battery, %.
    pub battery_pct: f64,
    /// Lost communication (> 2 s without commands): hover, minor 8.
    pub lost_com: bool,
    /// Progressive command in force (PCMD flag bit 0), `None` = hover.
    pub pcmd: Option<Pcmd>,
    /// Wind velocity (north, east; m/s), set by the fault script (issue 4 item 8).
    pub wind: (f64, f64),
    /// Battery drain while flying (%/min) set by a fault; `None` = `battery_flight_s`.
    pub drain_pct_per_min: Option<f64>,
    /// The start surface: (north, east, height) of the centre of its top, m.
    platform: (f64, f64, f64),
    last_ref_bit8: bool,
    rng: ChaCha8Rng,
    drift: (f64, f64),
}

impl Flight {
    /// A landed drone at `body`'s position, resting on `body.z` (a platform).
    pub fn new(cfg: FlightConfig, body: Body, rng: ChaCha8Rng) -> Self {
        Flight {
            cfg,
            battery_pct: cfg.battery_start_pct.clamp(0.0, 100.0),
            body,
            phase: Phase::Landed,
            emergency: false,
            lost_com: false,
            pcmd: None,
            wind: (0.0, 0.0),
            drain_pct_per_min: None,
            platform: (body.x, body.y, body.z.max(0.0)),
            last_ref_bit8: false,
            rng,
            drift: (0.0, 0.0),
        }
    }

    /// Apply AT*REF bits: bit 9 level (take off / land), bit 8 emergency toggle
    /// on its 0→1 edge (drone.md §1.1).
    pub fn apply_ref(&mut self, bits: u32) {
        let bit8 = bits & (1 << 8) != 0;
        if bit8 && !self.last_ref_bit8 {
            self.toggle_emergency();
        }
        self.last_ref_bit8 = bit8;
        let fly = bits & (1 << 9) != 0;
        match (fly, self.phase) {
            (true, Phase::Landed) if !self.emergency && self.battery_pct > 0.0 => {
                self.phase = Phase::TakingOff
            }
            (false, Phase::TakingOff | Phase::Airborne) => self.phase = Phase::Landing,
            _ => {}
        }
    }

    fn toggle_emergency(&mut self) {
        self.emergency = !self.emergency;
        if self.emergency {
            self.phase = Phase::Landed;
            self.pcmd = None;
        }
    }

    /// Apply AT*PCMD: `None` = hover (flag bit 0 clear).
    pub fn apply_pcmd(&mut self, pcmd: Option<Pcmd>) {
        self.pcmd = pcmd.map(|p| Pcmd {
            roll: clamp_unit(p.roll),
            pitch: clamp_unit(p.pitch),
            gaz: clamp_unit(p.gaz),
            yaw: clamp_unit(p.yaw),
        });
    }

    /// Enter or leave lost-communication hover (drone.md §3: never flies away).
    pub fn set_lost_com(&mut self, lost: bool) {
        if lost && !self.lost_com {
            self.pcmd = None;
        }
        self.lost_com = lost;
    }

    /// Advance one physics step.
    pub fn step(&mut self) {
        self.drain_battery();
        if self.emergency || self.phase == Phase::Landed {
            self.fall_or_rest();
            return;
        }
        let sp = self.setpoint();
        self.update_drift();
        let tilt = self.cfg.euler_angle_max;
        let env = Disturbance {
            drift: self.drift,
            wind: self.wind,
        };
        self.body
            .step(&sp, &self.cfg.dynamics, tilt, self.floor(), env);
        self.advance_phase();
    }

    fn fall_or_rest(&mut self) {
        if self.body.z > self.floor() + 1e-3 {
            // Motors cut: free fall onto the floor.
            self.body.vz -= 9.81 * STEP_S;
            self.body.z = (self.body.z + self.body.vz * STEP_S).max(self.floor());
        } else {
            self.body.rest(self.floor());
        }
    }

    fn setpoint(&self) -> Setpoint {
        let tilt = self.cfg.euler_angle_max;
        let vz_max = self.cfg.control_vz_max / 1000.0;
        match self.phase {
            Phase::TakingOff => {
                // Slow down on approach so the climb does not overshoot the hover height.
                let left = self.floor() + self.cfg.takeoff_altitude_m - self.body.z;
                Setpoint {
                    vz: (left * 3.0).clamp(0.1, self.cfg.takeoff_speed),
                    hold: true,
                    ..Setpoint::default()
                }
            }
            Phase::Landing => Setpoint {
                vz: -self.cfg.landing_speed,
                hold: true,
                ..Setpoint::default()
            },
            _ => match self.pcmd.filter(|_| !self.lost_com) {
                Some(p) => Setpoint {
                    pitch: f64::from(p.pitch) * tilt,
                    roll: f64::from(p.roll) * tilt,
                    vz: self.limit_climb(f64::from(p.gaz) * vz_max),
                    yaw_rate: f64::from(p.yaw) * self.cfg.control_yaw,
                    hold: false,
                },
                None => Setpoint {
                    vz: self.limit_climb(0.0),
                    hold: true,
                    ..Setpoint::default()
                },
            },
        }
    }

    /// Keep the altitude ≤ `altitude_max` and at least 0.2 m above the floor while flying.
    fn limit_climb(&self, vz: f64) -> f64 {
        let max = self.floor() + self.cfg.altitude_max / 1000.0;
        let min = self.floor() + 0.2;
        if self.body.z >= max {
            vz.min((max - self.body.z) * 2.0)
        } else if self.body.z <= min {
            vz.max((min - self.body.z) * 2.0)
        } else {
            vz
        }
    }

    fn advance_phase(&mut self) {
        match self.phase {
            Phase::TakingOff
                if self.body.z
                    >= self.floor() + self.cfg.takeoff_altitude_m - TAKEOFF_TOLERANCE_M =>
            {
                self.phase = Phase::Airborne;
            }
            Phase::Landing if self.body.z <= self.floor() + 1e-3 => {
                self.phase = Phase::Landed;
                self.body.rest(self.floor());
            }
            Phase::Airborne if self.battery_pct <= 0.0 => self.phase = Phase::Landing,
            _ => {}
        }
    }

    fn update_drift(&mut self) {
        let sigma = self.cfg.dynamics.hover_drift_mps2;
        if sigma > 0.0 {
            // A slowly wandering random acceleration (first-order filtered noise).
            let k = STEP_S / 2.0;
            let (n, e): (f64, f64) = (self.rng.gen_range(-1.0..1.0), self.rng.gen_range(-1.0..1.0));
            self.drift.0 += (n * sigma * 1.7 - self.drift.0) * k;
            self.drift.1 += (e * sigma * 1.7 - self.drift.1) * k;
        }
    }

    fn drain_battery(&mut self) {
        let flying = !self.emergency && self.phase != Phase::Landed;
        let rate = self
            .drain_pct_per_min
            .map_or(100.0 / self.cfg.battery_flight_s.max(1.0), |r| r / 60.0);
        let rate = if flying {
            rate
        } else {
            rate * self.cfg.battery_idle_fraction
        };
        self.battery_pct = (self.battery_pct - rate * STEP_S).max(0.0);
    }

    /// Navdata ctrl_state (major, minor) (drone.md §1.2).
    pub fn ctrl_state(&self) -> (u16, u16) {
        match self.phase {
            _ if self.emergency => (
                if self.body.z > self.floor() + 1e-3 {
                    0
                } else {
                    2
                },
                0,
            ),
            Phase::Landed => (2, 0),
            Phase::TakingOff => (6, 0),
            Phase::Landing => (8, 0),
            Phase::Airborne if self.lost_com => (4, 8),
            Phase::Airborne if self.pcmd.is_some() => (3, 0),
            Phase::Airborne => (4, 0),
        }
    }

    /// Whether the drone is in the air (state bit 0).
    pub fn flying(&self) -> bool {
        !self.emergency && self.phase != Phase::Landed
    }

    /// Altitude reported by the ultrasound: m above the surface under the drone.
    pub fn altitude(&self) -> f64 {
        (self.body.z - self.floor()).max(0.0)
    }

    /// Height of the surface under the drone: the platform's top over its footprint, else
    /// the ground (z = 0).
    fn floor(&self) -> f64 {
        let (x, y, height) = self.platform;
        let half = self.cfg.platform_half_side_m;
        let over = (self.body.x - x).abs() <= half && (self.body.y - y).abs() <= half;
        if over {
            height
        } else {
            0.0
        }
    }
}

fn clamp_unit(v: f32) -> f32 {
    if v.is_finite() {
        v.clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    const TAKEOFF: u32 = 290_718_208;
    const LAND: u32 = 290_717_696;
    const EMERGENCY: u32 = 290_717_952;

    fn flight() -> Flight {
        Flight::new(
            FlightConfig::default(),
            Body::default(),
            ChaCha8Rng::seed_from_u64(1),
        )
    }

    fn run(f: &mut Flight, seconds: f64) {
        for _ in 0..(seconds / STEP_S) as usize {
            f.step();
        }
    }

    #[test]
    fn takeoff_hover_land() {
        let mut f = flight();
        f.apply_ref(TAKEOFF);
        assert_eq!(f.ctrl_state(), (6, 0));
        run(&mut f, 4.0);
        assert_eq!(f.ctrl_state(), (4, 0));
        assert!((f.altitude() - 1.0).abs() < 0.15, "alt {}", f.altitude());
        f.apply_ref(LAND);
        run(&mut f, 5.0);
        assert_eq!(f.ctrl_state(), (2, 0));
        assert_eq!(f.altitude(), 0.0);
    }

    #[test]
    fn the_ultrasound_measures_from_the_platform_only_over_it() {
        let on_table = Body {
            z: 1.0,
            ..Body::default()
        };
        let mut f = Flight::new(
            FlightConfig::default(),
            on_table,
            ChaCha8Rng::seed_from_u64(1),
        );
        f.apply_ref(TAKEOFF);
        run(&mut f, 4.0);
        assert!(
            (f.altitude() - 1.0).abs() < 0.15,
            "over the table {}",
            f.altitude()
        );
        f.apply_pcmd(Some(Pcmd {
            pitch: -0.5,
            ..Pcmd::default()
        }));
        run(&mut f, 3.0);
        assert!(f.body.x > 1.0, "flew off the table: x = {}", f.body.x);
        let alt = f.altitude();
        assert!(
            (alt - f.body.z).abs() < 1e-9 && alt > 1.7,
            "beyond the table {alt}"
        );
    }

    #[test]
    fn emergency_toggles_only_on_the_rising_edge() {
        let mut f = flight();
        f.apply_ref(TAKEOFF);
        run(&mut f, 3.0);
        f.apply_ref(EMERGENCY);
        f.apply_ref(EMERGENCY);
        assert!(f.emergency);
        run(&mut f, 1.0);
        assert_eq!(f.altitude(), 0.0);
        f.apply_ref(LAND);
        f.apply_ref(EMERGENCY);
        assert!(!f.emergency);
    }

    #[test]
    fn lost_com_hovers_and_drops_the_pcmd() {
        let mut f = flight();
        f.apply_ref(TAKEOFF);
        run(&mut f, 3.0);
        f.apply_pcmd(Some(Pcmd {
            pitch: -1.0,
            ..Pcmd::default()
        }));
        run(&mut f, 1.0);
        assert_eq!(f.ctrl_state(), (3, 0));
        f.set_lost_com(true);
        assert_eq!(f.ctrl_state(), (4, 8));
        run(&mut f, 5.0);
        assert!(f.body.body_velocity().0.abs() < 0.2);
        assert!(f.flying());
    }

    #[test]
    fn battery_drains_in_flight_and_pcmd_is_clamped() {
        let mut f = flight();
        f.apply_ref(TAKEOFF);
        run(&mut f, 7.2);
        assert!((f.battery_pct - 99.0).abs() < 0.05, "{}", f.battery_pct);
        f.apply_pcmd(Some(Pcmd {
            roll: 5.0,
            pitch: f32::NAN,
            gaz: -3.0,
            yaw: 0.5,
        }));
        assert_eq!(
            f.pcmd,
            Some(Pcmd {
                roll: 1.0,
                pitch: 0.0,
                gaz: -1.0,
                yaw: 0.5
            })
        );
    }
}
