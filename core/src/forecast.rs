//! An earthquake early-warning forecast of the shaking at a site, and the
//! checks it passes before a decision may use it.
//!
//! Each predicted intensity is log-normal: its median and the standard
//! deviation σ of its natural logarithm (the form ShakeAlert, JMA and
//! ground-motion models give them). Times are on the stream's clock \[s\].

/// Spectral accelerations a forecast can carry.
pub const MAX_FORECAST_PERIODS: usize = 4;

/// A log-normal prediction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LogNormal {
    /// Median (> 0).
    pub median: f64,
    /// Standard deviation of ln (≥ 0).
    pub sigma_ln: f64,
}

/// A forecast of the shaking at one site.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Forecast {
    /// When the forecast was issued \[s\].
    pub issued: f64,
    /// Origin time of the earthquake \[s\].
    pub origin_time: f64,
    /// Expected arrival of the S waves at the site \[s\].
    pub s_arrival: f64,
    /// Peak ground acceleration, horizontal \[m/s²\].
    pub pga: LogNormal,
    /// Peak ground velocity, horizontal \[m/s\].
    pub pgv: LogNormal,
    /// Spectral accelerations (period \[s\], PSA \[m/s²\]) when given.
    pub psa: [Option<(f64, LogNormal)>; MAX_FORECAST_PERIODS],
    /// Expected duration of the strong motion \[s\].
    pub duration: f64,
}

/// Why a forecast is not used (the decision falls back to the reactive
/// advisory, degraded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForecastError {
    /// A field is NaN or infinite.
    NonFinite {
        /// The field.
        field: &'static str,
    },
    /// A median, period or duration is not positive, or a σ is negative.
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The S waves were due before the forecast was issued, or before the
    /// earthquake's origin.
    ArrivalInPast {
        /// Expected arrival \[s\].
        s_arrival: f64,
        /// The time it should follow \[s\].
        after: f64,
    },
    /// The forecast is older than the decision accepts.
    Stale {
        /// Its age \[s\].
        age: f64,
        /// The largest age accepted \[s\].
        max_age: f64,
    },
}

impl core::fmt::Display for ForecastError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite { field } => write!(f, "forecast: {field} is not a finite number"),
            Self::OutOfRange { field, value } => {
                write!(f, "forecast: {field} is out of range ({value})")
            }
            Self::ArrivalInPast { s_arrival, after } => write!(
                f,
                "forecast: S arrival {s_arrival} s is not after {after} s"
            ),
            Self::Stale { age, max_age } => {
                write!(
                    f,
                    "forecast: {age} s old, older than the {max_age} s accepted"
                )
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ForecastError {}

fn finite(field: &'static str, v: f64) -> Result<f64, ForecastError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ForecastError::NonFinite { field })
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ForecastError> {
    if finite(field, v)? > 0.0 {
        Ok(())
    } else {
        Err(ForecastError::OutOfRange { field, value: v })
    }
}

fn log_normal(
    median: &'static str,
    sigma: &'static str,
    p: LogNormal,
) -> Result<(), ForecastError> {
    positive(median, p.median)?;
    if finite(sigma, p.sigma_ln)? < 0.0 {
        return Err(ForecastError::OutOfRange {
            field: sigma,
            value: p.sigma_ln,
        });
    }
    Ok(())
}

impl Forecast {
    /// Checks the forecast at time `now`: every field finite, medians,
    /// periods and the duration positive, σ not negative, the S arrival
    /// after the origin and after the issue, and the forecast at most
    /// `max_age` old.
    pub fn validate(&self, now: f64, max_age: f64) -> Result<(), ForecastError> {
        let issued = finite("issued", self.issued)?;
        let origin = finite("origin_time", self.origin_time)?;
        let arrival = finite("s_arrival", self.s_arrival)?;
        finite("now", now)?;
        log_normal("pga.median", "pga.sigma_ln", self.pga)?;
        log_normal("pgv.median", "pgv.sigma_ln", self.pgv)?;
        for (period, psa) in self.psa.iter().flatten() {
            positive("psa.period", *period)?;
            log_normal("psa.median", "psa.sigma_ln", *psa)?;
        }
        positive("duration", self.duration)?;
        let after = issued.max(origin);
        if arrival <= after {
            return Err(ForecastError::ArrivalInPast {
                s_arrival: arrival,
                after,
            });
        }
        let age = now - issued;
        if age > max_age {
            return Err(ForecastError::Stale { age, max_age });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn good() -> Forecast {
        Forecast {
            issued: 10.0,
            origin_time: 4.0,
            s_arrival: 18.0,
            pga: LogNormal {
                median: 2.0,
                sigma_ln: 0.6,
            },
            pgv: LogNormal {
                median: 0.2,
                sigma_ln: 0.5,
            },
            psa: [
                Some((
                    1.0,
                    LogNormal {
                        median: 3.0,
                        sigma_ln: 0.7,
                    },
                )),
                None,
                None,
                None,
            ],
            duration: 12.0,
        }
    }

    /// A forecast with every field in range passes; each kind of bad field
    /// is refused with its name.
    #[test]
    fn bad_forecasts_are_refused_by_name() {
        assert_eq!(good().validate(11.0, 5.0), Ok(()));
        let mut f = good();
        f.pga.median = f64::NAN;
        assert_eq!(
            f.validate(11.0, 5.0),
            Err(ForecastError::NonFinite {
                field: "pga.median"
            })
        );
        let mut f = good();
        f.pgv.sigma_ln = -0.1;
        assert_eq!(
            f.validate(11.0, 5.0),
            Err(ForecastError::OutOfRange {
                field: "pgv.sigma_ln",
                value: -0.1
            })
        );
        let mut f = good();
        f.s_arrival = 9.0;
        assert_eq!(
            f.validate(11.0, 5.0),
            Err(ForecastError::ArrivalInPast {
                s_arrival: 9.0,
                after: 10.0
            })
        );
        assert_eq!(
            good().validate(20.0, 5.0),
            Err(ForecastError::Stale {
                age: 10.0,
                max_age: 5.0
            })
        );
        let mut f = good();
        f.psa[1] = Some((0.0, f.pga));
        assert_eq!(
            f.validate(11.0, 5.0),
            Err(ForecastError::OutOfRange {
                field: "psa.period",
                value: 0.0
            })
        );
    }
}
