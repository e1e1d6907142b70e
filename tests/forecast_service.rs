//! The forecast service `forecast/<site>` over real iceoryx2 shared memory:
//! the decision service subscribes to it, runs the look-ahead in the
//! background and publishes its outlook with the advisories; a refused
//! forecast makes the advisory the reactive one, degraded.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use railquake_core::advisory::{Level, Reasons};
use railquake_core::decision_table::{
    package_crc, Bin, Curve, DecisionTable, Measure, Rule, Span, TableIdentity,
};
use railquake_core::engine::{Engine, EngineConfig, TrainAction};
use railquake_core::forecast::{Forecast, LogNormal};
use railquake_core::package::ModelPackage;
use railquake_runtime::decision::{PredictionSetup, ServiceStats};
use railquake_runtime::lookahead::LookaheadConfig;
use railquake_runtime::monitor::watch;
use railquake_runtime::payload::{
    AdvisoryPacket, ForecastPacket, GroundPacket, PREDICTION_CURRENT, PREDICTION_REFUSED,
};
use railquake_runtime::predictive::{level_of, Source, TableSetup};
use railquake_runtime::replay::{replay, ReplayOptions};
use railquake_runtime::service_thread::{spawn_service, ServiceFlags};
use railquake_runtime::services::{node, quiet_logs, Names, Sender};

/// Eight seconds of still ground at 100 Hz.
fn still() -> Vec<(f64, [f64; 3])> {
    (0..800).map(|k| (k as f64 * 0.01, [0.0; 3])).collect()
}

fn forecast(issued: f64) -> Forecast {
    Forecast {
        issued,
        origin_time: issued - 5.0,
        s_arrival: issued + 2.0,
        pga: LogNormal {
            median: 3.0,
            sigma_ln: 0.3,
        },
        pgv: LogNormal {
            median: 0.3,
            sigma_ln: 0.3,
        },
        psa: [None; 4],
        duration: 3.0,
    }
}

/// A bridge's decision table for its package and train, or why not.
type Table = fn(&ModelPackage<'_>, &str) -> Result<TableSetup, String>;

/// A one-bin PGA table for `pkg` and `train`: medians 1, 2, 6, 6 m/s²
/// (β 0.4), the risk rule at 0.2. The test's forecast (PGA 3 m/s², σ 0.3)
/// gives P = Φ(ln(3/θ)/0.5) = 0.986, 0.792, 0.082, 0.082: ServiceBrake.
fn table_for(pkg: &ModelPackage<'_>, train: &str) -> Result<TableSetup, String> {
    let curve = |median| Curve { median, beta: 0.4 };
    let bin = Bin {
        speed: Span { lo: 0.0, hi: 100.0 },
        position: Span {
            lo: -1000.0,
            hi: 1000.0,
        },
        lead: Span { lo: 0.0, hi: 30.0 },
        curves: [curve(1.0), curve(2.0), curve(6.0), curve(6.0)],
        same_as: [0, 1, 2, 3],
    };
    let identity = TableIdentity::new(pkg.provenance().bridge, train, package_crc(pkg))
        .map_err(|e| e.to_string())?;
    let table = DecisionTable::new(identity, Measure::Pga, &[bin]).map_err(|e| e.to_string())?;
    table.check_for(pkg, train).map_err(|e| e.to_string())?;
    Ok(TableSetup {
        table,
        rule: Rule::Risk(0.2),
        refine: false,
    })
}

/// The repository's table, for viaduct-10x32: refused for ss32 by name.
fn other_bridges_table(pkg: &ModelPackage<'_>, train: &str) -> Result<TableSetup, String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/decision-tables/viaduct-10x32-crh380a-8.json");
    TableSetup::load(&path, (pkg, train), Rule::Risk(0.2), false)
}

/// Runs the service on ss32 with CRH380A-8 heading for the span, sends
/// `f` on the bridge's forecast service once the service is up, replays
/// `still()` at 4× real time, and collects the advisories.
fn run_with(test: &str, f: Forecast, table: Option<Table>) -> (ServiceStats, Vec<AdvisoryPacket>) {
    // An engine is a value of 0.78 MB (its state and its model, see the
    // core's `engine_state_fits_its_budget`), and the setup moves several
    // through this frame: on a thread of its own with room for them, not
    // the test harness's.
    let test = test.to_string();
    std::thread::Builder::new()
        .name(format!("{test}-setup"))
        .stack_size(32 << 20)
        .spawn(move || run_on_this_thread(&test, f, table))
        .unwrap()
        .join()
        .unwrap()
}

fn run_on_this_thread(
    test: &str,
    f: Forecast,
    table: Option<Table>,
) -> (ServiceStats, Vec<AdvisoryPacket>) {
    quiet_logs();
    let train = common::train("crh380a-8");
    let bytes = common::package(&common::bridge_text("ss32"), &train, 8);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let consist = common::consist(&train);
    let engine = Engine::new(pkg, &consist, cfg, common::cruising(-150.0, 300.0 / 3.6)).unwrap();
    let table = table.map(|t| t(&pkg, &train.spec.name));
    let names = Names::for_run(&format!("test-{test}-{}", std::process::id()));
    let flags = ServiceFlags::default();
    let (reader_ready, reader_stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let prediction = Some(PredictionSetup {
        site: "pier-1".into(),
        brakes: train.brakes,
        lookahead: LookaheadConfig {
            members: 4,
            budget: Some(Duration::from_secs(5)),
            ..LookaheadConfig::default()
        },
        table,
    });
    let setup = common::ss32_service(test, &names, (engine, prediction), Duration::from_secs(2));
    std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let n = node(&format!("{test}-reader")).unwrap();
            watch(&n, &names, "ss32", (&reader_ready, &reader_stop), |_, _| {})
        });
        let service = spawn_service(s, &flags, setup)
            .unwrap()
            .wait_ready(Duration::from_secs(10))
            .unwrap();
        let t0 = Instant::now();
        while !reader_ready.load(Ordering::Acquire) {
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "reader did not start"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        let n = node(&format!("{test}-publishers")).unwrap();
        let forecasts: Sender<ForecastPacket> =
            Sender::open(&n, &names.forecast("pier-1")).unwrap();
        forecasts
            .send(ForecastPacket::from_forecast(0, &f))
            .unwrap();
        let ground: Sender<GroundPacket> = Sender::open(&n, &names.ground(3)).unwrap();
        let opts = ReplayOptions {
            station: 3,
            samples_per_packet: 5,
            speedup: Some(4.0),
            faults: vec![],
        };
        replay(&ground, &still(), &opts).unwrap();
        // An outlook finished after the last packet goes out at the
        // service's next wake-up, the stream's 2 s deadline at the latest
        // (on a loaded machine the look-ahead may outlast the replay).
        std::thread::sleep(Duration::from_millis(2500));
        reader_stop.store(true, Ordering::Relaxed);
        let advisories = reader.join().unwrap().unwrap();
        (service.stop().unwrap(), advisories)
    })
}

/// A good forecast: the service runs look-aheads (the first at the first
/// sample, then every second of model time), publishes each outlook's
/// members and probabilities, and never publishes a level below the one
/// its outlook recommends. Still ground is what arrives: the advisory
/// stays healthy.
#[test]
fn forecasts_over_iceoryx2_give_published_outlooks() {
    let (stats, advisories) = run_with("forecast-good", forecast(0.0), None);
    assert_eq!(stats.prediction.forecasts, 1);
    assert_eq!(stats.prediction.refused_forecasts, 0);
    assert!(
        stats.prediction.outlooks >= 1,
        "{:?} {:?}",
        stats.prediction,
        stats.last_prediction_refusal
    );
    let with_outlook: Vec<&AdvisoryPacket> = advisories
        .iter()
        .filter(|p| p.prediction == PREDICTION_CURRENT && p.prediction_members > 0)
        .collect();
    assert!(!with_outlook.is_empty(), "no outlook published");
    for p in &with_outlook {
        assert_eq!(p.prediction_members, 4);
        assert!(p.p_danger.iter().all(|v| (0.0..=1.0).contains(v)));
        let action = [
            TrainAction::Continue,
            TrainAction::Caution,
            TrainAction::ServiceBrake,
            TrainAction::EmergencyBrake,
        ][usize::from(p.predicted)];
        // The level held is this outlook's or a higher earlier one's.
        assert!(p.level() >= level_of(action), "{p:?}");
        // Healthy while the stream runs; an outlook published at the
        // deadline after the replay's end is degraded for the stale stream
        // alone.
        if p.reasons().any(Reasons::STALE_STREAM) {
            assert!(!p.reasons().any(Reasons::FORECAST_REFUSED), "{p:?}");
        } else {
            assert_eq!(p.health, 0, "{p:?}");
        }
    }
}

/// A forecast already older than the look-ahead accepts: refused, and the
/// advisories are degraded, at least Caution, with the reason.
#[test]
fn a_stale_forecast_over_iceoryx2_degrades_the_advisory() {
    let (stats, advisories) = run_with("forecast-stale", forecast(-100.0), None);
    assert_eq!(stats.prediction.refused_forecasts, 1);
    assert_eq!(stats.prediction.launched, 0);
    let refused: Vec<&AdvisoryPacket> = advisories
        .iter()
        .filter(|p| p.prediction == PREDICTION_REFUSED)
        .collect();
    assert!(!refused.is_empty());
    for p in refused {
        assert!(p.health == 1 && p.level() >= Level::Caution, "{p:?}");
        assert!(p.reasons().any(Reasons::FORECAST_REFUSED));
    }
}

/// With a decision table the forecast is answered at once, on the
/// forecast's own packet: P per action from the table, its action
/// (ServiceBrake, see `table_for`) published and held; no look-ahead runs.
#[test]
fn a_decision_table_answers_over_iceoryx2_before_any_look_ahead() {
    let (stats, advisories) = run_with("forecast-table", forecast(0.0), Some(table_for));
    assert_eq!(
        (stats.prediction.table_answers, stats.prediction.launched),
        (1, 0),
        "{:?} {:?}",
        stats.prediction,
        stats.last_prediction_refusal
    );
    let answered: Vec<&AdvisoryPacket> = advisories
        .iter()
        .filter(|p| p.prediction_source == Source::Table as u8)
        .collect();
    assert!(!answered.is_empty(), "no table answer published");
    let phi = railquake_core::decision_table::normal_cdf;
    for p in answered {
        assert_eq!(p.predicted, TrainAction::ServiceBrake as u8);
        assert_eq!((p.prediction_members, p.health), (0, 0));
        assert!((p.p_danger[2] - phi((3.0f64 / 6.0).ln() / 0.5)).abs() < 1e-12);
        assert!(p.level() >= Level::ServiceBrake);
        assert!(p.reasons().any(Reasons::PREDICTED));
    }
}

/// A table built for another bridge is refused by name; the look-ahead
/// answers instead.
#[test]
fn a_table_for_another_bridge_is_refused_and_the_look_ahead_answers() {
    let (stats, advisories) = run_with(
        "forecast-other-table",
        forecast(0.0),
        Some(other_bridges_table),
    );
    assert_eq!(stats.prediction.table_answers, 0);
    assert!(stats.prediction.outlooks >= 1, "{:?}", stats.prediction);
    assert!(advisories
        .iter()
        .any(|p| p.prediction_source == Source::LookAhead as u8));
    assert!(advisories
        .iter()
        .all(|p| p.prediction_source != Source::Table as u8));
}
