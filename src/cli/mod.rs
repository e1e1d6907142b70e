//! Command definitions and dispatch.

mod basis;
mod build;
mod bundled;
mod campaign;
mod contact_geometry;
mod contact_summary;
mod decision_table;
mod demo;
mod forecast;
mod ingest;
mod inspect;
mod latency;
mod limits;
mod line;
mod matrix;
mod modes;
mod parts;
mod progress;
mod seedlink_source;
mod simulate;
mod spectrum;
mod synth;
mod track;
mod vehicle_modes;
mod verify;
mod verify_contact;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// railquake: real-time earthquake early-warning decisions for trains on bridges.
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// More log output on stderr: -v advisory changes and service events,
    /// -vv debug, -vvv trace (RUST_LOG, e.g. `railquake_runtime=info`,
    /// overrides). Without it only warnings (faults, refused input).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
}

/// Installs the logger: the level from `-v`, unless RUST_LOG says more.
fn install_logger(verbose: u8) {
    let level = match verbose {
        0 => log::LevelFilter::Warn,
        1 => log::LevelFilter::Info,
        2 => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    let mut builder = env_logger::Builder::new();
    builder.filter_level(level);
    if let Ok(spec) = std::env::var("RUST_LOG") {
        builder.parse_filters(&spec);
    }
    // A second logger (a test harness's) is not an error.
    let _ = builder.try_init();
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Natural modes of a bridge (full-order FE model).
    Modes {
        /// Bridge TOML.
        bridge: PathBuf,
        /// Number of modes.
        #[arg(long, default_value_t = 20)]
        count: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Build a model package from a bridge and vehicle types.
    Build {
        /// Bridge TOML.
        bridge: PathBuf,
        /// Vehicle TOMLs (or train TOMLs, whose vehicle types are all taken).
        #[arg(long, num_args = 1.., required = true)]
        vehicles: Vec<PathBuf>,
        /// The bridge's reduced basis.
        #[command(flatten)]
        basis: basis::BasisArgs,
        /// Time step the package is built for \[s\] (a local basis stores
        /// its Newmark matrix factored for it).
        #[arg(long, default_value_t = railquake_rom::package::DEFAULT_DT)]
        dt: f64,
        /// Output package.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Track irregularities and hunting written into the package.
        #[command(flatten)]
        track: track::TrackArgs,
        /// `nonlinear` writes the contact section (the contact file's
        /// constants and a contact table per wheel radius), so that the
        /// core can run its wheelsets on nonlinear contact.
        #[arg(long, value_enum, default_value_t = contact_summary::ContactMode::Linked)]
        contact: contact_summary::ContactMode,
        /// The contact file for `--contact nonlinear` (default: the bundled
        /// `reduced-models/models/contact/default.toml`).
        #[arg(long)]
        contact_model: Option<PathBuf>,
    },
    /// Print the summary of a model package.
    Inspect {
        /// Model package.
        package: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Natural frequencies of a vehicle on rigid track.
    VehicleModes {
        /// Vehicle TOML.
        vehicle: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// The contact geometry of a wheel on its rail against the wheelset's
    /// lateral displacement (CSV and plot).
    ContactGeometry(contact_geometry::ContactGeometryArgs),
    /// Run the reduced (or with --full the full-order) model on a record;
    /// writes summary.json and timeseries.csv.
    Simulate(simulate::SimulateArgs),
    /// Reduced against full-order model over records × speeds × PGA.
    Verify(verify::VerifyArgs),
    /// A case matrix on the reduced model: records × speeds × PGA, the
    /// physics advisory against the legacy triggers (CSV, summary, plots).
    Campaign(campaign::CampaignArgs),
    /// Decision tables: per-action fragility curves fitted on a campaign's
    /// truths, cross-validated by record (docs/decision-tables.md).
    #[command(subcommand)]
    DecisionTable(decision_table::DecisionTableCommand),
    /// A railway line: segments (bridges, embankments, track at grade),
    /// their stations and the trains on it (docs/lines.md).
    #[command(subcommand)]
    Line(line::LineCommand),
    /// Response spectra (SD, SV, PSA) and intensity measures of a record.
    Spectrum(spectrum::SpectrumArgs),
    /// The forecast a ShakeAlert event_message gives a site.
    Forecast(forecast::ForecastArgs),
    /// Seeded stochastic ground motions (Kanai–Tajimi / Clough–Penzien)
    /// written as records.
    Synth(synth::SynthArgs),
    /// The decision service (a TOML configuration names the bridges).
    Serve(parts::ServeArgs),
    /// Publish a record as ground packets (with optional faults).
    Replay(parts::ReplayArgs),
    /// A station's SeedLink stream (miniSEED) into the decision service:
    /// merged, offset removed, rotated to the track, with its health.
    Ingest(ingest::IngestArgs),
    /// A SeedLink server streaming a record as a station would (counts,
    /// offsets, Steim-2 records, real-time pacing), for tests and demos.
    SeedlinkSource(seedlink_source::SeedLinkSourceArgs),
    /// Follow a bridge's advisories and print their timeline.
    Monitor(parts::MonitorArgs),
    /// End-to-end latency over iceoryx2 (publish of a ground packet →
    /// receipt of its advisory), with the compute and bare-hop times.
    Latency(latency::LatencyArgs),
    /// The one-command demo: decision service, replay of a bundled record
    /// and monitor over iceoryx2; prints the advisory timeline, writes a plot.
    Demo {
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    install_logger(cli.verbose);
    match cli.command {
        Command::Modes {
            bridge,
            count,
            json,
        } => modes::run(&bridge, count, json),
        Command::Build {
            bridge,
            vehicles,
            basis,
            dt,
            output,
            track,
            contact,
            contact_model,
        } => build::run(
            &bridge,
            &vehicles,
            (&basis, dt),
            (&track, (contact, contact_model.as_deref())),
            &output,
        ),
        Command::Inspect { package, json } => inspect::run(&package, json),
        Command::VehicleModes { vehicle, json } => vehicle_modes::run(&vehicle, json),
        Command::ContactGeometry(args) => contact_geometry::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Verify(args) if args.contact == contact_summary::ContactMode::Nonlinear => {
            verify_contact::run(&args)
        }
        Command::Verify(args) => verify::run(&args),
        Command::Spectrum(args) => spectrum::run(&args),
        Command::Forecast(args) => forecast::run(&args),
        Command::Synth(args) => synth::run(&args),
        Command::Campaign(args) => campaign::run(&args),
        Command::DecisionTable(command) => decision_table::run(&command),
        Command::Line(command) => line::run(&command),
        Command::Demo { out } => demo::run(&out),
        Command::Serve(args) => parts::run_serve(&args),
        Command::Latency(args) => latency::run(&args),
        Command::Replay(args) => parts::run_replay(&args),
        Command::Monitor(args) => parts::run_monitor(&args),
        Command::Ingest(args) => ingest::run(&args),
        Command::SeedlinkSource(args) => seedlink_source::run(&args),
    }
}

/// Refuses a speed the train is not stated for (above its `max_speed_kmh`),
/// or says that the speeds are taken as given when it states none.
fn check_speeds(train: &railquake_rom::vehicle::Train, speeds_kmh: &[f64]) -> anyhow::Result<()> {
    let mut stated = true;
    for &v in speeds_kmh {
        stated &= train.check_speed(v)?;
    }
    if !stated {
        eprintln!(
            "note: train {} states no max_speed_kmh; {speeds_kmh:?} km/h taken as given",
            train.spec.name
        );
    }
    Ok(())
}

/// Reads a bridge TOML into a model, naming the file on error.
fn load_bridge(path: &std::path::Path) -> anyhow::Result<railquake_rom::bridge::BridgeModel> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    railquake_rom::bridge::BridgeModel::from_toml(&text)
        .with_context(|| format!("in {}", path.display()))
}
