//! Builds one wheel's contact table (the core's [`ContactTable`],
//! docs/contact-references.md) from its profiles: at each outward shift the tread's and
//! the flange's contact candidates ([`contact_candidates`]), each with the
//! rest height of the axle over the centred wheel's, its contact angle,
//! rolling radius, Hertz constant and the creep coefficients of its
//! ellipse. The core reads the rows linearly between them; the full-order
//! model and the core's engine step on the same table.

use railquake_core::contact::table::{row_bytes, TableHeader};
use railquake_core::contact::{Candidate, ContactTable, Row};

use super::creep::kalker_coefficients;
use super::geometry::{contact_candidates, ContactPoint};
use super::hertz::HertzContact;
use super::profile::{RailProfile, WheelProfile};

/// One wheel's contact table, owned by the host that built it.
pub type WheelTable = ContactTable<Vec<u8>>;

/// Row spacing of the tables the models step on \[m\]. Within the
/// flange's climb the profiles' branches are nearly straight, and the
/// interpolated contact angle and rolling-radius difference agree with a
/// direct search to 5e-8 of their values at this or a 4× coarser spacing
/// (the f32 rows set that floor; `interpolation_stays_within_the_f32_rows`):
/// the spacing is set by the onset of the flange candidate, which appears
/// at most one row late (0.05 mm).
pub const TABLE_STEP: f64 = 5e-5;
/// Outward shifts the tables cover either way \[m\] (past the flange's
/// climb on the default profiles, at about 18 mm).
pub const TABLE_REACH: f64 = 0.035;

/// Why a table could not be formed.
#[derive(Clone, Copy, Debug, thiserror::Error, PartialEq)]
pub enum TableError {
    /// The wheel misses the head, or a candidate's curvatures give no
    /// ellipse, at this shift.
    #[error("no contact of the wheel on the rail head at an outward shift of {shift} m")]
    NoContact {
        /// The shift \[m\].
        shift: f64,
    },
    /// The rows do not make a table the core accepts.
    #[error("{0}")]
    Refused(railquake_core::contact::TableError),
}

/// A candidate of rest height `height` for `(modulus, nu)`: E* \[Pa\] and
/// Poisson's ratio (a flange's thin ellipse, a/b ≈ 18, takes Kalker's
/// asymptotes beyond his table), its rise taken over `h0`.
fn candidate(
    p: &ContactPoint,
    height: f64,
    h0: f64,
    (modulus, nu): (f64, f64),
) -> Option<Candidate> {
    let (a_sum, b_sum) = p.curvature_sums();
    let hertz = HertzContact::new(a_sum, b_sum, modulus).ok()?;
    let (a, b) = hertz.semi_axes(1.0);
    let kalker = kalker_coefficients(a / b, nu)?;
    Some(Candidate {
        rise: height - h0,
        angle: p.angle,
        radius: p.rolling_radius,
        wheel_s: p.s,
        stiffness: hertz.stiffness,
        area_unit: a * b,
        kalker,
    })
}

/// The row at outward shift `shift`: the tread's candidate (largest x) and
/// the flange's (smallest x) where there are two.
fn row_at(
    wheel: &WheelProfile,
    rail: &RailProfile,
    shift: f64,
    h0: f64,
    material: (f64, f64),
) -> Result<Row, TableError> {
    let found = contact_candidates(wheel, rail, shift);
    let missing = TableError::NoContact { shift };
    let (first, last) = (found.first().ok_or(missing)?, found.last().ok_or(missing)?);
    let tread = candidate(&first.1, first.0, h0, material).ok_or(missing)?;
    let flange = if found.len() > 1 {
        Some(candidate(&last.1, last.0, h0, material).ok_or(missing)?)
    } else {
        None
    };
    Ok(Row {
        shift,
        tread,
        flange,
    })
}

/// The table of `wheel` on `rail` over outward shifts in ±`reach` \[m\] at
/// spacing `step`, for `material` = (contact modulus E* \[Pa\], Poisson's
/// ratio); the flange's climb shift is the first outward shift whose
/// highest candidate touches at the flange's tip (the reach if none does:
/// the core then refuses the table as too short for the flange).
pub fn wheel_table(
    wheel: &WheelProfile,
    rail: &RailProfile,
    material: (f64, f64),
    reach: f64,
    step: f64,
) -> Result<WheelTable, TableError> {
    let n = (2.0 * reach / step).round().max(2.0) as usize;
    let n = n + n % 2; // even: a row at zero shift
    let step = 2.0 * reach / n as f64;
    let centre = contact_candidates(wheel, rail, 0.0);
    let (h0, r0) = centre
        .first()
        .map(|c| (c.0, c.1.rolling_radius))
        .ok_or(TableError::NoContact { shift: 0.0 })?;
    let tip = -wheel.flange_offset - wheel.flange_height / wheel.flange_angle.tan();
    let mut rows = Vec::with_capacity(n + 1);
    for k in 0..=n {
        // The middle row exactly at zero shift.
        let shift = step * (k as f64 - (n / 2) as f64);
        rows.push(row_at(wheel, rail, shift, h0, material)?);
    }
    let climb_shift = rows
        .iter()
        .filter(|r| r.shift > 0.0)
        .find(|r| r.top().wheel_s <= tip + 1e-6)
        .map_or(reach, |r| r.shift);
    let header = TableHeader {
        rows: rows.len(),
        tape_radius: wheel.radius,
        centre_radius: r0,
        first_shift: -step * (n / 2) as f64,
        step,
        centre_height: h0,
        climb_shift,
        flange_height: wheel.flange_height,
    };
    let mut blob = Vec::with_capacity(header.blob_len());
    blob.extend_from_slice(&header.to_bytes());
    for r in &rows {
        blob.extend_from_slice(&row_bytes(r, r0));
    }
    ContactTable::parse(blob).map_err(TableError::Refused)
}

#[cfg(test)]
mod tests {
    use super::*;

    const E_STAR: f64 = 2.1e11 / (2.0 * (1.0 - 0.09));

    fn wheel() -> WheelProfile {
        WheelProfile::new(0.43, 0.05, 0.045, 70f64.to_radians(), 0.028).unwrap()
    }

    /// Between rows the table follows the geometry it was built from: at
    /// shifts half-way between rows on the tread, the interpolated height
    /// and angle agree with a direct contact search to the interpolation's
    /// error (the crown's curvature over half a 0.1 mm row: below 1e-8 m and
    /// 1e-6 rad; the f32 rows add some 1e-11 m and 1e-9 rad).
    #[test]
    fn the_table_reproduces_the_geometry_between_its_rows() {
        let rail = RailProfile::sixty_kg();
        let t = wheel_table(&wheel(), &rail, (E_STAR, 0.3), 0.03, 1e-4).unwrap();
        let h0 = t.header().centre_height;
        for s in [-0.00495, -0.00105, 0.00205, 0.00645] {
            let direct = contact_candidates(&wheel(), &rail, s);
            let row = t.at(s).unwrap();
            assert!((row.tread.rise + h0 - direct[0].0).abs() < 1e-8, "{s}");
            assert!((row.tread.angle - direct[0].1.angle).abs() < 1e-6, "{s}");
        }
    }

    /// The flange climbs when its contact reaches the tip: past the shift
    /// where the flange touches (its candidate as high as the tread's), and
    /// the climb raises the axle by the flange height, less the corner's
    /// drop from the crown at the flange's tip.
    #[test]
    fn the_climb_shift_lies_beyond_flange_contact() {
        let rail = RailProfile::sixty_kg();
        let t = wheel_table(&wheel(), &rail, (E_STAR, 0.3), 0.03, 1e-4).unwrap();
        let climb = t.header().climb_shift;
        let touch = (0..300)
            .map(|k| k as f64 * 1e-4)
            .find(|s| {
                let row = t.at(*s).unwrap();
                row.flange.is_some_and(|f| f.rise >= row.tread.rise)
            })
            .unwrap();
        assert!(touch > 0.005 && climb > touch, "{touch} {climb}");
        let rise = t.at(climb).unwrap().flange.unwrap().rise;
        assert!(rise > 0.5 * 0.028 && rise <= 0.028 + 1e-6, "{rise}");
    }

    /// A table too short for the flange's climb is refused by the core, by
    /// name: the wheel would otherwise leave the table before it derails.
    #[test]
    fn a_table_short_of_the_climb_is_refused() {
        let rail = RailProfile::sixty_kg();
        let e = wheel_table(&wheel(), &rail, (E_STAR, 0.3), 0.01, 1e-4).unwrap_err();
        assert!(
            matches!(
                e,
                TableError::Refused(railquake_core::contact::TableError {
                    field: railquake_core::contact::TableField::Reach,
                    ..
                })
            ),
            "{e}"
        );
    }

    /// Half-way between rows and within the climb (where each candidate
    /// follows one surface), the table's contact angle and rolling-radius
    /// difference r − r₀ agree with a direct search to 1e-6 of their
    /// values (floored at 1 % of their largest, where a relative error is
    /// meaningless): the f32 rows hold each value to 6e-8, and the
    /// branches' curvature over half a row adds less (measured 5e-8); the
    /// acceptance asks for 1 %.
    #[test]
    fn interpolation_stays_within_the_f32_rows() {
        let rail = RailProfile::sixty_kg();
        let material = (E_STAR, 0.3);
        let t = wheel_table(&wheel(), &rail, material, TABLE_REACH, TABLE_STEP).unwrap();
        let h = t.header();
        let mut pairs = Vec::new();
        let mut s = h.first_shift + 0.5 * h.step;
        while s < h.climb_shift - h.step {
            let (lo, hi) = (
                t.at(s - 0.5 * h.step).unwrap(),
                t.at(s + 0.5 * h.step).unwrap(),
            );
            let direct = row_at(&wheel(), &rail, s, h.centre_height, material).unwrap();
            let row = t.at(s).unwrap();
            if s.abs() < h.climb_shift - h.step
                && lo.flange.is_some() == hi.flange.is_some()
                && direct.flange.is_some() == lo.flange.is_some()
            {
                pairs.push((row.tread, direct.tread));
                pairs.extend(row.flange.zip(direct.flange));
            }
            s += h.step;
        }
        let largest = |f: &dyn Fn(&Candidate) -> f64| {
            pairs.iter().map(|(_, d)| f(d).abs()).fold(0.0, f64::max)
        };
        let angle = |c: &Candidate| c.angle;
        let radius = |c: &Candidate| c.radius - h.centre_radius;
        for (name, f) in [
            ("angle", &angle as &dyn Fn(&Candidate) -> f64),
            ("r - r0", &radius),
        ] {
            let floor = 0.01 * largest(f);
            let worst = pairs
                .iter()
                .map(|(a, d)| (f(a) - f(d)).abs() / f(d).abs().max(floor))
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-6,
                "{name}: {worst:e} over {} candidates",
                pairs.len()
            );
        }
    }

    /// The f32 rows against the f64 geometry at the rows themselves: rise
    /// and r − r₀ (each within ±30 mm) to half an f32 ulp of 30 mm,
    /// 1.8e-9 m; the other values to half an ulp relative, 2⁻²⁴ = 6e-8.
    /// At a static interference of some 8e-5 m the rise's error moves the
    /// normal force by 1.5 × 1.8e-9 / 8e-5 = 3e-5 of itself.
    #[test]
    fn the_f32_rows_hold_the_geometry_to_half_an_ulp() {
        let rail = RailProfile::sixty_kg();
        let material = (E_STAR, 0.3);
        let t = wheel_table(&wheel(), &rail, material, TABLE_REACH, 2e-4).unwrap();
        let h = t.header();
        let half_ulp = 0.5f64.powi(24);
        for k in 0..h.rows {
            let s = h.first_shift + h.step * k as f64;
            let (stored, exact) = (
                t.at(s).unwrap(),
                row_at(&wheel(), &rail, s, h.centre_height, material).unwrap(),
            );
            for (a, e) in [(stored.tread, exact.tread)]
                .into_iter()
                .chain(stored.flange.zip(exact.flange))
            {
                assert!(
                    (a.rise - e.rise).abs() <= 0.03 * half_ulp,
                    "{s}: {a:?} {e:?}"
                );
                assert!(
                    (a.radius - e.radius).abs() <= 0.03 * half_ulp + 1e-15,
                    "{s}"
                );
                let relative = |x: f64, y: f64| (x - y).abs() <= y.abs() * half_ulp * (1.0 + 1e-9);
                assert!(
                    relative(a.angle, e.angle) && relative(a.stiffness, e.stiffness),
                    "{s}"
                );
                assert!(
                    relative(a.area_unit, e.area_unit) && relative(a.kalker[2], e.kalker[2]),
                    "{s}"
                );
            }
        }
    }
}
