//! The decision service's configuration (TOML; `config/service.toml` is
//! the example, docs/services.md the reference): the stream deadline, the
//! service thread's placement, the stations' full scale, and per bridge its
//! model, station(s), track, starting train state and forecasts. Read and
//! checked here; [`BridgeEntry::bridge`] wires one bridge of it onto a
//! package the caller has read (or built offline).

use std::path::{Path, PathBuf};
use std::time::Duration;

use railquake_core::decision_table::{Costs, Rule};
use railquake_core::engine::{Brakes, Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_core::G;
use serde::Deserialize;

use crate::decision::{Bridge, PredictionSetup};
use crate::lookahead::LookaheadConfig;
use crate::predictive::TableSetup;

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (in the message, not as a source: a chain names it once).
        cause: std::io::Error,
    },
    /// The TOML is malformed or names an unknown field.
    #[error("in {path}: {reason}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// No bridges are configured.
    #[error("{0}: no bridges")]
    NoBridges(PathBuf),
    /// A bridge is asked for by a name the file does not have.
    #[error("{path}: no bridge {name:?} (it has {known})")]
    NoBridge {
        /// The file.
        path: PathBuf,
        /// The name asked for.
        name: String,
        /// The names it has, comma-separated.
        known: String,
    },
    /// A bridge gives both or neither of `bridge` and `package`.
    #[error("bridge {0}: give exactly one of `bridge` and `package`")]
    ModelSource(String),
    /// A look-ahead budget that is not a number of seconds ≥ 0.
    #[error("bridge {name}: lookahead_budget_s = {value} is not a number of seconds >= 0")]
    Budget {
        /// The bridge.
        name: String,
        /// The value given.
        value: f64,
    },
    /// A cost ratio or risk that is not a positive number (a risk at
    /// most 1).
    #[error("bridge {name}: {field} = {value} is not a positive number{hint}")]
    Rule {
        /// The bridge.
        name: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What else it must be.
        hint: &'static str,
    },
    /// Both a cost ratio and a risk are given.
    #[error("bridge {0}: give at most one of `cost_ratio` and `max_risk`")]
    TwoRules(String),
    /// A bridge's engine cannot be built on its package.
    #[error("bridge {name}: {why}")]
    Engine {
        /// The bridge.
        name: String,
        /// The engine's refusal.
        why: railquake_core::engine::EngineError,
    },
}

/// The service configuration.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServiceConfig {
    /// A ground stream silent this long is stale \[ms\].
    pub deadline_ms: u64,
    /// Pin the service's thread to this CPU (its tables stay in that core's
    /// cache).
    #[serde(default)]
    pub cpu: Option<usize>,
    /// Run the service's thread under SCHED_FIFO at this priority (1–99;
    /// needs the privilege).
    #[serde(default)]
    pub fifo_priority: Option<i32>,
    /// The stations' full scale \[g\]: a sample beyond it is refused as
    /// implausible (default 4 g).
    #[serde(default)]
    pub full_scale_g: Option<f64>,
    /// The monitored bridges.
    pub bridges: Vec<BridgeEntry>,
}

/// One monitored bridge.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeEntry {
    /// Name of its advisory service.
    pub name: String,
    /// Bridge TOML (the CLI builds a package from it at start-up) …
    pub bridge: Option<PathBuf>,
    /// … or a model package built offline.
    pub package: Option<PathBuf>,
    /// Train TOML (vehicle types and consist).
    pub train: PathBuf,
    /// Modes when building from the bridge TOML.
    #[serde(default = "default_modes")]
    pub modes: usize,
    /// Station whose ground packets drive it.
    pub station: u32,
    /// Stations that take over, in this order, when the one in use fails
    /// (redundancy: the engine takes one uniform ground motion).
    #[serde(default)]
    pub standby_stations: Vec<u32>,
    /// Azimuth of the track's +x \[degrees clockwise from north\]: how
    /// `ingest` turns the station's horizontals to track axes.
    #[serde(default)]
    pub track_azimuth_deg: Option<f64>,
    /// Track whose train states it follows.
    pub track: String,
    /// The train whose states it takes (their `consist`); states of any
    /// other are refused. Default: any train on its track.
    #[serde(default)]
    pub train_id: Option<u32>,
    /// Train state until the first train packet: head position \[m\] …
    pub s_head: f64,
    /// … and speed \[km/h\].
    pub speed_kmh: f64,
    /// Site whose forecasts (`forecast/<site>`) drive predictive
    /// advisories (the train TOML's `[brakes]` give the actions).
    #[serde(default)]
    pub forecast_site: Option<String>,
    /// Look-ahead members per forecast.
    #[serde(default)]
    pub lookahead_members: Option<usize>,
    /// The look-ahead's wall-time budget \[s\] (default 1 s).
    #[serde(default)]
    pub lookahead_budget_s: Option<f64>,
    /// The bridge's decision table (`railquake decision-table build`): it
    /// answers each forecast at once; refused (another bridge, train or
    /// package build), the look-ahead answers instead.
    #[serde(default)]
    pub decision_table: Option<PathBuf>,
    /// The table decides by least expected cost, an exceedance costing
    /// this many unneeded stops (default 10) …
    #[serde(default)]
    pub cost_ratio: Option<f64>,
    /// … or takes the least disruptive action whose P(danger) is at most
    /// this.
    #[serde(default)]
    pub max_risk: Option<f64>,
    /// Whether a look-ahead still runs after the table has answered and
    /// replaces its answer (default false).
    #[serde(default)]
    pub refine_with_lookahead: bool,
}

/// A table's cost ratio when none is given: an exceedance costs 10
/// unneeded stops.
pub const DEFAULT_COST_RATIO: f64 = 10.0;

fn default_modes() -> usize {
    60
}

/// Where a bridge's model comes from.
pub enum ModelSource<'a> {
    /// A bridge TOML to build a package from.
    Bridge(&'a Path),
    /// A package built offline.
    Package(&'a Path),
}

impl ServiceConfig {
    /// Reads and parses `path`; refuses a file without bridges.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|cause| ConfigError::Io {
            path: path.into(),
            cause,
        })?;
        let cfg: Self = toml::from_str(&text).map_err(|e| ConfigError::Toml {
            path: path.into(),
            reason: e.to_string(),
        })?;
        if cfg.bridges.is_empty() {
            return Err(ConfigError::NoBridges(path.into()));
        }
        Ok(cfg)
    }

    /// The bridge called `name` (`path` names the file in the error).
    pub fn bridge_named(&self, path: &Path, name: &str) -> Result<&BridgeEntry, ConfigError> {
        self.bridges
            .iter()
            .find(|b| b.name == name)
            .ok_or_else(|| ConfigError::NoBridge {
                path: path.into(),
                name: name.into(),
                known: self
                    .bridges
                    .iter()
                    .map(|b| b.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// The stream deadline.
    pub fn deadline(&self) -> Duration {
        Duration::from_millis(self.deadline_ms)
    }
}

impl BridgeEntry {
    /// Its stations: the one in use first, then the standbys.
    pub fn stations(&self) -> Vec<u32> {
        std::iter::once(self.station)
            .chain(self.standby_stations.iter().copied())
            .collect()
    }

    /// Where its model comes from: exactly one of `bridge` and `package`.
    pub fn model_source(&self) -> Result<ModelSource<'_>, ConfigError> {
        match (&self.bridge, &self.package) {
            (Some(b), None) => Ok(ModelSource::Bridge(b)),
            (None, Some(p)) => Ok(ModelSource::Package(p)),
            _ => Err(ConfigError::ModelSource(self.name.clone())),
        }
    }

    /// The decision service's bridge on `pkg`, its advisories published as
    /// model `model`, for the train `name` of `consist` with `brakes` (the
    /// actions of its predictive advisories); the engine at the package's
    /// step and limits, a sample beyond `full_scale_g` (default: the
    /// engine's 4 g) refused, starting from this entry's train state. Its
    /// decision table's path is relative to `base`.
    pub fn bridge<'a>(
        &self,
        model: u32,
        pkg: ModelPackage<'a>,
        (name, consist, brakes): (&str, &[&str], Option<Brakes>),
        (full_scale_g, base): (Option<f64>, &Path),
    ) -> Result<Bridge<'a>, ConfigError> {
        let start = TrainState {
            t: 0.0,
            s_head: self.s_head,
            speed: self.speed_kmh / 3.6,
            acceleration: 0.0,
        };
        let defaults = EngineConfig::for_package(&pkg);
        let cfg = EngineConfig {
            max_ground_acceleration: full_scale_g
                .map_or(defaults.max_ground_acceleration, |g| g * G),
            ..defaults
        };
        let engine = Engine::new(pkg, consist, cfg, start).map_err(|why| ConfigError::Engine {
            name: self.name.clone(),
            why,
        })?;
        Ok(Bridge {
            name: self.name.clone(),
            model,
            station: self.station,
            standby: self.standby_stations.clone(),
            track: self.track.clone(),
            train_id: self.train_id,
            engine,
            prediction: match &self.forecast_site {
                Some(site) => Some(PredictionSetup {
                    site: site.clone(),
                    brakes,
                    lookahead: self.lookahead()?,
                    table: self.table(&pkg, name, base)?,
                }),
                None => None,
            },
        })
    }

    /// The rule its table decides by: `max_risk`, or least cost at
    /// `cost_ratio` (default [`DEFAULT_COST_RATIO`]).
    pub fn rule(&self) -> Result<Rule, ConfigError> {
        let bad = |field, value, hint| ConfigError::Rule {
            name: self.name.clone(),
            field,
            value,
            hint,
        };
        match (self.cost_ratio, self.max_risk) {
            (Some(_), Some(_)) => Err(ConfigError::TwoRules(self.name.clone())),
            (_, Some(p)) if !(p > 0.0 && p <= 1.0) => Err(bad("max_risk", p, " at most 1")),
            (_, Some(p)) => Ok(Rule::Risk(p)),
            (Some(r), None) if !(r.is_finite() && r > 0.0) => Err(bad("cost_ratio", r, "")),
            (r, None) => Ok(Rule::LeastCost(Costs::ratio(
                r.unwrap_or(DEFAULT_COST_RATIO),
            ))),
        }
    }

    /// Its decision table, read and checked against `pkg` and the train
    /// `train`: none when not configured, the refusal in words when the
    /// file cannot be read or is not this bridge's (the look-ahead answers
    /// instead; a bad rule is a configuration error).
    fn table(
        &self,
        pkg: &ModelPackage<'_>,
        train: &str,
        base: &Path,
    ) -> Result<Option<Result<TableSetup, String>>, ConfigError> {
        let Some(path) = &self.decision_table else {
            return Ok(None);
        };
        let rule = self.rule()?;
        let checked = TableSetup::load(
            &base.join(path),
            (pkg, train),
            rule,
            self.refine_with_lookahead,
        );
        Ok(Some(checked))
    }

    /// Its look-ahead: the defaults with this entry's members and budget.
    fn lookahead(&self) -> Result<LookaheadConfig, ConfigError> {
        let defaults = LookaheadConfig::default();
        let budget = match self.lookahead_budget_s {
            Some(s) => Some(
                Duration::try_from_secs_f64(s).map_err(|_| ConfigError::Budget {
                    name: self.name.clone(),
                    value: s,
                })?,
            ),
            None => defaults.budget,
        };
        Ok(LookaheadConfig {
            members: self.lookahead_members.unwrap_or(defaults.members),
            budget,
            ..defaults
        })
    }
}
