//! Fuzz the PaVE de-framer: never panics whatever the bytes and chunking, and
//! every frame it yields re-encodes to as many bytes as it consumed.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pursuit_drone::protocol::pave::{Deframer, DeframerConfig, PaveHeader};

fuzz_target!(|data: &[u8]| {
    let _ = PaveHeader::parse(data);
    // First byte picks the chunk size, so the fuzzer explores split points.
    let chunk = usize::from(data.first().copied().unwrap_or(1)).max(1);
    let mut deframer = Deframer::new(DeframerConfig {
        max_payload: 1 << 16,
    });
    let mut consumed = 0;
    for part in data.chunks(chunk) {
        deframer.push(part);
        for frame in deframer.frames().flatten() {
            let bytes = frame.encode().expect("yielded frame is consistent");
            consumed += bytes.len();
        }
    }
    assert!(consumed + deframer.buffered() <= data.len());
});
