//! Property tests of the protocol codec: encode → decode is the identity for AT
//! commands, navdata and PaVE; decoding arbitrary or mutated bytes never panics
//! (and whatever navdata decodes re-encodes to the same bytes).

use proptest::prelude::*;
use pursuit_drone::protocol::at::{self, AtCommand};
use pursuit_drone::protocol::navdata::{self, CtrlState, Demo, DroneState, NavOption, Navdata};
use pursuit_drone::protocol::pave::{Deframer, PaveFrame, PaveHeader, HEADER_LEN};

const FULL_2014: &[u8] = include_bytes!("fixtures/navdata_full_gps_2014.bin");
const PAVE68: &[u8] = include_bytes!("fixtures/video_pave68.bin");

/// Any f32 except NaN (NaN ≠ NaN would defeat the equality check; its bits still round-trip).
fn float() -> impl Strategy<Value = f32> {
    any::<u32>()
        .prop_map(f32::from_bits)
        .prop_filter("not NaN", |f| !f.is_nan())
}

/// Text the quoted wire strings can carry (no `"`, CR, LF, NUL).
fn text() -> impl Strategy<Value = String> {
    "[a-zA-Z0-9:_ ,.=*-]{0,24}"
}

fn at_command() -> impl Strategy<Value = AtCommand> {
    let known = [
        "REF",
        "PCMD",
        "PCMD_MAG",
        "FTRIM",
        "COMWDG",
        "CALIB",
        "CONFIG",
        "CONFIG_IDS",
        "CTRL",
    ];
    prop_oneof![
        any::<u32>().prop_map(|bits| AtCommand::Ref { bits }),
        (any::<u32>(), float(), float(), float(), float()).prop_map(
            |(flag, roll, pitch, gaz, yaw)| AtCommand::Pcmd {
                flag,
                roll,
                pitch,
                gaz,
                yaw
            }
        ),
        (
            any::<u32>(),
            float(),
            float(),
            float(),
            float(),
            float(),
            float()
        )
            .prop_map(|(flag, roll, pitch, gaz, yaw, psi, psi_accuracy)| {
                AtCommand::PcmdMag {
                    flag,
                    roll,
                    pitch,
                    gaz,
                    yaw,
                    psi,
                    psi_accuracy,
                }
            }),
        Just(AtCommand::Ftrim),
        Just(AtCommand::Comwdg),
        any::<i32>().prop_map(|device| AtCommand::Calib { device }),
        (text(), text()).prop_map(|(key, value)| AtCommand::Config { key, value }),
        (text(), text(), text()).prop_map(|(session, profile, application)| AtCommand::ConfigIds {
            session,
            profile,
            application
        }),
        (any::<u32>(), any::<u32>()).prop_map(|(mode, arg)| AtCommand::Ctrl { mode, arg }),
        (
            "[A-Z][A-Z0-9_]{0,10}",
            prop::collection::vec("[a-zA-Z0-9\"]{1,8}", 0..4)
        )
            .prop_filter("unknown name, balanced quotes", move |(name, args)| {
                !known.contains(&name.as_str())
                    && args.iter().all(|a| a.matches('"').count() % 2 == 0)
            })
            .prop_map(|(name, args)| AtCommand::Unknown { name, args }),
    ]
}

fn demo() -> impl Strategy<Value = Demo> {
    (
        (any::<u16>(), any::<u16>(), any::<u32>()),
        (float(), float(), float()),
        any::<i32>(),
        (float(), float(), float()),
        any::<u32>(),
    )
        .prop_map(
            |(
                (major, minor, battery_pct),
                (theta, phi, psi),
                altitude_mm,
                (vx, vy, vz),
                frame_index,
            )| Demo {
                ctrl_state: CtrlState { major, minor },
                battery_pct,
                theta_mdeg: theta,
                phi_mdeg: phi,
                psi_mdeg: psi,
                altitude_mm,
                vx,
                vy,
                vz,
                frame_index,
            },
        )
}

fn navdata_packet() -> impl Strategy<Value = Navdata> {
    let raw = (1u16..0xFFFF, prop::collection::vec(any::<u8>(), 0..200))
        .prop_map(|(tag, payload)| NavOption { tag, payload });
    (
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        prop::collection::vec(raw, 0..8),
        prop::option::of(demo()),
        any::<prop::sample::Index>(),
    )
        .prop_map(|(state, sequence, vision_flag, mut options, demo, at)| {
            if let Some(d) = demo {
                let block = NavOption::from_block(&d);
                options.insert(at.index(options.len() + 1), block);
            }
            let mut n = Navdata {
                state: DroneState(state),
                sequence,
                vision_flag,
                options,
                checksum: 0,
            };
            n.checksum = n.compute_checksum().unwrap_or_default();
            n
        })
}

fn pave_frame() -> impl Strategy<Value = PaveFrame> {
    (
        any::<[u8; 32]>(),
        any::<[u8; 32]>(),
        prop::collection::vec(any::<u8>(), 0..8),
        prop::collection::vec(any::<u8>(), 0..3000),
    )
        .prop_map(|(a, b, extra, payload)| {
            let mut bytes = [a, b].concat();
            bytes[..4].copy_from_slice(b"PaVE");
            let header_size = (HEADER_LEN + extra.len()) as u16;
            bytes[6..8].copy_from_slice(&header_size.to_le_bytes());
            bytes[8..12].copy_from_slice(&(payload.len() as u32).to_le_bytes());
            let header = PaveHeader::parse(&bytes).expect("valid by construction");
            PaveFrame {
                header,
                extra,
                payload,
            }
        })
}

proptest! {
    #[test]
    fn at_command_round_trips(cmd in at_command(), seq in any::<u32>()) {
        let text = cmd.encode(seq);
        prop_assert_eq!(at::parse_datagram(text.as_bytes()), Ok(vec![(seq, cmd)]));
    }

    #[test]
    fn at_datagram_round_trips(cmds in prop::collection::vec((any::<u32>(), at_command()), 0..10), term in 0usize..3) {
        let terminator = ["\r", "\n", "\r\n"][term];
        let datagram: String = cmds.iter().map(|(s, c)| c.encode(*s).replace('\r', terminator)).collect();
        prop_assume!(datagram.len() <= at::MAX_DATAGRAM);
        prop_assert_eq!(at::parse_datagram(datagram.as_bytes()), Ok(cmds));
    }

    #[test]
    fn at_float_bits_round_trip(bits in any::<u32>()) {
        let f = f32::from_bits(bits);
        prop_assert_eq!(at::f32_to_at_int(f) as u32, bits);
        prop_assert_eq!(at::at_int_to_f32(at::f32_to_at_int(f)).to_bits(), bits);
    }

    #[test]
    fn at_parser_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..1500)) {
        let _ = at::parse_datagram(&bytes);
    }

    #[test]
    fn at_parser_never_panics_on_near_valid_text(text in "(AT\\*[A-Z_]{0,10}(=[0-9,\"a-z-]{0,20})?[\r\n\0]{0,2}){0,6}") {
        let _ = at::parse_datagram(text.as_bytes());
    }

    #[test]
    fn navdata_round_trips(packet in navdata_packet()) {
        let bytes = packet.encode().expect("encodable by construction");
        prop_assert_eq!(navdata::parse(&bytes), Ok(packet));
    }

    #[test]
    fn demo_block_round_trips(d in demo()) {
        let bytes = navdata::NavdataBuilder::new(DroneState(0), 1).demo(&d).encode().expect("encodes");
        prop_assert_eq!(navdata::parse(&bytes).ok().and_then(|p| p.demo()), Some(d));
    }

    #[test]
    fn navdata_parser_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let _ = navdata::parse(&bytes);
    }

    #[test]
    fn mutated_capture_never_panics_and_what_parses_re_encodes(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = FULL_2014.to_vec();
        for (at, value) in edits {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        bytes.truncate(cut.index(bytes.len() + 1).max(1));
        if let Ok(packet) = navdata::parse(&bytes) {
            prop_assert_eq!(packet.encode(), Ok(bytes));
        }
    }

    #[test]
    fn pave_frames_round_trip_in_any_chunking(frames in prop::collection::vec(pave_frame(), 1..5), chunk in 1usize..5000) {
        let stream: Vec<u8> = frames.iter().flat_map(|f| f.encode().expect("consistent")).collect();
        let mut d = Deframer::default();
        let mut got = Vec::new();
        for part in stream.chunks(chunk) {
            d.push(part);
            got.extend(d.frames());
        }
        let expected: Vec<_> = frames.into_iter().map(Ok).collect();
        prop_assert_eq!(got, expected);
        prop_assert_eq!(d.buffered(), 0);
    }

    #[test]
    fn pave_header_round_trips(frame in pave_frame()) {
        prop_assert_eq!(PaveHeader::parse(&frame.header.encode()), Ok(frame.header));
    }

    #[test]
    fn deframer_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..3000), chunk in 1usize..700) {
        let mut d = Deframer::default();
        for part in bytes.chunks(chunk) {
            d.push(part);
            for _ in d.frames() {}
        }
        prop_assert!(d.buffered() <= bytes.len());
    }

    #[test]
    fn mutated_video_never_panics(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
        chunk in 1usize..4000,
    ) {
        let mut bytes = PAVE68.to_vec();
        for (at, value) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *value;
        }
        let mut d = Deframer::default();
        let mut frame_bytes = 0;
        for part in bytes.chunks(chunk) {
            d.push(part);
            for frame in d.frames().flatten() {
                frame_bytes += usize::from(frame.header.header_size) + frame.payload.len();
            }
        }
        prop_assert!(frame_bytes + d.buffered() <= bytes.len());
    }
}
