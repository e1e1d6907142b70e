//! `railquake simulate`: the reduced model (or with `--full` the full-order
//! model) on a record (README, "CLI"), writing `summary.json` and
//! `timeseries.csv`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use railquake_core::engine::{Engine, EngineConfig, WheelRail};
use railquake_core::package::ModelPackage;
use railquake_core::G;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::contact_report::ContactReport;
use railquake_rom::full::FullModel;
use railquake_rom::motion::scale::{factor_to_psa, rotate_to_track};
use railquake_rom::motion::Accelerogram;
use railquake_rom::vehicle::Train;
use serde_json::{json, Value};

use super::contact_summary::{self, contact_spec, ContactMode};
use super::progress::progress_bar;
use super::track::TrackArgs;
use railquake_eval::record::{
    ground_motion, parse_components, read_record_station, read_samples_with, GroundMotion, Offset,
};
use railquake_eval::scenario::{self, Outcome, Scenario};

/// The options of `simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Bridge TOML (a package is built in memory).
    #[arg(long, conflicts_with = "model", required_unless_present = "model")]
    pub bridge: Option<PathBuf>,
    /// Or a model package built with `railquake build`.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Train TOML.
    #[arg(long)]
    pub train: PathBuf,
    /// Train speed \[km/h\].
    #[arg(long)]
    pub speed: f64,
    /// Ground-motion record (AT2, K-NET, CSV); none: still ground.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Component map, e.g. `h1=y,h2=x` (default: h1 lateral, h2 longitudinal).
    #[arg(long)]
    pub components: Option<String>,
    /// Azimuths of the record's two horizontals \[degrees clockwise from
    /// north\], e.g. `0,90` for N and E; with --track-azimuth, the record is
    /// rotated to track axes instead of mapped by --components.
    #[arg(long, value_delimiter = ',', requires = "track_azimuth")]
    pub azimuths: Vec<f64>,
    /// Azimuth of the track's +x (the direction of travel) \[degrees
    /// clockwise from north\]; y is to its left.
    #[arg(long, conflicts_with = "components")]
    pub track_azimuth: Option<f64>,
    /// Station file (TOML) of a miniSEED record: its channels' sensitivity,
    /// units and orientation (the horizontals' azimuths, unless --azimuths
    /// gives them).
    #[arg(long)]
    pub station: Option<PathBuf>,
    /// The record's offset: `online` (the causal filter a live stream gets;
    /// the default for formats recorded with one, K-NET), `mean` (the whole
    /// record's), `keep` (the default for processed records).
    #[arg(long, value_enum)]
    pub offset: Option<Offset>,
    /// Vertical = this ratio × the first component, when the record has none.
    #[arg(long)]
    pub vertical_ratio: Option<f64>,
    /// Scale the record to this horizontal-vector PGA \[g\].
    #[arg(long)]
    pub pga: Option<f64>,
    /// Scale the record instead so that the pseudo-spectral acceleration of
    /// its track-lateral component reaches a target: `T,ZETA,G` (period in
    /// s, damping ratio, PSA in g), e.g. `1.0,0.05,0.4`.
    #[arg(long, value_delimiter = ',', conflicts_with = "pga")]
    pub scale_psa: Vec<f64>,
    /// Use the full-order solver instead of the reduced model.
    #[arg(long)]
    pub full: bool,
    /// The wheel–rail contact: `linked` (the wheelsets follow the rails) or
    /// `nonlinear` (free wheelsets on Hertz and creep contact, with lift,
    /// flange contact and derailment): on the full model with --full, else
    /// on the core (on the package's contact section, or, with --bridge,
    /// one built from --contact-model).
    #[arg(long, value_enum, default_value_t = ContactMode::Linked)]
    pub contact: ContactMode,
    /// The contact file for `--contact nonlinear` (default: the bundled
    /// `reduced-models/models/contact/default.toml`).
    #[arg(long)]
    pub contact_model: Option<PathBuf>,
    /// The reduced model's bridge basis (with --bridge).
    #[command(flatten)]
    pub basis: super::basis::BasisArgs,
    /// Time step \[s\] (default: a `--model` package's own, which it was
    /// built for; 1 ms when the package is built from `--bridge`).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Simulated duration \[s\] (default: the record's, or the crossing's).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Time the head reaches the bridge \[s\], or `auto`: the middle of the
    /// train at mid-bridge at the record's peak horizontal acceleration.
    #[arg(long)]
    pub entry_time: Option<String>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Track irregularities and hunting (with --bridge).
    #[command(flatten)]
    pub track: TrackArgs,
}

/// The bridge TOML text and the package (built in memory from --bridge, or
/// read from --model).
fn load_package(args: &SimulateArgs, train: &Train) -> anyhow::Result<(Option<String>, Vec<u8>)> {
    if let Some(model) = &args.model {
        anyhow::ensure!(
            args.track.irregularity.is_none() && !args.track.hunting,
            "--irregularity and --hunting go with --bridge (a package carries its own track)"
        );
        let bytes =
            std::fs::read(model).with_context(|| format!("cannot read {}", model.display()))?;
        return Ok((None, bytes));
    }
    let Some(bridge) = &args.bridge else {
        bail!("give --bridge or --model")
    };
    let text = std::fs::read_to_string(bridge)
        .with_context(|| format!("cannot read {}", bridge.display()))?;
    let model =
        BridgeModel::from_toml(&text).with_context(|| format!("in {}", bridge.display()))?;
    let section = args.track.section(model.spec.length(), &train.vehicles)?;
    let (bytes, _) = railquake_rom::package::write_with(
        &model,
        args.basis.basis()?,
        &text,
        &train.vehicles,
        args.dt.unwrap_or(railquake_rom::package::DEFAULT_DT),
        section.as_ref(),
    )
    .with_context(|| format!("building the reduced model of {}", bridge.display()))?;
    Ok((Some(text), bytes))
}

/// `g` scaled (all components alike) so that PSA(T, ζ) of its lateral
/// component is `psa_g` (in g).
fn scaled_to_psa(
    mut g: GroundMotion,
    period: f64,
    zeta: f64,
    psa_g: f64,
) -> anyhow::Result<GroundMotion> {
    anyhow::ensure!(!g.t.is_empty(), "--scale-psa needs a record");
    let lateral = Accelerogram::from_times(&g.t, g.a.iter().map(|a| a[1]).collect())?;
    let k = factor_to_psa(&lateral, period, zeta, psa_g * G)?;
    g.a.iter_mut()
        .for_each(|a| a.iter_mut().for_each(|v| *v *= k));
    Ok(g)
}

/// The record of `--record` on track axes: components mapped by
/// `--components` (by default h1 across, h2 along), or a station's (or
/// `--azimuths`') horizontals turned to `--track-azimuth`; still ground
/// without a record.
fn record_ground(args: &SimulateArgs) -> anyhow::Result<GroundMotion> {
    Ok(match &args.record {
        Some(path) => {
            let samples =
                read_samples_with(path, args.offset, Offset::Online, args.station.as_deref())?;
            // A station's record: (h1, h2, up), its azimuths the station's.
            let station = args
                .station
                .as_deref()
                .map(|s| read_record_station(path, s))
                .transpose()?;
            let azimuths: Vec<f64> = match (&station, args.azimuths.is_empty()) {
                (Some(s), true) => s.horizontals.iter().map(|c| c.azimuth_deg).collect(),
                _ => args.azimuths.clone(),
            };
            let vertical = if station.is_some() { ",v=z" } else { "" };
            let default = if samples[0].components >= 2 {
                "h1=y,h2=x"
            } else {
                "h1=y"
            };
            match (args.track_azimuth, azimuths.as_slice()) {
                (Some(_), a) if a.len() != 2 => {
                    anyhow::bail!("--azimuths takes the two horizontals' azimuths, got {a:?}")
                }
                (Some(track), &[a1, a2]) => {
                    anyhow::ensure!(
                        samples[0].components >= 2,
                        "--track-azimuth needs a record with two horizontal components"
                    );
                    // Read h1, h2 into x, y as they are, then turn them; the
                    // horizontal PGA the scaling uses does not change.
                    let map = parse_components(&format!("h1=x,h2=y{vertical}"))?;
                    let mut g = ground_motion(&samples, map, args.pga, args.vertical_ratio)?;
                    let (h1, h2): (Vec<f64>, Vec<f64>) = g.a.iter().map(|a| (a[0], a[1])).unzip();
                    let (x, y) = rotate_to_track([&h1, &h2], [a1, a2], track)?;
                    for ((a, x), y) in g.a.iter_mut().zip(x).zip(y) {
                        (a[0], a[1]) = (x, y);
                    }
                    g
                }
                _ => {
                    let default = format!("{default}{vertical}");
                    let map = parse_components(args.components.as_deref().unwrap_or(&default))?;
                    ground_motion(&samples, map, args.pga, args.vertical_ratio)?
                }
            }
        }
        None => GroundMotion::default(),
    })
}

/// Runs the command.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let train = Train::load(&args.train)?;
    super::check_speeds(&train, &[args.speed])?;
    let (bridge_toml, bytes) = load_package(args, &train)?;
    let core_on_contact = args.contact == ContactMode::Nonlinear && !args.full;
    let bytes = if core_on_contact {
        with_contact(
            bytes,
            &train,
            bridge_toml.is_some(),
            args.contact_model.as_deref(),
        )?
    } else {
        bytes
    };
    let pkg =
        ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
    let consist = train.consist();
    let ground = record_ground(args)?;
    let ground = match args.scale_psa.as_slice() {
        [] => ground,
        &[period, zeta, psa_g] => scaled_to_psa(ground, period, zeta, psa_g)?,
        other => anyhow::bail!("--scale-psa takes T,ZETA,G (three numbers), got {other:?}"),
    };
    let observe: Vec<(String, f64)> = (0..pkg.observe_count())
        .filter_map(|i| pkg.observe_point(i))
        .map(|(n, s)| (n.to_string(), s))
        .collect();
    let sc = Scenario::new(
        &ground,
        (pkg.track_length(), train.length()),
        args.speed / 3.6,
        args.entry_time.as_deref(),
        args.duration,
        observe,
    )?;
    // A package is built for a time step (a local basis's matrix is
    // factored for it): by default the engine runs at it.
    let cfg = EngineConfig {
        dt: args.dt.unwrap_or(pkg.provenance().dt),
        wheel_rail: if core_on_contact {
            WheelRail::Package
        } else {
            WheelRail::Linked
        },
        ..EngineConfig::for_package(&pkg)
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let (outcome, model, state_hash, contact) = if args.full {
        let (outcome, contact) = run_full(args, bridge_toml, (pkg, &consist, cfg), &sc)?;
        (outcome, "full", None, contact)
    } else {
        let mut engine =
            Engine::new(pkg, &consist, cfg, sc.start()).map_err(|e| anyhow::anyhow!("{e}"))?;
        let outcome = scenario::run(&mut engine, &sc, &cfg, |_| ())?;
        (outcome, "reduced", Some(state_sha256(&engine)), None)
    };
    let mut summary = outcome.summary(&sc, &cfg, model, pkg.mode_count(), cfg.dt);
    if !args.full {
        super::basis::add_fields(&mut summary, &pkg);
        summary["state_sha256"] = json!(state_hash);
    }
    if core_on_contact {
        // The core's own contact figures (the full model's report is
        // `contact_summary`'s).
        let c = &outcome.peaks.contact;
        summary["contact"] = json!("nonlinear");
        summary["derailed"] = json!(c.derailment.is_some());
        summary["peak_wheel_lift_m"] = json!(c.wheel_lift.value);
        summary["core_contact"] = json!({
            "derailed": c.derailment.is_some(),
            "derailment": c.derailment.map(|d| json!({"t_s": d.t, "car": d.car, "wheelset": d.wheelset,
                                                      "side": if d.side == 0 { "left" } else { "right" },
                                                      "mode": d.mode.name()})),
            "peak_wheel_lift_m": c.wheel_lift.value,
            "peak_flange_climb_m": c.flange_climb.value,
            "detachments": c.detachments,
            "flange_contacts": c.flange_contacts,
            "first_detach": c.first_detachment.map(|e| json!({"t_s": e.t, "car": e.car, "wheelset": e.wheelset,
                                                            "side": if e.side == 0 { "left" } else { "right" }})),
        });
    } else {
        contact_summary::add_fields(&mut summary, contact.as_ref());
    }
    summary["record"] = json!(args.record.as_ref().map(|p| p.display().to_string()));
    let write = |name: &str, text: &str| -> anyhow::Result<()> {
        let path: PathBuf = args.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write("summary.json", &serde_json::to_string_pretty(&summary)?)?;
    write("timeseries.csv", &outcome.timeseries_csv(&sc))?;
    print_summary(&summary, &args.out);
    Ok(())
}

/// The package with a contact section for the core on nonlinear contact:
/// as it is if it has one; built from the contact file if the package was
/// built here from a bridge TOML; refused for a package file without one.
fn with_contact(
    bytes: Vec<u8>,
    train: &Train,
    built_here: bool,
    file: Option<&Path>,
) -> anyhow::Result<Vec<u8>> {
    let has_section = ModelPackage::parse(&bytes).is_ok_and(|p| p.contact().is_some());
    if has_section {
        return Ok(bytes);
    }
    if !built_here {
        bail!("--contact nonlinear on the core needs a package with its contact section: build it with `railquake build ... --contact nonlinear`, or pass --bridge")
    }
    let radii: Vec<f64> = train.vehicles.iter().map(|v| v.spec.wheel_radius).collect();
    contact_summary::with_contact_section(&bytes, &radii, file)
}

/// The scenario on the full-order model of the bridge TOML, with linked
/// or nonlinear contact, with a progress bar.
fn run_full(
    args: &SimulateArgs,
    bridge_toml: Option<String>,
    (pkg, consist, cfg): (ModelPackage<'_>, &[&str], EngineConfig),
    sc: &Scenario,
) -> anyhow::Result<(Outcome, Option<ContactReport>)> {
    let Some(text) = bridge_toml else {
        bail!("--full needs --bridge (the full model is the FE model of the bridge TOML)")
    };
    let bridge = BridgeModel::from_toml(&text)?;
    let mut full = FullModel::new(&bridge, pkg, consist, cfg, sc.start())?;
    if args.contact == ContactMode::Nonlinear {
        let file = args.contact_model.as_deref();
        full = full
            .with_nonlinear_contact(&contact_spec(file)?)
            .with_context(|| {
                format!("on the contact of {}", contact_summary::contact_file(file))
            })?;
    }
    let bar = progress_bar(sc.feed.last().map_or(0.0, |s| s.0));
    let outcome = scenario::run(&mut full, sc, &cfg, |f| bar.update(f))?;
    bar.finish();
    Ok((outcome, full.contact_report().cloned()))
}

/// SHA-256 of the engine's final state, bit for bit: the bridge
/// coordinates' x, ẋ, ẍ, then each car's free DOFs' (little-endian f64).
/// Two runs agree on it only if they did the same arithmetic.
fn state_sha256(engine: &Engine<'_>) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    let mut add = |v: &[f64]| v.iter().for_each(|x| h.update(x.to_bits().to_le_bytes()));
    let (x, xd, xdd) = engine.modal_state();
    for v in [x, xd, xdd] {
        add(v);
    }
    for c in 0..engine.car_count() {
        if let Some((x, xd, xdd)) = engine.car_state(c) {
            for v in [x, xd, xdd] {
                add(v);
            }
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn print_summary(s: &Value, out: &Path) {
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    println!(
        "{} model, {} modes, dt {} s: {:.1} s simulated in {:.3} s of stepping ({:.1}x real time)",
        s["model"].as_str().unwrap_or(""),
        s["modes"],
        s["dt"],
        f("duration_s"),
        f("wall_time_s"),
        f("realtime_factor")
    );
    println!(
        "peaks: D {:.3}  O {:.3}  U {:.3}  H/Hlim {:.3}  car body z {:.2} y {:.2} m/s2  max advisory {}",
        f("peak_derailment_factor"),
        f("peak_offload_factor"),
        f("peak_unloading_rate"),
        f("peak_lateral_axle_force_ratio"),
        f("peak_carbody_acc_z"),
        f("peak_carbody_acc_y"),
        s["max_advisory"].as_str().unwrap_or("")
    );
    let g = |k: &str| s["standard"][k].as_f64().unwrap_or(f64::NAN);
    println!(
        "standard forms: (Y/Q)2m {:.3}  (SumY)2m/lim {:.3}  JNR index {:.3}  U 20 Hz {:.3}  O 20 Hz {:.3}  ({} forms decide)",
        g("derailment_2m"),
        g("lateral_force_ratio_2m"),
        g("jnr_index"),
        g("unloading_rate_20hz"),
        g("offload_factor_20hz"),
        s["decided_on"].as_str().unwrap_or("")
    );
    println!("wrote {}/summary.json and timeseries.csv", out.display());
}
