//! The simulator's sockets (drone.md §1): one module per drone port.

pub mod at;
pub mod control;
pub mod ftp;
pub mod navdata;
pub mod video;

use super::config::SimError;
use std::net::{IpAddr, SocketAddr};
use tokio::net::{TcpListener, UdpSocket};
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
