//! `railquake forecast FILE [--site LAT,LON] [--json] [--publish SITE]`:
//! a forecast read from a ShakeAlert `event_message` (XML, for a site) or
//! from the project's small form (TOML or JSON), checked, printed, and
//! optionally published on the iceoryx2 service `forecast/<SITE>`.
//!
//! The form, all SI, times on the stream's clock \[s\]:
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
//! JSON takes the same keys; `--json` prints this form.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use railquake_core::forecast::{Forecast, LogNormal, MAX_FORECAST_PERIODS};
use railquake_runtime::forecast::{from_shakealert, ShakeAlertAssumptions, Site};
use railquake_runtime::payload::ForecastPacket;
use railquake_runtime::services::{node, quiet_logs, Sender};
use serde::{Deserialize, Serialize};

/// Arguments of `railquake forecast`.
#[derive(Debug, clap::Args)]
pub struct ForecastArgs {
    /// A ShakeAlert event_message (.xml) or a forecast form (.toml, .json).
    pub message: PathBuf,
    /// The site of a ShakeAlert message: latitude,longitude in degrees
    /// (north and east positive).
    #[arg(long, value_delimiter = ',')]
    pub site: Vec<f64>,
    /// S-wave speed from the hypocentre to the site \[km/s\] (assumed; the
    /// message carries none).
    #[arg(long, default_value_t = ShakeAlertAssumptions::default().s_wave_speed_kms)]
    pub s_wave_speed: f64,
    /// σ of ln PGA and of ln PGV (assumed for a ShakeAlert message).
    #[arg(long, default_value_t = ShakeAlertAssumptions::default().sigma_ln_pga)]
    pub sigma_ln: f64,
    /// Strong-motion duration \[s\] (assumed for a ShakeAlert message).
    #[arg(long, default_value_t = ShakeAlertAssumptions::default().duration_s)]
    pub duration: f64,
    /// Print the forecast form as JSON.
    #[arg(long)]
    pub json: bool,
    /// Publish the forecast on `forecast/<SITE>` (iceoryx2).
    #[arg(long)]
    pub publish: Option<String>,
    /// With --publish: how long the forecast stays readable \[s\] (a sample
    /// lives as long as its publisher).
    #[arg(long, default_value_t = 5.0)]
    pub hold: f64,
    /// Service names.
    #[command(flatten)]
    pub names: super::parts::RunArgs,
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
    pub fn forecast(&self) -> anyhow::Result<Forecast> {
        if self.psa.len() > MAX_FORECAST_PERIODS {
            bail!(
                "forecast: {} spectral periods, at most {MAX_FORECAST_PERIODS}",
                self.psa.len()
            );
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

/// Reads a forecast form (.toml or .json).
pub fn read_form(path: &Path) -> anyhow::Result<Forecast> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let form: ForecastForm = match path.extension().and_then(|e| e.to_str()) {
        Some("json") => serde_json::from_str(&text)
            .with_context(|| format!("{} is not a forecast form", path.display()))?,
        _ => toml::from_str(&text)
            .with_context(|| format!("{} is not a forecast form", path.display()))?,
    };
    form.forecast()
        .with_context(|| format!("in {}", path.display()))
}

/// Runs the command.
pub fn run(args: &ForecastArgs) -> anyhow::Result<()> {
    let path = &args.message;
    let is_xml = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
    let f = if is_xml {
        let [lat, lon] = args.site[..] else {
            bail!(
                "a ShakeAlert message needs --site LAT,LON (got {:?})",
                args.site
            )
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let assumed = ShakeAlertAssumptions {
            s_wave_speed_kms: args.s_wave_speed,
            sigma_ln_pga: args.sigma_ln,
            sigma_ln_pgv: args.sigma_ln,
            duration_s: args.duration,
        };
        from_shakealert(&text, Site { lat, lon }, &assumed)
            .with_context(|| format!("in {}", path.display()))?
    } else {
        anyhow::ensure!(
            args.site.is_empty(),
            "--site is for ShakeAlert messages; a forecast form is for its site already"
        );
        read_form(path)?
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&ForecastForm::of(&f))?);
    } else {
        println!(
            "PGA {:.3} m/s2 (sigma_ln {}), PGV {:.3} m/s (sigma_ln {}); S waves {:.2} s after the origin, {:.2} s after the issue; {} s of strong motion",
            f.pga.median,
            f.pga.sigma_ln,
            f.pgv.median,
            f.pgv.sigma_ln,
            f.s_arrival - f.origin_time,
            f.s_arrival - f.issued,
            f.duration
        );
    }
    if let Some(site) = &args.publish {
        quiet_logs();
        let names = args.names.names();
        let n = node("railquake-forecast")?;
        let out: Sender<ForecastPacket> = Sender::open(&n, &names.forecast(site))?;
        out.send(ForecastPacket::from_forecast(0, &f))?;
        eprintln!(
            "published on {}; holding it {} s",
            names.forecast(site),
            args.hold
        );
        anyhow::ensure!(
            args.hold.is_finite() && args.hold >= 0.0,
            "--hold must be seconds ≥ 0"
        );
        std::thread::sleep(std::time::Duration::from_secs_f64(args.hold));
    }
    Ok(())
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
