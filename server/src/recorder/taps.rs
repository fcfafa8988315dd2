//! The link's raw taps into the recorder (gcs.md §4 blackbox and raw video): an async task
//! that copies navdata and AT datagrams while the blackbox records, and PaVE frames while
//! video or blackbox records. A lagging tap only loses its oldest datagrams (counted as
//! dropped); the link never waits for it.
//!
//! The frames since the last IDR are kept, and handed over first when a recording starts, so
//! the first frames the loop ticks on can be decoded again (replay) and the raw video starts
//! on an IDR.

use pursuit_drone::link::{TapReceivers, TappedFrame};
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::watch;

use super::{Data, RecorderHandle};

/// Forwards the taps until `stop` turns true or the link closes them.
pub async fn forward(mut taps: TapReceivers, rec: RecorderHandle, mut stop: watch::Receiver<bool>) {
    let mut gop = Gop::default();
    loop {
        tokio::select! {
            _ = stop.wait_for(|s| *s) => return,
            n = taps.navdata.recv() => match n {
                Ok(t) if rec.blackbox_on() => rec.offer(Data::Navdata(t)),
                Ok(_) => {}
                Err(e) => if !lagged(&rec, e) { return },
            },
            a = taps.at.recv() => match a {
                Ok(t) if rec.blackbox_on() => rec.offer(Data::At(t)),
                Ok(_) => {}
                Err(e) => if !lagged(&rec, e) { return },
            },
            v = taps.video.recv() => match v {
                Ok(f) => {
                    let recording = rec.blackbox_on() || rec.video_on();
                    for f in gop.on_frame(f, recording) {
                        rec.offer(Data::Video(f.clone()));
                    }
                }
                Err(e) => if !lagged(&rec, e) { return },
            },
        }
    }
}

/// Most frames kept since an IDR: 10 s of the drone's 30 fps video. The drone sends an IDR
/// about every 15 frames (drone.md §1.3), so only a stream whose IDRs stopped coming reaches
/// it; without it such a stream would grow the kept list for as long as it ran. Past it the
/// list is dropped until the next IDR, as before the first one.
const MAX_GOP_FRAMES: usize = 300;

/// The frames since the last IDR (kept whether or not anything records, so that a recording
/// started at any time, also right after another one stopped, begins on an IDR), at most
/// [`MAX_GOP_FRAMES`].
#[derive(Default)]
struct Gop {
    kept: Vec<TappedFrame>,
    recording: bool,
    /// What [`Gop::on_frame`] hands over, refilled on each call: at 30 fps a fresh `Vec` per
    /// frame would be an allocation per frame for as long as the stream runs.
    out: Vec<TappedFrame>,
}

impl Gop {
    /// A PaVE frame in: the frames to hand the recorder now, in stream order — the kept GOP
    /// when a recording starts, then each frame as it comes; nothing while none records.
    fn on_frame(&mut self, f: TappedFrame, recording: bool) -> &[TappedFrame] {
        let idr = f.frame.header.is_idr();
        if idr || self.kept.len() >= MAX_GOP_FRAMES {
            self.kept.clear();
        }
        if idr || !self.kept.is_empty() {
            self.kept.push(f.clone());
        }
        let starts = recording && !self.recording;
        self.recording = recording;
        self.out.clear();
        if starts && !self.kept.is_empty() {
            self.out.extend_from_slice(&self.kept);
        } else if recording {
            self.out.push(f);
        }
        &self.out
    }
}

/// Counts a lag as drops; false when the tap is closed.
fn lagged(rec: &RecorderHandle, e: RecvError) -> bool {
    match e {
        RecvError::Lagged(n) => {
            if rec.video_on() || rec.blackbox_on() {
                rec.shared
                    .dropped
                    .fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            }
            true
        }
        RecvError::Closed => false,
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::time::Instant;

    use pursuit_drone::protocol::pave::{PaveFrame, PaveHeader};

    use super::*;

    fn frame(n: u32, idr: bool) -> TappedFrame {
        let header = PaveHeader {
            frame_number: n,
            frame_type: if idr {
                PaveHeader::FRAME_IDR
            } else {
                PaveHeader::FRAME_P
            },
            ..PaveHeader::default()
        };
        TappedFrame {
            at: Instant::now(),
            frame: Arc::new(PaveFrame::new(header, vec![0, 0, 0, 1])),
        }
    }

    fn numbers(frames: &[TappedFrame]) -> Vec<u32> {
        frames.iter().map(|f| f.frame.header.frame_number).collect()
    }

    #[test]
    fn a_recording_starts_with_the_gop_in_progress() {
        let mut gop = Gop::default();
        // P frames before the first IDR cannot be decoded: not kept.
        assert!(gop.on_frame(frame(1, false), false).is_empty());
        assert!(gop.on_frame(frame(2, true), false).is_empty());
        assert!(gop.on_frame(frame(3, false), false).is_empty());
        assert_eq!(numbers(gop.on_frame(frame(4, false), true)), [2, 3, 4]);
        assert_eq!(numbers(gop.on_frame(frame(5, false), true)), [5]);
    }

    #[test]
    fn a_new_idr_replaces_the_kept_gop() {
        let mut gop = Gop::default();
        for (n, idr) in [(1, true), (2, false), (3, true), (4, false)] {
            assert!(gop.on_frame(frame(n, idr), false).is_empty());
        }
        assert_eq!(numbers(gop.on_frame(frame(5, true), true)), [5]);
        // Stopped and started again within that GOP: it is handed over from its IDR.
        assert!(gop.on_frame(frame(6, false), false).is_empty());
        assert_eq!(numbers(gop.on_frame(frame(7, false), true)), [5, 6, 7]);
        assert_eq!(numbers(gop.on_frame(frame(8, true), true)), [8]);
    }

    #[test]
    fn a_stream_without_idrs_keeps_at_most_the_bound_then_waits_for_the_next_idr() {
        let mut gop = Gop::default();
        assert!(gop.on_frame(frame(0, true), false).is_empty());
        for n in 1..MAX_GOP_FRAMES as u32 {
            assert!(gop.on_frame(frame(n, false), false).is_empty());
        }
        assert_eq!(gop.kept.len(), MAX_GOP_FRAMES);
        // The next P frame drops the list: nothing is kept until an IDR comes.
        let next = MAX_GOP_FRAMES as u32;
        assert!(gop.on_frame(frame(next, false), false).is_empty());
        assert!(gop.kept.is_empty());
        assert_eq!(
            numbers(gop.on_frame(frame(next + 1, false), true)),
            [next + 1]
        );
        assert!(gop.on_frame(frame(next + 2, true), false).is_empty());
        assert_eq!(
            numbers(gop.on_frame(frame(next + 3, false), true)),
            [next + 2, next + 3]
        );
    }
}
