//! The paper's figures as CSV + PNG: command tracking (Fig. 5), gait verdict (Fig. 3), foot
//! trajectory and RG phase (Fig. 2), stride frequency and length, and learning curves over
//! runs (Fig. 4).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::episode::{FigureEpisode, Trace, run_episode_traced};
use super::gait::{self, GaitReport, LegStance};
use super::protocol::{GRIDS, Protocol, REPEATS, tracking_figure_jobs};
use super::stride_figure::{self, StrideRow};
use crate::config::Config;
use crate::error::Error;
use crate::files::write_atomic;
use crate::plot::{PNG_H, PNG_W, Panel, Series, save_png, write_text};
use crate::policy::Policy;
use crate::ppo::tracking::TrackingRow;
use crate::robot::RobotModel;

/// Foot-trajectory sampling period (s) and span (s) of Fig. 2.
pub const FOOT_SAMPLE_S: f64 = 0.05;
pub const FOOT_SPAN_S: f64 = 2.0;
/// The right rear foot (legs FR, FL, RR, RL).
pub const FOOT_LEG: usize = 2;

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

/// Random stream of the gait episode.
const GAIT_STREAM: u64 = 999;

/// The gait verdict's episode ([`Protocol::gait`]), its verdict and trace (the same for
/// `eval --out` and `eval --sweep`).
pub fn gait_episode(policy: &Policy, model: &RobotModel) -> (GaitReport, Trace) {
    let p = Protocol::gait();
    let command = p.commands[0];
    let (ep, tr) = run_episode_traced(policy, model, &p.setup, command, GAIT_STREAM);
    let n = tr.vel_body.len().max(1) as f64;
    let motion = gait::Motion {
        fell: ep.fell,
        mean_vx_mps: tr.vel_body.iter().map(|v| v[0] as f64).sum::<f64>() / n,
        command_vx_mps: command[0] as f64,
    };
    let rhythm = stride_figure::measures(&[&tr], &policy.config);
    let report = gait::classify(&tr.contacts, &tr.foot_height_m, &motion).with_rhythm(&rhythm);
    (report, tr)
}

/// Runs the figure episodes of one policy and writes every per-policy file into `out`:
/// command tracking (Fig. 5), gait verdict and foot trajectory (Figs. 3, 2), stride.
pub fn policy_figures(
    policy: &Policy,
    model: &RobotModel,
    out: &Path,
    pool: &rayon::ThreadPool,
) -> Result<PolicyFigures, Error> {
    crate::files::create_out_dir(out)?;
    let cfg = &policy.config;
    let mut files = Vec::new();
    let results = tracking_episodes(policy, model, pool);
    let tracking = tracking_figure(&results, out, &mut files)?;
    let (g, stance, tr) = gait_figure(policy, model, out, &mut files)?;
    foot_figure(&tr, cfg, out, &mut files)?;
    let stride = stride_figure::write(&results, cfg, out, &mut files)?;
    let mut report = PolicyFigures {
        tracking,
        gait: g,
        stance,
        stride,
        files,
    };
    let json = out.join("figures.json");
    let text = serde_json::to_string_pretty(&report).expect("serialisable");
    write_atomic(&json, text.as_bytes())?;
    report.files.push(json);
    Ok(report)
}

/// The tracking figure's episodes ([`Protocol::tracking_figure`]), in parallel.
fn tracking_episodes(
    policy: &Policy,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
) -> Vec<FigureEpisode> {
    let jobs = tracking_figure_jobs();
    let proto = Protocol::tracking_figure();
    pool.install(|| {
        jobs.par_iter()
            .enumerate()
            .map(|(i, &(a, c, r))| {
                let (_, tr) =
                    run_episode_traced(policy, model, &proto.setup, proto.commands[i], i as u64);
                let k = a;
                let achieved = tr.vel_body.iter().map(|v| v[k] as f64).sum::<f64>()
                    / tr.vel_body.len().max(1) as f64;
                (a, c, r, achieved, tr)
            })
            .collect()
    })
}

/// Command tracking (Fig. 5): per axis the achieved mean and spread against the command.
fn tracking_figure(
    results: &[FigureEpisode],
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<AxisTracking>, Error> {
    let mut csv = String::from("axis,commanded,repeat,achieved\n");
    let mut tracking = Vec::new();
    for (a, (name, grid)) in GRIDS.iter().enumerate() {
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
    write_text(&out.join("command_tracking.csv"), &csv, files)?;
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

    Ok(tracking)
}

/// The gait verdict (Fig. 3) from [`gait_episode`], with the stance quality per leg.
fn gait_figure(
    policy: &Policy,
    model: &RobotModel,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(GaitReport, Vec<gait::LegStance>, Trace), Error> {
    let cfg = &policy.config;
    let (g, tr) = gait_episode(policy, model);
    let no_phases = Vec::new();
    let phases = if cfg.env.mode.has_rg() {
        &tr.rg_phase
    } else {
        &no_phases
    };
    let stance = gait::stance_quality(&tr.contacts, &tr.foot_speed_xy_mps, phases);
    let json = serde_json::to_string_pretty(&g).expect("serialisable");
    write_text(&out.join("gait.json"), &json, files)?;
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
    write_text(&out.join("gait.csv"), &gcsv, files)?;
    Ok((g, stance, tr))
}

/// The right rear foot's trajectory in the body frame and its RG phase (Fig. 2).
fn foot_figure(
    tr: &Trace,
    cfg: &Config,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), Error> {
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
    write_text(&out.join("foot_trajectory.csv"), &fcsv, files)?;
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

    Ok(())
}

pub(crate) fn read_run(dir: &Path) -> Result<(String, Vec<TrackingRow>), Error> {
    let cfg = Config::load(&dir.join(crate::run_dir::CONFIG_FILE))?;
    let path = dir.join(crate::run_dir::TRACKING_FILE);
    let rows: Vec<TrackingRow> =
        crate::files::read_csv(&path, "cannot read the run's tracking errors")?;
    if rows.is_empty() {
        return Err(Error::Config {
            file: path.display().to_string(),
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
pub fn learning_curves(runs: &[PathBuf], out: &Path) -> Result<LearningCurves, Error> {
    crate::files::create_out_dir(out)?;
    let mut by_mode: BTreeMap<String, Vec<Vec<TrackingRow>>> = BTreeMap::new();
    for r in runs {
        let (mode, rows) = read_run(r)?;
        by_mode.entry(mode).or_default().push(rows);
    }
    let mut points = Vec::new();
    for (mode, rs) in &by_mode {
        let mut its: Vec<usize> = rs[0].iter().map(|r| r.iteration).collect();
        its.retain(|i| rs.iter().all(|run| run.iter().any(|r| r.iteration == *i)));
        for it in its {
            let at: Vec<TrackingRow> = rs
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
    Ok(LearningCurves { points, files })
}

impl crate::report::Report for PolicyFigures {
    fn text(&self) -> String {
        let mut lines: Vec<String> = self
            .tracking
            .iter()
            .map(|t| format!("tracking {}: mean error {:.3}", t.axis, t.mean_abs_error))
            .collect();
        let (g, pairs) = (&self.gait, &self.gait.pairs);
        lines.push(format!(
            "gait: {}{}, {} (contacts agree: diagonal pairs {:.2}, front/hind pairs {:.2}, same side {:.2})",
            g.verdict,
            g.leg.map(|l| format!(" ({l})")).unwrap_or_default(),
            g.pattern,
            pairs.diagonal,
            pairs.lateral,
            pairs.same_side
        ));
        for (l, st) in g.legs.iter().zip(&self.stance) {
            lines.push(format!(
                "  {}: duty {:.2}, swing clearance {:.3} m, {} touchdowns, slides {:.2} m/s in contact{}",
                l.leg,
                l.duty_factor,
                l.swing_clearance_m,
                l.touchdowns,
                st.slip_mps,
                st.rg_agreement
                    .map(|a| format!(", contact = RG stance {:.0} %", 100.0 * a))
                    .unwrap_or_default()
            ));
        }
        lines.extend(crate::report::wrote(&self.files));
        lines.join("\n")
    }
}

/// The learning curves of `rhyloc eval --run`: the points (the JSON report) and the files.
#[derive(Clone, Debug, Serialize)]
#[serde(transparent)]
pub struct LearningCurves {
    pub points: Vec<CurvePoint>,
    #[serde(skip)]
    pub files: Vec<PathBuf>,
}

impl crate::report::Report for LearningCurves {
    fn text(&self) -> String {
        crate::report::wrote(&self.files).join("\n")
    }
}
