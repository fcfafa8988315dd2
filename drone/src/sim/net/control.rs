//! TCP 5559: the configuration dump, sent to connected clients after
//! AT*CTRL=…,4,0 (drone.md §1.1, §1.3).

use crate::sim::shared::Shared;
use std::sync::Arc;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// Send a dump to every connected control client; with none connected, keep
/// it for the next one (a client may connect right after asking).
pub fn publish(shared: &Shared, dump: Vec<u8>) {
    let dump = Arc::new(dump);
    if shared.dumps.send(dump.clone()).is_err() {
        *shared.pending_dump() = Some(dump);
    }
}

/// Accept control clients until shutdown.
pub async fn serve(listener: TcpListener, shared: Arc<Shared>) {
    super::accept_until_shutdown(listener, &shared, |stream| {
        tokio::spawn(client(stream, shared.clone()));
    })
    .await;
}

async fn client(stream: TcpStream, shared: Arc<Shared>) {
    let mut dumps = shared.dumps.subscribe();
    let (mut rd, mut wr) = stream.into_split();
    let mut sink = [0u8; 512];
    let pending = shared.pending_dump().take();
    if let Some(dump) = pending {
        if wr.write_all(&dump).await.is_err() {
            return;
        }
    }
    let stop = super::stopped(shared.shutdown.subscribe());
    tokio::pin!(stop);
    loop {
        tokio::select! {
            _ = &mut stop => return,
            r = rd.read(&mut sink) => if matches!(r, Ok(0) | Err(_)) { return },
            d = dumps.recv() => match d {
                Ok(dump) => if wr.write_all(&dump).await.is_err() { return },
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {}
                Err(_) => return,
            },
        }
    }
}
