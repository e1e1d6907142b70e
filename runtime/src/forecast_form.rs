//! The project's forecast form (TOML or JSON), all SI, times on the
//! stream's clock \[s\] (docs/predictive.md, "Forecasts"):
//!
//! ```toml
//! issued_s = 10.0
//! origin_time_s = 4.0
//! s_arrival_s = 18.0
//! duration_s = 12.0
//! pga_mps2 = { median = 2.0, sigma_ln = 0.6 }
//! pgv_mps = { median = 0.2, sigma_ln = 0.5 }
//! [[psa]]                 # optional, up to four periods
//! period_s = 1.0
//! median_mps2 = 3.0
//! sigma_ln = 0.7
//! ```
//!
//! Read and checked as at its issue into a core [`Forecast`].

use std::path::{Path, PathBuf};

use railquake_core::forecast::{Forecast, ForecastError, LogNormal, MAX_FORECAST_PERIODS};
use serde::{Deserialize, Serialize};

/// Why a form was refused.
#[derive(Debug, thiserror::Error)]
pub enum FormError {
    /// The file could not be read.
    #[error("cannot read it: {0}")]
    Io(String),
    /// It is not a forecast form (a missing or unknown key, a bad value).
    #[error("not a forecast form: {0}")]
    Parse(String),
    /// More spectral periods than a forecast holds.
    #[error("{0} spectral periods, at most {MAX_FORECAST_PERIODS}")]
    Periods(usize),
    /// The forecast it states is refused.
    #[error("{0}")]
    Forecast(#[from] ForecastError),
}

/// A form file refused, with its path.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {error}")]
pub struct FormFileError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub error: FormError,
}

/// A log-normal value in the form.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogNormalForm {
    /// Median.
    pub median: f64,
    /// σ of ln.
    pub sigma_ln: f64,
}

/// A spectral acceleration in the form.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PsaForm {
    /// Period \[s\].
    pub period_s: f64,
    /// Median \[m/s²\].
    pub median_mps2: f64,
    /// σ of ln.
    pub sigma_ln: f64,
}

/// The forecast form (TOML or JSON).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForecastForm {
    /// Issue time \[s\].
    pub issued_s: f64,
    /// Origin time \[s\].
    pub origin_time_s: f64,
    /// Expected S arrival at the site \[s\].
    pub s_arrival_s: f64,
    /// Strong-motion duration \[s\].
    pub duration_s: f64,
    /// PGA \[m/s²\].
    pub pga_mps2: LogNormalForm,
    /// PGV \[m/s\].
    pub pgv_mps: LogNormalForm,
    /// Spectral accelerations.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub psa: Vec<PsaForm>,
}

impl ForecastForm {
    /// The form of a forecast.
    pub fn of(f: &Forecast) -> Self {
        let ln = |l: LogNormal| LogNormalForm {
            median: l.median,
            sigma_ln: l.sigma_ln,
        };
        Self {
            issued_s: f.issued,
            origin_time_s: f.origin_time,
            s_arrival_s: f.s_arrival,
            duration_s: f.duration,
            pga_mps2: ln(f.pga),
            pgv_mps: ln(f.pgv),
            psa: f
                .psa
                .iter()
                .flatten()
                .map(|(t, l)| PsaForm {
                    period_s: *t,
                    median_mps2: l.median,
                    sigma_ln: l.sigma_ln,
                })
                .collect(),
        }
    }

    /// The forecast, checked as at its issue (fields finite and in range,
    /// S arrival after the origin and the issue).
    pub fn forecast(&self) -> Result<Forecast, FormError> {
        if self.psa.len() > MAX_FORECAST_PERIODS {
            return Err(FormError::Periods(self.psa.len()));
        }
        let ln = |l: LogNormalForm| LogNormal {
            median: l.median,
            sigma_ln: l.sigma_ln,
        };
        let mut psa = [None; MAX_FORECAST_PERIODS];
        for (slot, p) in psa.iter_mut().zip(&self.psa) {
            *slot = Some((
                p.period_s,
                LogNormal {
                    median: p.median_mps2,
                    sigma_ln: p.sigma_ln,
                },
            ));
        }
        let f = Forecast {
            issued: self.issued_s,
            origin_time: self.origin_time_s,
            s_arrival: self.s_arrival_s,
            pga: ln(self.pga_mps2),
            pgv: ln(self.pgv_mps),
            psa,
            duration: self.duration_s,
        };
        f.validate(self.issued_s, f64::INFINITY)?;
        Ok(f)
    }
}

/// Reads a forecast form (.json as JSON, anything else as TOML).
pub fn read_form(path: &Path) -> Result<Forecast, FormFileError> {
    let named = |error: FormError| FormFileError {
        path: path.into(),
        error,
    };
    let text = std::fs::read_to_string(path).map_err(|e| named(FormError::Io(e.to_string())))?;
    let form: ForecastForm = match path.extension().and_then(|e| e.to_str()) {
        Some("json") => {
            serde_json::from_str(&text).map_err(|e| named(FormError::Parse(e.to_string())))?
        }
        _ => toml::from_str(&text).map_err(|e| named(FormError::Parse(e.to_string())))?,
    };
    form.forecast().map_err(named)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FORM: &str = r#"
issued_s = 10.0
origin_time_s = 4.0
s_arrival_s = 18.0
duration_s = 12.0
pga_mps2 = { median = 2.0, sigma_ln = 0.6 }
pgv_mps = { median = 0.2, sigma_ln = 0.5 }
[[psa]]
period_s = 1.0
median_mps2 = 3.0
sigma_ln = 0.7
"#;

    /// The TOML form reads to the forecast it states, and its JSON form
    /// reads back to the same forecast.
    #[test]
    fn the_form_reads_in_toml_and_json() {
        let f = toml::from_str::<ForecastForm>(FORM)
            .unwrap_or_else(|e| panic!("{e}"))
            .forecast()
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (f.issued, f.s_arrival, f.pga.median, f.pgv.sigma_ln),
            (10.0, 18.0, 2.0, 0.5)
        );
        assert_eq!(f.psa[0].map(|(t, l)| (t, l.median)), Some((1.0, 3.0)));
        let json = serde_json::to_string(&ForecastForm::of(&f)).unwrap_or_default();
        let back = serde_json::from_str::<ForecastForm>(&json)
            .unwrap_or_else(|e| panic!("{e}"))
            .forecast()
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, f);
    }

    /// A missing field, a non-finite one (TOML has nan), an arrival before
    /// the issue, and an unknown key are refused by name.
    #[test]
    fn bad_forms_are_refused_by_name() {
        let err = |text: &str| -> String {
            match toml::from_str::<ForecastForm>(text) {
                Err(e) => e.to_string(),
                Ok(form) => form
                    .forecast()
                    .err()
                    .map(|e| e.to_string())
                    .unwrap_or_default(),
            }
        };
        assert!(err(&FORM.replace("duration_s = 12.0\n", "")).contains("duration_s"));
        assert!(err(&FORM.replace("median = 2.0", "median = nan")).contains("pga.median"));
        assert!(
            err(&FORM.replace("s_arrival_s = 18.0", "s_arrival_s = 9.0")).contains("S arrival")
        );
        assert!(err(&format!("{FORM}\nmagnitude = 7.0\n")).contains("magnitude"));
    }
}
