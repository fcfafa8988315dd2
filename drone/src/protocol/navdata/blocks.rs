//! Typed layouts of the option blocks beyond the demo block that the GCS and
//! the `pursuit decode` tool read: time (tag 1), raw measures (tag 2) and the
//! firmware 2.4.8 GPS block (tag 27). Layouts follow the official SDK
//! `navdata_common.h`; golden values in `shared/data/ardrone/README.md`.

use serde::{Deserialize, Serialize};

use super::block::Block;
use crate::protocol::bytes::Reader;

/// Tag 1: drone time, top 11 bits seconds, low 21 bits microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NavTime {
    /// The raw word.
    pub raw: u32,
}

impl NavTime {
    /// Bits of the microsecond part.
    const MICROS_BITS: u32 = 21;

    /// Pack seconds (mod 2048) and microseconds (< 2^21).
    pub fn new(seconds: u32, micros: u32) -> NavTime {
        let micros = micros & ((1 << Self::MICROS_BITS) - 1);
        NavTime {
            raw: seconds << Self::MICROS_BITS | micros,
        }
    }

    /// Whole seconds.
    pub fn seconds(self) -> u32 {
        self.raw >> Self::MICROS_BITS
    }

    /// Microseconds within the second.
    pub fn micros(self) -> u32 {
        self.raw & ((1 << Self::MICROS_BITS) - 1)
    }

    /// The time in milliseconds.
    pub fn millis(self) -> f64 {
        f64::from(self.seconds()) * 1000.0 + f64::from(self.micros()) / 1000.0
    }
}

impl Block for NavTime {
    const TAG: u16 = 1;
    const FIELDS: usize = 4;

    fn read(payload: &[u8]) -> Option<NavTime> {
        Reader::new(payload).u32().map(|raw| NavTime { raw })
    }

    fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.raw.to_le_bytes());
    }
}

/// Tag 2 (`navdata_raw_measures_t`): raw sensor values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RawMeasures {
    /// Accelerometers x, y, z (LSB).
    pub raw_accs: [u16; 3],
    /// Gyroscopes x, y, z (LSB).
    pub raw_gyros: [i16; 3],
    /// 110°/s gyroscopes x, y.
    pub raw_gyros_110: [i16; 2],
    /// Battery voltage, mV.
    pub vbat_raw_mv: u32,
    /// Ultrasound: start of echo.
    pub us_debut_echo: u16,
    /// Ultrasound: end of echo.
    pub us_fin_echo: u16,
    /// Ultrasound: echo association.
    pub us_association_echo: u16,
    /// Ultrasound: echo distance.
    pub us_distance_echo: u16,
    /// Ultrasound: time curve.
    pub us_courbe_temps: u16,
    /// Ultrasound: value curve.
    pub us_courbe_valeur: u16,
    /// Ultrasound: reference curve.
    pub us_courbe_ref: u16,
    /// Ultrasound: echo init flag.
    pub flag_echo_ini: u16,
    /// Ultrasound: number of echoes.
    pub nb_echo: u16,
    /// Ultrasound: sum of echoes.
    pub sum_echo: u32,
    /// Raw altitude temperature.
    pub alt_temp_raw: i32,
    /// Gradient.
    pub gradient: i16,
}

impl Block for RawMeasures {
    const TAG: u16 = 2;
    const FIELDS: usize = 48;

    fn read(payload: &[u8]) -> Option<RawMeasures> {
        let mut r = Reader::new(payload);
        Some(RawMeasures {
            raw_accs: [r.u16()?, r.u16()?, r.u16()?],
            raw_gyros: [r.i16()?, r.i16()?, r.i16()?],
            raw_gyros_110: [r.i16()?, r.i16()?],
            vbat_raw_mv: r.u32()?,
            us_debut_echo: r.u16()?,
            us_fin_echo: r.u16()?,
            us_association_echo: r.u16()?,
            us_distance_echo: r.u16()?,
            us_courbe_temps: r.u16()?,
            us_courbe_valeur: r.u16()?,
            us_courbe_ref: r.u16()?,
            flag_echo_ini: r.u16()?,
            nb_echo: r.u16()?,
            sum_echo: r.u32()?,
            alt_temp_raw: r.i32()?,
            gradient: r.i16()?,
        })
    }

    fn write(&self, out: &mut Vec<u8>) {
        for v in self.raw_accs {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in self.raw_gyros.iter().chain(&self.raw_gyros_110) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.vbat_raw_mv.to_le_bytes());
        let us = [
            self.us_debut_echo,
            self.us_fin_echo,
            self.us_association_echo,
            self.us_distance_echo,
            self.us_courbe_temps,
            self.us_courbe_valeur,
            self.us_courbe_ref,
            self.flag_echo_ini,
            self.nb_echo,
        ];
        for v in us {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.sum_echo.to_le_bytes());
        out.extend_from_slice(&self.alt_temp_raw.to_le_bytes());
        out.extend_from_slice(&self.gradient.to_le_bytes());
    }
}

/// Tag 27 as in firmware 2.4.8 (216 bytes): the leading GPS fields. The rest
/// of the block (fused positions, satellites, ...) is sent as zeros.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Gps {
    /// Latitude, degrees.
    pub latitude: f64,
    /// Longitude, degrees.
    pub longitude: f64,
    /// Elevation, m.
    pub elevation: f64,
    /// Horizontal dilution of precision.
    pub hdop: f64,
    /// Non-zero when a fix is available.
    pub data_available: u32,
}

impl Block for Gps {
    const TAG: u16 = 27;
    const FIELDS: usize = 36;

    fn read(payload: &[u8]) -> Option<Gps> {
        let mut r = Reader::new(payload);
        Some(Gps {
            latitude: r.f64()?,
            longitude: r.f64()?,
            elevation: r.f64()?,
            hdop: r.f64()?,
            data_available: r.u32()?,
        })
    }

    fn write(&self, out: &mut Vec<u8>) {
        for v in [self.latitude, self.longitude, self.elevation, self.hdop] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.data_available.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_splits_seconds_and_micros() {
        let t = NavTime { raw: 0x2D4E_F0B5 };
        assert_eq!((t.seconds(), t.micros()), (362, 979_125));
        assert_eq!(t.millis(), 362_979.125);
        assert_eq!(NavTime::new(362, 979_125), t);
    }

    #[test]
    fn layouts_write_exactly_their_fields() {
        fn len<B: Block + Default>() -> usize {
            let mut v = Vec::new();
            B::default().write(&mut v);
            assert!(B::read(&v).is_some());
            assert!(B::read(&v[..v.len() - 1]).is_none());
            v.len()
        }
        assert_eq!(len::<NavTime>(), NavTime::FIELDS);
        assert_eq!(len::<RawMeasures>(), RawMeasures::FIELDS);
        assert_eq!(len::<Gps>(), Gps::FIELDS);
        assert_eq!(len::<super::super::demo::Demo>(), 40);
    }
}
