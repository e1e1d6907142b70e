//! A ShakeAlert event_message fixture (tests/data/shakealert-event.xml)
//! read for a site, against values worked out by hand.

use railquake_runtime::forecast::{
    from_shakealert, parse_utc, ForecastReadError, ShakeAlertAssumptions, Site,
};

fn fixture() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/shakealert-event.xml"
    ))
    .unwrap()
}

/// The site (35.80° N, 117.00° W) lies inside the MMI 6 contour and outside
/// the MMI 8 one: PGA 118 cm/s² → 1.18 m/s², PGV 11.5 cm/s → 0.115 m/s.
/// Its epicentral distance is 54.2245 km (haversine, R = 6371 km), with the
/// 8 km depth 54.8115 km: at 3.5 km/s the S waves arrive 15.6604 s after
/// the origin, 2019-07-06T03:19:53.040Z = 1 562 383 193.04 s (Unix time,
/// worked out with Python's datetime), issued at 03:19:58.250Z.
#[test]
fn the_fixture_gives_the_sites_forecast() {
    let site = Site {
        lat: 35.80,
        lon: -117.00,
    };
    let f = from_shakealert(&fixture(), site, &ShakeAlertAssumptions::default()).unwrap();
    assert!((f.origin_time - 1_562_383_193.04).abs() < 1e-6);
    assert!((f.issued - 1_562_383_198.25).abs() < 1e-6);
    assert!(
        (f.s_arrival - f.origin_time - 15.6604).abs() < 1e-3,
        "{}",
        f.s_arrival - f.origin_time
    );
    assert!((f.pga.median - 1.18).abs() < 1e-12 && f.pga.sigma_ln == 0.6);
    assert!((f.pgv.median - 0.115).abs() < 1e-12);
    assert_eq!(f.duration, 10.0);
    // Inside the MMI 8 contour (18 km east of the epicentre, S waves due
    // 0.4 s after the message) the strongest contour wins.
    let near = Site {
        lat: 35.78,
        lon: -117.40,
    };
    let f = from_shakealert(&fixture(), near, &ShakeAlertAssumptions::default()).unwrap();
    assert!((f.pga.median - 4.12).abs() < 1e-12);
}

/// A site no contour covers, a message with a field in other units, one
/// that is not XML and one without its origin time are refused by name;
/// so is a site whose S waves are due before the message was sent (the
/// epicentre: 8 km below, 2.3 s after the origin, 5.2 s before the message).
#[test]
fn bad_messages_and_uncovered_sites_are_refused_by_name() {
    let a = ShakeAlertAssumptions::default();
    let far = Site {
        lat: 38.5,
        lon: -117.6,
    };
    assert!(matches!(
        from_shakealert(&fixture(), far, &a),
        Err(ForecastReadError::SiteNotCovered { .. })
    ));
    let site = Site {
        lat: 35.80,
        lon: -117.00,
    };
    let g = fixture().replace("units=\"cm/s/s\">118.0", "units=\"g\">118.0");
    let err = from_shakealert(&g, site, &a).unwrap_err().to_string();
    assert!(err.contains("PGA") && err.contains("\"g\""), "{err}");
    assert!(matches!(
        from_shakealert("<event_message", site, &a),
        Err(ForecastReadError::Xml(_))
    ));
    let no_origin = fixture().replace("orig_time", "origin_time_missing");
    assert!(matches!(
        from_shakealert(&no_origin, site, &a),
        Err(ForecastReadError::Missing("orig_time"))
    ));
    // An arrival before the message was sent: the core's check refuses it.
    let late = fixture().replace(
        "timestamp=\"2019-07-06T03:19:58.250Z\"",
        "timestamp=\"2019-07-06T03:21:00.000Z\"",
    );
    let err = from_shakealert(&late, site, &a).unwrap_err().to_string();
    assert!(err.contains("S arrival"), "{err}");
}

/// UTC times against Python's datetime: the Unix epoch, a leap day, the
/// fixture's origin.
#[test]
fn utc_times_read_as_unix_seconds() {
    assert_eq!(parse_utc("1970-01-01T00:00:00Z"), Some(0.0));
    assert_eq!(parse_utc("2024-02-29T12:00:00Z"), Some(1_709_208_000.0));
    assert!((parse_utc("2019-07-06T03:19:53.040Z").unwrap() - 1_562_383_193.04).abs() < 1e-6);
    assert_eq!(parse_utc("2019-13-01T00:00:00Z"), None);
    assert_eq!(parse_utc("yesterday"), None);
}
