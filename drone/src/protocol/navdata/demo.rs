//! The demo block (tag 0, 148 bytes, drone.md §1.2) and the control state.

use serde::{Deserialize, Serialize};

use super::block::Block;
use crate::protocol::bytes::Reader;

/// Major control state (high 16 bits of `ctrl_state`, drone.md §1.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u16)]
pub enum ControlState {
    /// 0.
    Default = 0,
    /// 1.
    Init = 1,
    /// 2.
    Landed = 2,
    /// 3.
    Flying = 3,
    /// 4.
    Hovering = 4,
    /// 5.
    Test = 5,
    /// 6.
    TakingOff = 6,
    /// 7.
    GotoFix = 7,
    /// 8.
    Landing = 8,
    /// 9.
    Looping = 9,
}

impl ControlState {
    /// Every major state in numeric order.
    pub const ALL: [ControlState; 10] = [
        ControlState::Default,
        ControlState::Init,
        ControlState::Landed,
        ControlState::Flying,
        ControlState::Hovering,
        ControlState::Test,
        ControlState::TakingOff,
        ControlState::GotoFix,
        ControlState::Landing,
        ControlState::Looping,
    ];
}

/// `ctrl_state` = `major << 16 | minor`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct CtrlState {
    /// Major state (see [`ControlState`]).
    pub major: u16,
    /// Minor state (meaning depends on the major state).
    pub minor: u16,
}

impl CtrlState {
    /// Minor state of [`ControlState::Hovering`]: lost communication (the
    /// drone hovers by itself after 2 s without commands).
    pub const MINOR_HOVER_LOST_COM: u16 = 8;

    /// A state from its typed major value.
    pub fn new(major: ControlState, minor: u16) -> CtrlState {
        CtrlState {
            major: major as u16,
            minor,
        }
    }

    /// Split the wire word.
    pub fn from_u32(word: u32) -> CtrlState {
        CtrlState {
            major: (word >> 16) as u16,
            minor: word as u16,
        }
    }

    /// The wire word.
    pub fn to_u32(self) -> u32 {
        u32::from(self.major) << 16 | u32::from(self.minor)
    }

    /// The typed major state (`None` for values beyond 9).
    pub fn major_state(self) -> Option<ControlState> {
        ControlState::ALL.get(usize::from(self.major)).copied()
    }
}

/// The fields of the demo block the GCS uses (offsets 4..44 of the block);
/// the deprecated detection/camera matrices after them are sent as zeros.
///
/// Velocity convention (drone.md §1.2, used by the link and the simulator
/// alike): body frame, `vx` positive = moving forward, `vy` positive = moving
/// right (east when heading north), `vz` positive = up.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Demo {
    /// Control state.
    pub ctrl_state: CtrlState,
    /// Battery, percent.
    pub battery_pct: u32,
    /// Pitch θ, milli-degrees.
    pub theta_mdeg: f32,
    /// Roll φ, milli-degrees.
    pub phi_mdeg: f32,
    /// Yaw ψ, milli-degrees (±180000, clockwise positive).
    pub psi_mdeg: f32,
    /// Altitude, mm.
    pub altitude_mm: i32,
    /// Forward speed, mm/s.
    pub vx: f32,
    /// Rightward speed, mm/s.
    pub vy: f32,
    /// Vertical speed, mm/s.
    pub vz: f32,
    /// Frame index (`num_frames`).
    pub frame_index: u32,
}

impl Block for Demo {
    const TAG: u16 = 0;
    const FIELDS: usize = 40;

    fn read(payload: &[u8]) -> Option<Demo> {
        let mut r = Reader::new(payload);
        Some(Demo {
            ctrl_state: CtrlState::from_u32(r.u32()?),
            battery_pct: r.u32()?,
            theta_mdeg: r.f32()?,
            phi_mdeg: r.f32()?,
            psi_mdeg: r.f32()?,
            altitude_mm: r.i32()?,
            vx: r.f32()?,
            vy: r.f32()?,
            vz: r.f32()?,
            frame_index: r.u32()?,
        })
    }

    fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.ctrl_state.to_u32().to_le_bytes());
        out.extend_from_slice(&self.battery_pct.to_le_bytes());
        for v in [self.theta_mdeg, self.phi_mdeg, self.psi_mdeg] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.altitude_mm.to_le_bytes());
        for v in [self.vx, self.vy, self.vz] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.frame_index.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ctrl_state_splits_major_minor() {
        let c = CtrlState::from_u32(0x0004_0008);
        assert_eq!(c.major_state(), Some(ControlState::Hovering));
        assert_eq!(c.minor, CtrlState::MINOR_HOVER_LOST_COM);
        assert_eq!(c.to_u32(), 0x0004_0008);
        assert_eq!(CtrlState::from_u32(0x000A_0000).major_state(), None);
        for (i, s) in ControlState::ALL.iter().enumerate() {
            assert_eq!(*s as usize, i);
        }
    }
}
