//! Shared helpers of the integration tests: reference models and packages.
#![allow(dead_code)]

pub mod fault_proxy;
pub mod http;
pub mod live;
pub mod processes;
pub mod webdriver;

use std::f64::consts::PI;
use std::path::PathBuf;

use railquake_core::engine::{Engine, TrainState};
use railquake_rom::vehicle::Train;
use railquake_runtime::decision::{Bridge, PredictionSetup};
use railquake_runtime::service_thread::{Placement, ServiceSetup};
use railquake_runtime::services::Names;

pub fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reduced-models/models")
}

pub fn bridge_text(name: &str) -> String {
    std::fs::read_to_string(models().join(format!("bridges/{name}.toml"))).unwrap()
}

pub fn train(name: &str) -> Train {
    Train::load(&models().join(format!("trains/{name}.toml"))).unwrap()
}

/// A package of `bridge_toml` with the train's vehicle types.
pub fn package(bridge_toml: &str, train: &Train, modes: usize) -> Vec<u8> {
    railquake_rom::package::build(bridge_toml, &train.vehicles, modes, 1e-3).unwrap()
}

/// Vehicle type names of the train's cars, front first.
pub fn consist(train: &Train) -> Vec<&str> {
    train
        .cars
        .iter()
        .map(|c| train.vehicles[c.vehicle].spec.name.as_str())
        .collect()
}

/// The bridge TOML with its Rayleigh damping set to zero.
pub fn undamped(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.starts_with("zeta1") || l.starts_with("zeta2") {
                "zeta1 = 0.0".replace("zeta1", &l[..5])
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Frýba's series for the midspan deflection of a simply supported, undamped
/// Euler–Bernoulli beam under a force P moving at v, during the passage:
/// w(L/2, t) = Σ_j 2P/(mL) · [sin(jΩt) − (jΩ/ω_j) sin(ω_j t)] / (ω_j² − j²Ω²) · sin(jπ/2),
/// Ω = πv/L, ω_j = j²π²√(EI/m)/L². Returns max w / (PL³/48EI).
pub fn fryba_amplification(alpha: f64, l: f64, ei: f64, m: f64) -> f64 {
    let w1 = PI * PI * (ei / m).sqrt() / (l * l);
    let v = alpha * 2.0 * (w1 / (2.0 * PI)) * l;
    let omega = PI * v / l;
    let p = 1.0;
    let static_mid = p * l.powi(3) / (48.0 * ei);
    let passage = l / v;
    let mut peak: f64 = 0.0;
    for k in 0..=20_000 {
        let t = passage * k as f64 / 20_000.0;
        let mut w = 0.0;
        for j in (1..200).step_by(2) {
            let jf = j as f64;
            let wj = jf * jf * w1;
            let sign = if (j / 2) % 2 == 0 { 1.0 } else { -1.0 };
            w += 2.0 * p / (m * l) * ((jf * omega * t).sin() - jf * omega / wj * (wj * t).sin())
                / (wj * wj - jf * jf * omega * omega)
                * sign;
        }
        peak = peak.max(w);
    }
    peak / static_mid
}

/// A train at constant speed `speed` \[m/s\] with its head at `s_head` \[m\]
/// at t = 0.
pub fn cruising(s_head: f64, speed: f64) -> TrainState {
    TrainState {
        t: 0.0,
        s_head,
        speed,
        acceleration: 0.0,
    }
}

/// The services' tests' decision service: bridge "ss32" (model 7) fed by
/// station 3, following track "t", as node `<test>-service`.
pub fn ss32_service<'a>(
    test: &str,
    names: &Names,
    (engine, prediction): (Engine<'a>, Option<PredictionSetup>),
    deadline: std::time::Duration,
) -> ServiceSetup<'a> {
    ServiceSetup {
        node: format!("{test}-service"),
        names: names.clone(),
        bridges: vec![Bridge {
            name: "ss32".into(),
            model: 7,
            station: 3,
            standby: Vec::new(),
            track: "t".into(),
            train_id: None,
            engine,
            prediction,
        }],
        deadline,
        placement: Placement::default(),
        live: None,
    }
}

/// Lateral rocking of 1.2 g at 1 Hz for 2 s, written into `dir`: a wheel
/// of manchester-8 lifts within it on nonlinear contact.
pub fn rocking_record(dir: &std::path::Path) -> PathBuf {
    live::quiet_then_rocking(dir, 0.0)
}

/// The arguments of `railquake simulate` for manchester-8 at 200 km/h over
/// ss32 (12 modes), the case's own options to follow.
pub const SIMULATE_SS32: [&str; 9] = [
    "simulate",
    "--bridge",
    "reduced-models/models/bridges/ss32.toml",
    "--train",
    "reduced-models/models/trains/manchester-8.toml",
    "--speed",
    "200",
    "--modes",
    "12",
];
