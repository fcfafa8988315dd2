//! Golden tests: the real navdata captures of `shared/data/ardrone` (copied to
//! `tests/fixtures/`) decode to every value its README lists, and re-encode
//! byte for byte.

use pursuit_drone::protocol::navdata::{
    self, ControlState, Gps, NavTime, NavdataBuilder, OptionValue, RawMeasures, BOOTSTRAP_STATE,
    OFFICIAL,
};

const FULL_2012: &[u8] = include_bytes!("fixtures/navdata_full_2012.bin");
const FULL_2014: &[u8] = include_bytes!("fixtures/navdata_full_gps_2014.bin");
const BOOTSTRAP: &[u8] = include_bytes!("fixtures/navdata_bootstrap.bin");

/// (tag, size) of tags 0..=26, common to both full captures.
const COMMON_LAYOUT: [(u16, u16); 27] = [
    (0, 148),
    (1, 8),
    (2, 52),
    (3, 46),
    (4, 16),
    (5, 12),
    (6, 88),
    (7, 16),
    (8, 24),
    (9, 76),
    (10, 56),
    (11, 16),
    (12, 44),
    (13, 92),
    (14, 108),
    (15, 364),
    (16, 328),
    (17, 8),
    (18, 40),
    (19, 65),
    (20, 12),
    (21, 18),
    (22, 75),
    (23, 56),
    (24, 72),
    (25, 32),
    (26, 8),
];

fn layout(packet: &navdata::Navdata) -> Vec<(u16, u16)> {
    packet
        .options
        .iter()
        .map(|o| (o.tag, o.size().unwrap_or(0)))
        .collect()
}

fn check_full_capture(bytes: &[u8], tag27_size: u16, checksum: u32) -> navdata::Navdata {
    assert_eq!(&bytes[..4], &0x5566_7788u32.to_le_bytes());
    let p = navdata::parse(bytes).expect("capture parses and its checksum verifies");
    assert_eq!(p.state.0, 0x4f80_00d0);
    let set: Vec<u32> = (0..32).filter(|b| p.state.0 & (1 << b) != 0).collect();
    assert_eq!(set, [4, 6, 7, 23, 24, 25, 26, 27, 30]);
    assert_eq!(
        p.state.set_bits(),
        [
            "altitude_control",
            "command_ack",
            "camera_ready",
            "pic_version_ok",
            "at_codec_thread_on",
            "navdata_thread_on",
            "video_thread_on",
            "acquisition_thread_on",
            "communication_watchdog"
        ]
    );
    assert!(!p.state.navdata_demo() && !p.state.navdata_bootstrap() && !p.state.flying());
    assert_eq!(p.sequence, 300_711);
    assert_eq!(p.vision_flag, 1);
    let mut expected = COMMON_LAYOUT.to_vec();
    expected.push((27, tag27_size));
    assert_eq!(layout(&p), expected);
    assert_eq!(p.checksum, checksum);
    assert_eq!(p.compute_checksum(), Ok(checksum));
    assert_eq!(p.encode().as_deref(), Ok(bytes), "re-encodes byte for byte");
    check_demo(&p);
    check_extras(&p);
    p
}

fn check_demo(p: &navdata::Navdata) {
    let demo = p.demo().expect("demo block");
    assert_eq!(demo.ctrl_state.to_u32(), 0x0002_0000);
    assert_eq!(demo.ctrl_state.major_state(), Some(ControlState::Landed));
    assert_eq!(demo.ctrl_state.minor, 0);
    assert_eq!(demo.battery_pct, 50);
    assert_eq!(
        (demo.theta_mdeg, demo.phi_mdeg, demo.psi_mdeg),
        (2974.0, 550.0, 1933.0)
    );
    assert_eq!(demo.altitude_mm, 0);
    assert_eq!(f64::from(demo.vx), 0.0585307739675045);
    assert_eq!(f64::from(demo.vy), -0.8817979097366333);
    assert_eq!(demo.vz, 0.0);
    assert_eq!(demo.frame_index, 0);
}

fn check_extras(p: &navdata::Navdata) {
    let time: NavTime = p.option(1).expect("time").read().expect("time layout");
    assert_eq!(time.raw, 0x2D4E_F0B5);
    assert_eq!(time.raw, 760_148_149);
    assert_eq!((time.seconds(), time.micros()), (362, 979_125));
    assert_eq!(time.millis(), 362_979.125);
    let raw: RawMeasures = p.option(2).expect("raw_measures").read().expect("layout");
    assert_eq!(raw.vbat_raw_mv, 11_686);
    assert_eq!(
        p.option(2).map(|o| o.value()),
        Some(Ok(OptionValue::RawMeasures(raw)))
    );
}

#[test]
fn full_2012_capture() {
    let p = check_full_capture(FULL_2012, 12, 36_358);
    assert_eq!(p.checksum, 0x8e06);
    let tag27 = p.option(27).expect("tag 27");
    assert_eq!(tag27.name(), Some("zimmu_3000"));
    assert_eq!(tag27.value(), Ok(OptionValue::Undecoded));
}

#[test]
fn full_gps_2014_capture() {
    let p = check_full_capture(FULL_2014, 216, 46_179);
    assert_eq!(p.checksum, 0xb463);
    assert_eq!(&FULL_2012[..1896], &FULL_2014[..1896]);
    let tag27 = p.option(27).expect("tag 27");
    assert_eq!(tag27.name(), Some("gps"));
    let gps: Gps = tag27.read().expect("gps layout");
    assert_eq!((gps.latitude, gps.longitude), (34.0905016, -118.2766877));
    assert_eq!((gps.elevation, gps.hdop), (122.64, 1.0));
    assert_eq!(tag27.value(), Ok(OptionValue::Gps(gps)));
}

#[test]
fn bootstrap_capture() {
    assert_eq!(
        BOOTSTRAP,
        [
            0x88, 0x77, 0x66, 0x55, 0x10, 0x0c, 0x80, 0x4f, 1, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 8,
            0, 0xa6, 2, 0, 0
        ]
    );
    let p = navdata::parse(BOOTSTRAP).expect("bootstrap parses");
    assert_eq!(p.state, BOOTSTRAP_STATE);
    assert_eq!(p.state.0, 0x4f80_0c10);
    let set: Vec<u32> = (0..32).filter(|b| p.state.0 & (1 << b) != 0).collect();
    assert_eq!(set, [4, 10, 11, 23, 24, 25, 26, 27, 30]);
    assert!(p.state.navdata_demo() && p.state.navdata_bootstrap());
    assert_eq!((p.sequence, p.vision_flag), (1, 0));
    assert!(p.options.is_empty());
    assert_eq!(p.checksum, 678);
    assert_eq!(navdata::checksum(&BOOTSTRAP[..16]), 0x2a6);
}

#[test]
fn builder_reproduces_the_bootstrap_capture_exactly() {
    let built = NavdataBuilder::new(BOOTSTRAP_STATE, 1)
        .encode()
        .expect("encodes");
    assert_eq!(built, BOOTSTRAP);
}

#[test]
fn builder_full_mode_matches_the_firmware_2_4_8_layout() {
    let capture = navdata::parse(FULL_2014).expect("capture");
    let demo = capture.demo().expect("demo");
    let built = NavdataBuilder::new(capture.state, capture.sequence)
        .vision_flag(1)
        .demo(&demo)
        .full()
        .build()
        .expect("builds");
    assert_eq!(layout(&built), layout(&capture));
    let official: Vec<(u16, u16)> = OFFICIAL
        .iter()
        .enumerate()
        .map(|(t, (_, s))| (t as u16, *s))
        .collect();
    assert_eq!(layout(&capture), official);
    let reparsed = navdata::parse(&built.encode().expect("encodes")).expect("parses");
    assert_eq!(reparsed.demo(), Some(demo));
    assert_eq!(reparsed, built);
}

#[test]
fn every_truncation_of_a_capture_is_a_typed_error() {
    for len in 0..FULL_2014.len() {
        assert!(
            navdata::parse(&FULL_2014[..len]).is_err(),
            "prefix of {len} bytes"
        );
    }
}
