//! A station's SeedLink connection, on its own thread (a current-thread
//! tokio runtime inside it, so the rest of the runtime stays synchronous): connects,
//! selects the station's channels, streams, and on any loss reconnects with
//! a growing back-off, resuming from the last sequence number it passed on.
//! Frames go to the ingest thread over a channel with their arrival time;
//! a frame the stream had already delivered (a server that resends the one
//! `DATA n` names) is dropped here; a server that numbers afresh after a
//! restart without its buffer is followed (its repeated samples, if any,
//! are dropped by time in the ingest).
//!
//! Protocol v3 (SeedLink 3.1, which every server speaks): 512-byte
//! miniSEED v2 records, 24-bit sequence numbers that wrap.

use std::sync::mpsc::Sender;
use std::time::{Duration, SystemTime};

use seedlink_rs_client::{ClientConfig, SeedLinkClient};
use seedlink_rs_protocol::SequenceNumber;

/// What the connection thread tells the ingest.
#[derive(Debug)]
pub enum LinkEvent {
    /// Streaming (again) from the server.
    Connected,
    /// The connection is lost or could not be made.
    Disconnected(String),
    /// A frame, new to the stream.
    Frame {
        /// Its sequence number.
        sequence: u64,
        /// Its miniSEED record.
        payload: Vec<u8>,
        /// When it was read.
        arrival: SystemTime,
    },
}

/// Where to connect and what to ask for.
#[derive(Clone, Debug)]
pub struct LinkConfig {
    /// HOST:PORT.
    pub address: String,
    /// Network and station codes.
    pub network: String,
    /// Station code.
    pub station: String,
    /// SeedLink v3 selectors, `LLCCC.D` (location, channel, type).
    pub selectors: Vec<String>,
    /// A read that waits longer than this ends the connection.
    pub read_timeout: Duration,
    /// First and longest wait before a reconnection.
    pub backoff: (Duration, Duration),
}

impl LinkConfig {
    /// The connection to `address` for `station`'s `selectors` (every
    /// channel of the station when empty):
    /// reconnecting after 0.2 s, doubling to 5 s.
    pub fn for_station(
        address: &str,
        station: &crate::seismic::station::Station,
        selectors: Vec<String>,
        read_timeout: Duration,
    ) -> Self {
        Self {
            address: address.to_string(),
            network: station.network.clone(),
            station: station.station.clone(),
            selectors,
            read_timeout,
            backoff: (Duration::from_millis(200), Duration::from_secs(5)),
        }
    }
}

/// Sequence numbers on the v3 stream's 24-bit circle.
const SEQUENCE_MODULUS: u64 = 1 << 24;

/// Whether `seq` comes after `last` on the circle (within half of it).
fn is_after(seq: u64, last: u64) -> bool {
    let ahead = seq.wrapping_sub(last) % SEQUENCE_MODULUS;
    ahead != 0 && ahead < SEQUENCE_MODULUS / 2
}

/// Runs the connection until the ingest hangs up (its receiver dropped).
pub fn run(cfg: &LinkConfig, events: &Sender<LinkEvent>) {
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            let _ = events.send(LinkEvent::Disconnected(format!("no async runtime: {e}")));
            return;
        }
    };
    let mut last: Option<u64> = None;
    let mut backoff = cfg.backoff.0;
    loop {
        let before = last;
        let outcome = runtime.block_on(stream_once(cfg, &mut last, events));
        let why = match outcome {
            Ok(Flow::HungUp) => return,
            Ok(Flow::Ended) => "the server closed the connection".to_string(),
            Err(e) => e,
        };
        if events.send(LinkEvent::Disconnected(why)).is_err() {
            return;
        }
        if last != before {
            // Data flowed: this loss starts the back-off again.
            backoff = cfg.backoff.0;
        }
        std::thread::sleep(backoff);
        backoff = (backoff * 2).min(cfg.backoff.1);
    }
}

/// How a connection ended without an error.
enum Flow {
    /// The ingest is gone.
    HungUp,
    /// The server closed it.
    Ended,
}

async fn stream_once(
    cfg: &LinkConfig,
    last: &mut Option<u64>,
    events: &Sender<LinkEvent>,
) -> Result<Flow, String> {
    let config = ClientConfig {
        connect_timeout: Duration::from_secs(5),
        read_timeout: cfg.read_timeout,
        prefer_v4: false,
    };
    let fail = |what: &str, e: seedlink_rs_client::ClientError| format!("{what}: {e}");
    let mut client = SeedLinkClient::connect_with_config(&cfg.address, config)
        .await
        .map_err(|e| fail(&format!("connect to {}", cfg.address), e))?;
    client
        .station(&cfg.station, &cfg.network)
        .await
        .map_err(|e| fail("STATION", e))?;
    for s in &cfg.selectors {
        client.select(s).await.map_err(|e| fail("SELECT", e))?;
    }
    match *last {
        // `DATA n` resumes after n on some servers and at n on others: ask
        // for n and drop it if it comes again.
        Some(n) => client.data_from(SequenceNumber::new(n)).await,
        None => client.data().await,
    }
    .map_err(|e| fail("DATA", e))?;
    client.end_stream().await.map_err(|e| fail("END", e))?;
    if events.send(LinkEvent::Connected).is_err() {
        return Ok(Flow::HungUp);
    }
    let mut first = true;
    loop {
        let Some(frame) = client.next_frame().await.map_err(|e| fail("read", e))? else {
            return Ok(Flow::Ended);
        };
        let arrival = SystemTime::now();
        let sequence = frame.sequence().value();
        match *last {
            Some(l) if sequence == l && first => {
                log::info!("frame {sequence:06X} sent again on resumption: dropped");
                first = false;
                continue;
            }
            // The first frame is neither n nor after it: the server numbers
            // afresh (restarted without its buffer); the ingest drops any
            // samples it repeats by their times.
            Some(l) if first && !is_after(sequence, l) => {
                log::warn!("the server numbers afresh ({sequence:06X} after {l:06X})");
            }
            Some(l) if !is_after(sequence, l) => {
                log::info!("frame {sequence:06X} already delivered: dropped");
                continue;
            }
            _ => {}
        }
        first = false;
        *last = Some(sequence);
        let event = LinkEvent::Frame {
            sequence,
            payload: frame.payload().to_vec(),
            arrival,
        };
        if events.send(event).is_err() {
            return Ok(Flow::HungUp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequence_numbers_wrap_at_24_bits() {
        assert!(is_after(5, 4));
        assert!(!is_after(4, 4));
        assert!(!is_after(3, 4));
        assert!(is_after(0, 0xFF_FFFF));
        assert!(is_after(2, 0xFF_FFF0));
        assert!(!is_after(0xFF_FFF0, 2));
    }
}
