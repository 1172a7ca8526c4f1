//! PNG charts with plotters' bitmap backend and the embedded font ([`crate::font`]), so
//! no system fonts are needed.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::error::Error;
use crate::files::write_atomic;
use crate::font::register as register_font;

/// The per-policy figures' page size (px).
pub(crate) const PNG_W: u32 = 1500;
pub(crate) const PNG_H: u32 = 520;

/// Writes a figure's text file (CSV, JSON) atomically and lists it in `files`.
pub(crate) fn write_text(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> Result<(), Error> {
    write_atomic(path, text.as_bytes())?;
    files.push(path.to_path_buf());
    Ok(())
}

/// One series of a chart: a line (with an optional ± band) or points.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Half-width of a shaded band around each point (same length as `points`).
    pub spread: Option<Vec<f64>>,
    /// Draw markers only.
    pub scatter: bool,
}

/// One panel of a figure.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Draw the y = x line (commanded against achieved).
    pub diagonal: bool,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

/// Decimal places an axis label keeps at most; the key points plotters picks are round
/// numbers, so more than this is floating-point noise (0.30000000000000004).
const TICK_DECIMALS: usize = 6;

/// An axis label with no trailing zeros: 50 for 50.0, 0.25, 0.3 for 0.30000000000000004.
fn tick_label(v: f64) -> String {
    crate::report::decimal(v, TICK_DECIMALS)
}

fn draw_err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |e| Error::invalid(path.display().to_string(), format!("cannot draw: {e}"))
}

/// The series legend, the same on every chart.
macro_rules! legend {
    ($chart:expr, $err:expr) => {
        $chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font((crate::font::FAMILY, 15))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| $err(e.to_string()))?
    };
}

/// Draws into a temporary file beside `path`, then renames it into place.
fn save_via_tmp(path: &Path, draw: impl FnOnce(&Path) -> Result<(), Error>) -> Result<(), Error> {
    let tmp = path.with_extension("tmp.png");
    draw(&tmp)?;
    std::fs::rename(&tmp, path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: "cannot rename plot into place".into(),
        source: e,
    })
}

/// Draws `panels` side by side into a PNG of `width` × `height` pixels (through a temporary
/// file, renamed into place).
pub fn save_png(path: &Path, panels: &[Panel], width: u32, height: u32) -> Result<(), Error> {
    save_via_tmp(path, |tmp| draw(tmp, panels, width, height))
}

fn draw(path: &Path, panels: &[Panel], width: u32, height: u32) -> Result<(), Error> {
    register_font();
    let err = draw_err(path);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let xs = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0));
        let (x0, x1) = range(xs);
        let ys = panel.series.iter().flat_map(|s| {
            let sp = s.spread.clone().unwrap_or_default();
            s.points.iter().enumerate().flat_map(move |(i, p)| {
                let d = sp.get(i).copied().unwrap_or(0.0);
                [p.1 - d, p.1 + d]
            })
        });
        let (mut y0, mut y1) = range(ys);
        if panel.diagonal {
            y0 = y0.min(x0);
            y1 = y1.max(x1);
        }
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (crate::font::FAMILY, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_label_formatter(&|x: &f64| tick_label(*x))
            .y_label_formatter(&|y: &f64| tick_label(*y))
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style((crate::font::FAMILY, 15))
            .axis_desc_style((crate::font::FAMILY, 17))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        if panel.diagonal {
            let lo = x0.max(y0);
            let hi = x1.min(y1);
            chart
                .draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.mix(0.4)))
                .map_err(|e| err(e.to_string()))?
                .label("commanded = achieved")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.4)));
        }
        for (k, s) in panel.series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            if let Some(sp) = &s.spread {
                let upper = s.points.iter().zip(sp).map(|(p, d)| (p.0, p.1 + d));
                let lower = s.points.iter().zip(sp).rev().map(|(p, d)| (p.0, p.1 - d));
                let poly: Vec<(f64, f64)> = upper.chain(lower).collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))
                    .map_err(|e| err(e.to_string()))?;
            }
            let drawn = if s.scatter {
                chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
            } else {
                chart.draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
            };
            drawn
                .map_err(|e| err(e.to_string()))?
                .label(&s.name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(3)));
        }
        legend!(chart, err);
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// A bar chart panel: one bar per category, its series stacked (the paper's Fig. 3 counts).
#[derive(Clone, Debug, Default)]
pub struct Bars {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    /// Stacked bottom to top in this order.
    pub series: Vec<BarSeries>,
}

/// One segment of each category's bar, in one colour.
#[derive(Clone, Debug, Default)]
pub struct BarSeries {
    pub name: String,
    pub rgb: (u8, u8, u8),
    pub values: Vec<f64>,
}

/// Draws `panels` side by side, on one y scale, into a PNG (through a temporary file,
/// renamed into place).
pub fn save_bars_png(path: &Path, panels: &[Bars], width: u32, height: u32) -> Result<(), Error> {
    save_via_tmp(path, |tmp| draw_bars(tmp, panels, width, height))
}

fn draw_bars(path: &Path, panels: &[Bars], width: u32, height: u32) -> Result<(), Error> {
    register_font();
    let err = draw_err(path);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    // The tallest stack of any panel sets the common scale.
    let top = panels
        .iter()
        .flat_map(|b| {
            (0..b.categories.len()).map(|i| {
                b.series
                    .iter()
                    .map(|s| s.values.get(i).copied().unwrap_or(0.0))
                    .sum::<f64>()
            })
        })
        .fold(1.0f64, f64::max)
        .ceil();
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (bars, area) in panels.iter().zip(areas.iter()) {
        let n = bars.categories.len().max(1);
        let cats = bars.categories.clone();
        let mut chart = ChartBuilder::on(area)
            .caption(&bars.title, (crate::font::FAMILY, 20))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(60)
            // Headroom above the tallest bar for the legend.
            .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0.0f64..(top * 1.6))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE)
            .x_labels(n)
            .y_labels((top as usize + 1).min(11))
            .y_label_formatter(&|y: &f64| format!("{y:.0}"))
            .x_label_formatter(&|x: &f64| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    cats.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(&bars.y_label)
            .label_style((crate::font::FAMILY, 16))
            .axis_desc_style((crate::font::FAMILY, 17))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let mut base = vec![0.0f64; n];
        for bs in &bars.series {
            let c = RGBColor(bs.rgb.0, bs.rgb.1, bs.rgb.2);
            let rects: Vec<Rectangle<(f64, f64)>> = bs
                .values
                .iter()
                .enumerate()
                .filter(|&(i, &v)| i < n && v > 0.0)
                .map(|(i, &v)| {
                    let (x0, y0) = (i as f64 - 0.35, base[i]);
                    base[i] += v;
                    Rectangle::new([(x0, y0), (x0 + 0.7, base[i])], c.filled())
                })
                .collect();
            chart
                .draw_series(rects)
                .map_err(|e| err(e.to_string()))?
                .label(&bs.name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled()));
        }
        legend!(chart, err);
    }
    root.present().map_err(|e| err(e.to_string()))
}
