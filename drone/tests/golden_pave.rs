//! Golden tests: the real PaVE video captures of `shared/data/ardrone` (copied
//! to `tests/fixtures/`) de-frame to every value its README lists, in any
//! chunking, and re-encode byte for byte.

use pursuit_drone::protocol::pave::{nal_types, Deframer, PaveFrame, PaveHeader};

const PAVE64: &[u8] = include_bytes!("fixtures/video_pave64.bin");
const PAVE68: &[u8] = include_bytes!("fixtures/video_pave68.bin");

/// De-frame `stream` pushed in chunks of `chunk` bytes; every item must be a frame.
fn deframe(stream: &[u8], chunk: usize) -> Vec<PaveFrame> {
    let mut d = Deframer::default();
    let mut frames = Vec::new();
    for part in stream.chunks(chunk) {
        d.push(part);
        frames.extend(d.frames().map(|f| f.expect("clean stream has no errors")));
    }
    assert_eq!(d.buffered(), 0, "no trailing bytes");
    assert_eq!(d.garbage_bytes(), 0);
    frames
}

fn check_common(frames: &[PaveFrame], header_size: u16, stream_id: u16) {
    for f in frames {
        let h = &f.header;
        assert_eq!(
            (h.version, h.codec, h.header_size, h.stream_id),
            (2, 4, header_size, stream_id)
        );
        assert_eq!((h.encoded_width, h.encoded_height), (640, 368));
        assert_eq!((h.display_width, h.display_height), (640, 360));
        assert_eq!(h.payload_size as usize, f.payload.len());
        if h.is_idr() {
            assert_eq!((h.header1_size, h.header2_size), (14, 10));
            assert_eq!(nal_types(&f.payload), [7, 8, 5]);
            assert_eq!(
                nal_types(&f.payload[14..]),
                [8, 5],
                "PPS right after header1_size bytes"
            );
            assert_eq!(
                nal_types(&f.payload[24..]),
                [5],
                "IDR after header2_size more bytes"
            );
        } else {
            assert_eq!(h.frame_type, PaveHeader::FRAME_P);
            assert_eq!(nal_types(&f.payload), [1]);
        }
    }
}

fn types(frames: &[PaveFrame]) -> Vec<u8> {
    frames.iter().map(|f| f.header.frame_type).collect()
}

fn sizes(frames: &[PaveFrame]) -> Vec<u32> {
    frames.iter().map(|f| f.header.payload_size).collect()
}

fn reencode(frames: &[PaveFrame]) -> Vec<u8> {
    frames
        .iter()
        .flat_map(|f| f.encode().expect("consistent frame"))
        .collect()
}

#[test]
fn pave64_capture() {
    let frames = deframe(PAVE64, PAVE64.len());
    assert_eq!(frames.len(), 20);
    assert_eq!(PAVE64.len(), 102_747);
    check_common(&frames, 64, 5);
    let numbers: Vec<u32> = frames.iter().map(|f| f.header.frame_number).collect();
    let mut expected = vec![17368];
    expected.extend(17563..=17581);
    assert_eq!(numbers, expected);
    assert_eq!(
        types(&frames),
        [3, 3, 3, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 1, 3]
    );
    let idr: Vec<u32> = frames
        .iter()
        .filter(|f| f.header.is_idr())
        .map(|f| f.header.frame_number)
        .collect();
    assert_eq!(idr, [17565, 17580]);
    assert_eq!(
        sizes(&frames),
        [
            2632, 1928, 2679, 18800, 3786, 3467, 3292, 3504, 4388, 3167, 3244, 3197, 4024, 4003,
            3957, 4238, 5143, 3160, 19107, 3751
        ]
    );
    let stamps: Vec<u32> = frames.iter().map(|f| f.header.timestamp_ms).collect();
    assert_eq!(
        (stamps[0], stamps[1], stamps[19]),
        (1_792_570_814, 1_792_577_172, 1_792_577_759)
    );
    assert!(stamps.windows(2).all(|w| w[1] > w[0]));
    let mean_step = f64::from(stamps[19] - stamps[1]) / 18.0;
    assert!(
        (30.0..35.0).contains(&mean_step),
        "about 32 ms per frame: {mean_step}"
    );
    assert!(frames.iter().all(|f| f.extra.is_empty()));
    assert_eq!(reencode(&frames), PAVE64);
}

#[test]
fn pave68_capture() {
    let frames = deframe(PAVE68, PAVE68.len());
    assert_eq!(frames.len(), 5);
    assert_eq!(PAVE68.len(), 24_971);
    check_common(&frames, 68, 1);
    let numbers: Vec<u32> = frames.iter().map(|f| f.header.frame_number).collect();
    assert_eq!(numbers, [245401, 245402, 245403, 245404, 245405]);
    assert_eq!(types(&frames), [1, 3, 3, 3, 3]);
    assert_eq!(sizes(&frames), [10180, 3806, 3338, 3890, 3417]);
    let stamps: Vec<u32> = frames.iter().map(|f| f.header.timestamp_ms).collect();
    assert_eq!(stamps, [8015353, 8015385, 8015418, 8015451, 8015483]);
    for f in &frames {
        assert_eq!(f.extra.len(), 4);
        assert!(
            f.extra.iter().any(|&b| b != 0),
            "the 4 extra bytes are non-zero"
        );
        assert!(f.header.reserved3.iter().any(|&b| b != 0));
        assert_eq!(
            &f.payload[..4],
            &[0, 0, 0, 1],
            "payload starts at header_size, not 64"
        );
    }
    assert_eq!(reencode(&frames), PAVE68);
}

#[test]
fn any_chunking_gives_the_same_frames() {
    for stream in [PAVE64, PAVE68] {
        let whole = deframe(stream, stream.len());
        for chunk in [1, 3, 63, 64, 65, 1460, 4096] {
            assert_eq!(deframe(stream, chunk), whole, "chunk {chunk}");
        }
    }
}

#[test]
fn resyncs_after_garbage_between_real_frames() {
    let frames = deframe(PAVE68, PAVE68.len());
    let mut stream = b"\x00garbage PaV".to_vec();
    for f in &frames {
        stream.extend(f.encode().expect("encodes"));
        stream.extend_from_slice(b"Pa\xffjunk");
    }
    let mut d = Deframer::default();
    d.push(&stream);
    let items: Vec<_> = d.frames().collect();
    let got: Vec<u32> = items
        .iter()
        .filter_map(|i| i.as_ref().ok())
        .map(|f| f.header.frame_number)
        .collect();
    assert_eq!(got, [245401, 245402, 245403, 245404, 245405]);
    assert_eq!(
        items.iter().filter(|i| i.is_err()).count(),
        5,
        "one resync report per garbage run (the last is still pending)"
    );
    assert_eq!(d.garbage_bytes(), 12 + 4 * 7 + 4);
}
