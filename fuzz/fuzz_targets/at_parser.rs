//! Fuzz the drone-side AT datagram parser: never panics, and every known
//! command it accepts re-encodes to text it parses back to the same command.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pursuit_drone::protocol::at::{parse_datagram, AtCommand};

fuzz_target!(|data: &[u8]| {
    let Ok(commands) = parse_datagram(data) else {
        return;
    };
    for (seq, command) in commands {
        if matches!(command, AtCommand::Unknown { .. }) {
            continue;
        }
        let text = command.encode(seq);
        let again = parse_datagram(text.as_bytes()).expect("re-encoded command parses");
        assert_eq!(again.len(), 1);
        assert_eq!(again[0].0, seq);
        assert_eq!(again[0].1.encode(seq), text);
    }
});
