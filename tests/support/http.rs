//! A deliberately small HTTP/1.1 client over a raw `TcpStream`, so the tests
//! see exactly what goes over the wire (status, every header, chunked framing
//! of streamed bodies such as MJPEG). Loopback only.

use std::io;
use std::net::SocketAddr;

use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpStream;

/// A parsed response head plus (for [`request`]) the whole body.
#[derive(Debug, Clone)]
pub struct Response {
    /// Status code.
    pub status: u16,
    /// Headers in order, names lower-cased.
    pub headers: Vec<(String, String)>,
    /// The body, chunked framing removed.
    pub body: Vec<u8>,
}

impl Response {
    /// The first header with this (lower-case) name.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// The body as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "body is not JSON ({e}): {:?}",
                String::from_utf8_lossy(&self.body)
            )
        })
    }
}

fn bad(msg: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg.into())
}

/// The request line and headers of a one-shot request (`Connection: close`, so the
/// response ends at EOF) with a body of `body_len` bytes.
fn request_head(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body_len: usize,
) -> String {
    let mut head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {body_len}\r\n"
    );
    for (name, value) in headers {
        head.push_str(&format!("{name}: {value}\r\n"));
    }
    head.push_str("\r\n");
    head
}

async fn send_head(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> io::Result<BufReader<TcpStream>> {
    assert!(addr.ip().is_loopback(), "tests talk to loopback only");
    let mut stream = TcpStream::connect(addr).await?;
    let head = request_head(addr, method, path, headers, body.len());
    stream.write_all(head.as_bytes()).await?;
    stream.write_all(body).await?;
    Ok(BufReader::new(stream))
}

async fn read_head(r: &mut BufReader<TcpStream>) -> io::Result<Response> {
    read_head_from(r).await
}

async fn read_head_from<R: tokio::io::AsyncBufRead + Unpin>(r: &mut R) -> io::Result<Response> {
    let mut line = String::new();
    r.read_line(&mut line).await?;
    let status = line
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad(format!("status line {line:?}")))?;
    let mut headers = Vec::new();
    loop {
        line.clear();
        if r.read_line(&mut line).await? == 0 {
            return Err(bad("eof in headers"));
        }
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        let (n, v) = l
            .split_once(':')
            .ok_or_else(|| bad(format!("header {l:?}")))?;
        headers.push((n.trim().to_ascii_lowercase(), v.trim().to_owned()));
    }
    Ok(Response {
        status,
        headers,
        body: Vec::new(),
    })
}

/// One request; reads the whole response (the server closes after it).
pub async fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> io::Result<Response> {
    let mut r = send_head(addr, method, path, headers, body).await?;
    let mut resp = read_head(&mut r).await?;
    if resp.header("transfer-encoding") == Some("chunked") {
        let mut body = Body {
            r,
            buf: Vec::new(),
            chunked: true,
        };
        while body.fill().await? {}
        resp.body = body.buf;
    } else {
        r.read_to_end(&mut resp.body).await?;
    }
    Ok(resp)
}

/// A response whose body is read on demand (streams such as MJPEG).
pub struct Streaming {
    /// Status and headers.
    pub head: Response,
    body: Body,
}

struct Body {
    r: BufReader<TcpStream>,
    buf: Vec<u8>,
    chunked: bool,
}

impl Body {
    /// Reads more body bytes into `buf`; `false` at the end of the body.
    async fn fill(&mut self) -> io::Result<bool> {
        if !self.chunked {
            let mut tmp = [0u8; 16 * 1024];
            let n = self.r.read(&mut tmp).await?;
            self.buf.extend_from_slice(&tmp[..n]);
            return Ok(n > 0);
        }
        let mut line = String::new();
        self.r.read_line(&mut line).await?;
        let size = usize::from_str_radix(line.trim().split(';').next().unwrap_or(""), 16)
            .map_err(|_| bad(format!("chunk size {line:?}")))?;
        let start = self.buf.len();
        self.buf.resize(start + size, 0);
        self.r.read_exact(&mut self.buf[start..]).await?;
        let mut crlf = [0u8; 2];
        self.r.read_exact(&mut crlf).await?;
        Ok(size > 0)
    }
}

/// Sends a request and returns once the response head is in.
pub async fn stream(
    addr: SocketAddr,
    path: &str,
    headers: &[(&str, &str)],
) -> io::Result<Streaming> {
    let mut r = send_head(addr, "GET", path, headers, b"").await?;
    let head = read_head(&mut r).await?;
    let chunked = head.header("transfer-encoding") == Some("chunked");
    Ok(Streaming {
        head,
        body: Body {
            r,
            buf: Vec::new(),
            chunked,
        },
    })
}

impl Streaming {
    /// The next part of a `multipart/x-mixed-replace` body: its headers and payload.
    pub async fn next_part(
        &mut self,
        boundary: &str,
    ) -> io::Result<(Vec<(String, String)>, Vec<u8>)> {
        let delimiter = format!("--{boundary}\r\n");
        let head_end = loop {
            if let Some(end) = find(&self.body.buf, b"\r\n\r\n") {
                break end;
            }
            if !self.body.fill().await? {
                return Err(bad("stream ended"));
            }
        };
        let head = String::from_utf8_lossy(&self.body.buf[..head_end]).into_owned();
        let rest = head
            .strip_prefix(&delimiter)
            .ok_or_else(|| bad(format!("part does not start with the boundary: {head:?}")))?;
        let headers: Vec<(String, String)> = rest
            .split("\r\n")
            .filter_map(|l| l.split_once(':'))
            .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_owned()))
            .collect();
        let len: usize = headers
            .iter()
            .find(|(n, _)| n == "content-length")
            .and_then(|(_, v)| v.parse().ok())
            .ok_or_else(|| bad("part without Content-Length"))?;
        let start = head_end + 4;
        while self.body.buf.len() < start + len + 2 {
            if !self.body.fill().await? {
                return Err(bad("stream ended inside a part"));
            }
        }
        let payload = self.body.buf[start..start + len].to_vec();
        if &self.body.buf[start + len..start + len + 2] != b"\r\n" {
            return Err(bad("part payload not followed by CRLF"));
        }
        self.body.buf.drain(..start + len + 2);
        Ok((headers, payload))
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// A `multipart/form-data` body with one file part: (content type header value, body).
pub fn multipart(
    field: &str,
    filename: &str,
    content_type: &str,
    data: &[u8],
) -> (String, Vec<u8>) {
    const BOUNDARY: &str = "pursuit-test-boundary-7d1c";
    let mut body = format!(
        "--{BOUNDARY}\r\nContent-Disposition: form-data; name=\"{field}\"; filename=\"{filename}\"\r\n\
         Content-Type: {content_type}\r\n\r\n"
    )
    .into_bytes();
    body.extend_from_slice(data);
    body.extend_from_slice(format!("\r\n--{BOUNDARY}--\r\n").as_bytes());
    (format!("multipart/form-data; boundary={BOUNDARY}"), body)
}

/// One request whose body is written while the response is read, so a server that answers
/// before reading a large body (413) is seen answering instead of as a write error.
pub async fn upload(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> io::Result<Response> {
    assert!(addr.ip().is_loopback(), "tests talk to loopback only");
    let stream = TcpStream::connect(addr).await?;
    let (read, mut write) = stream.into_split();
    let head = request_head(addr, method, path, headers, body.len());
    let body = body.to_vec();
    // The task returns the write half so it stays open (no FIN) until the response is in:
    // the server treats a half-closed connection as a client that went away. The server may
    // also stop reading (and close) once it has refused the body: that write error is fine.
    let writer = tokio::spawn(async move {
        write.write_all(head.as_bytes()).await?;
        write.write_all(&body).await?;
        io::Result::Ok(write)
    });
    let mut r = BufReader::new(read);
    let mut resp = read_head_from(&mut r).await?;
    r.read_to_end(&mut resp.body).await.ok();
    writer.abort();
    Ok(resp)
}
