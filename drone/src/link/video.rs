//! Video reception (drone.md §1.3, §2): TCP with reconnect and backoff, PaVE
//! de-framing on the async side, H.264 decoding on its own OS thread so a slow
//! decoder never delays commands or navdata.

use super::{Frame, Inner};
use crate::protocol::pave::{Deframer, PaveFrame};
use crate::video::H264Decoder;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::AsyncReadExt;
use tokio::net::TcpStream;

/// Frames queued for the decoder; when it is full a frame is dropped and the
/// decoder resynchronises on the next IDR.
const DECODE_QUEUE: usize = 8;

/// What the network side hands the decoder.
pub enum ToDecoder {
    /// A frame to decode.
    Frame(PaveFrame),
    /// Frames were lost: wait for the next IDR.
    Resync,
}

/// Start the decoder thread.
pub fn spawn_decoder(
    inner: Arc<Inner>,
) -> std::io::Result<(SyncSender<ToDecoder>, std::thread::JoinHandle<()>)> {
    let (tx, rx) = sync_channel(DECODE_QUEUE);
    let handle = std::thread::Builder::new()
        .name("link-h264".into())
        .spawn(move || decode_loop(rx, &inner))?;
    Ok((tx, handle))
}

fn decode_loop(rx: Receiver<ToDecoder>, inner: &Inner) {
    let mut decoder = match H264Decoder::new() {
        Ok(d) => d,
        Err(e) => return tracing::error!("H.264 decoder unavailable: {e}"),
    };
    let mut dropped = 0;
    while let Ok(msg) = rx.recv() {
        match msg {
            ToDecoder::Resync => decoder.resync(),
            ToDecoder::Frame(f) => show(&mut decoder, f, inner),
        }
        let now_dropped = decoder.dropped();
        inner
            .stats
            .frames_dropped
            .fetch_add(now_dropped - dropped, Ordering::Relaxed);
        dropped = now_dropped;
    }
}

fn show(decoder: &mut H264Decoder, f: PaveFrame, inner: &Inner) {
    match decoder.decode(&f.payload) {
        Ok(Some(bgr)) => {
            let received = Instant::now();
            inner.stats.frame(received);
            let frame = Frame {
                number: f.header.frame_number,
                timestamp_ms: f.header.timestamp_ms,
                bgr,
                received,
            };
            inner.frames.send_replace(Some(Arc::new(frame)));
        }
        Ok(None) => {}
        Err(e) => tracing::debug!("video frame {} not decoded: {e}", f.header.frame_number),
    }
}

/// Keep a video connection up until shutdown.
pub async fn run(drone: SocketAddr, inner: Arc<Inner>, decoder: SyncSender<ToDecoder>) {
    let cfg = &inner.cfg;
    let min_backoff = Duration::from_millis(cfg.video_backoff_ms.max(10));
    let max_backoff = Duration::from_millis(cfg.video_backoff_max_ms.max(cfg.video_backoff_ms));
    let mut backoff = min_backoff;
    let mut connected_before = false;
    let stop = super::stopped(&inner);
    tokio::pin!(stop);
    loop {
        let session = async {
            let stream =
                tokio::time::timeout(Duration::from_secs(2), TcpStream::connect(drone)).await;
            let Ok(Ok(stream)) = stream else { return false };
            if std::mem::replace(&mut connected_before, true) {
                inner.stats.video_reconnects.fetch_add(1, Ordering::Relaxed);
            }
            inner.stats.video_connected.store(1, Ordering::Relaxed);
            let got_frames = read_stream(stream, &inner, &decoder).await;
            inner.stats.video_connected.store(0, Ordering::Relaxed);
            let _ = decoder.try_send(ToDecoder::Resync);
            got_frames
        };
        tokio::select! {
            _ = &mut stop => return,
            got_frames = session => if got_frames { backoff = min_backoff },
        }
        tokio::select! {
            _ = &mut stop => return,
            _ = tokio::time::sleep(backoff) => {}
        }
        backoff = (backoff * 2).min(max_backoff);
    }
}

/// Read one connection until it fails or stays silent; true if it gave frames.
async fn read_stream(
    mut stream: TcpStream,
    inner: &Inner,
    decoder: &SyncSender<ToDecoder>,
) -> bool {
    let silence = Duration::from_millis(inner.cfg.video_timeout_ms.max(50));
    let mut deframer = Deframer::default();
    let mut buf = vec![0u8; 64 * 1024];
    let mut any = false;
    let mut gap = false;
    loop {
        let n = match tokio::time::timeout(silence, stream.read(&mut buf)).await {
            Ok(Ok(n)) if n > 0 => n,
            Err(_) if any => {
                inner.stats.video_stalls.fetch_add(1, Ordering::Relaxed);
                return any; // silent for too long: a stall
            }
            _ => return any, // closed or error
        };
        deframer.push(&buf[..n]);
        for item in deframer.frames() {
            match item {
                Ok(frame) => {
                    any = true;
                    inner.taps.video(&frame);
                    forward(decoder, frame, inner, &mut gap);
                }
                Err(_) => inner.stats.malformed(),
            }
        }
    }
}

/// Queue a frame for decoding. After a frame had to be dropped (decoder
/// queue full), P frames are dropped too until the next IDR, so the decoder
/// never sees a gap in its references.
fn forward(decoder: &SyncSender<ToDecoder>, frame: PaveFrame, inner: &Inner, gap: &mut bool) {
    if *gap && !frame.header.is_idr() {
        inner.stats.frames_dropped.fetch_add(1, Ordering::Relaxed);
        return;
    }
    match decoder.try_send(ToDecoder::Frame(frame)) {
        Ok(()) => *gap = false,
        Err(_) => {
            inner.stats.frames_dropped.fetch_add(1, Ordering::Relaxed);
            *gap = true;
        }
    }
}
