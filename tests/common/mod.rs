//! Shared helpers of the integration tests: reference models and packages.
#![allow(dead_code)]

use std::path::PathBuf;

use railquake_rom::vehicle::Train;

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
