//! Test images built by hand: a PNG whose header lies about its size (a decompression bomb
//! in a few dozen bytes), for the upload and mail limits.

use std::io::Cursor;

/// A 1x1 PNG whose IHDR claims 20000x20000 (a few dozen bytes that would decode to 1.2 GB).
pub fn png_bomb() -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    image::RgbImage::new(1, 1)
        .write_to(&mut out, image::ImageFormat::Png)
        .expect("encode");
    let mut png = out.into_inner();
    assert_eq!(&png[12..16], b"IHDR");
    png[16..20].copy_from_slice(&20_000u32.to_be_bytes());
    png[20..24].copy_from_slice(&20_000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

/// CRC-32 (ISO-HDLC, as PNG chunks use).
fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
