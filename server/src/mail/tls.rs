//! TLS for the mailbox connection (gcs.md §3 "over TLS (implicit TLS ports, or STARTTLS for
//! IMAP)"): rustls with the ring provider, the Mozilla roots (webpki-roots) plus the
//! certificates of an optional `ca_file`, and the server name checked against `host`.
//!
//! The connection type is a boxed [`MailStream`], so IMAP and POP3 code is the same whether it
//! runs over TLS or (on loopback only, see [`super::config`]) plain TCP; [`connect`] is the one
//! way both open it.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use rustls_pki_types::pem::PemObject;
use rustls_pki_types::{CertificateDer, ServerName};
use tokio::io::{AsyncRead, AsyncWrite};
use tokio::net::TcpStream;
use tokio_rustls::rustls::{ClientConfig, RootCertStore};
use tokio_rustls::TlsConnector;

use super::config::{MailConfig, TlsMode};

/// A byte stream to a mail server: plain TCP or TLS over it.
pub trait Stream: AsyncRead + AsyncWrite + Unpin + Send + std::fmt::Debug {}
impl<T: AsyncRead + AsyncWrite + Unpin + Send + std::fmt::Debug> Stream for T {}

/// The boxed connection the fetchers use.
pub type MailStream = Box<dyn Stream>;

/// Why a connection could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// TCP or TLS I/O failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The connection took longer than the timeout.
    #[error("timed out after {0:?}")]
    Timeout(Duration),
    /// `host` is not a valid TLS server name.
    #[error("{0:?} is not a valid TLS server name")]
    ServerName(String),
    /// The CA file holds no usable certificate.
    #[error("ca_file {path}: {err}")]
    CaFile {
        /// The file.
        path: String,
        /// What was wrong.
        err: String,
    },
}

/// A TLS client for one mail server name.
#[derive(Clone)]
pub struct Tls {
    connector: TlsConnector,
    name: ServerName<'static>,
}

impl Tls {
    /// The client trusting the Mozilla roots (webpki-roots) plus `ca_file` (empty path: none).
    pub fn new(host: &str, ca_file: &Path) -> Result<Tls, ConnectError> {
        let mut roots = RootCertStore::empty();
        roots.extend(webpki_roots::TLS_SERVER_ROOTS.iter().cloned());
        if !ca_file.as_os_str().is_empty() {
            add_ca_file(&mut roots, ca_file)?;
        }
        // The station's provider, ring (see `crate::tls::ring_provider` for why).
        let provider = Arc::new(crate::tls::ring_provider());
        let config = ClientConfig::builder_with_provider(provider)
            .with_safe_default_protocol_versions()
            .map_err(|e| std::io::Error::other(e.to_string()))?
            .with_root_certificates(roots)
            .with_no_client_auth();
        let host = host.trim().trim_start_matches('[').trim_end_matches(']');
        let name = ServerName::try_from(host.to_owned())
            .map_err(|_| ConnectError::ServerName(host.to_owned()))?;
        Ok(Tls {
            connector: TlsConnector::from(Arc::new(config)),
            name,
        })
    }

    /// Runs the TLS handshake over `io`.
    pub async fn wrap<IO>(&self, io: IO) -> Result<MailStream, ConnectError>
    where
        IO: AsyncRead + AsyncWrite + Unpin + Send + std::fmt::Debug + 'static,
    {
        let stream = self.connector.connect(self.name.clone(), io).await?;
        Ok(Box::new(stream))
    }
}

/// The TLS client `cfg` asks for (`None` with `tls = "none"`).
pub fn client_for(cfg: &MailConfig) -> Result<Option<Tls>, String> {
    if cfg.tls == TlsMode::None {
        return Ok(None);
    }
    Tls::new(&cfg.host, &cfg.ca_file)
        .map(Some)
        .map_err(|e| e.to_string())
}

fn add_ca_file(roots: &mut RootCertStore, path: &Path) -> Result<(), ConnectError> {
    let err = |e: String| ConnectError::CaFile {
        path: path.display().to_string(),
        err: e,
    };
    let certs: Vec<CertificateDer<'static>> = CertificateDer::pem_file_iter(path)
        .map_err(|e| err(e.to_string()))?
        .collect::<Result<_, _>>()
        .map_err(|e| err(e.to_string()))?;
    if certs.is_empty() {
        return Err(err("no PEM certificate in the file".into()));
    }
    for cert in certs {
        roots.add(cert).map_err(|e| err(e.to_string()))?;
    }
    Ok(())
}

/// TCP to `host:port` within `timeout`.
pub async fn tcp(host: &str, port: u16, timeout: Duration) -> Result<TcpStream, ConnectError> {
    let host = host.trim().trim_start_matches('[').trim_end_matches(']');
    let s = tokio::time::timeout(timeout, TcpStream::connect((host, port)))
        .await
        .map_err(|_| ConnectError::Timeout(timeout))??;
    s.set_nodelay(true)?;
    Ok(s)
}

/// The connection to `cfg.host:cfg.port` as `cfg.tls` asks: implicit TLS wraps the TCP
/// connection at once; STARTTLS first runs `starttls` on the plain connection (the protocol's
/// own plain-text exchange, which only IMAP has here) and then wraps what it returns; `none`
/// (loopback only) stays plain. Every step is bounded by `timeout_s`.
pub async fn connect<U, F>(
    cfg: &MailConfig,
    tls: Option<&Tls>,
    starttls: U,
) -> Result<MailStream, String>
where
    U: FnOnce(TcpStream) -> F,
    F: std::future::Future<Output = Result<TcpStream, String>>,
{
    let timeout = Duration::from_secs(cfg.timeout_s);
    let tcp = tcp(&cfg.host, cfg.port, timeout)
        .await
        .map_err(|e| format!("connect {}:{}: {e}", cfg.host, cfg.port))?;
    match (cfg.tls, tls) {
        (TlsMode::Implicit, Some(tls)) => bounded(timeout, tls.wrap(tcp)).await,
        (TlsMode::Starttls, Some(tls)) => {
            let plain = bounded(timeout, starttls(tcp)).await?;
            bounded(timeout, tls.wrap(plain)).await
        }
        _ => Ok(Box::new(tcp)),
    }
}

/// Runs `fut` within `timeout` (every exchange with a server is bounded: a server that stops
/// answering counts as gone and the poller reconnects).
pub async fn bounded<T, E>(
    timeout: Duration,
    fut: impl std::future::Future<Output = Result<T, E>>,
) -> Result<T, String>
where
    E: std::fmt::Display,
{
    match tokio::time::timeout(timeout, fut).await {
        Ok(r) => r.map_err(|e| e.to_string()),
        Err(_) => Err(format!("no answer within {timeout:?}")),
    }
}
