//! `railquake forecast MESSAGE.xml --site LAT,LON [--s-wave-speed KMS]
//! [--sigma-ln S] [--duration S] [--json]`: the forecast a ShakeAlert
//! `event_message` gives a site (runtime::forecast).

use std::path::PathBuf;

use anyhow::Context;
use railquake_runtime::forecast::{from_shakealert, ShakeAlertAssumptions, Site};
use serde_json::json;

/// Arguments of `railquake forecast`.
#[derive(Debug, clap::Args)]
pub struct ForecastArgs {
    /// A ShakeAlert event_message (XML).
    pub message: PathBuf,
    /// The site: latitude,longitude in degrees (north and east positive).
    #[arg(long, value_delimiter = ',', required = true)]
    pub site: Vec<f64>,
    /// S-wave speed from the hypocentre to the site \[km/s\] (assumed; the
    /// message carries none).
    #[arg(long, default_value_t = ShakeAlertAssumptions::default().s_wave_speed_kms)]
    pub s_wave_speed: f64,
    /// σ of ln PGA and of ln PGV (assumed).
    #[arg(long, default_value_t = ShakeAlertAssumptions::default().sigma_ln_pga)]
    pub sigma_ln: f64,
    /// Strong-motion duration \[s\] (assumed).
    #[arg(long, default_value_t = ShakeAlertAssumptions::default().duration_s)]
    pub duration: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(args: &ForecastArgs) -> anyhow::Result<()> {
    let [lat, lon] = args.site[..] else {
        anyhow::bail!("--site takes LAT,LON (got {:?})", args.site)
    };
    let text = std::fs::read_to_string(&args.message)
        .with_context(|| format!("cannot read {}", args.message.display()))?;
    let assumed = ShakeAlertAssumptions {
        s_wave_speed_kms: args.s_wave_speed,
        sigma_ln_pga: args.sigma_ln,
        sigma_ln_pgv: args.sigma_ln,
        duration_s: args.duration,
    };
    let f = from_shakealert(&text, Site { lat, lon }, &assumed)
        .with_context(|| format!("in {}", args.message.display()))?;
    if args.json {
        let v = json!({
            "issued_unix_s": f.issued,
            "origin_unix_s": f.origin_time,
            "s_arrival_unix_s": f.s_arrival,
            "s_after_origin_s": f.s_arrival - f.origin_time,
            "s_after_issue_s": f.s_arrival - f.issued,
            "pga_mps2": {"median": f.pga.median, "sigma_ln": f.pga.sigma_ln},
            "pgv_mps": {"median": f.pgv.median, "sigma_ln": f.pgv.sigma_ln},
            "duration_s": f.duration,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "site ({lat}, {lon}): PGA {:.3} m/s2 (sigma_ln {}), PGV {:.3} m/s (sigma_ln {}); S waves {:.2} s after the origin, {:.2} s after the message; {} s of strong motion",
            f.pga.median,
            f.pga.sigma_ln,
            f.pgv.median,
            f.pgv.sigma_ln,
            f.s_arrival - f.origin_time,
            f.s_arrival - f.issued,
            f.duration
        );
    }
    Ok(())
}
