//! Fuzz the navdata parser: never panics, and whatever it accepts (checksum
//! verified) re-encodes to exactly the input bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pursuit_drone::protocol::navdata;

fuzz_target!(|data: &[u8]| {
    if let Ok(packet) = navdata::parse(data) {
        assert_eq!(packet.encode().expect("parsed packet encodes"), data);
        let _ = packet.demo();
        for option in &packet.options {
            let _ = option.value();
        }
    }
});
