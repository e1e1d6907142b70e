//! The railquake parts and the outside programs the end-to-end tests run:
//! the binary as its own process with its output in files, a free port, and
//! the installs a test needs (Debian packages, ObsPy's venv).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A port free on 127.0.0.1 now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `railquake ARGS` from the repository's root, its stdout and stderr
/// appended to `dir/<name>.out|err` (a part started again adds to them).
pub fn spawn(dir: &Path, name: &str, args: &[&str]) -> Child {
    let file = |ext: &str| {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(dir.join(format!("{name}.{ext}")))
            .unwrap()
    };
    Command::new(env!("CARGO_BIN_EXE_railquake"))
        .args(args)
        .current_dir(root())
        .stdout(Stdio::from(file("out")))
        .stderr(Stdio::from(file("err")))
        .spawn()
        .unwrap()
}

/// `dir/file`'s text ("" before it exists).
pub fn text(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap_or_default()
}

/// Waits until `dir/file` contains `what` `n` times (or fails after
/// 120 s, showing the file).
pub fn wait_for_count(dir: &Path, file: &str, what: &str, n: usize) {
    let started = Instant::now();
    while text(dir, file).matches(what).count() < n {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "{file} never said {what:?} {n} times: {}",
            text(dir, file)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Installs the Debian packages a test needs when they are missing
/// (`scripts/debian-packages.sh`; root).
pub fn install_debian(packages: &[&str]) {
    let status = Command::new(root().join("scripts/debian-packages.sh"))
        .args(packages)
        .status()
        .unwrap();
    assert!(status.success(), "{packages:?} could not be installed");
}

/// The test venv with ObsPy from PyPI (`scripts/obspy-venv.sh`), made once
/// per target directory; its Python.
pub fn obspy_python() -> PathBuf {
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("obspy-venv");
    let install = Command::new(root().join("scripts/obspy-venv.sh"))
        .arg(&venv)
        .output()
        .unwrap();
    assert!(
        install.status.success(),
        "installing ObsPy from PyPI: {}",
        String::from_utf8_lossy(&install.stderr)
    );
    venv.join("bin/python")
}
