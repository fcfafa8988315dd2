//! The render + encode thread: ~30 frames per simulated second, each wrapped
//! in a PaVE header (drone.md §1.3) and broadcast to the video clients. It
//! runs on its own OS thread so rendering never stalls the protocol tasks.

use super::render::{camera_pose, Renderer};
use super::shared::{Shared, VideoPacket};
use super::truth::TruthRecord;
use super::world_control::{apply_pending, WorldRequest};
use crate::protocol::pave::{PaveFrame, PaveHeader};
use crate::video::{EncoderConfig, H264Encoder, CODED_HEIGHT, DISPLAY_HEIGHT, DISPLAY_WIDTH};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

/// Frame period, simulated s (drone.md §1.3: ~30 fps).
const FRAME_S: f64 = 1.0 / 30.0;
/// PaVE `stream_id` of the real 640x360 H.264 stream (the 64-byte capture).
const STREAM_ID: u16 = 5;

/// Start the thread.
pub fn spawn(
    shared: Arc<Shared>,
    cfg: EncoderConfig,
    renderer: Renderer,
    requests: std::sync::mpsc::Receiver<WorldRequest>,
) -> Result<std::thread::JoinHandle<()>, super::SimError> {
    let encoder = H264Encoder::drone(&cfg)?;
    let thread = std::thread::Builder::new()
        .name("sim-video".into())
        .spawn(move || {
            Feed {
                shared,
                encoder,
                renderer,
                requests,
                number: 0,
                position: 0,
                due: 0.0,
            }
            .run()
        })
        .map_err(|e| super::SimError::Config(format!("cannot start the video thread: {e}")))?;
    Ok(thread)
}

struct Feed {
    shared: Arc<Shared>,
    encoder: H264Encoder,
    renderer: Renderer,
    requests: std::sync::mpsc::Receiver<WorldRequest>,
    number: u32,
    position: u64,
    due: f64,
}

impl Feed {
    fn run(mut self) {
        let mut next = self.shared.clock.now();
        while !self.shared.stopping() {
            apply_pending(&self.requests, self.renderer.world_mut());
            if self.shared.video.receiver_count() == 0 {
                std::thread::sleep(Duration::from_millis(20));
                next = self.shared.clock.now();
                continue;
            }
            self.shared.clock.sleep_until_blocking(next);
            // A video stall fault: no frame is rendered, numbered or sent.
            let stalled = self.shared.drone().faults.state().video_stall;
            if !stalled {
                if let Err(e) = self.frame(next) {
                    tracing::warn!("simulator video frame failed: {e}");
                }
            }
            next += FRAME_S;
            let now = self.shared.clock.now();
            if next < now - 4.0 * FRAME_S {
                next = now; // behind (slow machine): skip frames, keep time true
            }
        }
    }

    fn frame(&mut self, t: f64) -> Result<(), Box<dyn std::error::Error>> {
        let (pose, channel) = {
            let d = self.shared.drone();
            (camera_pose(&d.flight.body), d.video_channel)
        };
        if self.shared.idr_request.swap(false, Ordering::SeqCst) {
            self.encoder.request_idr();
        }
        let bgr = self.renderer.render(t, &pose, channel)?;
        let enc = self.encoder.encode_bgr(bgr)?;
        self.number = self.number.wrapping_add(1);
        let delay = {
            let mut d = self.shared.drone();
            d.frame_index = self.number;
            d.faults.video_delay_s()
        };
        self.due = (t + delay).max(self.due);
        if channel != 1 {
            // The truth describes the front camera; bottom-camera frames have none.
            self.shared.truth.publish(TruthRecord {
                frame_number: self.number,
                time_s: t,
                truth: self.renderer.truth(t, &pose),
            });
        }
        let header = PaveHeader {
            frame_number: self.number,
            timestamp_ms: (t * 1000.0) as u32,
            frame_type: if enc.is_idr {
                PaveHeader::FRAME_IDR
            } else {
                PaveHeader::FRAME_P
            },
            header1_size: enc.sps_len,
            header2_size: enc.pps_len,
            stream_byte_position_lw: self.position as u32,
            stream_byte_position_uw: (self.position >> 32) as u32,
            ..stream_header()
        };
        self.position += enc.annexb.len() as u64;
        let bytes = PaveFrame::new(header, enc.annexb).encode()?;
        let _ = self.shared.video.send(Arc::new(VideoPacket {
            bytes,
            is_idr: enc.is_idr,
            due_s: self.due,
        }));
        Ok(())
    }
}

/// The fields every frame of the stream shares (as in the real captures).
fn stream_header() -> PaveHeader {
    PaveHeader {
        version: 2,
        codec: PaveHeader::CODEC_H264,
        encoded_width: DISPLAY_WIDTH as u16,
        encoded_height: CODED_HEIGHT as u16,
        display_width: DISPLAY_WIDTH as u16,
        display_height: DISPLAY_HEIGHT as u16,
        total_chunks: 1,
        chunk_index: 0,
        stream_id: STREAM_ID,
        total_slices: 1,
        slice_index: 0,
        ..PaveHeader::default()
    }
}
