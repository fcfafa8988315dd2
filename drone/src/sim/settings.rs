//! The drone's configuration store (drone.md §1.1 AT*CONFIG, §1.3 TCP 5559
//! dump): `section:key = value` pairs, changed by AT*CONFIG and dumped on
//! AT*CTRL=…,4,0 as text lines ending with a NUL byte.

use std::collections::BTreeMap;

/// Firmware version the simulator reports (drone.md §1.2: "firmware 2.4.8").
pub const FIRMWARE_VERSION: &str = "2.4.8";

/// Keys and values of a factory-fresh AR.Drone 2.0 (firmware 2.4.8), the subset
/// clients read back. Values are the firmware defaults.
const DEFAULTS: &[(&str, &str)] = &[
    ("general:num_version_config", "1"),
    ("general:num_version_mb", "34"),
    ("general:num_version_soft", FIRMWARE_VERSION),
    ("general:drone_serial", "XXXXXXXXXXXX"),
    ("general:soft_build_date", "2013-07-25 15:06"),
    ("general:motor1_soft", "1.41"),
    ("general:motor1_hard", "5.0"),
    ("general:motor1_supplier", "1.1"),
    ("general:ardrone_name", "pursuit-sim"),
    ("general:flying_time", "0"),
    ("general:navdata_demo", "TRUE"),
    ("general:navdata_options", "65537"),
    ("general:com_watchdog", "2"),
    ("general:video_enable", "TRUE"),
    ("general:vision_enable", "TRUE"),
    ("general:vbat_min", "9000"),
    ("control:accs_offset", "{ -2.0e+03 2.0e+03 2.0e+03 }"),
    ("control:control_level", "0"),
    ("control:euler_angle_max", "2.5000000e-01"),
    ("control:altitude_max", "3000"),
    ("control:altitude_min", "50"),
    ("control:control_iphone_tilt", "3.4906584e-01"),
    ("control:control_vz_max", "7.0000000e+02"),
    ("control:control_yaw", "1.7453293e+00"),
    ("control:outdoor", "FALSE"),
    ("control:flight_without_shell", "FALSE"),
    ("control:autonomous_flight", "FALSE"),
    ("control:flight_anim", "0,0"),
    ("network:ssid_single_player", "ardrone2_pursuit"),
    ("network:ssid_multi_player", "ardrone2_pursuit"),
    ("network:wifi_mode", "0"),
    ("network:owner_mac", "00:00:00:00:00:00"),
    ("pic:ultrasound_freq", "8"),
    ("pic:pic_version", "184877090"),
    ("video:camif_fps", "30"),
    ("video:codec_fps", "30"),
    ("video:camif_buffers", "2"),
    ("video:num_trackers", "12"),
    ("video:video_codec", "129"),
    ("video:video_slices", "0"),
    ("video:video_live_socket", "0"),
    ("video:video_storage_space", "15360"),
    ("video:bitrate", "1000"),
    ("video:max_bitrate", "4000"),
    ("video:bitrate_control_mode", "0"),
    ("video:bitrate_storage", "4000"),
    ("video:video_channel", "0"),
    ("video:video_on_usb", "TRUE"),
    ("video:video_file_index", "1"),
    ("leds:leds_anim", "0,0,0"),
    ("detect:enemy_colors", "1"),
    ("detect:groundstripe_colors", "16"),
    ("detect:enemy_without_shell", "0"),
    ("detect:detect_type", "3"),
    ("syslog:output", "7"),
    ("syslog:max_size", "102400"),
    ("syslog:nb_files", "5"),
    ("userbox:userbox_cmd", "0"),
    ("gps:latitude", "5.0000000000000000e+02"),
    ("gps:longitude", "5.0000000000000000e+02"),
    ("gps:altitude", "0.0000000000000000e+00"),
    ("custom:application_id", "00000000"),
    (
        "custom:application_desc",
        "Default application configuration",
    ),
    ("custom:profile_id", "00000000"),
    ("custom:profile_desc", "Default profile configuration"),
    ("custom:session_id", "00000000"),
    ("custom:session_desc", "Default session configuration"),
];

/// The configuration store.
#[derive(Debug, Clone)]
pub struct Settings {
    values: BTreeMap<String, String>,
    order: Vec<String>,
}

impl Default for Settings {
    fn default() -> Self {
        let mut s = Settings {
            values: BTreeMap::new(),
            order: Vec::new(),
        };
        for (k, v) in DEFAULTS {
            s.set(k, v);
        }
        s
    }
}

impl Settings {
    /// Set a key (a new key is appended to the dump).
    pub fn set(&mut self, key: &str, value: &str) {
        if self
            .values
            .insert(key.to_string(), value.to_string())
            .is_none()
        {
            self.order.push(key.to_string());
        }
    }

    /// A value.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.values.get(key).map(String::as_str)
    }

    /// The TCP 5559 dump: `section:key = value\n` lines, then a NUL byte.
    pub fn dump(&self) -> Vec<u8> {
        let mut out = String::new();
        for k in &self.order {
            if let Some(v) = self.values.get(k) {
                out.push_str(k);
                out.push_str(" = ");
                out.push_str(v);
                out.push('\n');
            }
        }
        let mut bytes = out.into_bytes();
        bytes.push(0);
        bytes
    }
}

/// Whether a key is `section:key` with printable, non-space ASCII.
pub fn valid_key(key: &str) -> bool {
    let mut parts = key.splitn(2, ':');
    let ok = |p: Option<&str>| {
        p.is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_graphic() && b != b':'))
    };
    ok(parts.next()) && ok(parts.next())
}

/// Parse a config boolean (`TRUE`/`FALSE`, case-insensitive).
pub fn parse_bool(v: &str) -> Option<bool> {
    match v.trim().to_ascii_uppercase().as_str() {
        "TRUE" => Some(true),
        "FALSE" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dump_has_lines_and_ends_with_nul() {
        let mut s = Settings::default();
        s.set("control:altitude_max", "2500");
        s.set("custom:new_key", "x");
        let dump = s.dump();
        assert_eq!(dump.last(), Some(&0));
        let text = std::str::from_utf8(&dump[..dump.len() - 1]).unwrap();
        assert!(text.contains("general:num_version_soft = 2.4.8\n"));
        assert!(text.contains("control:altitude_max = 2500\n"));
        assert!(text.ends_with("custom:new_key = x\n"));
    }

    #[test]
    fn keys_and_bools() {
        assert!(valid_key("general:navdata_demo"));
        assert!(!valid_key("general"));
        assert!(!valid_key("a:b c"));
        assert!(!valid_key(":x"));
        assert_eq!(parse_bool("true"), Some(true));
        assert_eq!(parse_bool("FALSE"), Some(false));
        assert_eq!(parse_bool("1"), None);
    }
}
