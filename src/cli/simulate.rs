//! `railquake simulate`: the reduced model on a record (DESIGN §6), writing
//! `summary.json` and `timeseries.csv`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use railquake_core::advisory::Level;
use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_rom::vehicle::Train;
use serde_json::{json, Value};

use super::record::{ground_motion, horizontal_peak, parse_components, read_samples, GroundMotion};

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
    /// Vertical = this ratio × the first component, when the record has none.
    #[arg(long)]
    pub vertical_ratio: Option<f64>,
    /// Scale the record to this horizontal-vector PGA \[g\].
    #[arg(long)]
    pub pga: Option<f64>,
    /// Use the full-order solver instead of the reduced model.
    #[arg(long)]
    pub full: bool,
    /// Bridge modes (with --bridge).
    #[arg(long, default_value_t = 60)]
    pub modes: usize,
    /// Time step \[s\].
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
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
}

fn load_package(args: &SimulateArgs, train: &Train) -> anyhow::Result<Vec<u8>> {
    if let Some(model) = &args.model {
        return std::fs::read(model).with_context(|| format!("cannot read {}", model.display()));
    }
    let Some(bridge) = &args.bridge else {
        bail!("give --bridge or --model")
    };
    let text = std::fs::read_to_string(bridge)
        .with_context(|| format!("cannot read {}", bridge.display()))?;
    railquake_rom::package::build(&text, &train.vehicles, args.modes, args.dt)
        .with_context(|| format!("building the reduced model of {}", bridge.display()))
}

fn level_name(level: Level) -> &'static str {
    level.name()
}

/// Runs the command.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    if args.full {
        bail!("--full: the full-order solver is not built yet (issue 4); the reduced model runs without --full");
    }
    anyhow::ensure!(
        args.speed.is_finite() && args.speed > 0.0,
        "--speed must be a positive number of km/h"
    );
    let train = Train::load(&args.train)?;
    let bytes = load_package(args, &train)?;
    let pkg =
        ModelPackage::parse(&bytes).map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
    let consist: Vec<&str> = train
        .cars
        .iter()
        .map(|c| train.vehicles[c.vehicle].spec.name.as_str())
        .collect();
    let v = args.speed / 3.6;
    let ground = match &args.record {
        Some(path) => {
            let samples = read_samples(path)?;
            let default = if samples[0].components >= 2 {
                "h1=y,h2=x"
            } else {
                "h1=y"
            };
            let map = parse_components(args.components.as_deref().unwrap_or(default))?;
            ground_motion(&samples, map, args.pga, args.vertical_ratio)?
        }
        None => GroundMotion::default(),
    };
    let (bridge_len, train_len) = (pkg.track_length(), train.length());
    let entry = match args.entry_time.as_deref() {
        None | Some("auto") if !ground.t.is_empty() => {
            let (_, t_peak) = horizontal_peak(&ground);
            t_peak - (0.5 * bridge_len + 0.5 * train_len) / v
        }
        None | Some("auto") => 0.0,
        Some(text) => text
            .parse::<f64>()
            .with_context(|| format!("--entry-time {text:?} is neither a number nor auto"))?,
    };
    let duration = args.duration.unwrap_or_else(|| {
        ground
            .t
            .last()
            .copied()
            .unwrap_or((bridge_len + train_len) / v + entry.max(0.0))
    });
    anyhow::ensure!(
        duration.is_finite() && duration > 0.0,
        "--duration must be positive"
    );
    let cfg = EngineConfig {
        dt: args.dt,
        ..EngineConfig::with_limits(pkg.limits())
    };
    let start = TrainState {
        t: 0.0,
        s_head: -v * entry,
        speed: v,
        acceleration: 0.0,
    };
    let mut engine = Engine::new(pkg, &consist, cfg, start).map_err(|e| anyhow::anyhow!("{e}"))?;

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let observe: Vec<(String, f64)> = (0..pkg.observe_count())
        .filter_map(|i| pkg.observe_point(i))
        .map(|(n, s)| (n.to_string(), s))
        .collect();
    let mut csv = String::from("t_s,ag_x_mps2,ag_y_mps2,ag_z_mps2,s_head_m,D,O,U,H_ratio,carbody_acc_z_mps2,carbody_acc_y_mps2,advisory,health");
    for (name, _) in &observe {
        let _ = write!(csv, ",{name}_disp_z_m,{name}_disp_y_m,{name}_acc_z_mps2");
    }
    csv.push('\n');
    let mut obs_peaks = vec![[0.0f64; 3]; observe.len()];
    let mut first_level: [Option<f64>; 4] = [None; 4];
    let mut first_pga = None;
    let mut first_si = None;
    let mut stepping = Duration::ZERO;
    // Samples to feed: the record, then still ground at its rate to the duration.
    let rate_dt = if ground.t.len() >= 2 {
        ground.t[1] - ground.t[0]
    } else {
        0.01
    };
    let mut feed: Vec<(f64, [f64; 3])> = ground
        .t
        .iter()
        .copied()
        .zip(ground.a.iter().copied())
        .take_while(|(t, _)| *t <= duration)
        .collect();
    let mut t = feed.last().map_or(0.0, |s| s.0);
    if feed.is_empty() {
        feed.push((0.0, [0.0; 3]));
    }
    while t + rate_dt <= duration + 1e-9 {
        t += rate_dt;
        feed.push((t, [0.0; 3]));
    }
    let (mut coupled_samples, mut coupled_iterations) = (0u64, 0u64);
    for (t, a) in feed {
        let started = Instant::now();
        let result = engine.push_ground(t, a);
        stepping += started.elapsed();
        if engine.last_step().iterations > 0 {
            coupled_samples += 1;
            coupled_iterations += u64::from(engine.last_step().iterations);
        }
        if let Err(e) = result {
            bail!("sample at t = {t} s refused: {e}");
        }
        let step = engine.last_step();
        let adv = engine.advisory();
        for (i, lvl) in Level::ALL.iter().enumerate().skip(1) {
            if adv.level >= *lvl && first_level[i].is_none() {
                first_level[i] = Some(t);
            }
        }
        if first_pga.is_none() && engine.triggers().pga() >= cfg.pga_trigger {
            first_pga = Some(t);
        }
        if first_si.is_none() && engine.triggers().si_cmps() >= cfg.si_trigger {
            first_si = Some(t);
        }
        let (s_head, _, _) = engine.train_state().at(t);
        let w = &step.worst;
        let _ = write!(
            csv,
            "{t:.4},{:.6e},{:.6e},{:.6e},{s_head:.3},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{}",
            a[0],
            a[1],
            a[2],
            w.derailment.value,
            w.offload.value,
            w.unloading.value,
            w.lateral_force_ratio.value,
            w.carbody_acc_z.value,
            w.carbody_acc_y.value,
            level_name(adv.level),
            if adv.health == railquake_core::advisory::Health::Ok { "Ok" } else { "Degraded" }
        );
        for (i, (_, s)) in observe.iter().enumerate() {
            let r = engine.deck_response(*s).unwrap_or([0.0; 3]);
            for k in 0..3 {
                obs_peaks[i][k] = obs_peaks[i][k].max(r[k].abs());
            }
            let _ = write!(csv, ",{:.6e},{:.6e},{:.6e}", r[0], r[1], r[2]);
        }
        csv.push('\n');
    }
    let wall = stepping.as_secs_f64();
    let simulated = engine.time();
    let peaks = *engine.peaks();
    let where_ = |p: &railquake_core::engine::Peak| json!({"value": p.value, "t_s": p.t, "car": p.car, "wheelset": p.wheelset});
    let mut observations = serde_json::Map::new();
    for (i, (name, s)) in observe.iter().enumerate() {
        observations.insert(
            name.clone(),
            json!({"s_m": s, "peak_disp_z": obs_peaks[i][0], "peak_disp_y": obs_peaks[i][1], "peak_acc_z": obs_peaks[i][2]}),
        );
    }
    let max_level = (1..4)
        .rev()
        .find(|i| first_level[*i].is_some())
        .map_or(Level::Clear, |i| Level::ALL[i]);
    let first_times: serde_json::Map<String, Value> = Level::ALL
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, l)| (l.name().to_string(), json!(first_level[i])))
        .collect();
    let summary = json!({
        "model": "reduced",
        "modes": pkg.mode_count(),
        "dt": args.dt,
        "speed_kmh": args.speed,
        "entry_time_s": entry,
        "duration_s": simulated,
        "record": args.record.as_ref().map(|p| p.display().to_string()),
        "peak_derailment_factor": peaks.derailment.value,
        "peak_offload_factor": peaks.offload.value,
        "peak_unloading_rate": peaks.unloading.value,
        "peak_lateral_axle_force_ratio": peaks.lateral_force_ratio.value,
        "peak_carbody_acc_z": peaks.carbody_acc_z.value,
        "peak_carbody_acc_y": peaks.carbody_acc_y.value,
        "peaks_at": {
            "derailment_factor": where_(&peaks.derailment), "offload_factor": where_(&peaks.offload),
            "unloading_rate": where_(&peaks.unloading), "lateral_axle_force_ratio": where_(&peaks.lateral_force_ratio),
            "carbody_acc_z": where_(&peaks.carbody_acc_z), "carbody_acc_y": where_(&peaks.carbody_acc_y),
        },
        "observations": observations,
        "max_advisory": max_level.name(),
        "first_advisory_time_s": first_times,
        "contact_loss_events": peaks.contact_loss_events,
        "legacy": {"pga_mps2": engine.triggers().pga(), "si_cmps": engine.triggers().si_cmps(),
                   "pga_trigger_time_s": first_pga, "si_trigger_time_s": first_si},
        "steps": engine.steps(),
        "mean_coupling_iterations": if coupled_samples > 0 { coupled_iterations as f64 / coupled_samples as f64 } else { 0.0 },
        "wall_time_s": wall,
        "realtime_factor": if wall > 0.0 { simulated / wall } else { f64::INFINITY },
    });
    let write = |name: &str, text: &str| -> anyhow::Result<()> {
        let path: PathBuf = args.out.join(name);
        let mut f = std::fs::File::create(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        f.write_all(text.as_bytes())?;
        Ok(())
    };
    write("summary.json", &serde_json::to_string_pretty(&summary)?)?;
    write("timeseries.csv", &csv)?;
    print_summary(&summary, &args.out);
    Ok(())
}

fn print_summary(s: &Value, out: &Path) {
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    println!(
        "reduced model, {} modes, dt {} s: {:.1} s simulated in {:.3} s of stepping ({:.0}x real time)",
        s["modes"], s["dt"], f("duration_s"), f("wall_time_s"), f("realtime_factor")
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
    println!("wrote {}/summary.json and timeseries.csv", out.display());
}
