//! The navdata state word (drone.md §1.2 "State bits"): a `u32` whose bits are
//! named after the official SDK's `ARDRONE_*_MASK` flags.

use serde::{Deserialize, Serialize};

/// The 32-bit drone state word of every navdata packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DroneState(pub u32);

/// State after boot, in bootstrap mode (drone.md §1.2, the bootstrap capture).
pub const BOOTSTRAP_STATE: DroneState = DroneState(0x4F80_0C10);

macro_rules! state_bits {
    ($( $bit:literal $variant:ident $method:ident $doc:literal ),* $(,)?) => {
        /// One named bit of [`DroneState`] (bit number = discriminant).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum StateBit {
            $( #[doc = $doc] $variant = $bit, )*
        }

        impl StateBit {
            /// Every bit, from 0 to 31.
            pub const ALL: [StateBit; 32] = [ $( StateBit::$variant, )* ];

            /// The snake_case name used in JSON and logs.
            pub fn name(self) -> &'static str {
                match self { $( StateBit::$variant => stringify!($method), )* }
            }
        }

        impl DroneState {
            $(
                #[doc = $doc]
                pub fn $method(self) -> bool {
                    self.get(StateBit::$variant)
                }
            )*
        }
    };
}

state_bits! {
    0 Flying flying "Bit 0: flying (1) or landed (0).",
    1 VideoOn video_on "Bit 1: video enabled.",
    2 VisionOn vision_on "Bit 2: vision enabled.",
    3 AngularSpeedControl angular_speed_control "Bit 3: control loop on angular speed (1) or euler angles (0).",
    4 AltitudeControl altitude_control "Bit 4: altitude control active.",
    5 UserFeedbackStart user_feedback_start "Bit 5: start button pressed (user feedback).",
    6 CommandAck command_ack "Bit 6: control command ACK (config handshake of §1.1).",
    7 CameraReady camera_ready "Bit 7: camera ready.",
    8 Travelling travelling "Bit 8: travelling mode enabled.",
    9 UsbReady usb_ready "Bit 9: USB key ready.",
    10 NavdataDemo navdata_demo "Bit 10: navdata demo mode (only the demo block and requested options).",
    11 NavdataBootstrap navdata_bootstrap "Bit 11: navdata bootstrap mode (no option blocks sent).",
    12 MotorsProblem motors_problem "Bit 12: motors problem.",
    13 CommunicationLost communication_lost "Bit 13: communication lost.",
    14 SoftwareFault software_fault "Bit 14: software fault detected.",
    15 BatteryLow battery_low "Bit 15: battery too low to fly.",
    16 UserEmergencyLanding user_emergency_landing "Bit 16: user emergency landing.",
    17 TimerElapsed timer_elapsed "Bit 17: timer elapsed.",
    18 MagnetometerNeedsCalibration magnetometer_needs_calibration "Bit 18: magnetometer needs calibration.",
    19 AnglesOutOfRange angles_out_of_range "Bit 19: angles out of range.",
    20 TooMuchWind too_much_wind "Bit 20: too much wind.",
    21 UltrasoundDeaf ultrasound_deaf "Bit 21: ultrasonic sensor deaf.",
    22 Cutout cutout "Bit 22: cutout system detected.",
    23 PicVersionOk pic_version_ok "Bit 23: PIC version number OK.",
    24 AtCodecThreadOn at_codec_thread_on "Bit 24: AT codec thread on.",
    25 NavdataThreadOn navdata_thread_on "Bit 25: navdata thread on.",
    26 VideoThreadOn video_thread_on "Bit 26: video thread on.",
    27 AcquisitionThreadOn acquisition_thread_on "Bit 27: acquisition thread on.",
    28 ControlWatchdog control_watchdog "Bit 28: control loop delayed (watchdog).",
    29 AdcWatchdog adc_watchdog "Bit 29: ADC board delayed (watchdog).",
    30 CommunicationWatchdog communication_watchdog "Bit 30: communication watchdog (set after > 50 ms without commands; cleared by AT*COMWDG).",
    31 Emergency emergency "Bit 31: emergency (motors cut).",
}

impl DroneState {
    /// Whether `bit` is set.
    pub fn get(self, bit: StateBit) -> bool {
        self.0 & mask(bit) != 0
    }

    /// This state with `bit` set to `on`.
    #[must_use]
    pub fn with(self, bit: StateBit, on: bool) -> DroneState {
        if on {
            DroneState(self.0 | mask(bit))
        } else {
            DroneState(self.0 & !mask(bit))
        }
    }

    /// The names of the set bits, from bit 0 up.
    pub fn set_bits(self) -> Vec<&'static str> {
        StateBit::ALL
            .iter()
            .filter(|b| self.get(**b))
            .map(|b| b.name())
            .collect()
    }

    /// Every bit by name with its value, from bit 0 up.
    pub fn named_bits(self) -> Vec<(&'static str, bool)> {
        StateBit::ALL
            .iter()
            .map(|b| (b.name(), self.get(*b)))
            .collect()
    }
}

fn mask(bit: StateBit) -> u32 {
    1u32 << (bit as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_are_numbered_in_order() {
        for (i, bit) in StateBit::ALL.iter().enumerate() {
            assert_eq!(*bit as usize, i);
            assert!(DroneState(1 << i).get(*bit));
            assert_eq!(DroneState(1 << i).set_bits(), vec![bit.name()]);
        }
    }

    #[test]
    fn bootstrap_state_names() {
        let s = BOOTSTRAP_STATE;
        assert!(s.navdata_demo() && s.navdata_bootstrap() && s.altitude_control());
        assert!(s.communication_watchdog() && !s.flying() && !s.emergency());
    }

    #[test]
    fn with_sets_and_clears() {
        let s = DroneState(0).with(StateBit::CommandAck, true);
        assert_eq!(s.0, 1 << 6);
        assert!(s.command_ack());
        assert_eq!(s.with(StateBit::CommandAck, false), DroneState(0));
    }
}
