//! Trains: vehicle types and the order of their cars.

use std::path::{Path, PathBuf};

use super::spec::TrainSpec;
use super::{VehicleError, VehicleModel};

/// A train that cannot be loaded.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The train TOML is malformed.
    #[error("{path}: {reason}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// Parser message.
        reason: String,
    },
    /// A car names a vehicle type the train does not list.
    #[error("train {train}: car {car} uses unknown vehicle type {vehicle}")]
    UnknownVehicle {
        /// Train.
        train: String,
        /// Car index.
        car: usize,
        /// The type.
        vehicle: String,
    },
    /// A vehicle file is invalid.
    #[error("{path}: {source}")]
    Vehicle {
        /// The file.
        path: PathBuf,
        /// Why.
        source: VehicleError,
    },
}

/// One car of a train.
#[derive(Clone, Debug, PartialEq)]
pub struct Car {
    /// Index into [`Train::vehicles`].
    pub vehicle: usize,
    /// Length over couplers \[m\].
    pub length: f64,
    /// Distance of the car's front behind the head of the train \[m\].
    pub front: f64,
}

/// A loaded train.
#[derive(Clone, Debug)]
pub struct Train {
    /// The description.
    pub spec: TrainSpec,
    /// Vehicle types, in the order of `spec.vehicles` (sorted by key).
    pub vehicles: Vec<VehicleModel>,
    /// Cars from the front.
    pub cars: Vec<Car>,
}

/// Reads and assembles a vehicle TOML file.
pub fn load_vehicle(path: &Path) -> Result<VehicleModel, TrainError> {
    let text = std::fs::read_to_string(path).map_err(|source| TrainError::Io {
        path: path.into(),
        source,
    })?;
    VehicleModel::from_toml(&text).map_err(|source| TrainError::Vehicle {
        path: path.into(),
        source,
    })
}

impl Train {
    /// Reads a train TOML and the vehicle files it names (relative to it).
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Io {
            path: path.into(),
            source,
        })?;
        let spec: TrainSpec = toml::from_str(&text).map_err(|e| TrainError::Toml {
            path: path.into(),
            reason: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut vehicles = Vec::new();
        let mut keys = Vec::new();
        for (key, file) in &spec.vehicles {
            vehicles.push(load_vehicle(&dir.join(file))?);
            keys.push(key.clone());
        }
        let mut cars = Vec::new();
        let mut front = 0.0;
        for (i, group) in spec.cars.iter().enumerate() {
            let vehicle = keys
                .iter()
                .position(|k| *k == group.vehicle)
                .ok_or_else(|| TrainError::UnknownVehicle {
                    train: spec.name.clone(),
                    car: i,
                    vehicle: group.vehicle.clone(),
                })?;
            let length = group.length.unwrap_or(vehicles[vehicle].spec.length);
            for _ in 0..group.count {
                cars.push(Car {
                    vehicle,
                    length,
                    front,
                });
                front += length;
            }
        }
        Ok(Self {
            spec,
            vehicles,
            cars,
        })
    }

    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.cars
            .iter()
            .map(|c| self.vehicles[c.vehicle].total_mass())
            .sum()
    }

    /// Sum of the static vertical rail reactions of all cars \[N\].
    pub fn static_wheel_load_sum(&self) -> f64 {
        self.cars
            .iter()
            .map(|c| {
                self.vehicles[c.vehicle]
                    .static_loads
                    .iter()
                    .map(|w| w[1])
                    .sum::<f64>()
            })
            .sum()
    }

    /// The vehicle type name of each car, from the front (what the engines
    /// take as the consist).
    pub fn consist(&self) -> Vec<&str> {
        self.cars
            .iter()
            .map(|c| self.vehicles[c.vehicle].spec.name.as_str())
            .collect()
    }

    /// Length from the head to the tail \[m\].
    pub fn length(&self) -> f64 {
        self.cars.iter().map(|c| c.length).sum()
    }
}
