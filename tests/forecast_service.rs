//! The forecast service `forecast/<site>` over real iceoryx2 shared memory:
//! the decision service subscribes to it, runs the look-ahead in the
//! background and publishes its outlook with the advisories; a refused
//! forecast makes the advisory the reactive one, degraded.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use railquake_core::advisory::{Level, Reasons};
use railquake_core::engine::{Engine, EngineConfig, TrainAction};
use railquake_core::forecast::{Forecast, LogNormal};
use railquake_core::package::ModelPackage;
use railquake_runtime::decision::{PredictionSetup, ServiceStats};
use railquake_runtime::lookahead::LookaheadConfig;
use railquake_runtime::monitor::watch;
use railquake_runtime::payload::{
    AdvisoryPacket, ForecastPacket, GroundPacket, PREDICTION_CURRENT, PREDICTION_REFUSED,
};
use railquake_runtime::predictive::level_of;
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

/// Runs the service on ss32 with CRH380A-8 heading for the span, sends
/// `f` on the bridge's forecast service once the service is up, replays
/// `still()` at 4× real time, and collects the advisories.
fn run_with(test: &str, f: Forecast) -> (ServiceStats, Vec<AdvisoryPacket>) {
    quiet_logs();
    let train = common::train("crh380a-8");
    let bytes = common::package(&common::bridge_text("ss32"), &train, 8);
    let pkg = ModelPackage::parse(&bytes).unwrap();
    let cfg = EngineConfig::with_limits(pkg.limits());
    let consist = common::consist(&train);
    let engine = Engine::new(pkg, &consist, cfg, common::cruising(-150.0, 300.0 / 3.6)).unwrap();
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
    });
    let setup = common::ss32_service(test, &names, (engine, prediction), Duration::from_secs(2));
    std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let n = node(&format!("{test}-reader")).unwrap();
            watch(&n, &names, "ss32", (&reader_ready, &reader_stop), |_, _| {})
        });
        let service = spawn_service(s, &flags, setup)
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
        std::thread::sleep(Duration::from_millis(200));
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
    let (stats, advisories) = run_with("forecast-good", forecast(0.0));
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
        assert_eq!(p.health, 0);
    }
}

/// A forecast already older than the look-ahead accepts: refused, and the
/// advisories are degraded, at least Caution, with the reason.
#[test]
fn a_stale_forecast_over_iceoryx2_degrades_the_advisory() {
    let (stats, advisories) = run_with("forecast-stale", forecast(-100.0));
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
