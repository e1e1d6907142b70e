//! A TCP relay between a SeedLink client and its server that a test can
//! cut (every connection closed at once, as a network cut) or hold (the
//! server's bytes kept back, then released at once, as a relay that
//! batches: a burst).

use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The relay's controls.
#[derive(Default)]
struct Control {
    held: AtomicBool,
    /// Every open socket of every connection, to shut down at a cut.
    open: Mutex<Vec<TcpStream>>,
}

/// A running relay on 127.0.0.1.
pub struct FaultProxy {
    /// Its port.
    pub port: u16,
    control: Arc<Control>,
}

impl FaultProxy {
    /// Relays each client connection to 127.0.0.1:`upstream` (a client
    /// whose server is down is closed at once).
    pub fn start(upstream: u16) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        let control = Arc::new(Control::default());
        let c = Arc::clone(&control);
        std::thread::spawn(move || {
            for client in listener.incoming() {
                let Ok(client) = client else { continue };
                let Ok(server) = TcpStream::connect(("127.0.0.1", upstream)) else {
                    let _ = client.shutdown(Shutdown::Both);
                    continue;
                };
                {
                    let mut open = c.open.lock().unwrap();
                    open.retain(|s| s.peer_addr().is_ok());
                    open.push(client.try_clone().unwrap());
                    open.push(server.try_clone().unwrap());
                }
                let (mut c_in, mut s_out) =
                    (client.try_clone().unwrap(), server.try_clone().unwrap());
                std::thread::spawn(move || {
                    let _ = std::io::copy(&mut c_in, &mut s_out);
                    let _ = s_out.shutdown(Shutdown::Both);
                });
                let c = Arc::clone(&c);
                std::thread::spawn(move || downstream(server, client, &c));
            }
        });
        Self { port, control }
    }

    /// Closes every connection now.
    pub fn cut(&self) {
        for s in self.control.open.lock().unwrap().drain(..) {
            let _ = s.shutdown(Shutdown::Both);
        }
    }

    /// Keeps the server's bytes back for `d`, then sends them at once.
    pub fn hold(&self, d: Duration) {
        self.control.held.store(true, Ordering::Relaxed);
        std::thread::sleep(d);
        self.control.held.store(false, Ordering::Relaxed);
    }
}

/// Server to client, keeping bytes back while held.
fn downstream(mut from: TcpStream, mut to: TcpStream, c: &Control) {
    let _ = from.set_read_timeout(Some(Duration::from_millis(20)));
    let mut kept = Vec::new();
    let mut buf = [0u8; 8192];
    loop {
        match from.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => kept.extend_from_slice(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => break,
        }
        if !c.held.load(Ordering::Relaxed) && !kept.is_empty() {
            if to.write_all(&kept).is_err() {
                break;
            }
            kept.clear();
        }
    }
    let _ = to.shutdown(Shutdown::Both);
}
