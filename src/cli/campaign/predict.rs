//! `railquake campaign --predict`: its options, its driver, its table and
//! plots; the evaluation itself is `railquake_eval::predict`
//! (docs/predictive.md).

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use railquake_core::engine::EngineConfig;
use railquake_core::package::ModelPackage;
use railquake_core::package::{Limits, LIMIT_NAMES};
use railquake_eval::campaign::{load_records, matrix, orientations, ACROSS};
use railquake_eval::fragility::Fragility;
use railquake_eval::predict::{self, CaseResult, Options, Position, Shared, DECIDERS};
use serde_json::{json, Value};

use super::RunArgs;
use crate::cli::matrix::run_parallel;
use crate::plot::{Figure, Mark, Panel, Series, PALETTE};

/// The options of `campaign --predict`.
#[derive(Debug, clap::Args)]
pub struct PredictArgs {
    /// Evaluate predictive advisories (forecast look-aheads) against the
    /// reactive advisory and the legacy triggers.
    #[arg(long)]
    pub predict: bool,
    /// Warning leads L before the record's first 40 gal \[s\].
    #[arg(long, value_delimiter = ',', default_value = "0,5,10")]
    pub leads: Vec<f64>,
    /// σ_ln of the forecast's PGA error.
    #[arg(long, value_delimiter = ',', default_value = "0.3,0.6")]
    pub sigmas: Vec<f64>,
    /// Ensemble members per forecast.
    #[arg(long, default_value_t = 8)]
    pub members: usize,
    /// Train positions: `on` (its middle at mid-bridge at the record's
    /// peak) and `approach` (its head at the bridge at the peak).
    #[arg(long, value_delimiter = ',', default_value = "on,approach")]
    pub positions: Vec<String>,
    /// Accepted probability of a safety exceedance (the risk rule).
    #[arg(long, default_value_t = 0.01)]
    pub risk: f64,
    /// Seed of the forecast errors and the members.
    #[arg(long, default_value_t = 1)]
    pub forecast_seed: u64,
}

impl PredictArgs {
    /// The evaluation's options, checked.
    fn options(&self) -> anyhow::Result<Options> {
        let options = Options {
            leads: self.leads.clone(),
            sigmas: self.sigmas.clone(),
            members: self.members,
            positions: self
                .positions
                .iter()
                .map(|s| Position::parse(s))
                .collect::<anyhow::Result<_>>()?,
            risk: self.risk,
            forecast_seed: self.forecast_seed,
        };
        options.check()?;
        Ok(options)
    }
}

/// Runs `campaign --predict`.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let (m, p) = (&args.matrix, &args.predict);
    let (bridge, train) = m.checked()?;
    let p = &p.options()?;
    anyhow::ensure!(
        args.shard.is_none(),
        "--shard does not split --predict campaigns (their summary is not merged yet)"
    );
    let orientations = orientations(&args.across)?;
    let records = load_records(&m.records)?;
    let model = m.reduced_model()?;
    let brakes = model.train.brakes.with_context(|| {
        format!(
            "--predict needs the train's brakes: {} has no [brakes] table",
            train.display()
        )
    })?;
    let pkg = ModelPackage::parse(&model.bytes)
        .map_err(|e| anyhow::anyhow!("model package rejected: {e}"))?;
    let consist = model.train.consist();
    let cfg = EngineConfig::for_package(&pkg);
    let cases = predict::cases(
        matrix(&records, orientations, &m.speeds, &m.pga),
        &p.positions,
    );
    eprintln!(
        "{} cases × {} leads × {} σ, {} members per forecast",
        cases.len(),
        p.leads.len(),
        p.sigmas.len(),
        p.members
    );
    let ctx = Shared {
        pkg,
        consist: &consist,
        cfg,
        brakes,
        train_length: model.train.length(),
        vertical_ratio: m.vertical_ratio,
        predict: p,
    };
    let results = run_parallel(&cases, m.jobs, |c| ctx.run_case(c, &records[c.base.record]));
    let mut done = Vec::with_capacity(results.len());
    for (c, r) in cases.iter().zip(results) {
        done.push(r.with_context(|| {
            format!(
                "case {} ({} {} across, {} km/h, {} g, {})",
                c.index,
                records[c.base.record].0,
                ACROSS[c.base.across].0,
                c.base.speed_kmh,
                c.base.pga_g,
                c.position.name()
            )
        })?);
    }
    let limits = pkg.limits();
    let mut summary = predict::summarise(&done, p, &limits);
    summary["wall_time_s"] = json!(started.elapsed().as_secs_f64());
    summary["bridge"] = json!(bridge.display().to_string());
    summary["train"] = json!(train.display().to_string());
    summary["members"] = json!(p.members);
    summary["risk"] = json!(p.risk);
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let path = out.join("predict.csv");
    std::fs::write(&path, predict::csv(&done))
        .with_context(|| format!("cannot write {}", path.display()))?;
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    plot_deciders(&summary, &out.join("deciders.png"))?;
    plot_fragility(&done, &summary, &limits, &out.join("fragility_fit.png"))?;
    print_table(&summary);
    println!(
        "{} cases in {:.1} s wall; wrote {}/predict.csv, summary.json, deciders.png, fragility_fit.png",
        done.len(),
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// The table on stdout.
fn print_table(s: &Value) {
    println!(
        "{:>6} {:>5}  {:<11} {:>6} {:>11} {:>7} {:>10}",
        "L s", "σ", "decider", "stops", "unneeded", "missed", "lead s"
    );
    for g in s["groups"].as_array().into_iter().flatten() {
        for d in DECIDERS {
            let v = &g["deciders"][d];
            println!(
                "{:>6} {:>5}  {:<11} {:>6} {:>11} {:>7} {:>10}",
                g["lead_s"].as_f64().unwrap_or(f64::NAN),
                g["sigma_ln"].as_f64().unwrap_or(f64::NAN),
                d,
                v["stops"],
                v["unnecessary_stops"],
                v["missed_dangers"],
                v["median_lead_s"]
                    .as_f64()
                    .map_or("-".into(), |m| format!("{m:.2}"))
            );
        }
    }
    for (im, fits) in s["fragility"].as_object().into_iter().flatten() {
        for (name, f) in fits.as_object().into_iter().flatten() {
            match (f["median"].as_f64(), f["beta"].as_f64()) {
                (Some(m), Some(b)) => {
                    println!("fragility {name} vs {im}: median {m:.3} g, β {b:.2}")
                }
                _ => println!(
                    "fragility {name} vs {im}: {}",
                    f["reason"].as_str().unwrap_or("")
                ),
            }
        }
    }
}

/// deciders.png: unnecessary stops, missed dangers and median lead of each
/// decider against the warning lead, one line per decider and σ.
fn plot_deciders(s: &Value, path: &Path) -> anyhow::Result<()> {
    let groups: Vec<&Value> = s["groups"].as_array().into_iter().flatten().collect();
    let sigmas: Vec<f64> = s["sigmas_ln"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(Value::as_f64)
        .collect();
    let panel = |key: &str, title: &str, y: &str| -> Panel {
        let mut series = Vec::new();
        for (di, d) in DECIDERS.iter().enumerate() {
            // The reactive and legacy deciders do not depend on σ.
            let sig: &[f64] = if di == 0 {
                &sigmas
            } else {
                &sigmas[..1.min(sigmas.len())]
            };
            for sigma in sig {
                let points = groups
                    .iter()
                    .filter(|g| g["sigma_ln"].as_f64() == Some(*sigma))
                    .filter_map(|g| Some((g["lead_s"].as_f64()?, g["deciders"][d][key].as_f64()?)))
                    .collect();
                let label = if di == 0 {
                    format!("{d}, σ_ln {sigma}")
                } else {
                    d.to_string()
                };
                let colour = PALETTE[series.len() % PALETTE.len()];
                series.push(Series::new(&label, points, colour, Mark::Line));
            }
        }
        Panel {
            title: title.into(),
            x_label: "warning lead L before the first 40 gal [s]".into(),
            y_label: y.into(),
            series,
            ..Panel::default()
        }
    };
    Figure::new(vec![
        panel(
            "unnecessary_stops",
            "Unnecessary stops (continuing was safe)",
            "cases",
        ),
        panel(
            "missed_dangers",
            "Missed dangers (continued into an exceedance)",
            "cases",
        ),
        panel(
            "median_lead_s",
            "Median lead over the first 40 gal at the bridge",
            "s",
        ),
    ])
    .save(path)
}

/// fragility_fit.png: per indicator, the fraction of cases above the limit
/// at each PGA level (dots) and the fitted log-normal curve (line); then the
/// curves against PSA(1 s) with each case's outcome (0 or 1).
fn plot_fragility(
    results: &[CaseResult],
    s: &Value,
    limits: &Limits,
    path: &Path,
) -> anyhow::Result<()> {
    let values = limits.all_values();
    let mut levels: Vec<f64> = results.iter().map(|r| r.pga_g).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let curve = |fit: &Value, top: f64| -> Option<Vec<(f64, f64)>> {
        let f = Fragility {
            median: fit["median"].as_f64()?,
            beta: fit["beta"].as_f64()?,
        };
        Some(
            (1..=60)
                .map(|k| {
                    let x = top * k as f64 / 60.0;
                    (x, f.probability(x))
                })
                .collect(),
        )
    };
    let panel = |im: &str, title: &str, x_label: &str, x: &dyn Fn(&CaseResult) -> f64| -> Panel {
        let top = results.iter().map(x).fold(0.0, f64::max) * 1.05;
        let mut series = Vec::new();
        for (c, &i) in limits.safety_indices().iter().enumerate() {
            let name = &LIMIT_NAMES[i];
            let colour = PALETTE[c % PALETTE.len()];
            let dots: Vec<(f64, f64)> = if im == "pga_g" {
                levels
                    .iter()
                    .map(|l| {
                        let at: Vec<&CaseResult> =
                            results.iter().filter(|r| r.pga_g == *l).collect();
                        let n = at.iter().filter(|r| r.peaks[i] >= values[i]).count();
                        (*l, n as f64 / at.len().max(1) as f64)
                    })
                    .collect()
            } else {
                results
                    .iter()
                    .map(|r| (x(r), f64::from(u8::from(r.peaks[i] >= values[i]))))
                    .collect()
            };
            series.push(Series::new(
                &format!("{name} cases"),
                dots,
                colour,
                Mark::Dots,
            ));
            if let Some(c) = curve(&s["fragility"][im][*name], top) {
                series.push(Series::new(&format!("{name} fit"), c, colour, Mark::Line));
            }
        }
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: "P(peak ≥ limit)".into(),
            y_range: Some((0.0, 1.0)),
            series,
            ..Panel::default()
        }
    };
    Figure::new(vec![
        panel(
            "pga_g",
            "Fragility against PGA: fraction per level, log-normal fit",
            "PGA [g]",
            &|r| r.pga_g,
        ),
        panel(
            "psa_1s_g",
            "Fragility against PSA(1 s, 5 %): cases, log-normal fit",
            "PSA(1 s, 5 %) [g]",
            &|r| r.psa1_g,
        ),
    ])
    .save(path)
}
