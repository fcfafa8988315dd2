//! TCP 5555: the video stream (drone.md §1.3). Every new connection starts
//! with an IDR; a client too slow to keep up skips to the next IDR.

use crate::sim::shared::{Shared, VideoPacket};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::broadcast::error::RecvError;

/// Accept video clients until shutdown.
pub async fn serve(listener: TcpListener, shared: Arc<Shared>) {
    super::accept_until_shutdown(listener, &shared, |stream| {
        let _ = stream.set_nodelay(true);
        tokio::spawn(client(stream, shared.clone()));
    })
    .await;
}

async fn client(stream: TcpStream, shared: Arc<Shared>) {
    let mut frames = shared.video.subscribe();
    shared.idr_request.store(true, Ordering::SeqCst);
    shared.drone().video_clients += 1;
    let (mut rd, mut wr) = stream.into_split();
    let stop = super::stopped(shared.shutdown.subscribe());
    tokio::pin!(stop);
    let mut synced = false;
    let mut sink = [0u8; 256];
    loop {
        tokio::select! {
            _ = &mut stop => break,
            r = rd.read(&mut sink) => if matches!(r, Ok(0) | Err(_)) { break },
            f = frames.recv() => match f {
                Ok(packet) => {
                    if !send(&mut wr, &packet, &mut synced, &shared).await {
                        break;
                    }
                }
                Err(RecvError::Lagged(_)) => {
                    synced = false;
                    shared.idr_request.store(true, Ordering::SeqCst);
                }
                Err(RecvError::Closed) => break,
            },
        }
    }
    let mut d = shared.drone();
    d.video_clients = d.video_clients.saturating_sub(1);
}

/// Write a frame once the client is synced on an IDR, not before its due time (a
/// latency fault); false = client gone.
async fn send(
    wr: &mut tokio::net::tcp::OwnedWriteHalf,
    packet: &VideoPacket,
    synced: &mut bool,
    shared: &Shared,
) -> bool {
    *synced |= packet.is_idr;
    if !*synced {
        return true;
    }
    shared.clock.sleep_until(packet.due_s).await;
    wr.write_all(&packet.bytes).await.is_ok()
}
