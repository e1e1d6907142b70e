//! One simulated case — a train crossing a bridge during a record — run on
//! either model through the same loop, so that `simulate` and `verify` feed
//! the reduced and the full model the same samples and read the same
//! outputs.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use railquake_core::advisory::{Advisory, Health, Level};
use railquake_core::engine::{EngineConfig, Peak, Peaks, TrainState};
use railquake_core::package::LIMIT_NAMES;
use railquake_rom::simulator::Simulator;
use serde_json::{json, Value};

use crate::record::{horizontal_peak, GroundMotion};

/// The samples fed, the train's start and the deck points observed.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// (t, a) in track axes: the record, then still ground to the duration.
    pub feed: Vec<(f64, [f64; 3])>,
    /// Time the head reaches the bridge \[s\].
    pub entry: f64,
    /// Train speed \[m/s\].
    pub speed: f64,
    /// Named deck points (name, s).
    pub observe: Vec<(String, f64)>,
}

impl Scenario {
    /// The case for `ground` (empty: still ground), a bridge of `bridge_len`
    /// and a train of `train_len` at `speed` m/s. `entry`: a time or `auto`
    /// (the middle of the train at mid-bridge at the record's peak horizontal
    /// acceleration); `duration` defaults to the record's, or the crossing's.
    pub fn new(
        ground: &GroundMotion,
        (bridge_len, train_len): (f64, f64),
        speed: f64,
        entry: Option<&str>,
        duration: Option<f64>,
        observe: Vec<(String, f64)>,
    ) -> anyhow::Result<Self> {
        anyhow::ensure!(
            speed.is_finite() && speed > 0.0,
            "--speed must be a positive number of km/h"
        );
        let entry = match entry {
            None | Some("auto") if !ground.t.is_empty() => {
                let (_, t_peak) = horizontal_peak(ground);
                t_peak - (0.5 * bridge_len + 0.5 * train_len) / speed
            }
            None | Some("auto") => 0.0,
            Some(text) => text
                .parse::<f64>()
                .with_context(|| format!("--entry-time {text:?} is neither a number nor auto"))?,
        };
        let duration = duration.unwrap_or_else(|| {
            ground
                .t
                .last()
                .copied()
                .unwrap_or((bridge_len + train_len) / speed + entry.max(0.0))
        });
        anyhow::ensure!(
            duration.is_finite() && duration > 0.0,
            "--duration must be positive"
        );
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
        Ok(Self {
            feed,
            entry,
            speed,
            observe,
        })
    }

    /// The train at t = 0: its head `speed · entry` before the bridge.
    pub fn start(&self) -> TrainState {
        TrainState {
            t: 0.0,
            s_head: -self.speed * self.entry,
            speed: self.speed,
            acceleration: 0.0,
        }
    }
}

/// One sample's outputs.
#[derive(Clone, Debug)]
pub struct SampleRow {
    /// Time \[s\].
    pub t: f64,
    /// Ground acceleration \[m/s²\].
    pub ag: [f64; 3],
    /// Head position \[m\].
    pub s_head: f64,
    /// Worst D, O, U, H ratio, car body z and y over the train.
    pub worst: [f64; 6],
    /// Worst standard forms over the train: (Y/Q)₂ₘ, (ΣY)₂ₘ ratio, JNR
    /// index, ΔQ/Q₀ and O on the 20 Hz loads (docs/indicators.md).
    pub standard: [f64; 5],
    /// Advisory level and health.
    pub advisory: Advisory,
    /// Per observe point: z, y, a_z.
    pub observe: Vec<[f64; 3]>,
}

/// Everything a case produced.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Indicator peaks.
    pub peaks: Peaks,
    /// Per observe point: peak |z|, |y|, |a_z|.
    pub observe_peaks: Vec<[f64; 3]>,
    /// First time at or above each level (index = level).
    pub first_level: [Option<f64>; 4],
    /// First times of the legacy PGA and SI triggers.
    pub first_legacy: [Option<f64>; 2],
    /// Online PGA \[m/s²\] and SI \[cm/s\] at the end.
    pub legacy_values: [f64; 2],
    /// Wall time spent stepping \[s\].
    pub wall: f64,
    /// Simulated time \[s\].
    pub simulated: f64,
    /// Steps.
    pub steps: u64,
    /// Mean coupling iterations over the steps with wheelsets on the bridge.
    pub mean_iterations: f64,
    /// Per-sample outputs.
    pub rows: Vec<SampleRow>,
}

/// The standard forms' names in outputs: the package's names of their
/// limits.
pub const STANDARD_NAMES: [&str; 5] = [
    LIMIT_NAMES[6],
    LIMIT_NAMES[7],
    LIMIT_NAMES[8],
    LIMIT_NAMES[9],
    LIMIT_NAMES[10],
];

/// Runs the case on a model.
pub fn run<S: Simulator>(
    sim: &mut S,
    sc: &Scenario,
    cfg: &EngineConfig,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<Outcome> {
    let mut rows = Vec::with_capacity(sc.feed.len());
    let mut observe_peaks = vec![[0.0f64; 3]; sc.observe.len()];
    let mut first_level: [Option<f64>; 4] = [None; 4];
    let mut first_legacy = [None, None];
    let mut stepping = Duration::ZERO;
    let (mut coupled, mut iterations) = (0u64, 0u64);
    let t_end = sc.feed.last().map_or(0.0, |s| s.0).max(1e-9);
    for (k, &(t, a)) in sc.feed.iter().enumerate() {
        let started = Instant::now();
        let result = sim.push_ground(t, a);
        stepping += started.elapsed();
        if let Err(e) = result {
            bail!("sample at t = {t} s refused: {e}");
        }
        let step = sim.last_step();
        if step.iterations > 0 {
            coupled += 1;
            iterations += u64::from(step.iterations);
        }
        let adv = sim.advisory();
        for (i, lvl) in Level::ALL.iter().enumerate().skip(1) {
            if adv.level >= *lvl && first_level[i].is_none() {
                first_level[i] = Some(t);
            }
        }
        if first_legacy[0].is_none() && sim.triggers().pga() >= cfg.pga_trigger {
            first_legacy[0] = Some(t);
        }
        if first_legacy[1].is_none() && sim.triggers().si_cmps() >= cfg.si_trigger {
            first_legacy[1] = Some(t);
        }
        let w = &step.worst;
        let observe: Vec<[f64; 3]> = sc
            .observe
            .iter()
            .map(|(_, s)| sim.deck_response(*s).unwrap_or([0.0; 3]))
            .collect();
        for (p, r) in observe_peaks.iter_mut().zip(&observe) {
            for k in 0..3 {
                p[k] = p[k].max(r[k].abs());
            }
        }
        rows.push(SampleRow {
            t,
            ag: a,
            s_head: sim.train_state().at(t).0,
            worst: [
                w.derailment.value,
                w.offload.value,
                w.unloading.value,
                w.lateral_force_ratio.value,
                w.carbody_acc_z.value,
                w.carbody_acc_y.value,
            ],
            standard: w.standard.values(),
            advisory: adv,
            observe,
        });
        if k % 256 == 0 {
            progress(t / t_end);
        }
    }
    progress(1.0);
    Ok(Outcome {
        peaks: *sim.peaks(),
        observe_peaks,
        first_level,
        first_legacy,
        legacy_values: [sim.triggers().pga(), sim.triggers().si_cmps()],
        wall: stepping.as_secs_f64(),
        simulated: sim.time(),
        steps: sim.steps(),
        mean_iterations: if coupled > 0 {
            iterations as f64 / coupled as f64
        } else {
            0.0
        },
        rows,
    })
}

impl Outcome {
    /// The highest level reached.
    pub fn max_level(&self) -> Level {
        (1..4)
            .rev()
            .find(|i| self.first_level[*i].is_some())
            .map_or(Level::Clear, |i| Level::ALL[i])
    }

    /// summary.json (README, "CLI") for this outcome; `cfg`'s limits say
    /// which form decided.
    pub fn summary(
        &self,
        sc: &Scenario,
        cfg: &EngineConfig,
        model: &str,
        modes: usize,
        dt: f64,
    ) -> Value {
        let where_ =
            |p: &Peak| json!({"value": p.value, "t_s": p.t, "car": p.car, "wheelset": p.wheelset});
        let mut observations = serde_json::Map::new();
        for ((name, s), p) in sc.observe.iter().zip(&self.observe_peaks) {
            observations.insert(
                name.clone(),
                json!({"s_m": s, "peak_disp_z": p[0], "peak_disp_y": p[1], "peak_acc_z": p[2]}),
            );
        }
        let first_times: serde_json::Map<String, Value> = Level::ALL
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, l)| (l.name().to_string(), json!(self.first_level[i])))
            .collect();
        let p = &self.peaks;
        let sp = &p.standard;
        let standard_peaks = [
            &sp.derailment,
            &sp.lateral_force_ratio,
            &sp.jnr,
            &sp.unloading,
            &sp.offload,
        ];
        let mut standard = serde_json::Map::new();
        let mut standard_at = serde_json::Map::new();
        for (name, peak) in STANDARD_NAMES.iter().zip(standard_peaks) {
            standard.insert((*name).to_string(), json!(peak.value));
            standard_at.insert((*name).to_string(), where_(peak));
        }
        standard.insert("peaks_at".into(), Value::Object(standard_at));
        json!({
            "model": model,
            "modes": modes,
            "dt": dt,
            "speed_kmh": sc.speed * 3.6,
            "entry_time_s": sc.entry,
            "duration_s": self.simulated,
            "peak_derailment_factor": p.derailment.value,
            "peak_offload_factor": p.offload.value,
            "peak_unloading_rate": p.unloading.value,
            "peak_lateral_axle_force_ratio": p.lateral_force_ratio.value,
            "peak_carbody_acc_z": p.carbody_acc_z.value,
            "peak_carbody_acc_y": p.carbody_acc_y.value,
            "peaks_at": {
                "derailment_factor": where_(&p.derailment), "offload_factor": where_(&p.offload),
                "unloading_rate": where_(&p.unloading), "lateral_axle_force_ratio": where_(&p.lateral_force_ratio),
                "carbody_acc_z": where_(&p.carbody_acc_z), "carbody_acc_y": where_(&p.carbody_acc_y),
            },
            "standard": standard,
            "decided_on": cfg.limits.decide_on.name(),
            "observations": observations,
            "max_advisory": self.max_level().name(),
            "first_advisory_time_s": first_times,
            "contact_loss_events": p.contact_loss_events,
            "legacy": {"pga_mps2": self.legacy_values[0], "si_cmps": self.legacy_values[1],
                       "pga_trigger_time_s": self.first_legacy[0], "si_trigger_time_s": self.first_legacy[1]},
            "steps": self.steps,
            "mean_coupling_iterations": self.mean_iterations,
            "wall_time_s": self.wall,
            "realtime_factor": if self.wall > 0.0 { self.simulated / self.wall } else { f64::INFINITY },
        })
    }

    /// timeseries.csv: one row per sample.
    pub fn timeseries_csv(&self, sc: &Scenario) -> String {
        let mut csv = String::from("t_s,ag_x_mps2,ag_y_mps2,ag_z_mps2,s_head_m,D,O,U,H_ratio,carbody_acc_z_mps2,carbody_acc_y_mps2");
        for name in STANDARD_NAMES {
            let _ = write!(csv, ",{name}");
        }
        csv.push_str(",advisory,health");
        for (name, _) in &sc.observe {
            let _ = write!(csv, ",{name}_disp_z_m,{name}_disp_y_m,{name}_acc_z_mps2");
        }
        csv.push('\n');
        for r in &self.rows {
            let _ = write!(
                csv,
                "{:.4},{:.6e},{:.6e},{:.6e},{:.3}",
                r.t, r.ag[0], r.ag[1], r.ag[2], r.s_head
            );
            for v in r.worst.iter().chain(&r.standard) {
                let _ = write!(csv, ",{v:.6e}");
            }
            let health = if r.advisory.health == Health::Ok {
                "Ok"
            } else {
                "Degraded"
            };
            let _ = write!(csv, ",{},{health}", r.advisory.level.name());
            for o in &r.observe {
                let _ = write!(csv, ",{:.6e},{:.6e},{:.6e}", o[0], o[1], o[2]);
            }
            csv.push('\n');
        }
        csv
    }
}
