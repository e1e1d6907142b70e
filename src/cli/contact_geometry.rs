//! `railquake contact-geometry`: the contact-geometry table of a parametric
//! wheel on a 60 kg/m-like rail head against the wheelset's lateral
//! displacement, as CSV and a plot.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use railquake_rom::contact::geometry::{WheelContact, WheelsetContact};
use railquake_rom::contact::profile::{RailProfile, WheelProfile};

use crate::plot::{Figure, Mark, Panel, Series, PALETTE};

/// Arguments of `contact-geometry`.
#[derive(clap::Args, Debug)]
pub struct ContactGeometryArgs {
    /// Wheel radius at the tape circle [m].
    #[arg(long, default_value_t = 0.43)]
    pub radius: f64,
    /// Tread conicity λ.
    #[arg(long, default_value_t = 0.05)]
    pub conicity: f64,
    /// Distance from the tape circle to the flange root [m].
    #[arg(long, default_value_t = 0.045)]
    pub flange_offset: f64,
    /// Flange flank angle [deg].
    #[arg(long, default_value_t = 70.0)]
    pub flange_angle_deg: f64,
    /// Flange height [m].
    #[arg(long, default_value_t = 0.028)]
    pub flange_height: f64,
    /// Largest lateral displacement of the table [m].
    #[arg(long, default_value_t = 0.012)]
    pub y_max: f64,
    /// Rows of the table.
    #[arg(long, default_value_t = 481)]
    pub rows: usize,
    /// Output directory.
    #[arg(long, default_value = "out/contact-geometry")]
    pub out: PathBuf,
}

/// Writes contact_geometry.csv and contact_geometry.png and prints the
/// equivalent conicity and the flange clearance.
/// contact_geometry.csv: one row per lateral displacement where both
/// wheels bear.
fn table_csv(table: &[WheelsetContact]) -> String {
    let mut csv = String::from(
        "y_m,r_left_m,r_right_m,delta_r_m,angle_left_rad,angle_right_rad,x_left_m,x_right_m,points_left,points_right\n",
    );
    for row in table {
        let (Some(l), Some(r)) = (row.left.bearing(), row.right.bearing()) else {
            continue;
        };
        let tread = |w: &WheelContact| w.points.first().map_or(f64::NAN, |p| p.rolling_radius);
        let _ = writeln!(
            csv,
            "{:.6e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{}",
            row.y,
            tread(&row.left),
            tread(&row.right),
            row.radius_difference().unwrap_or(f64::NAN),
            l.angle,
            r.angle,
            l.x,
            r.x,
            row.left.points.len(),
            row.right.points.len()
        );
    }
    csv
}

/// contact_geometry.png: the rolling-radius difference (against the
/// cone's 2λy), the contact angles and the contact positions on the rail
/// heads, against the lateral displacement.
fn figure(table: &[WheelsetContact], conicity: f64) -> Figure {
    let mm = |v: f64| 1e3 * v;
    let series = |f: &dyn Fn(&WheelsetContact) -> Option<f64>| -> Vec<(f64, f64)> {
        table
            .iter()
            .filter_map(|r| Some((mm(r.y), f(r)?)))
            .collect()
    };
    let dr = series(&|r| r.radius_difference().map(mm));
    let linear: Vec<(f64, f64)> = dr.iter().map(|p| (p.0, 2.0 * conicity * p.0)).collect();
    let deg = |w: &WheelContact| w.bearing().map(|p| p.angle.to_degrees());
    let pos = |w: &WheelContact| w.bearing().map(|p| mm(p.x));
    Figure::new(vec![
        Panel {
            title: "Rolling-radius difference".into(),
            x_label: "lateral displacement y [mm] (to the left)".into(),
            y_label: "r_L − r_R [mm]".into(),
            series: vec![
                Series::new("computed", dr, PALETTE[0], Mark::Line),
                Series::new("2λy (cone)", linear, PALETTE[5], Mark::Dashed),
            ],
            ..Panel::default()
        },
        Panel {
            title: "Contact angle of the bearing point".into(),
            x_label: "lateral displacement y [mm] (to the left)".into(),
            y_label: "γ [°]".into(),
            series: vec![
                Series::new(
                    "left wheel",
                    series(&|r| deg(&r.left)),
                    PALETTE[0],
                    Mark::Line,
                ),
                Series::new(
                    "right wheel",
                    series(&|r| deg(&r.right)),
                    PALETTE[1],
                    Mark::Line,
                ),
            ],
            ..Panel::default()
        },
        Panel {
            title: "Contact position on the rail head (from the crown, outwards)".into(),
            x_label: "lateral displacement y [mm] (to the left)".into(),
            y_label: "x [mm]".into(),
            series: vec![
                Series::new(
                    "left rail",
                    series(&|r| pos(&r.left)),
                    PALETTE[0],
                    Mark::Line,
                ),
                Series::new(
                    "right rail",
                    series(&|r| pos(&r.right)),
                    PALETTE[1],
                    Mark::Line,
                ),
            ],
            ..Panel::default()
        },
    ])
}

pub fn run(args: &ContactGeometryArgs) -> anyhow::Result<()> {
    let wheel = WheelProfile::new(
        args.radius,
        args.conicity,
        args.flange_offset,
        args.flange_angle_deg.to_radians(),
        args.flange_height,
    )?;
    let rail = RailProfile::sixty_kg();
    anyhow::ensure!(
        args.y_max > 0.0 && args.y_max < 0.03 && args.rows >= 2,
        "--y-max {} must be in (0, 0.03) m and --rows {} at least 2",
        args.y_max,
        args.rows
    );
    let table = WheelsetContact::table(&wheel, &rail, args.y_max, args.rows)
        .context("the centred wheelset misses the rail head")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let csv_path = args.out.join("contact_geometry.csv");
    std::fs::write(&csv_path, table_csv(&table))
        .with_context(|| format!("cannot write {}", csv_path.display()))?;
    // The flange clearance: the smallest displacement at which a wheel bears
    // on its flank (the flank's contact angle is well above any tread's).
    let on_flange = |w: &WheelContact| {
        w.bearing()
            .is_some_and(|p| p.angle > 0.5 * wheel.flange_angle)
    };
    let clearance = table
        .iter()
        .filter(|row| row.y >= 0.0 && on_flange(&row.left))
        .map(|row| row.y)
        .next();
    let mm = |v: f64| 1e3 * v;
    let png = args.out.join("contact_geometry.png");
    figure(&table, wheel.conicity).save(&png)?;
    println!(
        "wheel r0 {} m, cone λ {}, flange {}° × {} mm at {} mm; rail head R{} mm crown, R{} mm gauge corner",
        wheel.radius,
        wheel.conicity,
        args.flange_angle_deg,
        mm(wheel.flange_height),
        mm(wheel.flange_offset),
        mm(rail.crown_radius),
        mm(rail.corner_radius)
    );
    match clearance {
        Some(y) => println!("flange contact from y = {:.2} mm", mm(y)),
        None => println!("no flange contact within ±{:.1} mm", mm(args.y_max)),
    }
    println!("wrote {} and {}", csv_path.display(), png.display());
    Ok(())
}
