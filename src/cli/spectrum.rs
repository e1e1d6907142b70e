//! `railquake spectrum`: elastic response spectra and intensity measures of
//! each component of a record (README, "CLI"), as JSON or a table, and a PNG of
//! the spectra and the Fourier amplitude.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use railquake_core::records::Sample;
use railquake_core::G;
use railquake_rom::motion::baseline::{detrend, Detrend, HighPass};
use railquake_rom::motion::intensity::{intensities, Intensities};
use railquake_rom::motion::spectrum::{
    fourier_amplitude, log_periods, response_spectrum, SpectralOrdinate,
};
use railquake_rom::motion::Accelerogram;
use serde_json::json;

use crate::plot::{Figure, Mark, Panel, Series, PALETTE};
use railquake_eval::record::{read_samples_with, Offset};

/// Arguments of `railquake spectrum`.
#[derive(Debug, Args)]
pub struct SpectrumArgs {
    /// Record (PEER AT2, K-NET, COSMOS V2 or CSV; CSV without units in g).
    pub record: PathBuf,
    /// Damping ratios, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.05")]
    pub damping: Vec<f64>,
    /// Periods \[s\], comma-separated (default: 60 log-spaced from 0.02 to 5 s).
    #[arg(long, value_delimiter = ',')]
    pub periods: Vec<f64>,
    /// The record's offset, removed before the baseline: `mean` (the
    /// default for formats recorded with one, K-NET), `online` (the causal
    /// filter a live stream gets), `keep` (the default for processed ones).
    #[arg(long, value_enum)]
    pub offset: Option<Offset>,
    /// Station file (TOML) of a miniSEED record: its channels' sensitivity,
    /// units and orientation.
    #[arg(long)]
    pub station: Option<PathBuf>,
    /// Baseline polynomial removed first: none, mean, linear, quadratic.
    #[arg(long, default_value = "none")]
    pub baseline: String,
    /// Corner of a zero-phase Butterworth high-pass applied after the
    /// baseline \[Hz\] (none by default).
    #[arg(long)]
    pub highpass: Option<f64>,
    /// Order of that filter.
    #[arg(long, default_value_t = 4)]
    pub highpass_order: usize,
    /// Add the Fourier amplitude spectrum to the JSON.
    #[arg(long)]
    pub fourier: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Directory of the plot.
    #[arg(long, default_value = "out/spectrum")]
    pub out: PathBuf,
}

/// One component's results.
struct Component {
    name: &'static str,
    record: Accelerogram,
    spectra: Vec<SpectralOrdinate>,
    intensities: Intensities,
}

/// Component `c` of the samples as a uniformly sampled accelerogram.
fn component(samples: &[Sample], c: usize) -> anyhow::Result<Accelerogram> {
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let a = samples.iter().map(|s| s.a[c]).collect();
    Ok(Accelerogram::from_times(&t, a)?)
}

/// The record's components after the requested baseline correction.
pub fn corrected_components(
    path: &Path,
    station: Option<&Path>,
    offset: Option<Offset>,
    baseline: Detrend,
    highpass: Option<HighPass>,
) -> anyhow::Result<Vec<(&'static str, Accelerogram)>> {
    const NAMES: [&str; 3] = ["h1", "h2", "v"];
    let samples = read_samples_with(path, offset, Offset::Mean, station)?;
    let count = samples.first().map_or(0, |s| usize::from(s.components));
    (0..count)
        .map(|c| {
            let mut a = detrend(&component(&samples, c)?, baseline);
            if let Some(hp) = highpass {
                a = hp.apply(&a)?;
            }
            Ok((NAMES[c], a))
        })
        .collect::<anyhow::Result<Vec<_>>>()
        .with_context(|| format!("in {}", path.display()))
}

/// Runs the command.
pub fn run(args: &SpectrumArgs) -> anyhow::Result<()> {
    let baseline = Detrend::parse(&args.baseline).with_context(|| {
        format!(
            "unknown --baseline {:?} (none, mean, linear, quadratic)",
            args.baseline
        )
    })?;
    let highpass = args.highpass.map(|corner_hz| HighPass {
        corner_hz,
        order: args.highpass_order,
    });
    anyhow::ensure!(!args.damping.is_empty(), "--damping needs a value");
    let periods = if args.periods.is_empty() {
        log_periods(0.02, 5.0, 60)
    } else {
        args.periods.clone()
    };
    let components = corrected_components(
        &args.record,
        args.station.as_deref(),
        args.offset,
        baseline,
        highpass,
    )?
    .into_iter()
    .map(|(name, record)| {
        Ok(Component {
            name,
            spectra: response_spectrum(&record, &periods, &args.damping)?,
            intensities: intensities(&record)?,
            record,
        })
    })
    .collect::<anyhow::Result<Vec<_>>>()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let stem = args
        .record
        .file_stem()
        .map_or("record".into(), |s| s.to_string_lossy().into_owned());
    let plot = args.out.join(format!("{stem}-spectrum.png"));
    spectrum_plot(&components, &args.damping, &plot)?;
    if args.json {
        let body = |c: &Component| {
            let mut v = serde_json::to_value(c.intensities).unwrap_or_default();
            v["spectra"] = serde_json::to_value(&c.spectra).unwrap_or_default();
            if args.fourier {
                v["fourier"] = fourier_amplitude(&c.record)
                    .into_iter()
                    .map(|(f, a)| json!({"f_hz": f, "amplitude_mps": a}))
                    .collect();
            }
            v
        };
        let mut out = if let [only] = components.as_slice() {
            body(only)
        } else {
            let list: Vec<_> = components
                .iter()
                .map(|c| {
                    let mut v = body(c);
                    v["component"] = json!(c.name);
                    v
                })
                .collect();
            json!({ "components": list })
        };
        out["record"] = json!(args.record.display().to_string());
        out["plot"] = json!(plot.display().to_string());
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for c in &components {
            print_component(c);
        }
        println!("plot: {}", plot.display());
    }
    Ok(())
}

fn print_component(c: &Component) {
    let i = &c.intensities;
    println!(
        "component {} ({} samples at {} s)",
        c.name,
        c.record.values().len(),
        c.record.dt()
    );
    println!("  period_s  damping      SD_m      SV_mps  PSA_mps2  PSA_g");
    for s in &c.spectra {
        println!(
            "  {:>8.3}  {:>7.3}  {:>9.5}  {:>9.5}  {:>8.4}  {:>6.4}",
            s.period_s,
            s.damping,
            s.sd_m,
            s.sv_mps,
            s.psa_mps2,
            s.psa_mps2 / G
        );
    }
    println!(
        "  PGA {:.4} m/s² ({:.4} g), PGV {:.4} m/s, PGD {:.4} m, Arias {:.4} m/s, D5-95 {:.2} s, Housner SI {:.4} m, railway SI {:.2} cm/s",
        i.pga_mps2,
        i.pga_mps2 / G,
        i.pgv_mps,
        i.pgd_m,
        i.arias_mps,
        i.d5_95_s,
        i.housner_si_m,
        i.railway_si_cmps
    );
}

/// PSA and SD against period per component and damping, and the Fourier
/// amplitude (0–25 Hz) of each component.
fn spectrum_plot(components: &[Component], dampings: &[f64], path: &Path) -> anyhow::Result<()> {
    // A dense grid for the picture whatever periods were asked for.
    let periods = log_periods(0.02, 5.0, 120);
    let mut psa = Vec::new();
    let mut sd = Vec::new();
    let mut fourier = Vec::new();
    for (k, c) in components.iter().enumerate() {
        for (j, z) in dampings.iter().enumerate() {
            let s = response_spectrum(&c.record, &periods, &[*z])?;
            let color = PALETTE[(k * dampings.len() + j) % PALETTE.len()];
            let label = format!("{}, ζ = {} %", c.name, 100.0 * z);
            psa.push(Series::new(
                &label,
                s.iter().map(|o| (o.period_s, o.psa_mps2 / G)).collect(),
                color,
                Mark::Line,
            ));
            sd.push(Series::new(
                &label,
                s.iter().map(|o| (o.period_s, o.sd_m)).collect(),
                color,
                Mark::Line,
            ));
        }
        fourier.push(Series::new(
            c.name,
            fourier_amplitude(&c.record)
                .into_iter()
                .filter(|(f, _)| *f > 0.0 && *f <= 25.0)
                .collect(),
            PALETTE[k % PALETTE.len()],
            Mark::Line,
        ));
    }
    Figure::new(vec![
        Panel {
            title: "Pseudo-spectral acceleration".into(),
            x_label: "period T [s]".into(),
            y_label: "PSA [g]".into(),
            series: psa,
            ..Panel::default()
        },
        Panel {
            title: "Spectral displacement".into(),
            x_label: "period T [s]".into(),
            y_label: "SD [m]".into(),
            series: sd,
            ..Panel::default()
        },
        Panel {
            title: "Fourier amplitude".into(),
            x_label: "frequency [Hz]".into(),
            y_label: "|A(f)| [m/s]".into(),
            series: fourier,
            ..Panel::default()
        },
    ])
    .save(path)
}
