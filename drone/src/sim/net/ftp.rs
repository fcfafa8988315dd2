//! TCP 5551: the drone's FTP server, reduced to what clients use: anonymous
//! login, passive mode and `version.txt` (drone.md §1.3). Replies follow the
//! drone's busybox ftpd, including `227 PASV ok (h1,h2,h3,h4,p1,p2)`.

use crate::sim::settings::FIRMWARE_VERSION;
use crate::sim::shared::Shared;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};
use tokio::net::{TcpListener, TcpStream};

/// Longest command line accepted; a longer one ends the session.
const MAX_LINE: usize = 512;
/// How long a passive data port waits for the client.
const DATA_WAIT: Duration = Duration::from_secs(10);

/// Accept FTP clients until shutdown.
pub async fn serve(listener: TcpListener, shared: Arc<Shared>) {
    super::accept_until_shutdown(listener, &shared, |stream| {
        let stop = super::stopped(shared.shutdown.subscribe());
        tokio::spawn(async move {
            tokio::select! { _ = stop => {}, _ = session(stream) => {} }
        });
    })
    .await;
}

/// The one file the drone serves.
fn version_file() -> Vec<u8> {
    format!("{FIRMWARE_VERSION}\n").into_bytes()
}

async fn session(stream: TcpStream) -> std::io::Result<()> {
    let local_ip = stream.local_addr()?.ip();
    let (rd, mut wr) = stream.into_split();
    // Bound what one session may send (the line buffer cannot grow past it).
    let mut lines = BufReader::new(tokio::io::AsyncReadExt::take(rd, 1 << 20));
    wr.write_all(b"220 Operation successful\r\n").await?;
    let mut passive: Option<TcpListener> = None;
    let mut line = String::new();
    loop {
        line.clear();
        if lines.read_line(&mut line).await? == 0 || line.len() > MAX_LINE {
            return Ok(());
        }
        let (verb, arg) = split_command(&line);
        let reply = match verb.as_str() {
            "USER" => "331 Specify password\r\n".to_string(),
            "PASS" => "230 Operation successful\r\n".to_string(),
            "SYST" => "215 UNIX Type: L8\r\n".to_string(),
            "TYPE" | "MODE" | "STRU" | "NOOP" => "200 Operation successful\r\n".to_string(),
            "PWD" | "XPWD" => "257 \"/\"\r\n".to_string(),
            "CWD" | "CDUP" => "250 Operation successful\r\n".to_string(),
            "FEAT" => "211-Features:\r\n EPSV\r\n PASV\r\n SIZE\r\n211 Ok\r\n".to_string(),
            "SIZE" if is_version(&arg) => format!("213 {}\r\n", version_file().len()),
            "PASV" | "EPSV" => match open_passive(local_ip).await {
                Ok((l, port)) => {
                    passive = Some(l);
                    pasv_reply(&verb, local_ip, port)
                }
                Err(_) => "425 Can't open passive connection\r\n".to_string(),
            },
            "RETR" if is_version(&arg) => {
                let body = version_file();
                let head = format!(
                    "150 Opening BINARY connection for version.txt ({} bytes)\r\n",
                    body.len()
                );
                transfer(&mut wr, passive.take(), &head, &body).await?
            }
            "LIST" | "NLST" => {
                transfer(
                    &mut wr,
                    passive.take(),
                    "150 Directory listing\r\n",
                    listing(&verb).as_bytes(),
                )
                .await?
            }
            "RETR" | "SIZE" => "550 No such file\r\n".to_string(),
            "QUIT" => {
                wr.write_all(b"221 Goodbye\r\n").await?;
                return Ok(());
            }
            _ => "500 Unknown command\r\n".to_string(),
        };
        wr.write_all(reply.as_bytes()).await?;
    }
}

fn split_command(line: &str) -> (String, String) {
    let line = line.trim_end_matches(['\r', '\n']);
    let (verb, arg) = line.split_once(' ').unwrap_or((line, ""));
    (verb.to_ascii_uppercase(), arg.trim().to_string())
}

fn is_version(arg: &str) -> bool {
    arg.trim_start_matches('/') == "version.txt"
}

fn listing(verb: &str) -> String {
    if verb == "NLST" {
        "version.txt\r\n".to_string()
    } else {
        format!(
            "-rw-r--r--    1 0        0        {:>8} Jan  1 00:00 version.txt\r\n",
            version_file().len()
        )
    }
}

async fn open_passive(ip: IpAddr) -> std::io::Result<(TcpListener, u16)> {
    let l = TcpListener::bind(SocketAddr::new(ip, 0)).await?;
    let port = l.local_addr()?.port();
    Ok((l, port))
}

/// The passive-mode reply; for IPv4 exactly `227 PASV ok (h1,h2,h3,h4,p1,p2)`.
fn pasv_reply(verb: &str, ip: IpAddr, port: u16) -> String {
    match (verb, ip) {
        ("PASV", IpAddr::V4(v4)) => {
            let o = v4.octets();
            format!(
                "227 PASV ok ({},{},{},{},{},{})\r\n",
                o[0],
                o[1],
                o[2],
                o[3],
                port >> 8,
                port & 0xFF
            )
        }
        _ => format!("229 EPSV ok (|||{port}|)\r\n"),
    }
}

/// Send `body` over the passive data connection; returns the final reply.
async fn transfer(
    wr: &mut tokio::net::tcp::OwnedWriteHalf,
    passive: Option<TcpListener>,
    head: &str,
    body: &[u8],
) -> std::io::Result<String> {
    let Some(listener) = passive else {
        return Ok("425 Use PASV first\r\n".to_string());
    };
    wr.write_all(head.as_bytes()).await?;
    match tokio::time::timeout(DATA_WAIT, listener.accept()).await {
        Ok(Ok((mut data, _))) => {
            data.write_all(body).await?;
            data.shutdown().await?;
            Ok("226 Operation successful\r\n".to_string())
        }
        _ => Ok("425 Can't open data connection\r\n".to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pasv_reply_has_the_busybox_form() {
        let r = pasv_reply("PASV", "127.0.0.1".parse().unwrap(), 0x1234);
        assert_eq!(r, "227 PASV ok (127,0,0,1,18,52)\r\n");
        assert_eq!(
            pasv_reply("EPSV", "127.0.0.1".parse().unwrap(), 99),
            "229 EPSV ok (|||99|)\r\n"
        );
    }

    #[test]
    fn commands_split_case_insensitively() {
        assert_eq!(
            split_command("retr /version.txt\r\n"),
            ("RETR".into(), "/version.txt".into())
        );
        assert!(is_version("/version.txt") && !is_version("../etc/passwd"));
    }
}
