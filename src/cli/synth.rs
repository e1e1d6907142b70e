//! `railquake synth`: seeded stochastic ground motions (Kanai–Tajimi or
//! Clough–Penzien filtered white noise in a Jennings–Housner–Tsai envelope,
//! `railquake_rom::motion::stochastic`) written as records the other
//! commands read, with a plot of the first record and the set's spectra.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use railquake_core::G;
use railquake_rom::motion::spectrum::{log_periods, response_spectrum};
use railquake_rom::motion::stochastic::{Envelope, GroundFilter, StochasticMotion};
use railquake_rom::motion::Accelerogram;

use crate::plot::{Figure, Mark, Panel, Series, PALETTE};

/// Arguments of `railquake synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Number of records.
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Seed of the first record (record k uses seed + k).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Duration \[s\].
    #[arg(long, default_value_t = 40.0)]
    pub duration: f64,
    /// Time step \[s\].
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Peak of each component \[g\].
    #[arg(long, default_value_t = 0.3)]
    pub pga: f64,
    /// Horizontal components per record (1 or 2, independent).
    #[arg(long, default_value_t = 2)]
    pub components: usize,
    /// Ground filter frequency ω_g \[rad/s\].
    #[arg(long, default_value_t = GroundFilter::FIRM_SOIL.omega_g)]
    pub omega_g: f64,
    /// Ground filter damping ζ_g.
    #[arg(long, default_value_t = GroundFilter::FIRM_SOIL.zeta_g)]
    pub zeta_g: f64,
    /// Clough–Penzien high-pass frequency ω_f \[rad/s\]; 0 for Kanai–Tajimi
    /// alone.
    #[arg(long, default_value_t = 1.56)]
    pub omega_f: f64,
    /// Clough–Penzien damping ζ_f.
    #[arg(long, default_value_t = 0.6)]
    pub zeta_f: f64,
    /// End of the envelope's quadratic rise \[s\].
    #[arg(long, default_value_t = 3.0)]
    pub rise: f64,
    /// End of its strong phase \[s\].
    #[arg(long, default_value_t = 15.0)]
    pub strong_end: f64,
    /// Its decay rate after that \[1/s\].
    #[arg(long, default_value_t = 0.25)]
    pub decay: f64,
    /// Output directory.
    #[arg(long, default_value = "out/synth")]
    pub out: PathBuf,
}

/// Runs the command.
pub fn run(args: &SynthArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=2).contains(&args.components),
        "--components must be 1 or 2"
    );
    anyhow::ensure!(args.count > 0, "--count must be positive");
    let model = StochasticMotion {
        filter: GroundFilter {
            omega_g: args.omega_g,
            zeta_g: args.zeta_g,
            clough_penzien: (args.omega_f > 0.0).then_some((args.omega_f, args.zeta_f)),
        },
        envelope: Envelope {
            rise_end: args.rise,
            strong_end: args.strong_end,
            decay: args.decay,
        },
        g0: 1.0,
        pga: Some(args.pga * G),
        duration: args.duration,
        dt: args.dt,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let kind = if model.filter.clough_penzien.is_some() {
        "Clough-Penzien"
    } else {
        "Kanai-Tajimi"
    };
    let mut records: Vec<Vec<Accelerogram>> = Vec::with_capacity(args.count);
    for k in 0..args.count {
        let seed = args.seed.wrapping_add(k as u64);
        let comps = (0..args.components as u64)
            .map(|c| model.generate(seed, c))
            .collect::<Result<Vec<_>, _>>()?;
        let mut text = String::new();
        let _ = writeln!(
            text,
            "# record: synthetic {kind} filtered white noise, seed {seed}"
        );
        let _ = writeln!(
            text,
            "# filter: omega_g {} rad/s, zeta_g {}, omega_f {} rad/s, zeta_f {}; envelope rise {} s, strong end {} s, decay {} 1/s",
            args.omega_g, args.zeta_g, args.omega_f, args.zeta_f, args.rise, args.strong_end, args.decay
        );
        let _ = writeln!(text, "# units: g (standard gravity, 9.80665 m/s^2)");
        let header = ["time_s", "h1_g", "h2_g"];
        let _ = writeln!(text, "# columns: {}", header[..=args.components].join(","));
        let n = comps[0].values().len();
        // Three digits below the step's own: any step reads back uniform.
        let decimals = (3.0 - args.dt.log10().floor()).max(3.0) as usize;
        for i in 0..n {
            let _ = write!(text, "{:.decimals$}", i as f64 * args.dt);
            for c in &comps {
                let _ = write!(text, ",{:.6e}", c.values()[i] / G);
            }
            text.push('\n');
        }
        let path = args.out.join(format!("synthetic-{seed:04}.csv"));
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        records.push(comps);
    }
    plot(&records, args)?;
    println!(
        "wrote {} {kind} records of {} s at {} s ({} component(s), {} g each) to {}; plot synthetic.png",
        args.count,
        args.duration,
        args.dt,
        args.components,
        args.pga,
        args.out.display()
    );
    Ok(())
}

/// The first record's components, and the 5 % PSA of every record's h1
/// with their mean.
fn plot(records: &[Vec<Accelerogram>], args: &SynthArgs) -> anyhow::Result<()> {
    let history: Vec<Series> = records[0]
        .iter()
        .enumerate()
        .map(|(c, a)| {
            Series::new(
                &format!("h{}", c + 1),
                a.values()
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (i as f64 * a.dt(), v / G))
                    .collect(),
                PALETTE[c],
                Mark::Line,
            )
        })
        .collect();
    let periods = log_periods(0.05, 4.0, 60);
    let mut spectra = Vec::new();
    let mut mean = vec![0.0; periods.len()];
    for r in records {
        let s = response_spectrum(&r[0], &periods, &[0.05])?;
        for (m, o) in mean.iter_mut().zip(&s) {
            *m += o.psa_mps2 / G / records.len() as f64;
        }
        spectra.push(Series::new(
            "",
            s.iter().map(|o| (o.period_s, o.psa_mps2 / G)).collect(),
            PALETTE[5],
            Mark::Line,
        ));
    }
    spectra.truncate(20);
    if let Some(first) = spectra.first_mut() {
        first.label = "each record (h1)".into();
    }
    spectra.push(Series::new(
        "mean",
        periods.iter().copied().zip(mean).collect(),
        PALETTE[1],
        Mark::Line,
    ));
    Figure::new(vec![
        Panel {
            title: format!("First record (seed {})", args.seed),
            x_label: "time [s]".into(),
            y_label: "a [g]".into(),
            series: history,
            ..Panel::default()
        },
        Panel {
            title: format!("PSA, 5 % damping, {} records", records.len()),
            x_label: "period T [s]".into(),
            y_label: "PSA [g]".into(),
            series: spectra,
            ..Panel::default()
        },
    ])
    .save(&args.out.join("synthetic.png"))
}
