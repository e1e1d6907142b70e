//! The SeedLink front the field's clients speak (docs/ground-motion-input.md,
//! "The SeedLink server"): a TCP front on the `seedlink-rs-server` crate's
//! server, reached in process through its `LocalConnector`, which mends
//! where that server leaves the protocol (SeedLink 3.1, FDSN's
//! specification) and passes everything else through:
//!
//! - a command ends with CR, LF or CR LF (the crate reads to LF only, so a
//!   client that ends its commands with a lone CR, as ObsPy and libslink
//!   do, gets no answer);
//! - `INFO` is answered with INFO packets: 8-byte `SLINFO *` headers (`SLINFO`
//!   and two spaces on the last) each before a 512-byte ASCII miniSEED log
//!   record holding a piece of the XML (the crate sends `SL000000` data
//!   frames and a text `END`). ID, STATIONS, STREAMS and CONNECTIONS carry
//!   the crate's XML, CAPABILITIES the front's own; any other level is one
//!   error INFO packet (channel `ERR`) naming it;
//! - `DATA` without a sequence number starts at the next packet (the crate
//!   replays its whole buffer): the front asks the crate, on a connection of
//!   its own, for the stations' last sequence numbers and sends `DATA` with
//!   the newest.
//!
//! The front forwards a client's commands in order and rewrites the crate's
//! replies in the same order, so a client that sends several commands at
//! once gets its answers as it sent them. SeedLink 4 connections
//! (`SLPROTO 4.0`) pass through unchanged.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

use seedlink_rs_server::LocalConnector;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;

/// Bytes of a v3 frame's header and payload.
const HEADER: usize = 8;
const PAYLOAD: usize = 512;
/// Where an INFO record's text starts: the fixed header and blockette 1000.
const TEXT_AT: usize = 56;
/// The longest command line the front takes \[bytes\].
const MAX_LINE: usize = 1024;

/// What the front does to the crate's reply to an `INFO` it forwarded.
#[derive(Clone, Debug, PartialEq)]
enum InfoReply {
    /// Carry the crate's XML in INFO packets.
    Repack,
    /// Replace it with this XML (a level the crate does not answer).
    Replace(String),
    /// Replace it with an error INFO packet naming this level.
    Error(String),
}

/// Splits a client's bytes into commands at CR, LF or CR LF.
#[derive(Debug, Default)]
struct CommandLines {
    partial: Vec<u8>,
}

impl CommandLines {
    /// The commands `bytes` completes (empty lines skipped; a line longer
    /// than [`MAX_LINE`] is cut there).
    fn push(&mut self, bytes: &[u8]) -> Vec<String> {
        let mut out = Vec::new();
        for &b in bytes {
            if b == b'\r' || b == b'\n' {
                if !self.partial.is_empty() {
                    out.push(String::from_utf8_lossy(&self.partial).trim().to_string());
                    self.partial.clear();
                }
            } else if self.partial.len() < MAX_LINE {
                self.partial.push(b);
            }
        }
        out.retain(|l| !l.is_empty());
        out
    }
}

/// The BTIME of `unix_s` (year, day of year, hour, minute, second, 0.1 ms).
fn btime(unix_s: f64) -> [u8; 10] {
    let secs = unix_s.max(0.0).floor() as i64;
    let tenth_ms = ((unix_s - secs as f64) * 1e4).floor() as u16;
    let (mut year, mut day) = (1970i64, secs.div_euclid(86_400));
    let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    loop {
        let len = if leap(year) { 366 } else { 365 };
        if day < len {
            break;
        }
        day -= len;
        year += 1;
    }
    let in_day = secs.rem_euclid(86_400);
    let mut b = [0u8; 10];
    b[0..2].copy_from_slice(&(year as u16).to_be_bytes());
    b[2..4].copy_from_slice(&((day + 1) as u16).to_be_bytes());
    b[4] = (in_day / 3600) as u8;
    b[5] = (in_day / 60 % 60) as u8;
    b[6] = (in_day % 60) as u8;
    b[8..10].copy_from_slice(&tenth_ms.to_be_bytes());
    b
}

/// One 512-byte ASCII miniSEED (v2) record of `text` (at most 456 bytes),
/// station INFO, channel `channel`, big-endian, blockette 1000 at 48.
fn ascii_record(sequence: usize, channel: &str, text: &[u8], unix_s: f64) -> [u8; PAYLOAD] {
    let mut r = [0u8; PAYLOAD];
    let n = text.len().min(PAYLOAD - TEXT_AT);
    r[0..6].copy_from_slice(format!("{:06}", sequence % 1_000_000).as_bytes());
    r[6] = b'D';
    r[7] = b' ';
    r[8..13].copy_from_slice(b"INFO ");
    r[13..15].copy_from_slice(b"  ");
    let mut ch = [b' '; 3];
    for (d, s) in ch.iter_mut().zip(channel.bytes()) {
        *d = s;
    }
    r[15..18].copy_from_slice(&ch);
    r[18..20].copy_from_slice(b"SL");
    r[20..30].copy_from_slice(&btime(unix_s));
    r[30..32].copy_from_slice(&(n as u16).to_be_bytes());
    // Sample rate factor and multiplier 0: no rate (a log record).
    r[39] = 1;
    r[44..46].copy_from_slice(&(TEXT_AT as u16).to_be_bytes());
    r[46..48].copy_from_slice(&48u16.to_be_bytes());
    // Blockette 1000: type, next (none), ASCII, big-endian, 2⁹ bytes.
    r[48..50].copy_from_slice(&1000u16.to_be_bytes());
    r[52] = 0;
    r[53] = 1;
    r[54] = 9;
    r[TEXT_AT..TEXT_AT + n].copy_from_slice(&text[..n]);
    r
}

fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// `xml` as INFO packets: `SLINFO *` before every record but the last,
/// `SLINFO  ` before the last, each record on channel `channel`.
fn info_packets(xml: &str, channel: &str) -> Vec<u8> {
    let mut chunks: Vec<&[u8]> = xml.as_bytes().chunks(PAYLOAD - TEXT_AT).collect();
    // An empty answer is still one (last) packet.
    if chunks.is_empty() {
        chunks.push(&[]);
    }
    let t = now_s();
    let mut out = Vec::with_capacity(chunks.len() * (HEADER + PAYLOAD));
    for (k, chunk) in chunks.iter().enumerate() {
        let last = k + 1 == chunks.len();
        out.extend_from_slice(if last { b"SLINFO  " } else { b"SLINFO *" });
        out.extend_from_slice(&ascii_record(k + 1, channel, chunk, t));
    }
    out
}

/// The XML of INFO CAPABILITIES: what this server does.
fn capabilities_xml() -> String {
    let mut xml = String::from("<?xml version=\"1.0\"?>\n<seedlink>\n");
    for name in [
        "dialup",
        "multistation",
        "window-extraction",
        "info:id",
        "info:capabilities",
        "info:stations",
        "info:streams",
        "info:connections",
    ] {
        xml.push_str(&format!("  <capability name=\"{name}\"/>\n"));
    }
    xml.push_str("</seedlink>\n");
    xml
}

/// The XML of an INFO error.
fn error_xml(level: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<seedlink>\n  <error>INFO {} is not supported by this server</error>\n</seedlink>\n",
        level.replace(['<', '>', '&', '"'], "")
    )
}

/// The command the front sends the crate for a v3 `INFO level`, and what it
/// does to the reply.
fn info_request(level: &str) -> (String, InfoReply) {
    let level = level.to_ascii_uppercase();
    match level.as_str() {
        "ID" | "STATIONS" | "STREAMS" | "CONNECTIONS" => {
            (format!("INFO {level}"), InfoReply::Repack)
        }
        // The crate answers ID; its reply is replaced whole.
        "CAPABILITIES" => ("INFO ID".into(), InfoReply::Replace(capabilities_xml())),
        _ => ("INFO ID".into(), InfoReply::Error(level)),
    }
}

/// The crate's INFO reply being read: its frames' text so far.
#[derive(Debug, Default)]
struct CrateInfo {
    xml: Vec<u8>,
}

/// Rewrites the crate's replies on one connection: text lines and the data
/// stream pass; the reply to each forwarded INFO becomes INFO packets.
#[derive(Debug, Default)]
struct Replies {
    buf: Vec<u8>,
    reading: Option<CrateInfo>,
}

impl Replies {
    /// Takes the crate's next bytes; returns what goes to the client.
    fn push(&mut self, bytes: &[u8], pending: &Mutex<VecDeque<InfoReply>>) -> Vec<u8> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::new();
        loop {
            let waiting = pending.lock().map_or(0, |p| p.len());
            if waiting == 0 && self.reading.is_none() {
                out.append(&mut self.buf);
                return out;
            }
            if self.reading.is_some() {
                if self.buf.starts_with(b"END\r\n") {
                    self.buf.drain(..5);
                    let xml = self.reading.take().map_or_else(Vec::new, |r| r.xml);
                    let reply = pending.lock().ok().and_then(|mut p| p.pop_front());
                    let xml = String::from_utf8_lossy(&xml).into_owned();
                    out.extend(match reply {
                        Some(InfoReply::Replace(own)) => info_packets(&own, "LOG"),
                        Some(InfoReply::Error(level)) => info_packets(&error_xml(&level), "ERR"),
                        _ => info_packets(&xml, "LOG"),
                    });
                    continue;
                }
                if self.buf.len() < HEADER + PAYLOAD {
                    // An END not yet whole, or a frame not yet whole.
                    return out;
                }
                let frame: Vec<u8> = self.buf.drain(..HEADER + PAYLOAD).collect();
                if let Some(r) = self.reading.as_mut() {
                    let text = &frame[HEADER..];
                    let end = text.iter().position(|b| *b == 0).unwrap_or(text.len());
                    r.xml.extend_from_slice(&text[..end]);
                }
                continue;
            }
            // An INFO is awaited: before it come the replies to the
            // commands sent earlier, text lines (an ERROR among them is an
            // earlier command's: the crate answers every level forwarded).
            if self.buf.len() < 2 {
                return out;
            }
            if self.buf.starts_with(b"SL") {
                self.reading = Some(CrateInfo::default());
                continue;
            }
            let Some(end) = self.buf.windows(2).position(|w| w == b"\r\n") else {
                return out;
            };
            out.extend(self.buf.drain(..end + 2));
        }
    }
}

/// The newest sequence number the crate's store holds, from its INFO
/// STATIONS on a connection of the front's own (`None`: no record yet).
async fn newest_sequence(connector: &LocalConnector) -> Option<u64> {
    let mut link = connector.connect();
    link.write_all(b"INFO STATIONS\r\n").await.ok()?;
    let mut reply = Vec::new();
    let mut buf = [0u8; 4096];
    while !reply.ends_with(b"END\r\n") {
        let n = link.read(&mut buf).await.ok()?;
        if n == 0 {
            return None;
        }
        reply.extend_from_slice(&buf[..n]);
    }
    let text: String = reply
        .chunks(HEADER + PAYLOAD)
        .filter(|f| f.len() == HEADER + PAYLOAD)
        .map(|f| String::from_utf8_lossy(&f[HEADER..]).replace('\0', ""))
        .collect();
    text.split("end_seq=\"")
        .skip(1)
        .filter_map(|rest| u64::from_str_radix(rest.split('"').next()?, 16).ok())
        .max()
}

/// Serves one client through the crate's handler.
async fn client(stream: TcpStream, connector: LocalConnector) {
    stream.set_nodelay(true).ok();
    let (mut from_client, mut to_client) = stream.into_split();
    let (mut from_crate, mut to_crate) = tokio::io::split(connector.connect());
    let pending = Arc::new(Mutex::new(VecDeque::new()));
    let replies_pending = Arc::clone(&pending);
    let down = tokio::spawn(async move {
        let mut replies = Replies::default();
        let mut buf = vec![0u8; 8192];
        loop {
            let n = match from_crate.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(n) => n,
            };
            let out = replies.push(&buf[..n], &replies_pending);
            if !out.is_empty() && to_client.write_all(&out).await.is_err() {
                break;
            }
        }
        let _ = to_client.shutdown().await;
    });
    let mut lines = CommandLines::default();
    let mut v4 = false;
    let mut buf = [0u8; 1024];
    'read: loop {
        let n = match from_client.read(&mut buf).await {
            Ok(0) | Err(_) => break,
            Ok(n) => n,
        };
        for line in lines.push(&buf[..n]) {
            let mut words = line.split_whitespace();
            let keyword = words.next().unwrap_or("").to_ascii_uppercase();
            let args: Vec<&str> = words.collect();
            let forward = match (keyword.as_str(), args.as_slice()) {
                ("SLPROTO", [version]) => {
                    v4 = *version == "4.0";
                    line
                }
                ("INFO", [level]) if !v4 => {
                    let (request, reply) = info_request(level);
                    if let Ok(mut p) = pending.lock() {
                        p.push_back(reply);
                    }
                    request
                }
                ("DATA", []) if !v4 => match newest_sequence(&connector).await {
                    Some(seq) => format!("DATA {:06X}", seq & 0xFF_FFFF),
                    None => line,
                },
                _ => line,
            };
            let mut bytes = forward.into_bytes();
            bytes.extend_from_slice(b"\r\n");
            if to_crate.write_all(&bytes).await.is_err() {
                break 'read;
            }
        }
    }
    drop(to_crate);
    let _ = down.await;
}

/// Accepts clients on `listener` until `shutdown` turns true, each served
/// through `connector`.
pub async fn serve(
    listener: TcpListener,
    connector: LocalConnector,
    mut shutdown: watch::Receiver<bool>,
) {
    loop {
        tokio::select! {
            accepted = listener.accept() => {
                if let Ok((stream, _)) = accepted {
                    tokio::spawn(client(stream, connector.clone()));
                }
            }
            _ = shutdown.changed() => break,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_end_at_cr_lf_or_both() {
        let mut lines = CommandLines::default();
        assert_eq!(lines.push(b"HELLO\r"), ["HELLO"]);
        assert_eq!(
            lines.push(b"\nSTATION BRG1 XX\r\nSELECT"),
            ["STATION BRG1 XX"]
        );
        assert_eq!(lines.push(b" ??HNZ.D\nEND\r"), ["SELECT ??HNZ.D", "END"]);
        assert!(lines.push(b"\r\n\n\r").is_empty());
    }

    /// An INFO packet's record: a miniSEED v2 fixed header whose data
    /// offset, sample count (the text's bytes) and blockette 1000 (ASCII,
    /// 512 bytes) let a reader take the text back out.
    #[test]
    fn info_packets_carry_the_xml_in_ascii_records() {
        let xml = "x".repeat(1000);
        let packets = info_packets(&xml, "LOG");
        assert_eq!(packets.len(), 3 * (HEADER + PAYLOAD));
        let mut text = Vec::new();
        for (k, p) in packets.chunks(HEADER + PAYLOAD).enumerate() {
            let header: &[u8] = if k == 2 { b"SLINFO  " } else { b"SLINFO *" };
            assert_eq!(&p[..8], header);
            let r = &p[HEADER..];
            assert_eq!(&r[15..18], b"LOG");
            let n = u16::from_be_bytes([r[30], r[31]]) as usize;
            let at = u16::from_be_bytes([r[44], r[45]]) as usize;
            assert_eq!(u16::from_be_bytes([r[48], r[49]]), 1000);
            assert_eq!((r[52], r[54]), (0, 9));
            text.extend_from_slice(&r[at..at + n]);
        }
        assert_eq!(text, xml.as_bytes());
    }

    #[test]
    fn btime_of_a_known_instant() {
        // 2024-03-01T12:34:56.789 UTC: day 61 of a leap year.
        let b = btime(1_709_296_496.789);
        assert_eq!(u16::from_be_bytes([b[0], b[1]]), 2024);
        assert_eq!(u16::from_be_bytes([b[2], b[3]]), 61);
        assert_eq!((b[4], b[5], b[6]), (12, 34, 56));
        assert_eq!(u16::from_be_bytes([b[8], b[9]]), 7890);
    }

    /// Regression: an earlier command's ERROR, arriving while an INFO was
    /// awaited, was taken for the INFO's and answered as an error INFO
    /// packet, and the INFO's own frames then passed raw. It passes as the
    /// text line it is, and the INFO that follows is repacked, into one
    /// packet even when its text is empty (none was sent before).
    #[test]
    fn an_earlier_commands_error_is_not_the_infos() {
        let pending = Mutex::new(VecDeque::from([InfoReply::Repack]));
        let mut replies = Replies::default();
        let mut crate_bytes = b"ERROR\r\n".to_vec();
        crate_bytes.extend_from_slice(b"SL000000");
        crate_bytes.extend_from_slice(&[0u8; PAYLOAD]);
        crate_bytes.extend_from_slice(b"END\r\n");
        let out = replies.push(&crate_bytes, &pending);
        assert_eq!(&out[..7], b"ERROR\r\n");
        assert_eq!(&out[7..15], b"SLINFO  ");
        assert_eq!(out.len(), 7 + HEADER + PAYLOAD);
    }

    /// The crate's INFO reply (SL000000 frames, then END) becomes INFO
    /// packets; the text lines before it pass as they came.
    #[test]
    fn the_crates_info_reply_becomes_info_packets_in_order() {
        let pending = Mutex::new(VecDeque::from([InfoReply::Repack]));
        let mut replies = Replies::default();
        let mut frame = b"SL000000".to_vec();
        let mut payload = vec![0u8; PAYLOAD];
        payload[..7].copy_from_slice(b"<a b=1>");
        frame.extend_from_slice(&payload);
        let mut crate_bytes = b"OK\r\n".to_vec();
        crate_bytes.extend_from_slice(&frame);
        crate_bytes.extend_from_slice(b"END\r\nOK\r\n");
        // In pieces, as a socket may deliver them.
        let mut out = Vec::new();
        for piece in crate_bytes.chunks(100) {
            out.extend(replies.push(piece, &pending));
        }
        assert_eq!(&out[..4], b"OK\r\n");
        assert_eq!(&out[4..12], b"SLINFO  ");
        let r = &out[12..12 + PAYLOAD];
        assert_eq!(&r[TEXT_AT..TEXT_AT + 7], b"<a b=1>");
        assert_eq!(&out[12 + PAYLOAD..], b"OK\r\n");
        assert!(pending.lock().unwrap().is_empty());
    }
}
