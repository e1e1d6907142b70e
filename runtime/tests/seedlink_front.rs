//! The project's SeedLink server as the field's clients speak to it
//! (`railquake_runtime::seedlink_front` over the `seedlink-rs-server`
//! crate's server), spoken to byte by byte as ObsPy and libslink do:
//! commands ended by a lone CR, INFO levels answered as INFO packets, and
//! `DATA` without a sequence number starting at the next packet.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use railquake_runtime::seedlink_front;
use railquake_runtime::seismic::miniseed::encode_steim2;
use seedlink_rs_server::{DataStore, SeedLinkServer};

const FRAME: usize = 520;

/// A server with the front before it: its store and the front's address.
fn server(rt: &tokio::runtime::Runtime) -> (DataStore, std::net::SocketAddr) {
    let server = rt.block_on(SeedLinkServer::bind("127.0.0.1:0")).unwrap();
    let store = server.store().clone();
    let connector = server.local_connector();
    rt.spawn(server.run());
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let address = listener.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::watch::channel(false);
    // Kept for the runtime's life: the front serves until it drops.
    std::mem::forget(stop);
    rt.spawn(seedlink_front::serve(listener, connector, stopped));
    (store, address)
}

/// Record k of channel HNZ of XX.BRG1: 100 samples at 100 Hz from second k.
fn push(store: &DataStore, k: i64) {
    let counts: Vec<i32> = (0..100).map(|i| i * 7 % 50).collect();
    let start = (1_767_225_600 + k) * 1_000_000_000;
    for r in encode_steim2(("XX", "BRG1", "", "HNZ"), start, 100.0, &counts).unwrap() {
        store.push("XX", "BRG1", &r).unwrap();
    }
}

fn read_exact(c: &mut TcpStream, n: usize) -> Vec<u8> {
    let mut b = vec![0u8; n];
    c.read_exact(&mut b).unwrap();
    b
}

/// One text line of the server's, CR LF stripped.
fn line(c: &mut TcpStream) -> String {
    let mut out = Vec::new();
    while !out.ends_with(b"\r\n") {
        out.extend(read_exact(c, 1));
    }
    String::from_utf8_lossy(&out[..out.len() - 2]).into_owned()
}

/// INFO packets until the last: their headers and the text of their
/// records (taken out by each record's data offset and sample count).
fn info(c: &mut TcpStream) -> (Vec<String>, String) {
    let (mut headers, mut text) = (Vec::new(), Vec::new());
    loop {
        let p = read_exact(c, FRAME);
        let header = String::from_utf8_lossy(&p[..8]).into_owned();
        let r = &p[8..];
        let n = u16::from_be_bytes([r[30], r[31]]) as usize;
        let at = u16::from_be_bytes([r[44], r[45]]) as usize;
        text.extend_from_slice(&r[at..at + n]);
        let last = header == "SLINFO  ";
        headers.push(header);
        if last {
            return (headers, String::from_utf8(text).unwrap());
        }
    }
}

#[test]
fn a_client_ending_commands_with_cr_gets_info_packets_and_only_new_data() {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let (store, address) = server(&rt);
    for k in 0..3 {
        push(&store, k);
    }
    let mut c = TcpStream::connect(address).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    // A lone CR ends each command, as ObsPy and libslink send them.
    c.write_all(b"HELLO\r").unwrap();
    assert!(line(&mut c).starts_with("SeedLink v3.1"));
    let _organization = line(&mut c);
    c.write_all(b"INFO CAPABILITIES\r").unwrap();
    let (headers, xml) = info(&mut c);
    assert!(
        headers.iter().all(|h| h.starts_with("SLINFO")),
        "{headers:?}"
    );
    assert!(xml.contains("<capability name=\"multistation\"/>"), "{xml}");
    c.write_all(b"INFO STREAMS\r\n").unwrap();
    let (_, xml) = info(&mut c);
    assert!(xml.contains("seedname=\"HNZ\""), "{xml}");
    c.write_all(b"INFO GAPS\n").unwrap();
    let (_, xml) = info(&mut c);
    assert!(xml.contains("<error>INFO GAPS"), "{xml}");
    for command in [&b"STATION BRG1 XX\r"[..], b"SELECT HNZ.D\r", b"DATA\r"] {
        c.write_all(command).unwrap();
        assert_eq!(line(&mut c), "OK");
    }
    c.write_all(b"END\r").unwrap();
    // The three records before DATA are not sent; the two after are.
    std::thread::sleep(Duration::from_millis(300));
    for k in 3..5 {
        push(&store, k);
    }
    let mut sequences = Vec::new();
    for k in 3..5 {
        let f = read_exact(&mut c, FRAME);
        assert_eq!(&f[..2], b"SL");
        sequences.push(u64::from_str_radix(std::str::from_utf8(&f[2..8]).unwrap(), 16).unwrap());
        // The record's start (BTIME's second, at byte 26 of the record):
        // 2026-01-01T00:00:0k.
        assert_eq!(f[8 + 26], k as u8);
    }
    assert_eq!(sequences[1], sequences[0] + 1, "{sequences:?}");
    c.set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let mut more = [0u8; 1];
    assert!(
        c.read(&mut more).is_err(),
        "a frame beyond the two new ones"
    );
}
