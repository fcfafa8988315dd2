//! The simulator's sockets (drone.md §1): one module per drone port.

pub mod at;
pub mod control;
pub mod ftp;
pub mod navdata;
pub mod video;

use super::config::SimError;
use super::shared::Shared;
use std::net::{IpAddr, SocketAddr};
use tokio::net::{TcpListener, TcpStream, UdpSocket};
use tokio::sync::watch;

/// Bind a UDP port (0 = OS-assigned).
pub async fn bind_udp(ip: IpAddr, port: u16, what: &'static str) -> Result<UdpSocket, SimError> {
    let addr = SocketAddr::new(ip, port);
    UdpSocket::bind(addr)
        .await
        .map_err(|source| SimError::Bind { what, addr, source })
}

/// Bind a TCP port (0 = OS-assigned).
pub async fn bind_tcp(ip: IpAddr, port: u16, what: &'static str) -> Result<TcpListener, SimError> {
    let addr = SocketAddr::new(ip, port);
    TcpListener::bind(addr)
        .await
        .map_err(|source| SimError::Bind { what, addr, source })
}

/// Resolves when shutdown is signalled.
pub async fn stopped(mut rx: watch::Receiver<bool>) {
    while !*rx.borrow_and_update() {
        if rx.changed().await.is_err() {
            return;
        }
    }
}

/// Accepts TCP clients until shutdown, handing each connection to `client` (which spawns its
/// session): the one accept loop of the simulator's TCP ports, so each stops the same way.
pub async fn accept_until_shutdown(
    listener: TcpListener,
    shared: &Shared,
    mut client: impl FnMut(TcpStream),
) {
    let stop = stopped(shared.shutdown.subscribe());
    tokio::pin!(stop);
    loop {
        tokio::select! {
            _ = &mut stop => return,
            r = listener.accept() => if let Ok((stream, _)) = r {
                client(stream);
            }
        }
    }
}
