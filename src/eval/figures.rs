//! The paper's figures as CSV + PNG: command tracking (Fig. 5), gait verdict (Fig. 3), foot
//! trajectory and RG phase (Fig. 2), stride frequency and length, and learning curves over
//! runs (Fig. 4).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::gait::{self, GaitReport, LegStance};
use super::plot::{Panel, Series, save_png};
use super::{EvalSetup, Trace, run_episode_traced};
use crate::config::{Config, TerrainKind};
use crate::error::Error;
use crate::files::write_atomic;
use crate::policy::Policy;
use crate::robot::RobotModel;

/// Command grids of the tracking figure (the other two commands 0).
pub const GRID_VX: [f32; 8] = [0.3, 0.55, 0.8, 1.05, 1.3, 1.55, 1.8, 2.0];
pub const GRID_VY: [f32; 9] = [-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0];
pub const GRID_WZ: [f32; 9] = [-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0];
/// Repeats per command (different initial RG phases and streams).
pub const REPEATS: usize = 5;
/// Episode length and scored window of the figure episodes (s).
pub const EPISODE_S: f64 = 6.0;
pub const SCORE_FROM_S: f64 = 1.0;
/// The gait verdict and foot plot come from an episode at this forward speed (m/s).
pub const GAIT_VX: f32 = 1.0;
/// Foot-trajectory sampling period (s) and span (s) of Fig. 2.
pub const FOOT_SAMPLE_S: f64 = 0.05;
pub const FOOT_SPAN_S: f64 = 2.0;
/// The right rear foot (legs FR, FL, RR, RL).
pub const FOOT_LEG: usize = 2;
const PNG_W: u32 = 1500;
const PNG_H: u32 = 520;

/// Commanded against achieved, per axis.
#[derive(Clone, Debug, Serialize)]
pub struct AxisTracking {
    pub axis: &'static str,
    pub commanded: Vec<f32>,
    pub achieved_mean: Vec<f64>,
    pub achieved_std: Vec<f64>,
    /// Mean |commanded − achieved| over the grid and repeats.
    pub mean_abs_error: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct StrideRow {
    pub commanded_vx: f32,
    pub achieved_vx: f64,
    pub stride_frequency_hz: f64,
    pub stride_length_m: f64,
}

/// What `rhyloc eval --checkpoint FILE --out DIR` measured.
#[derive(Clone, Debug, Serialize)]
pub struct PolicyFigures {
    pub tracking: Vec<AxisTracking>,
    pub gait: GaitReport,
    /// Per leg: foot slide while in contact, contact against RG stance (the same episode).
    pub stance: Vec<LegStance>,
    pub stride: Vec<StrideRow>,
    pub files: Vec<PathBuf>,
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    (m, var.sqrt())
}

fn setup(seed: u64) -> EvalSetup {
    EvalSetup {
        terrain: TerrainKind::Flat,
        pushes: false,
        episode_s: EPISODE_S,
        score_from_s: SCORE_FROM_S,
        seed,
    }
}

fn write_text(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> Result<(), Error> {
    write_atomic(path, text.as_bytes())?;
    files.push(path.to_path_buf());
    Ok(())
}

/// Stride frequency (Hz): the mean RG frequency over legs and time with an RG (the paper's
/// Fig. 2), else touchdowns per leg per second (chattering feet count).
fn stride_freq(tr: &Trace, has_rg: bool, dt_s: f64) -> f64 {
    if has_rg {
        let n = (tr.rg_freq_hz.len() * 4).max(1) as f64;
        return tr
            .rg_freq_hz
            .iter()
            .flatten()
            .map(|&f| f as f64)
            .sum::<f64>()
            / n;
    }
    let span_s = tr.contacts.len() as f64 * dt_s;
    if span_s <= 0.0 {
        return 0.0;
    }
    let touchdowns = tr
        .contacts
        .windows(2)
        .map(|w| (0..4).filter(|&l| !w[0][l] && w[1][l]).count())
        .sum::<usize>();
    touchdowns as f64 / 4.0 / span_s
}

/// The gait verdict's episode: 10 s on flat ground at v̂x = [`GAIT_VX`], its verdict and
/// trace (the same for `eval --out` and `eval --sweep`).
pub fn gait_episode(policy: &Policy, model: &RobotModel) -> (GaitReport, Trace) {
    let gait_setup = EvalSetup {
        episode_s: 10.0,
        ..setup(7)
    };
    let (_, tr) = run_episode_traced(policy, model, &gait_setup, [GAIT_VX, 0.0, 0.0], 999);
    (gait::classify(&tr.contacts, &tr.foot_height_m), tr)
}

/// Runs the figure episodes of one policy and writes every per-policy file into `out`.
pub fn policy_figures(
    policy: &Policy,
    model: &RobotModel,
    out: &Path,
    pool: &rayon::ThreadPool,
) -> Result<PolicyFigures, Error> {
    crate::files::create_out_dir(out)?;
    let cfg = &policy.config;
    let mut files = Vec::new();
    let axes: [(&'static str, &[f32], usize); 3] = [
        ("vx", &GRID_VX, 0),
        ("vy", &GRID_VY, 1),
        ("wz", &GRID_WZ, 2),
    ];
    let mut jobs: Vec<(usize, f32, usize)> = Vec::new();
    for (a, (_, grid, _)) in axes.iter().enumerate() {
        for &c in grid.iter() {
            for r in 0..REPEATS {
                jobs.push((a, c, r));
            }
        }
    }
    let st = setup(7);
    let results: Vec<(usize, f32, usize, f64, f64, Trace)> = pool.install(|| {
        jobs.par_iter()
            .enumerate()
            .map(|(i, &(a, c, r))| {
                let mut cmd = [0.0f32; 3];
                cmd[axes[a].2] = c;
                let (_, tr) = run_episode_traced(policy, model, &st, cmd, i as u64);
                let k = axes[a].2;
                let achieved = tr.vel_body.iter().map(|v| v[k] as f64).sum::<f64>()
                    / tr.vel_body.len().max(1) as f64;
                (
                    a,
                    c,
                    r,
                    achieved,
                    stride_freq(&tr, cfg.env.mode.has_rg(), cfg.env.policy_dt_s),
                    tr,
                )
            })
            .collect()
    });
    // Command tracking (Fig. 5).
    let mut csv = String::from("axis,commanded,repeat,achieved\n");
    let mut tracking = Vec::new();
    for (a, (name, grid, _)) in axes.iter().enumerate() {
        let (mut means, mut stds, mut errs) = (Vec::new(), Vec::new(), Vec::new());
        for &c in grid.iter() {
            let vals: Vec<f64> = results
                .iter()
                .filter(|r| r.0 == a && r.1 == c)
                .map(|r| {
                    let _ = writeln!(csv, "{name},{c},{},{:.5}", r.2, r.3);
                    r.3
                })
                .collect();
            errs.extend(vals.iter().map(|v| (v - c as f64).abs()));
            let (m, s) = mean_std(&vals);
            means.push(m);
            stds.push(s);
        }
        tracking.push(AxisTracking {
            axis: name,
            commanded: grid.to_vec(),
            achieved_mean: means,
            achieved_std: stds,
            mean_abs_error: mean_std(&errs).0,
        });
    }
    write_text(&out.join("command_tracking.csv"), &csv, &mut files)?;
    let units = [
        ("forward velocity", "m/s"),
        ("lateral velocity", "m/s"),
        ("yaw rate", "rad/s"),
    ];
    let panels: Vec<Panel> = tracking
        .iter()
        .zip(units)
        .map(|(t, (what, unit))| Panel {
            title: format!("{what}: mean error {:.3} {unit}", t.mean_abs_error),
            x_label: format!("commanded {} ({unit})", t.axis),
            y_label: format!("achieved {} ({unit})", t.axis),
            series: vec![Series {
                name: format!("achieved, mean ± std of {REPEATS}"),
                points: t
                    .commanded
                    .iter()
                    .zip(&t.achieved_mean)
                    .map(|(&c, &m)| (c as f64, m))
                    .collect(),
                spread: Some(t.achieved_std.clone()),
                scatter: false,
            }],
            diagonal: true,
        })
        .collect();
    let png = out.join("command_tracking.png");
    save_png(&png, &panels, PNG_W, PNG_H)?;
    files.push(png);

    // Gait verdict (Fig. 3) and foot trajectory (Fig. 2) from a longer episode at 1 m/s.
    let (g, tr) = gait_episode(policy, model);
    let no_phases = Vec::new();
    let phases = if cfg.env.mode.has_rg() {
        &tr.rg_phase
    } else {
        &no_phases
    };
    let stance = gait::stance_quality(&tr.contacts, &tr.foot_speed_xy_mps, phases);
    let json = serde_json::to_string_pretty(&g).expect("serialisable");
    write_text(&out.join("gait.json"), &json, &mut files)?;
    let mut gcsv = String::from(
        "leg,duty_factor,swing_clearance_m,touchdowns,stance_slip_mps,rg_agreement,verdict\n",
    );
    for (l, st) in g.legs.iter().zip(&stance) {
        let _ = writeln!(
            gcsv,
            "{},{:.4},{:.4},{},{:.4},{},{}",
            l.leg,
            l.duty_factor,
            l.swing_clearance_m,
            l.touchdowns,
            st.slip_mps,
            st.rg_agreement.map_or(String::new(), |a| format!("{a:.4}")),
            g.verdict.name()
        );
    }
    write_text(&out.join("gait.csv"), &gcsv, &mut files)?;
    let every = (FOOT_SAMPLE_S / cfg.env.policy_dt_s).round().max(1.0) as usize;
    let span = (FOOT_SPAN_S / cfg.env.policy_dt_s).round() as usize;
    let mut fcsv = String::from("t_s,foot_x_body_m,foot_z_body_m,rg_phase_rad,rg_stance,contact\n");
    let has_rg = cfg.env.mode.has_rg();
    let (mut traj, mut phase, mut height) = (Vec::new(), Vec::new(), Vec::new());
    for k in (0..tr.t_s.len().min(span)).step_by(every) {
        let p = tr.foot_body_m[k][FOOT_LEG];
        let ph = tr.rg_phase[k][FOOT_LEG];
        let contact = tr.contacts[k][FOOT_LEG];
        let (ph_text, stance_text) = if has_rg {
            (format!("{ph:.4}"), crate::rhythm::is_stance(ph).to_string())
        } else {
            (String::new(), String::new())
        };
        let _ = writeln!(
            fcsv,
            "{:.3},{:.4},{:.4},{ph_text},{stance_text},{contact}",
            tr.t_s[k], p[0], p[2],
        );
        traj.push((p[0] as f64, p[2] as f64));
        // Without an RG the middle panel shows the contact state instead.
        phase.push((
            tr.t_s[k],
            if has_rg {
                ph as f64
            } else {
                f64::from(u8::from(contact))
            },
        ));
        height.push((tr.t_s[k], tr.foot_height_m[k][FOOT_LEG] as f64));
    }
    write_text(&out.join("foot_trajectory.csv"), &fcsv, &mut files)?;
    let png = out.join("foot_trajectory.png");
    let pts = |name: &str, p: Vec<(f64, f64)>, scatter| Series {
        name: name.into(),
        points: p,
        spread: None,
        scatter,
    };
    save_png(
        &png,
        &[
            Panel {
                title: format!(
                    "right rear foot in the body frame, every {:.0} ms",
                    FOOT_SAMPLE_S * 1e3
                ),
                x_label: "x forward (m)".into(),
                y_label: "z up (m)".into(),
                series: vec![pts("foot", traj, true)],
                diagonal: false,
            },
            if has_rg {
                Panel {
                    title: "RG phase of the right rear leg (stance < π)".into(),
                    x_label: "time (s)".into(),
                    y_label: "phase (rad)".into(),
                    series: vec![pts("phase", phase, true)],
                    diagonal: false,
                }
            } else {
                Panel {
                    title: format!(
                        "right rear foot contact (mode {}: no RG)",
                        cfg.env.mode.name()
                    ),
                    x_label: "time (s)".into(),
                    y_label: "in contact (1) or not (0)".into(),
                    series: vec![pts("contact", phase, true)],
                    diagonal: false,
                }
            },
            Panel {
                title: "right rear foot height above the ground".into(),
                x_label: "time (s)".into(),
                y_label: "height (m)".into(),
                series: vec![pts("height", height, false)],
                diagonal: false,
            },
        ],
        PNG_W,
        PNG_H,
    )?;
    files.push(png);

    // Stride frequency and length against commanded speed (first repeat of the vx grid).
    let stride: Vec<StrideRow> = GRID_VX
        .iter()
        .filter_map(|&c| {
            let r = results.iter().find(|r| r.0 == 0 && r.1 == c && r.2 == 0)?;
            let f = r.4;
            Some(StrideRow {
                commanded_vx: c,
                achieved_vx: r.3,
                stride_frequency_hz: f,
                stride_length_m: if f > 1e-6 { r.3 / f } else { 0.0 },
            })
        })
        .collect();
    let mut scsv = String::from("commanded_vx,achieved_vx,stride_frequency_hz,stride_length_m\n");
    for s in &stride {
        let _ = writeln!(
            scsv,
            "{},{:.4},{:.4},{:.4}",
            s.commanded_vx, s.achieved_vx, s.stride_frequency_hz, s.stride_length_m
        );
    }
    write_text(&out.join("stride.csv"), &scsv, &mut files)?;
    let png = out.join("stride.png");
    let xy = |f: fn(&StrideRow) -> f64| {
        stride
            .iter()
            .map(|s| (s.commanded_vx as f64, f(s)))
            .collect()
    };
    save_png(
        &png,
        &[
            Panel {
                title: if has_rg {
                    "stride frequency (mean RG frequency)".into()
                } else {
                    "stride frequency (touchdowns per leg per second)".into()
                },
                x_label: "commanded vx (m/s)".into(),
                y_label: "frequency (Hz)".into(),
                series: vec![pts(
                    "stride frequency",
                    xy(|s| s.stride_frequency_hz),
                    false,
                )],
                diagonal: false,
            },
            Panel {
                title: "stride length (achieved speed / frequency)".into(),
                x_label: "commanded vx (m/s)".into(),
                y_label: "length (m)".into(),
                series: vec![pts("stride length", xy(|s| s.stride_length_m), false)],
                diagonal: false,
            },
        ],
        PNG_W * 2 / 3,
        PNG_H,
    )?;
    files.push(png);
    Ok(PolicyFigures {
        tracking,
        gait: g,
        stance,
        stride,
        files,
    })
}

/// One row of a run's `tracking.csv`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TrackRow {
    pub iteration: usize,
    pub e_vx: f64,
    pub e_wz: f64,
}

pub(crate) fn read_run(dir: &Path) -> Result<(String, Vec<TrackRow>), Error> {
    let cfg = Config::load(&dir.join("config.toml"))?;
    let path = dir.join("tracking.csv");
    let text = crate::files::read_text(&path, "cannot read the run's tracking errors")?;
    let file = path.display().to_string();
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || Error::Config {
            file: file.clone(),
            msg: format!(
                "line {}: expected iteration,env_steps,wall_s,e_vx,e_wz,falls",
                n + 1
            ),
        };
        if f.len() < 5 {
            return Err(bad());
        }
        rows.push(TrackRow {
            iteration: f[0].parse().map_err(|_| bad())?,
            e_vx: f[3].parse().map_err(|_| bad())?,
            e_wz: f[4].parse().map_err(|_| bad())?,
        });
    }
    if rows.is_empty() {
        return Err(Error::Config {
            file,
            msg: "no tracking rows yet (the first comes with the first checkpoint)".into(),
        });
    }
    Ok((cfg.env.mode.name().to_string(), rows))
}

/// One curve point: a mode's mean and spread over its runs at one iteration.
#[derive(Clone, Debug, Serialize)]
pub struct CurvePoint {
    pub mode: String,
    pub iteration: usize,
    pub runs: usize,
    pub e_vx_mean: f64,
    pub e_vx_std: f64,
    pub e_wz_mean: f64,
    pub e_wz_std: f64,
}

/// Learning curves (Fig. 4) of `runs`: the tracking errors every run's trainer measured at
/// each checkpoint (`tracking.csv`: deterministic policy, fixed commands and seed, no noise
/// or pushes), mean ± std over the runs of each mode, modes overlaid.
pub fn learning_curves(
    runs: &[PathBuf],
    out: &Path,
) -> Result<(Vec<CurvePoint>, Vec<PathBuf>), Error> {
    crate::files::create_out_dir(out)?;
    let mut by_mode: BTreeMap<String, Vec<Vec<TrackRow>>> = BTreeMap::new();
    for r in runs {
        let (mode, rows) = read_run(r)?;
        by_mode.entry(mode).or_default().push(rows);
    }
    let mut points = Vec::new();
    for (mode, rs) in &by_mode {
        let mut its: Vec<usize> = rs[0].iter().map(|r| r.iteration).collect();
        its.retain(|i| rs.iter().all(|run| run.iter().any(|r| r.iteration == *i)));
        for it in its {
            let at: Vec<TrackRow> = rs
                .iter()
                .filter_map(|run| run.iter().find(|r| r.iteration == it).copied())
                .collect();
            let (vm, vs) = mean_std(&at.iter().map(|r| r.e_vx).collect::<Vec<_>>());
            let (wm, ws) = mean_std(&at.iter().map(|r| r.e_wz).collect::<Vec<_>>());
            points.push(CurvePoint {
                mode: mode.clone(),
                iteration: it,
                runs: at.len(),
                e_vx_mean: vm,
                e_vx_std: vs,
                e_wz_mean: wm,
                e_wz_std: ws,
            });
        }
    }
    let mut csv = String::from("mode,iteration,runs,e_vx_mean,e_vx_std,e_wz_mean,e_wz_std\n");
    for p in &points {
        let _ = writeln!(
            csv,
            "{},{},{},{:.5},{:.5},{:.5},{:.5}",
            p.mode, p.iteration, p.runs, p.e_vx_mean, p.e_vx_std, p.e_wz_mean, p.e_wz_std
        );
    }
    let mut files = Vec::new();
    write_text(&out.join("learning_curves.csv"), &csv, &mut files)?;
    let series = |f: fn(&CurvePoint) -> (f64, f64)| -> Vec<Series> {
        by_mode
            .iter()
            .map(|(mode, rs)| {
                let pts: Vec<&CurvePoint> = points.iter().filter(|p| &p.mode == mode).collect();
                Series {
                    name: format!(
                        "{mode} ({} run{})",
                        rs.len(),
                        if rs.len() == 1 { "" } else { "s" }
                    ),
                    points: pts.iter().map(|p| (p.iteration as f64, f(p).0)).collect(),
                    spread: Some(pts.iter().map(|p| f(p).1).collect()),
                    scatter: false,
                }
            })
            .collect()
    };
    let png = out.join("learning_curves.png");
    save_png(
        &png,
        &[
            Panel {
                title: "forward-velocity tracking error".into(),
                x_label: "training iteration".into(),
                y_label: "e_vx (m/s)".into(),
                series: series(|p| (p.e_vx_mean, p.e_vx_std)),
                diagonal: false,
            },
            Panel {
                title: "yaw-rate tracking error".into(),
                x_label: "training iteration".into(),
                y_label: "e_wz (rad/s)".into(),
                series: series(|p| (p.e_wz_mean, p.e_wz_std)),
                diagonal: false,
            },
        ],
        PNG_W,
        PNG_H,
    )?;
    files.push(png);
    Ok((points, files))
}
