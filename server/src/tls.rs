//! Optional TLS for the station (gcs.md §5 "optional TLS with a certificate generated at first
//! start").
//!
//! Why: phones' browsers give some APIs only to secure pages (the Gamepad API, for one), and a
//! token typed on a café's network should not cross it in clear. With `--tls` and no
//! certificate of its own, the station generates a self-signed certificate at its first start
//! (names: `localhost`, the machine's LAN address and the loopback addresses) and keeps it in
//! the data directory (`tls/cert.pem`, `tls/key.pem` 0600), so a browser that was told to trust
//! it once keeps trusting it. `--cert`/`--key` use the user's own files instead.

use std::fs;
use std::io::Write;
use std::net::IpAddr;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use serde::{Deserialize, Serialize};
use tokio_rustls::TlsAcceptor;

/// `[server.tls]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TlsConfig {
    /// Serve HTTPS (and WSS) instead of plain HTTP.
    pub enabled: bool,
    /// PEM certificate chain; empty: the generated one in the data directory.
    pub cert: Option<PathBuf>,
    /// PEM private key of `cert`.
    pub key: Option<PathBuf>,
}

/// Why TLS could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum TlsError {
    /// A certificate or key file could not be read or written.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        err: std::io::Error,
    },
    /// A PEM file holds no usable certificate or key.
    #[error("{path}: {detail}")]
    Pem {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// Only one of `cert` and `key` was given.
    #[error("give both --cert and --key, or neither (a certificate is then generated)")]
    HalfPair,
    /// The certificate could not be generated.
    #[error("cannot generate a certificate: {0}")]
    Generate(#[from] rcgen::Error),
    /// rustls refused the certificate and key.
    #[error("the certificate and key do not make a TLS configuration: {0}")]
    Rustls(#[from] rustls::Error),
}

/// The acceptor and where its certificate lives (printed at start).
pub struct Tls {
    /// Accepts TLS connections.
    pub acceptor: TlsAcceptor,
    /// The certificate in use.
    pub cert_path: PathBuf,
    /// Whether it was generated now.
    pub generated: bool,
}

/// The acceptor for `cfg`; generates (or reuses) the certificate in `data_dir` when none given.
pub fn setup(cfg: &TlsConfig, data_dir: &Path, names: &[IpAddr]) -> Result<Tls, TlsError> {
    let (cert_path, key_path, generated) = match (&cfg.cert, &cfg.key) {
        (Some(c), Some(k)) => (c.clone(), k.clone(), false),
        (None, None) => {
            let dir = data_dir.join("tls");
            let (c, k) = (dir.join("cert.pem"), dir.join("key.pem"));
            let generated = !(c.exists() && k.exists());
            if generated {
                generate(&dir, &c, &k, names)?;
            }
            (c, k, generated)
        }
        _ => return Err(TlsError::HalfPair),
    };
    let certs = CertificateDer::pem_file_iter(&cert_path)
        .and_then(|it| it.collect::<Result<Vec<_>, _>>())
        .map_err(|e| pem(&cert_path, e))?;
    if certs.is_empty() {
        return Err(TlsError::Pem {
            path: cert_path,
            detail: "no certificate in the file".into(),
        });
    }
    let key = PrivateKeyDer::from_pem_file(&key_path).map_err(|e| pem(&key_path, e))?;
    let provider = Arc::new(ring_provider());
    let config = rustls::ServerConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()?
        .with_no_client_auth()
        .with_single_cert(certs, key)?;
    Ok(Tls {
        acceptor: TlsAcceptor::from(Arc::new(config)),
        cert_path,
        generated,
    })
}

/// rustls's *ring* provider. It is deprecated only for lacking post-quantum key exchange; the
/// alternative (aws-lc-rs) needs cmake and a C toolchain setup this project does not carry, and
/// a station on a LAN is well served by the classic suites.
#[allow(deprecated)]
pub fn ring_provider() -> rustls::crypto::CryptoProvider {
    rustls::crypto::ring::default_provider()
}

fn pem(path: &Path, e: rustls::pki_types::pem::Error) -> TlsError {
    TlsError::Pem {
        path: path.to_owned(),
        detail: e.to_string(),
    }
}

/// A self-signed certificate for `localhost` and `names`, the key written 0600.
fn generate(dir: &Path, cert: &Path, key: &Path, names: &[IpAddr]) -> Result<(), TlsError> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |err| TlsError::Io { path, err }
    };
    fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .map_err(io(dir))?;
    let mut sans = vec!["localhost".to_owned()];
    sans.extend(names.iter().map(IpAddr::to_string));
    let rcgen::CertifiedKey { cert: c, key_pair } = rcgen::generate_simple_self_signed(sans)?;
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(key)
        .map_err(io(key))?;
    file.write_all(key_pair.serialize_pem().as_bytes())
        .map_err(io(key))?;
    fs::write(cert, c.pem()).map_err(io(cert))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn a_certificate_is_generated_once_and_reused() {
        let dir = tempfile::tempdir().unwrap();
        let names = [IpAddr::from([127, 0, 0, 1])];
        let first = setup(&TlsConfig::default(), dir.path(), &names).unwrap();
        assert!(first.generated);
        let key = dir.path().join("tls/key.pem");
        let mode = fs::metadata(&key).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let pem = fs::read(&first.cert_path).unwrap();
        let second = setup(&TlsConfig::default(), dir.path(), &names).unwrap();
        assert!(!second.generated);
        assert_eq!(fs::read(&second.cert_path).unwrap(), pem, "kept");
    }

    #[test]
    fn half_a_pair_or_a_bad_file_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let half = TlsConfig {
            enabled: true,
            cert: Some(dir.path().join("c.pem")),
            key: None,
        };
        assert!(matches!(
            setup(&half, dir.path(), &[]),
            Err(TlsError::HalfPair)
        ));
        fs::write(dir.path().join("c.pem"), "not a certificate").unwrap();
        fs::write(dir.path().join("k.pem"), "not a key").unwrap();
        let bad = TlsConfig {
            enabled: true,
            cert: Some(dir.path().join("c.pem")),
            key: Some(dir.path().join("k.pem")),
        };
        assert!(matches!(
            setup(&bad, dir.path(), &[]),
            Err(TlsError::Pem { .. })
        ));
    }
}
