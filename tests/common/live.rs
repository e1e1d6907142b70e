//! A decision service with its operators' server, as a user starts it
//! (`railquake serve --http 127.0.0.1:0`), for the tests of the page, the
//! metrics and the soak: manchester-8 on ss32 (12 modes), station 1, and a
//! record to replay into it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use super::processes::{spawn, text};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A running `serve --http`.
pub struct LiveService {
    pub child: Child,
    /// `127.0.0.1:PORT` of its page.
    pub addr: String,
    /// Its run id (`--run`).
    pub run: String,
    pub dir: PathBuf,
}

impl Drop for LiveService {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The service configuration of these tests, `dir/service.toml`:
/// manchester-8 standing with its head at 30 m on ss32 (12 modes), fed by
/// station 1 on an eastbound track, a stream stale after `deadline_ms`.
pub fn service_config(dir: &Path, deadline_ms: u32) -> PathBuf {
    let config = dir.join("service.toml");
    std::fs::write(
        &config,
        format!(
            "deadline_ms = {deadline_ms}\n[[bridges]]\nname = \"ss32\"\nbridge = \"{}\"\ntrain = \"{}\"\nmodes = 12\nstation = 1\ntrack_azimuth_deg = 90.0\ntrack = \"up\"\ns_head = 30.0\nspeed_kmh = 0.0\n",
            root().join("reduced-models/models/bridges/ss32.toml").display(),
            root().join("reduced-models/models/trains/manchester-8.toml").display()
        ),
    )
    .unwrap();
    config
}

/// Starts the service for `seconds` under run `name`, and waits for its
/// page's address.
pub fn serve(dir: &Path, name: &str, seconds: u32) -> LiveService {
    std::fs::create_dir_all(dir).unwrap();
    let config = service_config(dir, 500);
    let run = format!("{name}-{}", std::process::id());
    let seconds = seconds.to_string();
    let args = ["serve", "--config", config.to_str().unwrap(), "--run", &run];
    let child = spawn(
        dir,
        "serve",
        &[
            &args[..],
            &["--duration", &seconds, "--http", "127.0.0.1:0"],
        ]
        .concat(),
    );
    let mut service = LiveService {
        child,
        addr: String::new(),
        run,
        dir: dir.to_path_buf(),
    };
    let started = Instant::now();
    loop {
        let said = text(dir, "serve.err");
        if said.contains("serving 1 bridge(s)") {
            service.addr = page_address(&said).expect("no page address").to_string();
            return service;
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "serve: {said}"
        );
        assert!(
            service.child.try_wait().unwrap().is_none(),
            "serve ended: {said}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The address of the operators' page a `serve --http` printed last (a
/// service started again prints its own).
pub fn page_address(said: &str) -> Option<&str> {
    let (_, rest) = said.rsplit_once("operators' page on http://")?;
    rest.split('/').next()
}

/// A record: `quiet_s` of still ground, then 2 s of a 1 Hz lateral
/// rocking at 1.2 g (past every limit: EmergencyBrake).
pub fn quiet_then_rocking(dir: &Path, quiet_s: f64) -> PathBuf {
    let record = dir.join("quiet-then-rocking.csv");
    let mut text = String::from("# units: g\n# columns: time_s,h1_g,h2_g\n");
    let n = ((quiet_s + 2.0) / 0.005).round() as usize;
    for k in 0..=n {
        let t = k as f64 * 0.005;
        let a = if t < quiet_s {
            0.0
        } else {
            1.2 * (2.0 * std::f64::consts::PI * (t - quiet_s)).sin()
        };
        let _ = writeln!(text, "{t:.4},{a:.6e},0.0");
    }
    std::fs::write(&record, text).unwrap();
    record
}

impl LiveService {
    /// `railquake replay RECORD --run RUN ARGS…`, started.
    pub fn replay(&self, record: &Path, args: &[&str]) -> Child {
        let head = ["replay", record.to_str().unwrap(), "--run", &self.run];
        spawn(&self.dir, "replay", &[&head[..], args].concat())
    }

    /// What the service printed so far.
    pub fn stderr(&self) -> String {
        text(&self.dir, "serve.err")
    }
}
