//! `rhyloc eval --sweep DIR`: the paper's Fig. 3 table — per mode, how many of a sweep's
//! policies walk with a natural gait and how many drag or hang a leg — from the final
//! checkpoint of every job `rhyloc sweep` planned.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::figures::{gait_episode, read_run};
use super::plot::{BarSeries, Bars, save_bars_png};
use super::trot_score;
use crate::error::Error;
use crate::files::write_atomic;
use crate::policy::Policy;
use crate::robot::RobotModel;
use crate::sweep::read_manifest;

/// One job of the sweep, evaluated.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    pub name: String,
    pub mode: String,
    pub seed: u64,
    pub variant: usize,
    /// The noised terms' weights of this job.
    pub weights: BTreeMap<String, f64>,
    /// Iterations of the evaluated checkpoint (0 if the job has not written one).
    pub iteration: usize,
    /// The trainer's last tracking errors (m/s, rad/s); NaN if none yet.
    pub e_vx: f64,
    pub e_wz: f64,
    /// `success`, `failure_dragging`, `failure_hanging`, or `unfinished` (no checkpoint).
    pub verdict: String,
    /// The failing leg, if one failed.
    pub leg: Option<String>,
    pub trot_score: f64,
}

/// Successes and failures of one mode.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ModeCount {
    pub mode: String,
    pub jobs: usize,
    pub success: usize,
    pub failure_dragging: usize,
    pub failure_hanging: usize,
    pub unfinished: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct SweepTable {
    pub modes: Vec<ModeCount>,
    pub rows: Vec<SweepRow>,
    pub files: Vec<PathBuf>,
}

/// Evaluates every job of the sweep in `dir` and writes `sweep.csv` (per mode),
/// `sweep_runs.csv` (per job) and `sweep.png` into `out`. Long because it is the table's
/// whole pipeline (read the manifest, evaluate each finished job, count per mode, write
/// CSV and PNG), each step a few lines.
pub fn sweep_table(
    dir: &Path,
    out: &Path,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
) -> Result<SweepTable, Error> {
    let manifest = read_manifest(dir)?;
    if manifest.jobs.is_empty() {
        return Err(Error::Config {
            file: dir.join("sweep.json").display().to_string(),
            msg: "the sweep has no jobs".into(),
        });
    }
    crate::files::create_out_dir(out)?;
    let rows: Vec<Result<SweepRow, Error>> = pool.install(|| {
        manifest
            .jobs
            .par_iter()
            .map(|job| {
                let mut row = SweepRow {
                    name: job.name.clone(),
                    mode: job.mode.clone(),
                    seed: job.seed,
                    variant: job.variant,
                    weights: job.weights.clone(),
                    iteration: 0,
                    e_vx: f64::NAN,
                    e_wz: f64::NAN,
                    verdict: "unfinished".into(),
                    leg: None,
                    trot_score: f64::NAN,
                };
                let ckpt = job.run.join("last.safetensors");
                if !ckpt.exists() {
                    return Ok(row);
                }
                let policy = Policy::load(&ckpt)?;
                if let Some(why) = policy.spec.mismatch(model) {
                    return Err(Error::invalid(
                        "--sweep",
                        format!("{}: {why}", ckpt.display()),
                    ));
                }
                if let Ok((_, track)) = read_run(&job.run)
                    && let Some(last) = track.last()
                {
                    row.e_vx = last.e_vx;
                    row.e_wz = last.e_wz;
                }
                let (g, tr) = gait_episode(&policy, model);
                row.iteration = policy.iteration;
                row.verdict = g.verdict.name().into();
                row.leg = g.leg.map(str::to_string);
                row.trot_score = trot_score(&tr.contacts);
                Ok(row)
            })
            .collect()
    });
    let rows = rows.into_iter().collect::<Result<Vec<_>, _>>()?;

    let mut by_mode: BTreeMap<String, ModeCount> = BTreeMap::new();
    for r in &rows {
        let m = by_mode.entry(r.mode.clone()).or_insert_with(|| ModeCount {
            mode: r.mode.clone(),
            ..ModeCount::default()
        });
        m.jobs += 1;
        match r.verdict.as_str() {
            "success" => m.success += 1,
            "failure_dragging" => m.failure_dragging += 1,
            "failure_hanging" => m.failure_hanging += 1,
            _ => m.unfinished += 1,
        }
    }
    let modes: Vec<ModeCount> = by_mode.into_values().collect();

    let mut files = Vec::new();
    let mut csv = String::from("mode,jobs,success,failure_dragging,failure_hanging,unfinished\n");
    for m in &modes {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            m.mode, m.jobs, m.success, m.failure_dragging, m.failure_hanging, m.unfinished
        );
    }
    let path = out.join("sweep.csv");
    write_atomic(&path, csv.as_bytes())?;
    files.push(path);

    let mut runs =
        String::from("name,mode,seed,variant,weights,iteration,e_vx,e_wz,verdict,leg,trot_score\n");
    for r in &rows {
        let weights: Vec<String> = r
            .weights
            .iter()
            .map(|(t, w)| format!("w{t}={w:.5}"))
            .collect();
        let _ = writeln!(
            runs,
            "{},{},{},{},{},{},{:.4},{:.4},{},{},{:.3}",
            r.name,
            r.mode,
            r.seed,
            r.variant,
            weights.join(" "),
            r.iteration,
            r.e_vx,
            r.e_wz,
            r.verdict,
            r.leg.as_deref().unwrap_or(""),
            r.trot_score
        );
    }
    let path = out.join("sweep_runs.csv");
    write_atomic(&path, runs.as_bytes())?;
    files.push(path);

    let bar = |name: &str, rgb, f: fn(&ModeCount) -> usize| BarSeries {
        name: name.into(),
        rgb,
        values: modes.iter().map(|m| f(m) as f64).collect(),
    };
    let mut series = vec![
        bar("success", (44, 160, 44), |m| m.success),
        bar("leg dragging (Failure I)", (214, 39, 40), |m| {
            m.failure_dragging
        }),
        bar("leg hanging (Failure II)", (255, 127, 14), |m| {
            m.failure_hanging
        }),
    ];
    if modes.iter().any(|m| m.unfinished > 0) {
        series.push(bar("unfinished", (150, 150, 150), |m| m.unfinished));
    }
    let bars = Bars {
        title: format!(
            "gait verdicts of {} policies ({})",
            rows.len(),
            dir.display()
        ),
        y_label: "policies".into(),
        categories: modes.iter().map(|m| m.mode.clone()).collect(),
        series,
    };
    let path = out.join("sweep.png");
    save_bars_png(&path, &bars, 900, 520)?;
    files.push(path);
    Ok(SweepTable { modes, rows, files })
}

impl crate::report::Report for SweepTable {
    fn text(&self) -> String {
        let mut lines = vec!["mode      jobs  success  dragging  hanging  unfinished".to_string()];
        for m in &self.modes {
            lines.push(format!(
                "{:<9} {:>4}  {:>7}  {:>8}  {:>7}  {:>10}",
                m.mode, m.jobs, m.success, m.failure_dragging, m.failure_hanging, m.unfinished
            ));
        }
        lines.extend(crate::report::wrote(&self.files));
        lines.join("\n")
    }
}
