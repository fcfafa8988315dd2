//! The link's raw taps into the recorder (gcs.md §4 blackbox and raw video): an async task
//! that copies navdata and AT datagrams while the blackbox records, and PaVE frames while
//! video or blackbox records. A lagging tap only loses its oldest datagrams (counted as
//! dropped); the link never waits for it.
//!
//! The frames since the last IDR are kept while nothing records, and handed over first when
//! a recording starts, so the first frames the loop ticks on can be decoded again (replay)
//! and the raw video starts on an IDR.

use pursuit_drone::link::{TapReceivers, TappedFrame};
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::watch;

use super::{Data, RecorderHandle};

/// Forwards the taps until `stop` turns true or the link closes them.
pub async fn forward(mut taps: TapReceivers, rec: RecorderHandle, mut stop: watch::Receiver<bool>) {
    let mut gop: Vec<TappedFrame> = Vec::new();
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
                Ok(f) => video(&rec, &mut gop, f),
                Err(e) => if !lagged(&rec, e) { return },
            },
        }
    }
}

/// A PaVE frame: to the recorder while recording (after the kept GOP), else kept when it
/// belongs to the current GOP.
fn video(rec: &RecorderHandle, gop: &mut Vec<TappedFrame>, f: TappedFrame) {
    let recording = rec.blackbox_on() || rec.video_on();
    if f.frame.header.is_idr() {
        gop.clear();
    }
    if !recording {
        if f.frame.header.is_idr() || !gop.is_empty() {
            gop.push(f);
        }
        return;
    }
    for kept in gop.drain(..) {
        rec.offer(Data::Video(kept));
    }
    rec.offer(Data::Video(f));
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
