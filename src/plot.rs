//! PNG line and scatter plots with no system dependency: shapes and the
//! built-in 6×10 bitmap font of `embedded-graphics` drawn into an RGB buffer,
//! encoded with `png`. A figure is a column of panels sharing its width.

use std::path::Path;

use anyhow::Context;
use embedded_graphics::mono_font::ascii::FONT_6X10;
use embedded_graphics::mono_font::MonoTextStyle;
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::primitives::{Circle, Line, PrimitiveStyle, Rectangle};
use embedded_graphics::text::{Alignment, Text};

/// Colours for successive series.
pub const PALETTE: [[u8; 3]; 6] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [120, 120, 120],
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Joined points.
    Line,
    /// A dashed line (limits, references).
    Dashed,
    /// Unjoined dots.
    Dots,
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// RGB colour.
    pub color: [u8; 3],
    /// Drawing style.
    pub mark: Mark,
}

impl Series {
    /// A series.
    pub fn new(label: &str, points: Vec<(f64, f64)>, color: [u8; 3], mark: Mark) -> Self {
        Self {
            label: label.to_string(),
            points,
            color,
            mark,
        }
    }
}

/// One panel: axes, title, series.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label (written above the axis).
    pub y_label: String,
    /// The data.
    pub series: Vec<Series>,
    /// Legend preferably in the top-left corner instead of the top-right
    /// (the other corner is taken if data lie under it).
    pub legend_left: bool,
}

/// A column of panels.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Width in pixels.
    pub width: u32,
    /// Height of each panel in pixels.
    pub panel_height: u32,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

struct Canvas {
    w: u32,
    h: u32,
    px: Vec<u8>,
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(self.w, self.h)
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = core::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        for Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < self.w && (p.y as u32) < self.h {
                let i = 3 * (p.y as usize * self.w as usize + p.x as usize);
                self.px[i..i + 3].copy_from_slice(&[c.r(), c.g(), c.b()]);
            }
        }
        Ok(())
    }
}

fn rgb(c: [u8; 3]) -> Rgb888 {
    Rgb888::new(c[0], c[1], c[2])
}

/// Ticks at 1, 2 or 5 × 10^k covering [lo, hi], about `target` of them.
fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let raw = span / target as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    ((first..=last).map(|k| k as f64 * step).collect(), step)
}

fn tick_label(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if v.abs() < 1e-3 || v.abs() >= 1e5 {
        return format!("{v:.1e}");
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// Data range with 5 % padding (a flat series gets a unit range).
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-300 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

impl Figure {
    /// A figure of `panels` at 900 px wide, 320 px per panel.
    pub fn new(panels: Vec<Panel>) -> Self {
        Self {
            width: 900,
            panel_height: 320,
            panels,
        }
    }

    /// Draws and writes the PNG.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        let h = self.panel_height * self.panels.len().max(1) as u32;
        let mut c = Canvas {
            w: self.width,
            h,
            px: vec![255; (3 * self.width * h) as usize],
        };
        for (i, p) in self.panels.iter().enumerate() {
            self.draw_panel(&mut c, p, i as i32 * self.panel_height as i32);
        }
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), c.w, c.h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .with_context(|| format!("cannot write {}", path.display()))?;
        writer
            .write_image_data(&c.px)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }

    fn draw_panel(&self, c: &mut Canvas, p: &Panel, top: i32) {
        let black = Rgb888::BLACK;
        let grey = Rgb888::new(225, 225, 225);
        let font = MonoTextStyle::new(&FONT_6X10, black);
        let (left, right) = (70, self.width as i32 - 20);
        let (y_top, y_bottom) = (top + 40, top + self.panel_height as i32 - 40);
        let (x_lo, x_hi) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
        let (y_lo, mut y_hi) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)));
        let sx = |x: f64| left + ((x - x_lo) / (x_hi - x_lo) * f64::from(right - left)) as i32;
        // The legend goes in the preferred top corner, or the other one if
        // data lie under it there; if both are taken, the y range grows until
        // the data pass below it.
        let rows = p.series.iter().filter(|s| !s.label.is_empty()).count() as i32;
        let legend_w = p.series.iter().map(|s| s.label.len()).max().unwrap_or(0) as i32 * 6 + 30;
        let legend_bottom = y_top + 12 + 13 * rows;
        let corner_x = |left_side: bool| {
            if left_side {
                left + 8
            } else {
                right - legend_w - 8
            }
        };
        let covered = |left_side: bool, y_hi: f64| {
            let x0 = corner_x(left_side);
            let sy = |y: f64| {
                y_bottom - ((y - y_lo) / (y_hi - y_lo) * f64::from(y_bottom - y_top)) as i32
            };
            let inside = |x: f64, y: f64| {
                let (px, py) = (sx(x), sy(y));
                px >= x0 && px <= x0 + legend_w && py <= legend_bottom
            };
            p.series.iter().any(|s| {
                let joined = s.mark != Mark::Dots;
                s.points.iter().any(|q| inside(q.0, q.1))
                    || (joined
                        && s.points.windows(2).any(|w| {
                            (1..16).any(|k| {
                                let f = f64::from(k) / 16.0;
                                inside(
                                    w[0].0 + f * (w[1].0 - w[0].0),
                                    w[0].1 + f * (w[1].1 - w[0].1),
                                )
                            })
                        }))
            })
        };
        let legend_left = if !covered(p.legend_left, y_hi) || covered(!p.legend_left, y_hi) {
            p.legend_left
        } else {
            !p.legend_left
        };
        if rows > 0 && covered(legend_left, y_hi) && legend_bottom < y_bottom - 20 {
            let y_max = p
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1))
                .filter(|v| v.is_finite())
                .fold(y_lo, f64::max);
            y_hi = y_lo
                + (y_max - y_lo) * f64::from(y_bottom - y_top)
                    / f64::from(y_bottom - legend_bottom - 4);
        }
        let sy =
            |y: f64| y_bottom - ((y - y_lo) / (y_hi - y_lo) * f64::from(y_bottom - y_top)) as i32;
        let thin = |col| PrimitiveStyle::with_stroke(col, 1);
        let (xt, xs) = nice_ticks(x_lo, x_hi, 8);
        for x in xt {
            let px = sx(x);
            let _ = Line::new(Point::new(px, y_top), Point::new(px, y_bottom))
                .into_styled(thin(grey))
                .draw(c);
            let _ = Text::with_alignment(
                &tick_label(x, xs),
                Point::new(px, y_bottom + 14),
                font,
                Alignment::Center,
            )
            .draw(c);
        }
        let (yt, ys) = nice_ticks(y_lo, y_hi, 6);
        for y in yt {
            let py = sy(y);
            let _ = Line::new(Point::new(left, py), Point::new(right, py))
                .into_styled(thin(grey))
                .draw(c);
            let _ = Text::with_alignment(
                &tick_label(y, ys),
                Point::new(left - 4, py + 3),
                font,
                Alignment::Right,
            )
            .draw(c);
        }
        let _ = Rectangle::with_corners(Point::new(left, y_top), Point::new(right, y_bottom))
            .into_styled(thin(black))
            .draw(c);
        let _ = Text::with_alignment(
            &p.title,
            Point::new((left + right) / 2, top + 16),
            font,
            Alignment::Center,
        )
        .draw(c);
        let _ = Text::new(&p.y_label, Point::new(left, y_top - 6), font).draw(c);
        let _ = Text::with_alignment(
            &p.x_label,
            Point::new((left + right) / 2, y_bottom + 30),
            font,
            Alignment::Center,
        )
        .draw(c);
        for s in &p.series {
            let col = rgb(s.color);
            let pts: Vec<Point> = s
                .points
                .iter()
                .filter(|q| q.0.is_finite() && q.1.is_finite())
                .map(|q| Point::new(sx(q.0), sy(q.1)))
                .collect();
            match s.mark {
                Mark::Dots => {
                    for q in &pts {
                        let _ = Circle::with_center(*q, 5)
                            .into_styled(PrimitiveStyle::with_fill(col))
                            .draw(c);
                    }
                }
                Mark::Line | Mark::Dashed => {
                    for (k, w) in pts.windows(2).enumerate() {
                        if s.mark == Mark::Dashed && k % 2 == 1 && pts.len() > 2 {
                            continue;
                        }
                        let _ = Line::new(w[0], w[1])
                            .into_styled(PrimitiveStyle::with_stroke(col, 2))
                            .draw(c);
                    }
                }
            }
        }
        // Legend, in the corner chosen above.
        let width = legend_w;
        let x0 = corner_x(legend_left);
        for (k, s) in p.series.iter().filter(|s| !s.label.is_empty()).enumerate() {
            let y = y_top + 12 + 13 * k as i32;
            let _ = Rectangle::new(Point::new(x0, y - 8), Size::new(width as u32, 13))
                .into_styled(PrimitiveStyle::with_fill(Rgb888::WHITE))
                .draw(c);
            let _ = Line::new(Point::new(x0 + 2, y - 3), Point::new(x0 + 20, y - 3))
                .into_styled(PrimitiveStyle::with_stroke(rgb(s.color), 3))
                .draw(c);
            let _ = Text::new(&s.label, Point::new(x0 + 26, y), font).draw(c);
        }
    }
}

/// A dashed horizontal line across the x range of `of` (a limit).
pub fn limit_line(label: &str, y: f64, of: &[(f64, f64)], color: [u8; 3]) -> Series {
    let (lo, hi) = of
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
            (a.min(q.0), b.max(q.0))
        });
    let n = 40;
    let points = (0..=n)
        .map(|k| (lo + (hi - lo) * k as f64 / n as f64, y))
        .collect();
    Series::new(label, points, color, Mark::Dashed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        // 0.74 / 6 = 0.123 rounds up to the step 0.2: ticks 0.2 … 0.8.
        let (t, step) = nice_ticks(0.13, 0.87, 6);
        assert_eq!(step, 0.2);
        assert_eq!(t.len(), 4);
        assert!((t[0] - 0.2).abs() < 1e-12 && (t[t.len() - 1] - 0.8).abs() < 1e-12);
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
    }

    /// A figure writes a PNG that decodes to the stated size.
    #[test]
    fn a_figure_writes_a_decodable_png() {
        let dir = std::env::temp_dir().join(format!("railquake-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.png");
        let pts: Vec<(f64, f64)> = (0..100)
            .map(|k| (k as f64, (k as f64 / 10.0).sin()))
            .collect();
        let lim = limit_line("limit", 0.8, &pts, PALETTE[1]);
        Figure::new(vec![Panel {
            title: "sine".into(),
            x_label: "t [s]".into(),
            y_label: "D".into(),
            series: vec![Series::new("D", pts, PALETTE[0], Mark::Line), lim],
            legend_left: false,
        }])
        .save(&path)
        .unwrap();
        let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
        let reader = decoder.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), (900, 320));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
