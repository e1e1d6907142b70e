//! Criterion bench of the core engine (issue 3), reference scenario:
//! crh380a-8 at 300 km/h over viaduct-10x32, 60 modes, dt = 1 ms.
//! - `step/loaded`: one 1 ms step with the whole train (32 wheelsets) on the
//!   bridge, under a 0.3 g-class shaking;
//! - `step/off_bridge`: one step with the train on the approach embankment;
//! - `scenario/farfield-06`: the whole 39 s record (FEMA P695 far-field 06,
//!   RSN 174, h1 lateral, h2 longitudinal, vertical 2/3 of h1, PGA 0.3 g),
//!   the crossing centred on the peak ground acceleration: its real-time
//!   factor is 39 s / the measured time;
//! - `scenario/farfield-06-full`: the same on the full-order model (issue 4),
//!   so that the full/reduced ratio comes from one run;
//! - `packet/1x200Hz`, `packet/10x100Hz`: one ground packet as the decision
//!   service feeds it (issue 5), the train standing across the bridge.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use railquake_core::engine::{Engine, EngineConfig, TrainState};
use railquake_core::package::ModelPackage;
use railquake_core::records::{Format, RecordReader, Units, G};
use railquake_rom::bridge::BridgeModel;
use railquake_rom::full::FullModel;
use railquake_rom::vehicle::Train;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Scenario {
    bridge_toml: String,
    bytes: Vec<u8>,
    consist: Vec<String>,
    ground: Vec<(f64, [f64; 3])>,
}

fn scenario() -> Scenario {
    let train = Train::load(&root().join("reduced-models/models/trains/crh380a-8.toml")).unwrap();
    let text =
        std::fs::read_to_string(root().join("reduced-models/models/bridges/viaduct-10x32.toml"))
            .unwrap();
    let bytes = railquake_rom::package::build(&text, &train.vehicles, 60, 1e-3).unwrap();
    let consist = train
        .cars
        .iter()
        .map(|c| train.vehicles[c.vehicle].spec.name.clone())
        .collect();
    let record = std::fs::read_to_string(
        root().join("data/ground-motions/fema-p695/farfield-06-RSN174.csv"),
    )
    .unwrap();
    let mut reader = RecordReader::new(Format::Csv, Units::G);
    let mut raw = Vec::new();
    for line in record.lines() {
        for s in reader.feed_line(line).unwrap().as_slice() {
            raw.push((s.t, [s.a[1], s.a[0], s.a[0] * 2.0 / 3.0]));
        }
    }
    let peak = raw
        .iter()
        .map(|(_, a)| (a[0] * a[0] + a[1] * a[1]).sqrt())
        .fold(0.0, f64::max);
    let k = 0.3 * G / peak;
    let ground = raw
        .into_iter()
        .map(|(t, a)| (t, a.map(|v| v * k)))
        .collect();
    Scenario {
        bridge_toml: text,
        bytes,
        consist,
        ground,
    }
}

/// Floating-point operations of one step, counted from the algorithm (see
/// the engine's module docs): per linked wheelset and coupled pass, 12
/// length-N dot products per component (rows φ, φ' at both stations against
/// q, b1, b0) and 12 length-N axpys for its force; per car,
/// the four condensed maps counted as dense (two of them are stored sparse
/// and skip their zeros, so the executed count is somewhat lower); the
/// bridge's own O(N) work. One FMA = 2 flops.
fn flops_per_step(
    modes: usize,
    linked_wheelsets: usize,
    passes: f64,
    cars: usize,
    nf: usize,
    nt: usize,
) -> f64 {
    let (n, w) = (modes as f64, linked_wheelsets as f64);
    let (nf, nw) = (nf as f64, 3.0 * nt as f64);
    let wheelset = 2.0 * (3.0 * 12.0 * n + 12.0 * n);
    let car_rigid = 2.0 * (nf * 2.0 * nf + nw * (nw + 2.0 * nf)) + 300.0;
    let car_linked = 2.0 * (nw * 3.0 * nw * passes + nf * 2.0 * nw);
    let linked_cars = (w / nt as f64).ceil();
    let bridge = 20.0 * n;
    w * wheelset * passes.max(1.0) + cars as f64 * car_rigid + linked_cars * car_linked + bridge
}

fn engine<'a>(pkg: ModelPackage<'a>, consist: &[&str], s_head: f64) -> Engine<'a> {
    let start = TrainState {
        t: 0.0,
        s_head,
        speed: 300.0 / 3.6,
        acceleration: 0.0,
    };
    Engine::new(pkg, consist, EngineConfig::with_limits(pkg.limits()), start).unwrap()
}

fn bench(c: &mut Criterion) {
    let sc = scenario();
    let pkg = ModelPackage::parse(&sc.bytes).unwrap();
    let consist: Vec<&str> = sc.consist.iter().map(String::as_str).collect();
    let mut group = c.benchmark_group("step");
    for (name, s_head) in [("loaded", 250.0), ("off_bridge", -400.0)] {
        let mut e = engine(pkg, &consist, s_head);
        e.push_ground(0.0, [0.0; 3]).unwrap();
        let mut t = 0.0;
        let mut iterations = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                t += 1e-3;
                // Restart the train's position so that it stays where it is.
                let _ = e.set_train_state(TrainState {
                    t,
                    s_head,
                    speed: 300.0 / 3.6,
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
        let passes = iterations as f64 / e.steps().max(1) as f64;
        let linked = if s_head > 0.0 { 32 } else { 0 };
        let flops = flops_per_step(pkg.mode_count(), linked, passes, consist.len(), 15, 4);
        eprintln!("{name}: {passes:.2} coupled passes per step, {flops:.0} flops per step (counted; divide by the time above for GFLOP/s)");
    }
    group.finish();
    // One ground packet as the decision service feeds it (`railquake
    // latency`'s case): the train standing across the bridge, K samples at
    // K × rate Hz, so that a packet advances the engine by 1/rate.
    let mut group = c.benchmark_group("packet");
    for (name, k, rate) in [("1x200Hz", 1usize, 200.0), ("10x100Hz", 10, 100.0)] {
        let start = TrainState {
            t: 0.0,
            s_head: pkg.track_length() - 10.0,
            speed: 0.0,
            acceleration: 0.0,
        };
        let mut e = Engine::new(
            pkg,
            &consist,
            EngineConfig::with_limits(pkg.limits()),
            start,
        )
        .unwrap();
        let sample_dt = 1.0 / (rate * k as f64);
        // The record resampled to the stream's rate (linear, repeated).
        let record_dt = sc.ground[1].0 - sc.ground[0].0;
        let at = |t: f64| {
            let x = (t / record_dt) % (sc.ground.len() - 1) as f64;
            let (j, w) = (x.floor() as usize, x - x.floor());
            let (a, b) = (sc.ground[j].1, sc.ground[j + 1].1);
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
    let duration = sc.ground.last().unwrap().0;
    let v = 300.0 / 3.6;
    let (_, t_peak) = sc
        .ground
        .iter()
        .map(|(t, a)| ((a[0] * a[0] + a[1] * a[1]).sqrt(), *t))
        .fold((0.0, 0.0), |b, x| if x.0 > b.0 { x } else { b });
    let entry = t_peak - (160.0 + 100.0) / v;
    group.bench_function("farfield-06", |b| {
        b.iter(|| {
            let mut e = engine(pkg, &consist, -v * entry);
            for (t, a) in &sc.ground {
                black_box(e.push_ground(*t, *a).unwrap());
            }
            black_box(e.peaks().derailment.value)
        })
    });
    let bridge = BridgeModel::from_toml(&sc.bridge_toml).unwrap();
    group.bench_function("farfield-06-full", |b| {
        b.iter(|| {
            let start = TrainState {
                t: 0.0,
                s_head: -v * entry,
                speed: v,
                acceleration: 0.0,
            };
            let cfg = EngineConfig::with_limits(pkg.limits());
            let mut f = FullModel::new(&bridge, pkg, &consist, cfg, start).unwrap();
            for (t, a) in &sc.ground {
                black_box(f.push_ground(*t, *a).unwrap());
            }
            black_box(f.peaks().derailment.value)
        })
    });
    group.finish();
    eprintln!("scenario: {duration:.2} s of record per iteration; real-time factor = {duration:.2} s / time per iteration");
}

criterion_group!(benches, bench);
criterion_main!(benches);
