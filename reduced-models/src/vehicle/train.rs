//! Trains: vehicle types and the order of their cars.

use std::path::{Path, PathBuf};

use super::spec::{BrakesSpec, TrainSpec};
use super::{VehicleError, VehicleModel};
use railquake_core::engine::Brakes;

/// A train that cannot be loaded.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file could not be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why; in the message, not the error's source, so that a printed
        /// chain names it once.
        cause: std::io::Error,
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
    /// A run is asked above the train's stated maximum speed, or at a
    /// speed that is not a number not below zero.
    #[error("train {train}: a speed of {speed_kmh} km/h is outside 0..={max_kmh} km/h (its max_speed_kmh)")]
    Speed {
        /// The train's name.
        train: String,
        /// The speed asked \[km/h\].
        speed_kmh: f64,
        /// The train's stated maximum \[km/h\].
        max_kmh: f64,
    },
    /// A vehicle file is invalid.
    #[error("{path}: {cause}")]
    Vehicle {
        /// The file.
        path: PathBuf,
        /// Why; in the message, not the error's source (as `Io`).
        cause: VehicleError,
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
    let text = std::fs::read_to_string(path).map_err(|cause| TrainError::Io {
        path: path.into(),
        cause,
    })?;
    VehicleModel::from_toml(&text).map_err(|cause| TrainError::Vehicle {
        path: path.into(),
        cause,
    })
}

impl Train {
    /// Reads a train TOML and the vehicle files it names (relative to it).
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|cause| TrainError::Io {
            path: path.into(),
            cause,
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

    /// Whether the train may run at `speed_kmh`: refused (typed) above its
    /// stated `max_speed_kmh` or when not a number ≥ 0. Returns `false`
    /// when the train states no maximum, so that the caller says what it
    /// assumes.
    pub fn check_speed(&self, speed_kmh: f64) -> Result<bool, TrainError> {
        let max_kmh = self.spec.max_speed_kmh.unwrap_or(f64::INFINITY);
        if !(speed_kmh.is_finite() && (0.0..=max_kmh).contains(&speed_kmh)) {
            return Err(TrainError::Speed {
                train: self.spec.name.clone(),
                speed_kmh,
                max_kmh,
            });
        }
        Ok(self.spec.max_speed_kmh.is_some())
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: a missing train file printed its cause twice through a
    /// chain ("…: No such file or directory (os error 2): No such file or
    /// directory (os error 2)"), once in the message and once as the source.
    #[test]
    fn a_missing_train_file_names_its_cause_once() {
        let err = Train::load(Path::new("no-such-train.toml")).unwrap_err();
        let message = err.to_string();
        assert!(
            message.starts_with("cannot read no-such-train.toml: "),
            "{message}"
        );
        assert!(std::error::Error::source(&err).is_none(), "{message}");
    }

    /// Regression: `simulate --speed 2000` ran a CRH380A at 2000 km/h
    /// without a word.
    #[test]
    fn a_speed_beyond_the_stated_maximum_is_refused() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/trains/crh380a-8.toml");
        let train = Train::load(&path).unwrap();
        assert!(train.check_speed(380.0).unwrap());
        let err = train.check_speed(2000.0).unwrap_err();
        assert!(err.to_string().contains("2000 km/h"), "{err}");
        assert!(train.check_speed(-1.0).is_err());
        assert!(train.check_speed(f64::NAN).is_err());
    }
}
