//! The link's H.264 decoder: Annex-B access units → 640x360 BGR (drone.md §2:
//! "drops frames before the first IDR"; §1.3: coded 640x368, displayed 640x360).

use super::nal::{nal_units, NalType};
use super::{VideoError, DISPLAY_HEIGHT, DISPLAY_WIDTH};
use opencv::core::{Mat, MatTraitManual, Scalar, CV_8UC1};
use opencv::imgproc;
use openh264::decoder::{DecodedYUV, Decoder, DecoderConfig};
use openh264::formats::YUVSource;
use openh264::OpenH264API;

/// openh264 decoder that waits for an IDR, crops to the displayed size and
/// converts to BGR.
pub struct H264Decoder {
    decoder: Decoder,
    synced: bool,
    dropped: u64,
    i420: Mat,
}

impl H264Decoder {
    /// A fresh decoder, waiting for its first IDR.
    pub fn new() -> Result<Self, VideoError> {
        let decoder = Decoder::with_api_config(OpenH264API::from_source(), DecoderConfig::new())?;
        let i420 = Mat::new_rows_cols_with_default(
            DISPLAY_HEIGHT * 3 / 2,
            DISPLAY_WIDTH,
            CV_8UC1,
            Scalar::all(0.0),
        )?;
        Ok(H264Decoder {
            decoder,
            synced: false,
            dropped: 0,
            i420,
        })
    }

    /// Access units dropped so far: before the first IDR, after a decode error
    /// until the next IDR, or too small to show 640x360.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Forget the stream (e.g. after a video reconnect): wait for the next IDR.
    pub fn resync(&mut self) {
        self.synced = false;
    }

    /// Decode one access unit. `Ok(None)` = nothing to show yet (dropped before
    /// an IDR, or the decoder needs more data). A corrupt unit is an error and
    /// the decoder then waits for the next IDR, so no smeared frames are shown.
    pub fn decode(&mut self, annexb: &[u8]) -> Result<Option<Mat>, VideoError> {
        if !self.synced {
            if !nal_units(annexb).iter().any(|u| u.0 == NalType::Idr) {
                self.dropped += 1;
                return Ok(None);
            }
            self.synced = true;
        }
        let yuv = match self.decoder.decode(annexb) {
            Ok(Some(yuv)) => yuv,
            Ok(None) => return Ok(None),
            Err(e) => {
                self.synced = false;
                self.dropped += 1;
                return Err(e.into());
            }
        };
        let (w, h) = yuv.dimensions();
        if w < DISPLAY_WIDTH as usize || h < DISPLAY_HEIGHT as usize {
            self.dropped += 1;
            return Err(VideoError::BadFrame(format!(
                "decoded {w}x{h}, need 640x360"
            )));
        }
        copy_cropped(&yuv, self.i420.data_bytes_mut()?);
        let mut bgr = Mat::default();
        imgproc::cvt_color(&self.i420, &mut bgr, imgproc::COLOR_YUV2BGR_I420, 0)?;
        Ok(Some(bgr))
    }
}

/// Copy the top-left 640x360 of a decoded picture into a contiguous I420 buffer
/// (Y plane, then U, then V), dropping the 8 padding rows of the coded 368.
fn copy_cropped(yuv: &DecodedYUV<'_>, out: &mut [u8]) {
    let (w, h) = (DISPLAY_WIDTH as usize, DISPLAY_HEIGHT as usize);
    let (sy, su, sv) = yuv.strides();
    let (y_out, rest) = out.split_at_mut(w * h);
    let (u_out, v_out) = rest.split_at_mut(w * h / 4);
    copy_plane(yuv.y(), sy, y_out, w, h);
    copy_plane(yuv.u(), su, u_out, w / 2, h / 2);
    copy_plane(yuv.v(), sv, v_out, w / 2, h / 2);
}

fn copy_plane(src: &[u8], stride: usize, dst: &mut [u8], w: usize, h: usize) {
    for (row, out) in dst.chunks_exact_mut(w).take(h).enumerate() {
        let start = row * stride;
        if let Some(line) = src.get(start..start + w) {
            out.copy_from_slice(line);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_frame_before_idr_is_dropped() {
        let mut d = H264Decoder::new().unwrap();
        let p_slice = [0u8, 0, 0, 1, 0x41, 0x9a, 0x00, 0x10];
        assert!(d.decode(&p_slice).unwrap().is_none());
        assert_eq!(d.dropped(), 1);
    }

    #[test]
    fn garbage_is_dropped_not_a_panic() {
        let mut d = H264Decoder::new().unwrap();
        for junk in [
            &b""[..],
            &b"PaVE garbage"[..],
            &[0, 0, 1, 0x65, 0xff, 0xff][..],
        ] {
            let _ = d.decode(junk);
        }
        assert!(d.dropped() >= 2);
    }
}
