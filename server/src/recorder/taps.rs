//! The link's raw taps into the recorder (gcs.md §4 blackbox and raw video): an async task
//! that copies navdata and AT datagrams while the blackbox records, and PaVE frames while
//! video or blackbox records. A lagging tap only loses its oldest datagrams (counted as
//! dropped); the link never waits for it.

use pursuit_drone::link::TapReceivers;
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::watch;

use super::{Data, RecorderHandle};

/// Forwards the taps until `stop` turns true or the link closes them.
pub async fn forward(mut taps: TapReceivers, rec: RecorderHandle, mut stop: watch::Receiver<bool>) {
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
                Ok(f) if rec.blackbox_on() || rec.video_on() => rec.offer(Data::Video(f)),
                Ok(_) => {}
                Err(e) => if !lagged(&rec, e) { return },
            },
        }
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
