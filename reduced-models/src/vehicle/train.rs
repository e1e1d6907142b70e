//! Trains: vehicle types and the order of their cars.

use std::path::{Path, PathBuf};

use super::spec::{BrakesSpec, TrainSpec};
use super::{VehicleError, VehicleModel};
use railquake_core::engine::Brakes;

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
    /// The `[brakes]` table has a value out of range.
    #[error("{path}: brakes.{field}: {reason}, got {value}")]
    Brakes {
        /// The file.
        path: PathBuf,
        /// The field.
        field: &'static str,
        /// What it must be.
        reason: &'static str,
        /// Its value.
        value: f64,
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
    /// Its brakes, if the TOML gives them.
    pub brakes: Option<Brakes>,
}

/// The core's brakes from a `[brakes]` table, each value checked.
fn brakes_of(b: &BrakesSpec, path: &Path) -> Result<Brakes, TrainError> {
    let check = |field: &'static str, value: f64, positive: bool| {
        let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
        if ok {
            Ok(value)
        } else {
            Err(TrainError::Brakes {
                path: path.into(),
                field,
                reason: if positive {
                    "must be a positive number"
                } else {
                    "must be a number not below zero"
                },
                value,
            })
        }
    };
    Ok(Brakes {
        service_deceleration: check("service_deceleration", b.service_deceleration, true)?,
        emergency_deceleration: check("emergency_deceleration", b.emergency_deceleration, true)?,
        build_up_delay: check("build_up_delay", b.build_up_delay, false)?,
        caution_speed: check("caution_speed_kmh", b.caution_speed_kmh, false)? / 3.6,
    })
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
        let brakes = spec
            .brakes
            .as_ref()
            .map(|b| brakes_of(b, path))
            .transpose()?;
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
            brakes,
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
