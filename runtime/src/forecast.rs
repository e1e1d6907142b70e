//! Earthquake early-warning forecasts from a ShakeAlert `event_message`
//! (XML) for one site, as the core's [`Forecast`].
//!
//! What the message gives: the origin (`core_info`: `orig_time`, `lat`,
//! `lon`, `depth`), the time it was sent (the `timestamp` attribute), and in
//! `gm_info/gmcontour_pred` nested contours of predicted shaking, each with
//! its PGA (cm/s/s), PGV (cm/s) and the polygon ("lat,lon lat,lon …") it
//! encloses. The site's forecast takes the strongest contour whose polygon
//! contains the site. What the message does not give is assumed
//! ([`ShakeAlertAssumptions`], stated with each value): the S arrival (the
//! hypocentral distance over an S-wave speed), the log-normal σ of PGA and
//! PGV, and the strong motion's duration. Times are seconds since the Unix
//! epoch (UTC).

use railquake_core::forecast::{Forecast, ForecastError, LogNormal};

/// A site: latitude and longitude \[degrees\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    /// Latitude \[deg\], north positive.
    pub lat: f64,
    /// Longitude \[deg\], east positive.
    pub lon: f64,
}

/// What a ShakeAlert message leaves out, assumed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShakeAlertAssumptions {
    /// S-wave speed from the hypocentre to the site \[km/s\].
    pub s_wave_speed_kms: f64,
    /// σ of ln PGA.
    pub sigma_ln_pga: f64,
    /// σ of ln PGV.
    pub sigma_ln_pgv: f64,
    /// Strong-motion duration \[s\].
    pub duration_s: f64,
}

impl Default for ShakeAlertAssumptions {
    /// 3.5 km/s (a crustal S-wave speed); σ_ln 0.6 for PGA and PGV (the
    /// order of ground-motion models' total scatter); 10 s of strong motion.
    /// Representative values, not ShakeAlert's: set them per region.
    fn default() -> Self {
        Self {
            s_wave_speed_kms: 3.5,
            sigma_ln_pga: 0.6,
            sigma_ln_pgv: 0.6,
            duration_s: 10.0,
        }
    }
}

/// Why a ShakeAlert message gave no forecast for the site.
#[derive(Debug, thiserror::Error)]
pub enum ForecastReadError {
    /// Not well-formed XML.
    #[error("ShakeAlert message is not XML: {0}")]
    Xml(String),
    /// A required element or attribute is absent.
    #[error("ShakeAlert message: {0} is missing")]
    Missing(&'static str),
    /// A value that does not read as a number or a UTC time.
    #[error("ShakeAlert message: {field} {text:?} is not a valid value")]
    Bad {
        /// The element.
        field: &'static str,
        /// Its text.
        text: String,
    },
    /// A value in units the reader does not convert.
    #[error("ShakeAlert message: {field} in {units:?}, expected {expected}")]
    Units {
        /// The element.
        field: &'static str,
        /// Its units attribute.
        units: String,
        /// The units read.
        expected: &'static str,
    },
    /// No contour's polygon contains the site.
    #[error("ShakeAlert message: no predicted contour covers the site ({lat}, {lon})")]
    SiteNotCovered {
        /// Site latitude.
        lat: f64,
        /// Site longitude.
        lon: f64,
    },
    /// The forecast read does not pass the core's checks.
    #[error(transparent)]
    Invalid(#[from] ForecastError),
}

type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

fn child<'a, 'i>(
    node: Node<'a, 'i>,
    name: &'static str,
) -> Result<Node<'a, 'i>, ForecastReadError> {
    node.children()
        .find(|c| c.has_tag_name(name))
        .ok_or(ForecastReadError::Missing(name))
}

fn number(node: Node<'_, '_>, field: &'static str) -> Result<f64, ForecastReadError> {
    let text = node.text().unwrap_or("").trim();
    text.parse::<f64>().map_err(|_| ForecastReadError::Bad {
        field,
        text: text.into(),
    })
}

fn in_units(
    node: Node<'_, '_>,
    field: &'static str,
    expected: &'static str,
) -> Result<f64, ForecastReadError> {
    let units = node.attribute("units").unwrap_or("");
    if units != expected {
        return Err(ForecastReadError::Units {
            field,
            units: units.into(),
            expected,
        });
    }
    number(node, field)
}

/// Seconds since 1970-01-01T00:00:00Z of an ISO 8601 UTC time
/// `YYYY-MM-DDTHH:MM:SS[.fff]Z` (days from the civil calendar, Gregorian).
pub fn parse_utc(text: &str) -> Option<f64> {
    let t = text.trim().strip_suffix('Z')?;
    let (date, time) = t.split_once('T')?;
    let mut d = date.split('-').map(|p| p.parse::<i64>().ok());
    let (y, m, day) = (d.next()??, d.next()??, d.next()??);
    let mut c = time.split(':');
    let (h, min) = (
        c.next()?.parse::<i64>().ok()?,
        c.next()?.parse::<i64>().ok()?,
    );
    let s: f64 = c.next()?.parse().ok()?;
    if !(1..=12).contains(&m)
        || !(1..=31).contains(&day)
        || h > 23
        || min > 59
        || !(0.0..61.0).contains(&s)
    {
        return None;
    }
    // Days from 1970-01-01 (H. Hinnant's days_from_civil).
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some((days * 86_400 + h * 3600 + min * 60) as f64 + s)
}

/// Great-circle distance \[km\] between two points (haversine, R = 6371 km).
fn epicentral_km(a: Site, b: Site) -> f64 {
    let (p1, p2) = (a.lat.to_radians(), b.lat.to_radians());
    let (dp, dl) = (p2 - p1, (b.lon - a.lon).to_radians());
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * 6371.0 * h.sqrt().asin()
}

/// The polygon "lat,lon lat,lon …" contains `site` (ray casting in the
/// lon–lat plane, fine for contours far from the poles and the antimeridian).
fn contains(polygon: &str, site: Site) -> Result<bool, ForecastReadError> {
    let bad = || ForecastReadError::Bad {
        field: "polygon",
        text: polygon.chars().take(60).collect(),
    };
    let points: Vec<(f64, f64)> = polygon
        .split_whitespace()
        .map(|p| {
            let (la, lo) = p.split_once(',')?;
            Some((la.parse().ok()?, lo.parse().ok()?))
        })
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    if points.len() < 3 {
        return Err(bad());
    }
    let mut inside = false;
    for (i, (la_i, lo_i)) in points.iter().enumerate() {
        let (la_j, lo_j) = points[(i + points.len() - 1) % points.len()];
        if (la_i > &site.lat) != (la_j > site.lat) {
            let lon_at = lo_i + (site.lat - la_i) / (la_j - la_i) * (lo_j - lo_i);
            if site.lon < lon_at {
                inside = !inside;
            }
        }
    }
    Ok(inside)
}

/// The forecast for `site` in a ShakeAlert `event_message`.
pub fn from_shakealert(
    xml: &str,
    site: Site,
    assumed: &ShakeAlertAssumptions,
) -> Result<Forecast, ForecastReadError> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| ForecastReadError::Xml(e.to_string()))?;
    let root = doc.root_element();
    if !root.has_tag_name("event_message") {
        return Err(ForecastReadError::Missing("event_message"));
    }
    let time = |field: &'static str, text: &str| {
        parse_utc(text).ok_or_else(|| ForecastReadError::Bad {
            field,
            text: text.into(),
        })
    };
    let issued = time(
        "timestamp",
        root.attribute("timestamp")
            .ok_or(ForecastReadError::Missing("timestamp"))?,
    )?;
    let core = child(root, "core_info")?;
    let origin_node = child(core, "orig_time")?;
    let origin_time = time("orig_time", origin_node.text().unwrap_or(""))?;
    let epicentre = Site {
        lat: in_units(child(core, "lat")?, "lat", "deg")?,
        lon: in_units(child(core, "lon")?, "lon", "deg")?,
    };
    let depth = in_units(child(core, "depth")?, "depth", "km")?;
    let predictions = child(child(root, "gm_info")?, "gmcontour_pred")?;
    let mut best: Option<(f64, f64)> = None;
    for contour in predictions.children().filter(|c| c.has_tag_name("contour")) {
        let pga = in_units(child(contour, "PGA")?, "PGA", "cm/s/s")?;
        let pgv = in_units(child(contour, "PGV")?, "PGV", "cm/s")?;
        let polygon = child(contour, "polygon")?.text().unwrap_or("");
        if contains(polygon, site)? && best.is_none_or(|(p, _)| pga > p) {
            best = Some((pga, pgv));
        }
    }
    let (pga, pgv) = best.ok_or(ForecastReadError::SiteNotCovered {
        lat: site.lat,
        lon: site.lon,
    })?;
    let distance = epicentral_km(epicentre, site).hypot(depth);
    let forecast = Forecast {
        issued,
        origin_time,
        s_arrival: origin_time + distance / assumed.s_wave_speed_kms,
        pga: LogNormal {
            median: pga / 100.0,
            sigma_ln: assumed.sigma_ln_pga,
        },
        pgv: LogNormal {
            median: pgv / 100.0,
            sigma_ln: assumed.sigma_ln_pgv,
        },
        psa: [None; railquake_core::forecast::MAX_FORECAST_PERIODS],
        duration: assumed.duration_s,
    };
    forecast.validate(issued, f64::INFINITY)?;
    Ok(forecast)
}
