//! Criterion bench of the core engine. Reference scenario: crh380a-8 at
//! 300 km/h over viaduct-10x32, dt = 1 ms, on both bridge bases measured in
//! the same run: the span-local basis (component modes to 60 Hz) and the
//! global basis of 60 modes.
//! - `step/loaded/{local,global-60}`: one 1 ms step with the whole train
//!   (32 wheelsets) on the bridge, under a 0.3 g-class shaking;
//! - `step/off_bridge/{local,global-60}`: one step with the train on the
//!   approach embankment;
//! - `step/loaded_contact/global-60`: the loaded step with every wheelset
//!   free on nonlinear contact (the bundled contact file; its sub-steps);
//! - `scaling/loaded/local-{10,40,100}`: the loaded step over 10-, 40- and
//!   100-span versions of the viaduct (`bridge::generate::viaduct`), and
//!   `scaling/build/local-{10,40,100}`: building each package;
//! - `scenario/farfield-06/{local,global-60}`: the whole 39 s record (FEMA
//!   P695 far-field 06, RSN 174, h1 lateral, h2 longitudinal, vertical 2/3
//!   of h1, PGA 0.3 g), the crossing centred on the peak ground
//!   acceleration: its real-time factor is 39 s / the measured time;
//!   `scenario/farfield-06-full`: the same on the full-order model;
//! - `packet/1x200Hz`, `packet/10x100Hz`: one ground packet as the decision
//!   service feeds it, the train standing across the bridge (local basis).
//!
//! - `lookahead/decision/{4,8}`: a look-ahead of 4 and 8 members at a
//!   forecast, on both cores (see `lookahead_bench`);
//! - `indicators/gather_32`: one step's gathering of the indicators of 32
//!   linked wheelsets (the instantaneous and the standard forms: filters,
//!   2 m windows, JNR queues; docs/indicators.md), the share of the loaded
//!   step they cost.
//!
//! - `decision_table/decide`: the bundled case's decision table answering
//!   one train at a forecast.
//!
//! After each loaded-step bench the work of a step is printed: flops and
//! bytes of tables and matrices read, counted from the algorithm.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_core::records::{Format, RecordReader, Units};
use railquake_core::G;
use railquake_rom::bridge::substructure::LocalOptions;
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::FullModel;
use railquake_rom::package::{Basis, Hunting, TrackIrregularity};
use railquake_rom::vehicle::{Train, VehicleModel};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const SPEED: f64 = 300.0 / 3.6;

fn train() -> Train {
    Train::load(&root().join("reduced-models/models/trains/crh380a-8.toml")).unwrap()
}

fn package(text: &str, vehicles: &[VehicleModel], basis: Basis) -> Vec<u8> {
    let bridge = BridgeModel::from_toml(text).unwrap();
    railquake_rom::package::write_with(&bridge, basis, text, vehicles, 1e-3, None)
        .unwrap()
        .0
}

const LOCAL: Basis = Basis::Local(LocalOptions { cutoff_hz: 60.0 });
const GLOBAL: Basis = Basis::Global { modes: 60 };

/// The reference record, track axes, scaled to 0.3 g.
fn record() -> Vec<(f64, [f64; 3])> {
    let text = std::fs::read_to_string(
        root().join("data/ground-motions/fema-p695/farfield-06-RSN174.csv"),
    )
    .unwrap();
    let mut reader = RecordReader::new(Format::Csv, Units::G);
    let mut raw = Vec::new();
    for line in text.lines() {
        for s in reader.feed_line(line).unwrap().as_slice() {
            raw.push((s.t, [s.a[1], s.a[0], s.a[0] * 2.0 / 3.0]));
        }
    }
    let peak = raw
        .iter()
        .map(|(_, a)| (a[0] * a[0] + a[1] * a[1]).sqrt())
        .fold(0.0, f64::max);
    let k = 0.3 * G / peak;
    raw.into_iter()
        .map(|(t, a)| (t, a.map(|v| v * k)))
        .collect()
}

fn engine<'a>(pkg: ModelPackage<'a>, consist: &[&str], s_head: f64, speed: f64) -> Engine<'a> {
    let start = TrainState {
        t: 0.0,
        s_head,
        speed,
        acceleration: 0.0,
    };
    Engine::new(pkg, consist, EngineConfig::with_limits(pkg.limits()), start).unwrap()
}

/// Work of one loaded step, counted from the algorithm (one FMA = 2 flops;
/// tables read once per step as stored, f64): per linked wheelset, the
/// first pass's 12 rows × 3 vectors of dot products over its shape columns
/// and every further pass's 12 × 1, plus 12 row axpys of its force; per car
/// the condensed maps (counted dense); the bridge: global, 20 flops per
/// mode; local, per solve (the predictor's and one per pass) 2 flops per
/// coupling and profile entry, each used twice, and K̂Δx (2 per profile
/// entry, twice) plus 30 per coordinate.
fn work(pkg: &ModelPackage<'_>, passes: f64, wheelsets: usize) -> (f64, f64) {
    let w = wheelsets as f64;
    let (nf, nw, cars) = (15.0, 12.0, 8.0);
    let columns = pkg.shape_columns() as f64;
    let wheelset = 2.0 * (36.0 + 12.0 * (passes - 1.0).max(0.0) + 12.0) * columns;
    let car = 2.0 * (nf * 2.0 * nf + nw * (nw + 2.0 * nf) + nw * 3.0 * nw * passes + nf * 2.0 * nw);
    let table_bytes = w * 2.0 * 9.0 * columns * 8.0;
    let (bridge, bridge_bytes) = match pkg.local() {
        Some(l) => {
            let c = l.counts();
            let (nc, np, n) = (c.coupling as f64, c.profile as f64, c.coordinates() as f64);
            // The predictor's solve, then one correction per pass (none
            // off the bridge, where no wheelset force changes).
            let solves = if wheelsets > 0 { 1.0 + passes } else { 1.0 };
            (
                solves * 2.0 * 2.0 * (nc + np) + 2.0 * 2.0 * np + 30.0 * n,
                (solves * (16.0 * nc + 8.0 * np) + 8.0 * np + 24.0 * l.counts().modes as f64)
                    + 24.0 * n,
            )
        }
        None => (
            20.0 * pkg.mode_count() as f64,
            72.0 * pkg.mode_count() as f64,
        ),
    };
    (
        w * wheelset + cars * car + bridge,
        table_bytes + bridge_bytes,
    )
}

/// One loaded (or off-bridge) step bench of `pkg`, printing the step's
/// counted work.
fn step_bench(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    (name, parameter): (&str, String),
    pkg: ModelPackage<'_>,
    consist: &[&str],
    s_head: f64,
) {
    let mut e = engine(pkg, consist, s_head, SPEED);
    e.push_ground(0.0, [0.0; 3]).unwrap();
    let mut t = 0.0;
    let mut iterations = 0u64;
    let before = e.steps();
    let id = format!("{name}/{parameter}");
    group.bench_function(BenchmarkId::new(name, &parameter), |b| {
        b.iter(|| {
            t += 1e-3;
            // Restart the train's position so that it stays where it is.
            let _ = e.set_train_state(TrainState {
                t,
                s_head,
                speed: SPEED,
                acceleration: 0.0,
            });
            let a = [
                0.5 * (9.0 * t).sin(),
                2.0 * (7.0 * t).sin(),
                1.2 * (11.0 * t).cos(),
            ];
            black_box(e.push_ground(t, a).unwrap());
            iterations += u64::from(e.last_step().iterations);
        })
    });
    let passes = iterations as f64 / (e.steps() - before).max(1) as f64;
    let linked = if s_head > 0.0 { 32 } else { 0 };
    let (flops, bytes) = work(&pkg, passes, linked);
    eprintln!(
        "{id}: {} coordinates, {} shape columns; {passes:.2} coupled passes per step, {flops:.0} flops and {:.0} kB read per step (counted), {:.0} flops per wheelset",
        pkg.coordinate_count(),
        pkg.shape_columns(),
        bytes / 1e3,
        if linked > 0 { flops / linked as f64 } else { 0.0 }
    );
}

fn bench(c: &mut Criterion) {
    let train = train();
    let consist = train.consist();
    let text = railquake_rom::bridge::generate::viaduct(10);
    let reference =
        std::fs::read_to_string(root().join("reduced-models/models/bridges/viaduct-10x32.toml"))
            .unwrap();
    let bases = [
        ("local", package(&reference, &train.vehicles, LOCAL)),
        ("global-60", package(&reference, &train.vehicles, GLOBAL)),
    ];
    let mut group = c.benchmark_group("step");
    for (name, s_head) in [("loaded", 250.0), ("off_bridge", -400.0)] {
        for (basis, bytes) in &bases {
            let pkg = ModelPackage::parse(bytes).unwrap();
            step_bench(&mut group, (name, basis.to_string()), pkg, &consist, s_head);
        }
    }
    // The same loaded step with track input: a flat profile plus wheel
    // hunting (3 mm, 20 m), so every wheelset evaluates its hunting phase.
    let track = TrackIrregularity {
        s_start: -2000.0,
        spacing: 1.0,
        samples: vec![[0.0; 3]; 3000],
        hunting: Some(Hunting {
            amplitude: 3e-3,
            wavelength: 20.0,
            phase: 0.3,
            conicity: 0.05,
        }),
    };
    let bridge = BridgeModel::from_toml(&reference).unwrap();
    let hunting = railquake_rom::package::write_with(
        &bridge,
        GLOBAL,
        &reference,
        &train.vehicles,
        1e-3,
        Some(&track),
    )
    .unwrap()
    .0;
    let pkg = ModelPackage::parse(&hunting).unwrap();
    step_bench(
        &mut group,
        ("loaded_hunting", "global-60".into()),
        pkg,
        &consist,
        250.0,
    );
    // The loaded step on nonlinear contact: the package's contact section
    // (the bundled contact file), every wheelset free on it.
    let on_contact = railquake_rom::contact::section::with_contact_section(
        &bases[1].1,
        &railquake_rom::contact::spec::ContactSpec::bundled(),
        &train
            .vehicles
            .iter()
            .map(|v| v.spec.wheel_radius)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let pkg = ModelPackage::parse(&on_contact).unwrap();
    step_bench(
        &mut group,
        ("loaded_contact", "global-60".into()),
        pkg,
        &consist,
        250.0,
    );
    group.finish();

    // Scaling with the bridge's length: the same train over 10, 40 and 100
    // spans, its tail on the 3rd span.
    let mut group = c.benchmark_group("scaling");
    group.sample_size(10);
    let mut long = Vec::new();
    for spans in [10usize, 40, 100] {
        let t = if spans == 10 {
            text.clone()
        } else {
            railquake_rom::bridge::generate::viaduct(spans)
        };
        group.bench_function(BenchmarkId::new("build/local", spans), |b| {
            b.iter(|| black_box(package(&t, &train.vehicles, LOCAL)))
        });
        long.push((spans, package(&t, &train.vehicles, LOCAL)));
    }
    group.finish();
    let mut group = c.benchmark_group("scaling");
    for (spans, bytes) in &long {
        let pkg = ModelPackage::parse(bytes).unwrap();
        step_bench(
            &mut group,
            ("loaded/local", spans.to_string()),
            pkg,
            &consist,
            250.0,
        );
    }
    group.finish();

    // One ground packet as the decision service feeds it (`railquake
    // latency`'s case): the train standing across the bridge, K samples at
    // K × rate Hz, so that a packet advances the engine by 1/rate.
    let ground = record();
    let local = ModelPackage::parse(&bases[0].1).unwrap();
    let mut group = c.benchmark_group("packet");
    for (name, k, rate) in [("1x200Hz", 1usize, 200.0), ("10x100Hz", 10, 100.0)] {
        let mut e = engine(local, &consist, local.track_length() - 10.0, 0.0);
        let sample_dt = 1.0 / (rate * k as f64);
        // The record resampled to the stream's rate (linear, repeated).
        let record_dt = ground[1].0 - ground[0].0;
        let at = |t: f64| {
            let x = (t / record_dt) % (ground.len() - 1) as f64;
            let (j, w) = (x.floor() as usize, x - x.floor());
            let (a, b) = (ground[j].1, ground[j + 1].1);
            [0, 1, 2].map(|c| a[c] * (1.0 - w) + b[c] * w)
        };
        let mut i = 0usize;
        group.bench_function(name, |b| {
            b.iter(|| {
                for _ in 0..k {
                    let t = i as f64 * sample_dt;
                    black_box(e.push_ground(t, at(t)).unwrap());
                    i += 1;
                }
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("scenario");
    group.sample_size(10);
    let duration = ground.last().unwrap().0;
    let (_, t_peak) = ground
        .iter()
        .map(|(t, a)| ((a[0] * a[0] + a[1] * a[1]).sqrt(), *t))
        .fold((0.0, 0.0), |b, x| if x.0 > b.0 { x } else { b });
    let entry = t_peak - (160.0 + 100.0) / SPEED;
    for (basis, bytes) in &bases {
        let pkg = ModelPackage::parse(bytes).unwrap();
        group.bench_function(BenchmarkId::new("farfield-06", basis), |b| {
            b.iter(|| {
                let mut e = engine(pkg, &consist, -SPEED * entry, SPEED);
                for (t, a) in &ground {
                    black_box(e.push_ground(*t, *a).unwrap());
                }
                black_box(e.peaks().derailment.value)
            })
        });
    }
    let bridge = BridgeModel::from_toml(&reference).unwrap();
    group.bench_function("farfield-06-full", |b| {
        b.iter(|| {
            let start = TrainState {
                t: 0.0,
                s_head: -SPEED * entry,
                speed: SPEED,
                acceleration: 0.0,
            };
            let cfg = EngineConfig::with_limits(local.limits());
            let mut f = FullModel::new(&bridge, local, &consist, cfg, start).unwrap();
            for (t, a) in &ground {
                black_box(f.push_ground(*t, *a).unwrap());
            }
            black_box(f.peaks().derailment.value)
        })
    });
    group.finish();
    eprintln!("scenario: {duration:.2} s of record per iteration; real-time factor = {duration:.2} s / time per iteration");
}

/// The look-ahead at a forecast (the demo's geometry): the forecast issued
/// 10 s before the S waves, 8.7 s of strong motion at 0.3 g (σ_ln 0.3),
/// crh380a-8 at 300 km/h reaching viaduct-10x32 11.9 s after the fork, so
/// that it crosses in the strong motion. `lookahead/decision/N` is one
/// look-ahead of N members on the machine's two cores, no budget: the wall
/// time of a decision. The ensemble a budget B allows is (B − a)/b for the
/// fitted wall time a + b·N, printed after the group.
fn lookahead_bench(c: &mut Criterion) {
    use railquake_core::forecast::{Forecast, LogNormal};
    use railquake_runtime::lookahead::{look_ahead, Continuation, LookaheadConfig};
    let train = train();
    let consist = train.consist();
    let reference =
        std::fs::read_to_string(root().join("reduced-models/models/bridges/viaduct-10x32.toml"))
            .unwrap();
    let bytes = package(&reference, &train.vehicles, GLOBAL);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let mut e = engine(pkg, &consist, -11.9 * SPEED, SPEED);
    e.push_ground(0.0, [0.0; 3]).unwrap();
    let forecast = Forecast {
        issued: 0.0,
        origin_time: -5.0,
        s_arrival: 10.0,
        pga: LogNormal {
            median: 0.3 * G,
            sigma_ln: 0.3,
        },
        pgv: LogNormal {
            median: 0.3,
            sigma_ln: 0.3,
        },
        psa: [None; 4],
        duration: 8.7,
    };
    let brakes = train.brakes.unwrap();
    let mut group = c.benchmark_group("lookahead");
    group.sample_size(10);
    let sizes = [4usize, 8];
    for n in sizes {
        let cfg = LookaheadConfig {
            members: n,
            budget: None,
            nice: 0,
            ..LookaheadConfig::default()
        };
        group.bench_function(BenchmarkId::new("decision", n), |b| {
            b.iter(|| {
                let o = look_ahead(&e, &brakes, Continuation::Forecast(&forecast), &cfg).unwrap();
                black_box(o.recommended)
            })
        });
    }
    group.finish();
    eprintln!(
        "lookahead: fit the medians of decision/4 and decision/8 as a + b·N; a 1 s budget allows N = (1 s − a)/b members"
    );
}

/// One step's indicator gathering over 32 linked wheelsets at 300 km/h
/// (83 mm a step), their rail forces a 3 Hz sway of a 140 kN axle.
fn indicators_bench(c: &mut Criterion) {
    use railquake_core::engine::{StepGather, WheelsetMemory};
    use railquake_core::indicators::{WheelForces, WheelsetStatics};
    use railquake_core::standards::StandardsConfig;
    let standards = StandardsConfig::new(1e-3).unwrap();
    let statics = WheelsetStatics::new(140e3, 0.7465);
    let mut memory = vec![WheelsetMemory::default(); 32];
    let mut k = 0u64;
    let mut group = c.benchmark_group("indicators");
    group.bench_function("gather_32", |b| {
        b.iter(|| {
            k += 1;
            let t = k as f64 * 1e-3;
            let sway = (2.0 * std::f64::consts::PI * 3.0 * t).sin();
            let mut gather = StepGather::new(&mut memory, &standards, 0.0833);
            for w in 0..32 {
                let r = [30e3 * sway, 140e3, 2e4 * sway * (1.0 + 0.01 * w as f64)];
                gather.wheelset(&WheelForces::linked(r, &statics), &statics, t, w / 4, w % 4);
            }
            black_box(gather.finish())
        })
    });
    group.finish();
}

/// `decision_table/decide`: the bundled case's decision table
/// (data/decision-tables/, docs/decision-tables.md) answering one train
/// at a forecast: the bin's lookup, four probabilities and the least-cost
/// choice — what a decision costs per train when the table answers.
fn decision_table_bench(c: &mut Criterion) {
    use railquake_core::decision_table::{Costs, Rule, TrainAtArrival};
    use railquake_core::forecast::LogNormal;
    let table = railquake_runtime::decision_table_file::read(
        &root().join("data/decision-tables/viaduct-10x32-crh380a-8.json"),
    )
    .unwrap();
    let at = TrainAtArrival {
        speed: SPEED,
        position: -200.0,
        lead: 5.0,
    };
    let forecast = LogNormal {
        median: 0.3 * G,
        sigma_ln: 0.6,
    };
    let rule = Rule::LeastCost(Costs::ratio(10.0));
    c.bench_function("decision_table/decide", |b| {
        b.iter(|| table.decide(black_box(at), black_box(forecast), rule))
    });
}

criterion_group!(
    benches,
    bench,
    lookahead_bench,
    indicators_bench,
    decision_table_bench
);
criterion_main!(benches);
