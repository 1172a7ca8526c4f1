//! `rhyloc eval --sweep DIR [--sweep DIR …]`: the paper's Fig. 3 table — per experiment
//! (one sweep folder each, such as A: reward-weight noise, B: seeds) and mode, how many
//! policies walk with a natural gait, how many drag or hang a leg, and how many do not
//! walk at all — from the final checkpoint of every job `rhyloc sweep` planned.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize, Serializer};

use super::episode::trot_score;
use super::figures::{gait_episode, read_run};
use super::gait::{GaitReport, PairAgreement, Pattern, Verdict};
use crate::action::ActionMode;
use crate::error::Error;
use crate::files::write_atomic;
use crate::plot::{BarSeries, Bars, save_bars_png};
use crate::policy::Policy;
use crate::robot::{LEG_NAMES, RobotModel};
use crate::sweep::{Job, KEPT_VERDICT, read_manifest};

/// The verdict of a job without its final checkpoint.
pub const UNFINISHED: &str = "unfinished";

/// A job's verdict as the tables write it: [`UNFINISHED`] for none yet.
fn verdict_name(v: Option<Verdict>) -> &'static str {
    v.map_or(UNFINISHED, Verdict::name)
}

fn serialize_verdict<S: Serializer>(v: &Option<Verdict>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(verdict_name(*v))
}

/// A job's pattern as the tables write it: empty for none yet.
fn serialize_pattern<S: Serializer>(p: &Option<Pattern>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(p.map_or("", Pattern::name))
}

/// One job of the sweep, evaluated.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// The sweep folder's name (the experiment).
    pub experiment: String,
    pub name: String,
    pub mode: ActionMode,
    pub seed: u64,
    pub variant: usize,
    /// The noised terms' weights of this job, and their noise factors.
    pub weights: BTreeMap<String, f64>,
    pub factors: BTreeMap<String, f64>,
    /// Iterations of the evaluated checkpoint (0 if the job has not written one).
    pub iteration: usize,
    /// The trainer's last tracking errors (m/s, rad/s); NaN if none yet.
    pub e_vx: f64,
    pub e_wz: f64,
    /// `success`, `failure_dragging`, `failure_hanging`, `no_gait`, `rg_unused`,
    /// `vibrating`; written `unfinished` when none (no checkpoint with the job's iterations
    /// yet).
    #[serde(serialize_with = "serialize_verdict")]
    pub verdict: Option<Verdict>,
    /// The failing leg, if one failed.
    pub leg: Option<String>,
    pub trot_score: f64,
    /// The footfall pattern (`trot`, `pace`, `bound`, `pronk or stand`, `mixed`; empty if
    /// unfinished), the pairs' agreement it is read from, and each leg's duty factor and
    /// touchdowns in the gait episode.
    #[serde(serialize_with = "serialize_pattern")]
    pub pattern: Option<Pattern>,
    pub pairs: Option<PairAgreement>,
    pub legs: Vec<LegFootfall>,
    /// The verdict came from the run's kept `verdict.json`, its checkpoint being gone.
    pub kept: bool,
}

/// One leg's footfalls in the gait episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegFootfall {
    pub leg: String,
    /// Share of the episode in contact.
    pub duty_factor: f64,
    pub touchdowns: usize,
}

/// What `eval --sweep` keeps of a finished job in `runs/NAME/verdict.json`: the verdict of
/// its final checkpoint, so the table needs the checkpoint no more.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct KeptVerdict {
    /// Iterations of the checkpoint it was measured on.
    iteration: usize,
    verdict: Verdict,
    leg: Option<String>,
    trot_score: f64,
    pattern: Pattern,
    pairs: PairAgreement,
    legs: Vec<LegFootfall>,
}

impl KeptVerdict {
    fn of(iteration: usize, g: &GaitReport, trot_score: f64) -> Self {
        KeptVerdict {
            iteration,
            verdict: g.verdict,
            leg: g.leg.map(str::to_string),
            trot_score,
            pattern: g.pattern,
            pairs: g.pairs,
            legs: g
                .legs
                .iter()
                .map(|l| LegFootfall {
                    leg: l.leg.into(),
                    duty_factor: l.duty_factor,
                    touchdowns: l.touchdowns,
                })
                .collect(),
        }
    }

    fn read(run: &Path) -> Result<Self, Error> {
        let path = run.join(KEPT_VERDICT);
        let text = crate::files::read_text(&path, "cannot read the kept verdict")?;
        serde_json::from_str(&text).map_err(|e| Error::Config {
            file: path.display().to_string(),
            msg: e.to_string(),
        })
    }

    fn apply(self, row: &mut SweepRow) {
        row.iteration = self.iteration;
        row.verdict = Some(self.verdict);
        row.leg = self.leg;
        row.trot_score = self.trot_score;
        row.pattern = Some(self.pattern);
        row.pairs = Some(self.pairs);
        row.legs = self.legs;
    }
}

/// Successes and failures of one mode in one experiment.
#[derive(Clone, Debug, Serialize)]
pub struct ModeCount {
    pub experiment: String,
    pub mode: ActionMode,
    pub jobs: usize,
    pub success: usize,
    pub failure_dragging: usize,
    pub failure_hanging: usize,
    /// Fell, stood or stepped in place (not one of the paper's categories).
    pub no_gait: usize,
    /// Walked with an RG parked or pinned (not one of the paper's categories).
    pub rg_unused: usize,
    /// Walked with feet landing too often (not one of the paper's categories).
    pub vibrating: usize,
    pub unfinished: usize,
}

impl ModeCount {
    fn new(experiment: &str, mode: ActionMode) -> Self {
        ModeCount {
            experiment: experiment.to_string(),
            mode,
            jobs: 0,
            success: 0,
            failure_dragging: 0,
            failure_hanging: 0,
            no_gait: 0,
            rg_unused: 0,
            vibrating: 0,
            unfinished: 0,
        }
    }

    fn add(&mut self, verdict: Option<Verdict>) {
        self.jobs += 1;
        match verdict {
            Some(Verdict::Success) => self.success += 1,
            Some(Verdict::FailureDragging) => self.failure_dragging += 1,
            Some(Verdict::FailureHanging) => self.failure_hanging += 1,
            Some(Verdict::NoGait) => self.no_gait += 1,
            Some(Verdict::RgUnused) => self.rg_unused += 1,
            Some(Verdict::Vibrating) => self.vibrating += 1,
            None => self.unfinished += 1,
        }
    }
}

/// One verdict count: its `sweep.csv` column, its `sweep.png` legend label and colour.
struct CountColumn {
    csv: &'static str,
    label: &'static str,
    rgb: (u8, u8, u8),
    of: fn(&ModeCount) -> usize,
}

/// The count columns of `sweep.csv` and the segments of `sweep.png` (bottom to top):
/// declared once.
const COUNTS: [CountColumn; 7] = [
    CountColumn {
        csv: "success",
        label: "success",
        rgb: (44, 160, 44),
        of: |m| m.success,
    },
    CountColumn {
        csv: "failure_dragging",
        label: "leg dragging (Failure I)",
        rgb: (214, 39, 40),
        of: |m| m.failure_dragging,
    },
    CountColumn {
        csv: "failure_hanging",
        label: "leg hanging (Failure II)",
        rgb: (255, 127, 14),
        of: |m| m.failure_hanging,
    },
    CountColumn {
        csv: "no_gait",
        label: "no gait: fell, stood or stalled (not in the paper)",
        rgb: (120, 90, 170),
        of: |m| m.no_gait,
    },
    CountColumn {
        csv: "rg_unused",
        label: "RG parked or pinned (not in the paper)",
        rgb: (140, 86, 75),
        of: |m| m.rg_unused,
    },
    CountColumn {
        csv: "vibrating",
        label: "feet vibrating (not in the paper)",
        rgb: (227, 119, 194),
        of: |m| m.vibrating,
    },
    CountColumn {
        csv: "unfinished",
        label: "unfinished",
        rgb: (170, 170, 170),
        of: |m| m.unfinished,
    },
];

#[derive(Clone, Debug, Serialize)]
pub struct SweepTable {
    pub modes: Vec<ModeCount>,
    pub rows: Vec<SweepRow>,
    pub files: Vec<PathBuf>,
}

/// Evaluates every job of the sweeps in `dirs` (one experiment each, named by its folder)
/// and writes `sweep.csv` (per experiment and mode), `sweep_runs.csv` (per job) and
/// `sweep.png` (a panel per experiment, stacked verdict counts per mode) into `out`.
pub fn sweep_table(
    dirs: &[PathBuf],
    out: &Path,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
) -> Result<SweepTable, Error> {
    let mut jobs: Vec<(String, Job)> = Vec::new();
    for dir in dirs {
        let manifest = read_manifest(dir)?;
        if manifest.jobs.is_empty() {
            return Err(Error::Config {
                file: dir.join("sweep.json").display().to_string(),
                msg: "the sweep has no jobs".into(),
            });
        }
        let experiment = experiment_name(dir);
        if jobs.iter().any(|(e, _)| *e == experiment) {
            return Err(Error::invalid(
                "sweep",
                format!("two sweeps are named {experiment:?}: give folders of different names"),
            ));
        }
        jobs.extend(manifest.jobs.into_iter().map(|j| (experiment.clone(), j)));
    }
    crate::files::create_out_dir(out)?;
    let rows: Vec<Result<SweepRow, Error>> = pool.install(|| {
        jobs.par_iter()
            .map(|(experiment, job)| evaluate_job(experiment, job, model))
            .collect()
    });
    let rows = rows.into_iter().collect::<Result<Vec<_>, _>>()?;

    // Experiments in the order given, modes in the paper's (POS, INC, RHY+POS, RHY+INC).
    let experiments: Vec<String> = dirs.iter().map(|d| experiment_name(d)).collect();
    let mode_rank = |m: ActionMode| {
        ActionMode::ALL
            .iter()
            .position(|a| *a == m)
            .unwrap_or(ActionMode::ALL.len())
    };
    let mut by_mode: BTreeMap<(usize, usize), ModeCount> = BTreeMap::new();
    for r in &rows {
        let e = experiments
            .iter()
            .position(|e| *e == r.experiment)
            .unwrap_or(0);
        by_mode
            .entry((e, mode_rank(r.mode)))
            .or_insert_with(|| ModeCount::new(&r.experiment, r.mode))
            .add(r.verdict);
    }
    let modes: Vec<ModeCount> = by_mode.into_values().collect();

    let mut files = Vec::new();
    let names: Vec<&str> = COUNTS.iter().map(|c| c.csv).collect();
    let mut csv = format!("experiment,mode,jobs,{}\n", names.join(","));
    for m in &modes {
        let counts: Vec<String> = COUNTS.iter().map(|c| (c.of)(m).to_string()).collect();
        let _ = writeln!(
            csv,
            "{},{},{},{}",
            m.experiment,
            m.mode.name(),
            m.jobs,
            counts.join(",")
        );
    }
    let path = out.join("sweep.csv");
    write_atomic(&path, csv.as_bytes())?;
    files.push(path);

    let path = out.join("sweep_runs.csv");
    write_atomic(&path, runs_csv(&rows).as_bytes())?;
    files.push(path);

    let path = out.join("sweep.png");
    let panels = bar_panels(&modes);
    save_bars_png(&path, &panels, 560 * panels.len() as u32 + 120, 560)?;
    files.push(path);
    Ok(SweepTable { modes, rows, files })
}

/// The experiment's name: the sweep folder's own name.
fn experiment_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string())
}

/// The gait verdict of one job's final checkpoint, or `unfinished` if it has none with the
/// job's iterations yet. A finished job's verdict is kept in `runs/NAME/verdict.json`; a
/// job whose checkpoint is gone is read from that file (its tracking errors from its
/// `tracking.csv`).
fn evaluate_job(experiment: &str, job: &Job, model: &RobotModel) -> Result<SweepRow, Error> {
    let mut row = SweepRow {
        experiment: experiment.to_string(),
        name: job.name.clone(),
        mode: job.mode,
        seed: job.seed,
        variant: job.variant,
        weights: job.weights.clone(),
        factors: job.factors.clone(),
        iteration: 0,
        e_vx: f64::NAN,
        e_wz: f64::NAN,
        verdict: None,
        leg: None,
        trot_score: f64::NAN,
        pattern: None,
        pairs: None,
        legs: Vec::new(),
        kept: false,
    };
    if let Ok((_, track)) = read_run(&job.run)
        && let Some(last) = track.last()
    {
        row.e_vx = last.e_vx;
        row.e_wz = last.e_wz;
    }
    let ckpt = job.run.join(crate::run_dir::LAST_CHECKPOINT);
    if !ckpt.exists() {
        if job.run.join(KEPT_VERDICT).exists() {
            let kept = KeptVerdict::read(&job.run)?;
            if kept.iteration >= job.iterations {
                kept.apply(&mut row);
                row.kept = true;
            }
        }
        return Ok(row);
    }
    let policy = Policy::load(&ckpt)?;
    if let Some(why) = policy.spec.mismatch(model) {
        return Err(Error::invalid(
            "sweep",
            format!("{}: {why}", ckpt.display()),
        ));
    }
    row.iteration = policy.iteration;
    if policy.iteration < job.iterations {
        return Ok(row);
    }
    let (g, tr) = gait_episode(&policy, model);
    let kept = KeptVerdict::of(policy.iteration, &g, trot_score(&tr.contacts));
    let json = serde_json::to_string_pretty(&kept).expect("serialisable");
    write_atomic(&job.run.join(KEPT_VERDICT), json.as_bytes())?;
    kept.apply(&mut row);
    Ok(row)
}

fn runs_csv(rows: &[SweepRow]) -> String {
    let per_leg = |what: &str| LEG_NAMES.map(|l| format!("{what}_{l}")).join(",");
    let mut runs = format!(
        "experiment,name,mode,seed,variant,weights,iteration,e_vx,e_wz,verdict,leg,trot_score,\
         pattern,diagonal,lateral,same_side,{},{}\n",
        per_leg("duty"),
        per_leg("touchdowns")
    );
    for r in rows {
        let weights: Vec<String> = r
            .weights
            .iter()
            .map(|(t, w)| match r.factors.get(t) {
                Some(f) => format!("w{t}={w:.5} (x{f:.4})"),
                None => format!("w{t}={w:.5}"),
            })
            .collect();
        let pairs = r.pairs.map_or(",,".into(), |p| {
            format!("{:.3},{:.3},{:.3}", p.diagonal, p.lateral, p.same_side)
        });
        // In LEG_NAMES order whatever order the file listed them in; blank if unfinished.
        let leg = |l: &str| r.legs.iter().find(|f| f.leg == l);
        let duty =
            LEG_NAMES.map(|l| leg(l).map_or(String::new(), |f| format!("{:.3}", f.duty_factor)));
        let downs = LEG_NAMES.map(|l| leg(l).map_or(String::new(), |f| f.touchdowns.to_string()));
        let _ = writeln!(
            runs,
            "{},{},{},{},{},{},{},{:.4},{:.4},{},{},{:.3},{},{},{},{}",
            r.experiment,
            r.name,
            r.mode,
            r.seed,
            r.variant,
            weights.join(" "),
            r.iteration,
            r.e_vx,
            r.e_wz,
            verdict_name(r.verdict),
            r.leg.as_deref().unwrap_or(""),
            r.trot_score,
            r.pattern.map_or("", Pattern::name),
            pairs,
            duty.join(","),
            downs.join(",")
        );
    }
    runs
}

/// One panel per experiment, a stacked bar per mode; a segment kind that no experiment
/// has (no `no_gait`, nothing unfinished) is left out of every legend.
fn bar_panels(modes: &[ModeCount]) -> Vec<Bars> {
    let mut experiments: Vec<&str> = modes.iter().map(|m| m.experiment.as_str()).collect();
    experiments.dedup();
    experiments
        .iter()
        .map(|&e| {
            let ms: Vec<&ModeCount> = modes.iter().filter(|m| m.experiment == e).collect();
            let total: usize = ms.iter().map(|m| m.jobs).sum();
            let series = COUNTS
                .iter()
                .filter(|c| modes.iter().any(|m| (c.of)(m) > 0) || c.csv == "success")
                .map(|c| BarSeries {
                    name: c.label.into(),
                    rgb: c.rgb,
                    values: ms.iter().map(|m| (c.of)(m) as f64).collect(),
                })
                .collect();
            Bars {
                title: format!("{e} ({total} policies)"),
                y_label: "policies".into(),
                categories: ms.iter().map(|m| m.mode.name().to_string()).collect(),
                series,
            }
        })
        .collect()
}

impl crate::report::Report for SweepTable {
    fn text(&self) -> String {
        let mut lines = vec![format!(
            "{:<16} {:<9} jobs  success  dragging  hanging  no_gait  rg_unused  vibrating  \
             unfinished",
            "experiment", "mode"
        )];
        for m in &self.modes {
            lines.push(format!(
                "{:<16} {:<9} {:>4}  {:>7}  {:>8}  {:>7}  {:>7}  {:>9}  {:>9}  {:>10}",
                m.experiment,
                m.mode,
                m.jobs,
                m.success,
                m.failure_dragging,
                m.failure_hanging,
                m.no_gait,
                m.rg_unused,
                m.vibrating,
                m.unfinished
            ));
        }
        lines.extend(crate::report::wrote(&self.files));
        lines.join("\n")
    }
}
