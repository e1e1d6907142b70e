//! `railquake forecast FILE [--site LAT,LON] [--json] [--publish SITE]`:
//! a forecast read from a ShakeAlert `event_message` (XML, for a site) or
//! from the project's small form (`railquake_runtime::forecast_form`, TOML
//! or JSON), checked, printed, and optionally published on the iceoryx2
//! service `forecast/<SITE>`. `--json` prints the form.

use std::path::PathBuf;

use anyhow::{bail, Context};
use railquake_runtime::forecast::{from_shakealert, ShakeAlertAssumptions, Site};
use railquake_runtime::forecast_form::{read_form, ForecastForm};
use railquake_runtime::payload::ForecastPacket;
use railquake_runtime::services::{node, quiet_logs, Sender};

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
