//! stride.csv and stride.png of `eval --out`: per speed of the forward grid, how often the
//! feet land and what the RG did (the paper's Fig. 2: stride frequency and length rising
//! with the commanded speed), from the tracking figure's episodes at that speed (every
//! repeat pooled). The measures are [`crate::stride`]'s.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::episode::{FigureEpisode, Trace};
use super::gait::{PairAgreement, Pattern};
use super::protocol::GRID_VX;
use crate::config::Config;
use crate::error::Error;
use crate::plot::{PNG_H, PNG_W, Panel, Series, save_png, write_text};
use crate::stride::{StrideMeasures, StrideSums};

/// One row of stride.csv: a commanded forward speed.
#[derive(Clone, Debug, Serialize)]
pub struct StrideRow {
    pub commanded_vx: f32,
    /// Mean forward speed over the repeats (m/s).
    pub achieved_vx: f64,
    /// The RG's mean frequency with an RG, the footfall frequency without (Hz): the
    /// column's meaning before the footfall and RG columns existed.
    pub stride_frequency_hz: f64,
    /// Achieved speed / stride frequency (m).
    pub stride_length_m: f64,
    pub measures: StrideMeasures,
    /// [`PairAgreement::pattern`] of the pooled contacts.
    pub pattern: Pattern,
}

/// One stride.csv column: its name and how a row's field is written.
type Column = (&'static str, fn(&StrideRow) -> String);

/// stride.csv's columns in order, declared once (the header and each row come from it).
/// Names are fixed for other tools; an empty field is a measure that does not apply (no
/// RG) or could not be had (NaN).
const COLUMNS: [Column; 15] = [
    ("commanded_vx", |r| r.commanded_vx.to_string()),
    ("achieved_vx", |r| fixed(r.achieved_vx)),
    ("stride_frequency_hz", |r| fixed(r.stride_frequency_hz)),
    ("stride_length_m", |r| fixed(r.stride_length_m)),
    ("footfall_frequency_hz", |r| {
        opt(r.measures.footfall_frequency_hz)
    }),
    ("rg_frequency_hz", |r| opt(r.measures.rg_frequency_hz)),
    ("rg_frequency_stance_hz", |r| {
        opt(r.measures.rg_frequency_stance_hz)
    }),
    ("rg_frequency_swing_hz", |r| {
        opt(r.measures.rg_frequency_swing_hz)
    }),
    ("rg_bound_share", |r| opt(r.measures.rg_bound_share)),
    ("touchdowns_per_rg_cycle", |r| {
        opt(r.measures.touchdowns_per_rg_cycle)
    }),
    ("rg_agreement", |r| opt(r.measures.rg_agreement)),
    ("pattern", |r| r.pattern.name().to_string()),
    ("duty_factor", |r| opt(r.measures.duty_factor)),
    ("swing_share", |r| opt(r.measures.swing_share)),
    ("flight_share", |r| opt(r.measures.flight_share)),
];

fn fixed(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        String::new()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), fixed)
}

/// The measures of `traces` (one episode each) of a policy trained with `cfg`.
pub fn measures(traces: &[&Trace], cfg: &Config) -> StrideMeasures {
    let has_rg = cfg.env.mode.has_rg();
    let range = [cfg.env.f_min_hz as f32, cfg.env.f_max_hz as f32];
    let mut sums = StrideSums::new(cfg.env.policy_dt_s, range);
    for tr in traces {
        for (k, c) in tr.contacts.iter().enumerate() {
            let rg = has_rg.then(|| (&tr.rg_phase[k], &tr.rg_freq_hz[k]));
            sums.push(Some(c), rg);
        }
        sums.end_stretch();
    }
    sums.measures()
}

/// The rows of stride.csv from the tracking figure's forward-speed episodes.
pub fn rows(results: &[FigureEpisode], cfg: &Config) -> Vec<StrideRow> {
    GRID_VX
        .iter()
        .filter_map(|&c| {
            let eps: Vec<&FigureEpisode> =
                results.iter().filter(|r| r.0 == 0 && r.1 == c).collect();
            if eps.is_empty() {
                return None;
            }
            let traces: Vec<&Trace> = eps.iter().map(|r| &r.4).collect();
            let achieved = eps.iter().map(|r| r.3).sum::<f64>() / eps.len() as f64;
            let m = measures(&traces, cfg);
            let f = m
                .rg_frequency_hz
                .or(m.footfall_frequency_hz)
                .unwrap_or(f64::NAN);
            let contacts: Vec<_> = traces
                .iter()
                .flat_map(|t| t.contacts.iter().copied())
                .collect();
            Some(StrideRow {
                commanded_vx: c,
                achieved_vx: achieved,
                stride_frequency_hz: f,
                stride_length_m: if f > 1e-6 { achieved / f } else { 0.0 },
                measures: m,
                pattern: PairAgreement::of(&contacts).pattern(),
            })
        })
        .collect()
}

/// The CSV text of `rows`.
pub fn csv(rows: &[StrideRow]) -> String {
    let names: Vec<&str> = COLUMNS.iter().map(|c| c.0).collect();
    let mut text = names.join(",") + "\n";
    for r in rows {
        let fields: Vec<String> = COLUMNS.iter().map(|c| (c.1)(r)).collect();
        let _ = writeln!(text, "{}", fields.join(","));
    }
    text
}

/// Writes stride.csv and stride.png into `out`; returns the rows.
pub fn write(
    results: &[FigureEpisode],
    cfg: &Config,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<StrideRow>, Error> {
    let stride = rows(results, cfg);
    write_text(&out.join("stride.csv"), &csv(&stride), files)?;
    let line = |name: &str, y: fn(&StrideMeasures) -> Option<f64>| Series {
        name: name.into(),
        points: stride
            .iter()
            .filter_map(|s| Some((s.commanded_vx as f64, y(&s.measures)?)))
            .filter(|p| p.1.is_finite())
            .collect(),
        ..Default::default()
    };
    let mut freq = vec![line("footfalls per leg per second", |m| {
        m.footfall_frequency_hz
    })];
    if cfg.env.mode.has_rg() {
        freq.push(line("RG, mean", |m| m.rg_frequency_hz));
        freq.push(line("RG in stance", |m| m.rg_frequency_stance_hz));
        freq.push(line("RG in swing", |m| m.rg_frequency_swing_hz));
    }
    let png = out.join("stride.png");
    save_png(
        &png,
        &[
            Panel {
                title: format!(
                    "footfall and RG frequency (RG map {}–{} Hz)",
                    crate::report::decimal(cfg.env.f_min_hz, 2),
                    crate::report::decimal(cfg.env.f_max_hz, 2)
                ),
                x_label: "commanded vx (m/s)".into(),
                y_label: "frequency (Hz)".into(),
                series: freq,
                diagonal: false,
            },
            Panel {
                title: "stride length (achieved speed / stride frequency)".into(),
                x_label: "commanded vx (m/s)".into(),
                y_label: "length (m)".into(),
                series: vec![Series {
                    name: "stride length".into(),
                    points: stride
                        .iter()
                        .map(|s| (s.commanded_vx as f64, s.stride_length_m))
                        .collect(),
                    ..Default::default()
                }],
                diagonal: false,
            },
        ],
        PNG_W * 2 / 3,
        PNG_H,
    )?;
    files.push(png);
    Ok(stride)
}
