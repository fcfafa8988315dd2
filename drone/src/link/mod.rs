//! The GCS side of the AR.Drone 2.0 link (drone.md §2): an async client that
//! sends AT commands every 30 ms (the latest PCMD or hover), wakes and parses
//! navdata, configures demo navdata with the ACK handshake, sends COMWDG when
//! the drone's watchdog bit is set, and keeps a video connection up with
//! reconnect and backoff, decoding H.264 on its own thread so commands and
//! navdata never wait on video. Malformed input is counted and dropped.

mod command;
mod config;
mod health;
mod navdata;
mod tap;
mod video;

pub use command::{Commander, LinkCommand};
pub use config::{DroneSetup, LinkConfig};
pub use health::LinkHealth;
pub use tap::{TapReceivers, Tapped, TappedFrame};

use crate::protocol::navdata::Navdata;
use health::Stats;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;
use tokio::sync::watch;

/// A decoded video frame (INTERFACES.md).
#[derive(Debug)]
pub struct Frame {
    /// PaVE frame number.
    pub number: u32,
    /// PaVE timestamp, ms.
    pub timestamp_ms: u32,
    /// 640x360 BGR pixels.
    pub bgr: opencv::core::Mat,
    /// When it was decoded.
    pub received: Instant,
}

/// Why the link could not start.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// A local socket could not be opened.
    #[error("cannot open the {what} socket: {source}")]
    Socket {
        /// Which socket.
        what: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// The decoder thread could not start.
    #[error("cannot start the video decoder thread: {0}")]
    Decoder(std::io::Error),
}

/// State shared by the link's tasks.
struct Inner {
    cfg: LinkConfig,
    commander: Mutex<Commander>,
    stats: Stats,
    navdata: watch::Sender<Option<Arc<Navdata>>>,
    frames: watch::Sender<Option<Arc<Frame>>>,
    shutdown: watch::Sender<bool>,
    taps: tap::Taps,
}

impl Inner {
    fn commander(&self) -> MutexGuard<'_, Commander> {
        self.commander.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Resolves when the link shuts down.
async fn stopped(inner: &Inner) {
    let mut rx = inner.shutdown.subscribe();
    while !*rx.borrow_and_update() {
        if rx.changed().await.is_err() {
            return;
        }
    }
}

/// A running link.
pub struct Link {
    inner: Arc<Inner>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    decoder: Option<std::thread::JoinHandle<()>>,
}

impl Link {
    /// Open the sockets and start the tasks. Returns at once: navdata and
    /// video arrive when the drone answers (see [`Link::health`]).
    pub async fn connect(cfg: LinkConfig) -> Result<Link, LinkError> {
        let local = unspecified(cfg.addr);
        let at = udp(local, "AT").await?;
        let nav = udp(local, "navdata").await?;
        let (navdata, _) = watch::channel(None);
        let (frames, _) = watch::channel(None);
        let inner = Arc::new(Inner {
            commander: Mutex::new(Commander::new(&cfg)),
            stats: Stats::default(),
            navdata,
            frames,
            shutdown: watch::channel(false).0,
            taps: tap::Taps::default(),
            cfg,
        });
        let (to_decoder, decoder) =
            video::spawn_decoder(inner.clone()).map_err(LinkError::Decoder)?;
        let c = &inner.cfg;
        let tasks = vec![
            tokio::spawn(command_loop(
                at,
                SocketAddr::new(c.addr, c.at_port),
                inner.clone(),
            )),
            tokio::spawn(navdata::run(
                nav,
                SocketAddr::new(c.addr, c.navdata_port),
                inner.clone(),
            )),
            tokio::spawn(video::run(
                SocketAddr::new(c.addr, c.video_port),
                inner.clone(),
                to_decoder,
            )),
        ];
        Ok(Link {
            inner,
            tasks,
            decoder: Some(decoder),
        })
    }

    /// Latest navdata packet.
    pub fn navdata(&self) -> watch::Receiver<Option<Arc<Navdata>>> {
        self.inner.navdata.subscribe()
    }

    /// Latest decoded frame.
    pub fn frames(&self) -> watch::Receiver<Option<Arc<Frame>>> {
        self.inner.frames.subscribe()
    }

    /// Subscribes to the raw navdata, AT and PaVE taps (recordings, gcs.md §4).
    pub fn taps(&self) -> TapReceivers {
        self.inner.taps.subscribe()
    }

    /// Set the command; the command loop repeats it every period (latest wins).
    pub fn send(&self, cmd: LinkCommand) {
        self.inner.commander().apply(cmd, Instant::now());
    }

    /// Queue a configuration write (`section:key`, value) with the ACK handshake.
    pub fn configure(&self, key: &str, value: &str) {
        self.inner.commander().queue_config(key, value);
    }

    /// Configuration writes still waiting for their handshake.
    pub fn pending_configs(&self) -> usize {
        self.inner.commander().pending_configs()
    }

    /// Health snapshot.
    pub fn health(&self) -> LinkHealth {
        let stale = Duration::from_millis(self.inner.cfg.video_timeout_ms.max(50));
        self.inner.stats.health(Instant::now(), stale)
    }

    /// Stop the tasks and the decoder thread.
    pub async fn shutdown(mut self) {
        let _ = self.inner.shutdown.send(true);
        for t in self.tasks.drain(..) {
            let _ = t.await;
        }
        if let Some(d) = self.decoder.take() {
            let _ = tokio::task::spawn_blocking(move || d.join()).await;
        }
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        let _ = self.inner.shutdown.send(true);
        for t in &self.tasks {
            t.abort();
        }
    }
}

/// Local address to bind: loopback for a loopback peer (tests, the built-in
/// simulator), else any.
fn unspecified(peer: IpAddr) -> IpAddr {
    match peer {
        IpAddr::V4(v4) if v4.is_loopback() => IpAddr::V4(Ipv4Addr::LOCALHOST),
        IpAddr::V6(v6) if v6.is_loopback() => IpAddr::V6(Ipv6Addr::LOCALHOST),
        IpAddr::V4(_) => IpAddr::V4(Ipv4Addr::UNSPECIFIED),
        IpAddr::V6(_) => IpAddr::V6(Ipv6Addr::UNSPECIFIED),
    }
}

async fn udp(local: IpAddr, what: &'static str) -> Result<UdpSocket, LinkError> {
    UdpSocket::bind(SocketAddr::new(local, 0))
        .await
        .map_err(|source| LinkError::Socket { what, source })
}

/// Send the current commands every `command_period_ms` (drone.md §1.1).
async fn command_loop(socket: UdpSocket, drone: SocketAddr, inner: Arc<Inner>) {
    let period = Duration::from_millis(inner.cfg.command_period_ms.max(1));
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let stop = stopped(&inner);
    tokio::pin!(stop);
    loop {
        tokio::select! {
            _ = &mut stop => return,
            _ = tick.tick() => {
                let datagram = {
                    let mut c = inner.commander();
                    let cmds = c.tick(Instant::now());
                    c.encode(&cmds)
                };
                let _ = socket.send_to(&datagram, drone).await;
                inner.taps.at(&datagram);
            }
        }
    }
}
