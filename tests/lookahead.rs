//! The look-ahead against independent runs of the engine: a fork fed the
//! record that later arrives predicts what a plain run on that record
//! gives, for every action; forecast ensembles converge as they grow; bad
//! forecasts and budgets are refused by name.

mod common;

use railquake_core::engine::{Engine, EngineConfig, TrainAction};
use railquake_core::forecast::{Forecast, ForecastError, LogNormal};
use railquake_core::package::ModelPackage;
use railquake_core::records::{Format, RecordReader, Units};
use railquake_runtime::lookahead::{
    look_ahead, members, Continuation, LookaheadConfig, LookaheadError, ACTIONS,
};

/// FEMA P695 far-field #1 (Northridge, Beverly Hills), h1 across the track
/// and h2 along, scaled by `scale`, as (t, [x, y, z]) in m/s².
fn record(scale: f64) -> Vec<(f64, [f64; 3])> {
    let path = common::models().join("../../data/ground-motions/fema-p695/farfield-01-RSN953.csv");
    let text = std::fs::read_to_string(path).unwrap();
    let mut reader = RecordReader::new(Format::Csv, Units::G);
    let mut out = Vec::new();
    for line in text.lines() {
        for s in reader.feed_line(line).unwrap().as_slice() {
            out.push((s.t, [scale * s.a[1], scale * s.a[0], 0.0]));
        }
    }
    out
}

fn engine<'a>(pkg: ModelPackage<'a>, consist: &[&str], s_head: f64) -> Engine<'a> {
    let cfg = EngineConfig::with_limits(pkg.limits());
    Engine::new(pkg, consist, cfg, common::cruising(s_head, 300.0 / 3.6)).unwrap()
}

/// The look-ahead at t = 4 s (before the record's strong motion) with the
/// record itself as the continuation: for each action its peaks are those of
/// an engine that ran the record from the start with that action's brake
/// command at 4 s (the splice is void: the continuation *is* what the
/// engine would have been fed). Equal to the last bit: the fork replays the
/// same arithmetic. At 300 km/h the Caution's slow-down to 160 km/h (65 s)
/// outlasts the record, so the look-ahead does not run it but takes the
/// service brake's row (`same_by_kinematics`): equal to the last bit to a
/// plain run with the Caution command too.
#[test]
fn a_fork_fed_the_coming_record_predicts_a_plain_run() {
    let train = common::train("crh380a-8");
    let bytes = common::package(&common::bridge_text("viaduct-10x32"), &train, 20);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    let brakes = train.brakes.unwrap();
    let rec = record(2.0);
    // The train's middle at mid-bridge 9 s in (the record's strong part).
    let s_head = 160.0 + 100.0 - 9.0 * 300.0 / 3.6;
    let t_fork = 4.0;
    let (before, after): (Vec<_>, Vec<_>) = rec.iter().partition(|(t, _)| *t <= t_fork);
    let mut forked = engine(pkg, &consist, s_head);
    for &(t, a) in &before {
        forked.push_ground(t, a).unwrap();
    }
    let pre = forked.peaks().values();
    // The fork's clock (the engine's, after its steps to t = 4 s).
    let now = forked.time();
    let cfg = LookaheadConfig {
        budget: None,
        ..LookaheadConfig::default()
    };
    let outlook = look_ahead(&forked, &brakes, Continuation::Record(&after), &cfg).unwrap();
    assert_eq!(outlook.members, 1);
    for action in ACTIONS {
        let mut plain = engine(pkg, &consist, s_head);
        for &(t, a) in &rec {
            let first_after_fork = t > t_fork && plain.time() <= t_fork;
            if let Some(c) = brakes.command(action, now).filter(|_| first_after_fork) {
                plain.apply_brakes(c).unwrap();
            }
            plain.push_ground(t, a).unwrap();
        }
        let whole = plain.peaks().values();
        let predicted = outlook.of(action).median;
        for i in 0..6 {
            assert_eq!(
                pre[i].max(predicted[i]),
                whole[i],
                "{action:?}, indicator {i}"
            );
        }
    }
    // The record is strong enough that the prediction is not trivially 0.
    assert!(outlook.of(TrainAction::Continue).median[0] > pre[0]);
}

/// A forecast issued at `now`: S waves 3 s later, 4 s of strong motion,
/// median PGA 2 m/s² and PGV 0.2 m/s, both with `sigma_ln`.
fn forecast(now: f64, sigma_ln: f64) -> Forecast {
    let ln = |median: f64| LogNormal { median, sigma_ln };
    Forecast {
        issued: now,
        origin_time: now - 5.0,
        s_arrival: now + 3.0,
        pga: ln(2.0),
        pgv: ln(0.2),
        psa: [None; 4],
        duration: 4.0,
    }
}

/// Nested ensembles (member k depends only on the seed and k): the running
/// mean of the predicted peak D for Continue over the first N members
/// approaches the 64-member mean as the standard error says. For nested
/// means of independent members, m_N − m_64 has standard deviation
/// s·√(1/N − 1/64); each difference stays within 4 of those (a 6e-5 chance
/// of failing per check for a normal mean), and the bound shrinks with N.
#[test]
fn forecast_ensembles_converge_as_they_grow() {
    let train = common::train("crh380a-8");
    let bytes = common::package(&common::bridge_text("ss32"), &train, 10);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    // The train's head enters the span 2 s after the fork.
    let mut e = engine(pkg, &consist, -2.0 * 300.0 / 3.6);
    e.push_ground(0.0, [0.0; 3]).unwrap();
    let f = forecast(0.0, 0.3);
    let cfg = LookaheadConfig {
        members: 64,
        budget: None,
        nice: 0,
        horizon: Some(8.0),
        ..LookaheadConfig::default()
    };
    let o = look_ahead(&e, &train.brakes.unwrap(), Continuation::Forecast(&f), &cfg).unwrap();
    assert_eq!(o.members, 64);
    let d: Vec<f64> = o.peaks[0].iter().map(|p| p[0]).collect();
    let mean = |n: usize| d[..n].iter().sum::<f64>() / n as f64;
    let m64 = mean(64);
    let s = (d.iter().map(|v| (v - m64) * (v - m64)).sum::<f64>() / 63.0).sqrt();
    assert!(
        s > 0.0 && m64 > 0.0,
        "a varied ensemble: mean {m64}, sd {s}"
    );
    for n in [4, 8, 16, 32] {
        let bound = 4.0 * s * (1.0 / n as f64 - 1.0 / 64.0).sqrt();
        assert!(
            (mean(n) - m64).abs() <= bound,
            "N = {n}: {} against {m64} ± {bound}",
            mean(n)
        );
    }
    // The members fork after their shared part (the splice before the
    // envelope): member 3 fed as a known record, from the fork itself, gives
    // the same peaks to the bit.
    let member = members::forecast_member(
        &cfg.shape,
        &f,
        (0.0, [0.0; 3]),
        8.0,
        (e.triggers().pga(), e.config().max_ground_acceleration),
        (cfg.seed, 3),
    );
    let alone = look_ahead(
        &e,
        &train.brakes.unwrap(),
        Continuation::Record(&member),
        &cfg,
    )
    .unwrap();
    for k in 0..4 {
        assert_eq!(alone.peaks[k][0], o.peaks[k][3], "action {k}");
    }
    // Determinism: the same seed gives the same members on any thread count.
    let one = look_ahead(
        &e,
        &train.brakes.unwrap(),
        Continuation::Forecast(&f),
        &LookaheadConfig {
            members: 8,
            threads: 1,
            ..cfg
        },
    )
    .unwrap();
    assert_eq!(one.peaks[0][..], o.peaks[0][..8]);
}

/// A stale or non-finite forecast, or a budget that allows no member, is
/// refused with its reason.
#[test]
fn bad_forecasts_and_budgets_are_refused_by_name() {
    let train = common::train("crh380a-8");
    let bytes = common::package(&common::bridge_text("ss32"), &train, 10);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let consist = common::consist(&train);
    let mut e = engine(pkg, &consist, -500.0);
    e.push_ground(40.0, [0.0; 3]).unwrap();
    let brakes = train.brakes.unwrap();
    let cfg = LookaheadConfig::default();
    let stale = forecast(0.0, 0.3);
    assert_eq!(
        look_ahead(&e, &brakes, Continuation::Forecast(&stale), &cfg).err(),
        Some(LookaheadError::Forecast(ForecastError::Stale {
            age: 40.0,
            max_age: 30.0
        }))
    );
    let mut nan = forecast(40.0, 0.3);
    nan.pga.median = f64::NAN;
    assert_eq!(
        look_ahead(&e, &brakes, Continuation::Forecast(&nan), &cfg).err(),
        Some(LookaheadError::Forecast(ForecastError::NonFinite {
            field: "pga.median"
        }))
    );
    let tight = LookaheadConfig {
        budget: Some(std::time::Duration::from_nanos(1)),
        ..cfg
    };
    let err = look_ahead(
        &e,
        &brakes,
        Continuation::Forecast(&forecast(40.0, 0.3)),
        &tight,
    )
    .err()
    .unwrap();
    assert!(
        matches!(
            err,
            LookaheadError::TooFewMembers {
                done: 0,
                needed: 4,
                ..
            }
        ),
        "{err}"
    );
}
