//! The bar a deployable policy has to pass, measured in one call: tracking and trot on
//! flat ground (`rhyloc eval`), the gait verdict (`eval --out`), falls on hills with pushes
//! over several seeds (`eval --terrain hills --pushes --seed N`) and the deploy loop on the
//! mock robot at 1 m/s (`deploy --sim --command 1,0,0 --duration 20 --compare-estimators`).
//!
//! `rhyloc eval --bar` measures it on a policy with [`FULL_HILLS_SEEDS`]; `rhyloc train`
//! measures it every few minutes of training with [`CURVE_HILLS_SEEDS`] and writes the rows
//! to [`CURVE_FILE`], so a run's folder says when each criterion was first met. When a
//! measurement meets the whole bar, training checks the hills on all [`FULL_HILLS_SEEDS`]
//! and, if the policy passes that too, keeps it as [`BAR_POLICY_FILE`] (the latest such
//! policy of the run, with its measurement in [`BAR_POLICY_ROW_FILE`]).

use serde::{Deserialize, Serialize};

use crate::config::TerrainKind;
use crate::deploy::{self, LoopOptions, mock::MockWorld};
use crate::error::Error;
use crate::eval::figures::gait_episode;
use crate::eval::gait::Verdict;
use crate::eval::protocol::Protocol;
use crate::files::round_to;
use crate::policy::Policy;
use crate::robot::RobotModel;

/// Flat ground, `rhyloc eval`'s grid: mean e_vx at most this (m/s) …
pub const E_VX_MAX_MPS: f64 = 0.08;
/// … mean e_wz at most this (rad/s) …
pub const E_WZ_MAX_RAD_S: f64 = 0.15;
/// … and the trot score of the 1 m/s episode at least this.
pub const TROT_MIN: f64 = 0.8;
/// Hills with pushes: seeds 1..=this of `rhyloc eval`'s 11 episodes, no falls (`eval --bar`).
pub const FULL_HILLS_SEEDS: u64 = 20;
/// The same during training, fewer seeds to keep an evaluation short.
pub const CURVE_HILLS_SEEDS: u64 = 2;
/// Hills episodes' length (s).
pub const HILLS_EPISODE_S: f64 = 10.0;
/// The deploy run: command (v̂x m/s, v̂y m/s, ω̂z rad/s), length (s), mock seed.
pub const DEPLOY_COMMAND: [f32; 3] = [1.0, 0.0, 0.0];
pub const DEPLOY_DURATION_S: f64 = 20.0;
pub const DEPLOY_SEED: u64 = 0;
/// Its mean true forward speed within this range (m/s) …
pub const DEPLOY_SPEED_MPS: [f64; 2] = [0.9, 1.1];
/// … and the estimator's mean forward-velocity error at most this (m/s).
pub const EST_ERR_MAX_MPS: f64 = 0.1;
/// The training curve's file in a run's folder.
pub const CURVE_FILE: &str = "bar_curve.csv";
/// The latest policy of a run that passed the full bar (`eval --bar`'s hills seeds) at a
/// curve measurement, in the run's folder, and that measurement as JSON beside it.
pub const BAR_POLICY_FILE: &str = "bar_policy.safetensors";
pub const BAR_POLICY_ROW_FILE: &str = "bar_policy.json";

/// One measurement of the bar (a row of [`CURVE_FILE`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BarRow {
    pub iteration: usize,
    pub env_steps: u64,
    /// Training wall time (collection + update) of the policy measured (s).
    pub wall_s: f64,
    pub e_vx: f64,
    pub e_wz: f64,
    pub flat_falls: usize,
    pub trot_score: f64,
    /// The gait verdict (on disk as `success`, `failure_dragging`, `rg_unused`, …).
    pub verdict: Verdict,
    pub hills_episodes: usize,
    pub hills_falls: usize,
    pub deploy_speed_mps: f64,
    pub deploy_est_err_mps: f64,
    pub deploy_est_err_no_rg_mps: f64,
    pub deploy_fell: bool,
    /// e_vx, e_wz, trot score and no flat falls.
    pub tracking_ok: bool,
    pub gait_ok: bool,
    pub hills_ok: bool,
    /// Speed in range, estimator error small, no fall and no safe mode.
    pub deploy_ok: bool,
    pub all_ok: bool,
}

/// Measures the bar on `policy` with hills seeds 1..=`hills_seeds`; `at` is the policy's
/// (iteration, env steps, training wall time in s).
pub fn measure(
    policy: &Policy,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
    hills_seeds: u64,
    at: (usize, u64, f64),
) -> Result<BarRow, Error> {
    let flat = crate::eval::evaluate(policy, model, &Protocol::eval(), pool);
    let (gait, _) = gait_episode(policy, model);
    let (hills_episodes, hills_falls) = hills(policy, model, pool, 1..=hills_seeds);
    let mut run = LoopOptions::constant(DEPLOY_COMMAND, DEPLOY_DURATION_S);
    run.compare_estimators = true;
    let world = MockWorld::flat(DEPLOY_SEED);
    let d = deploy::simulate(policy, "the policy", &run, &world, DEPLOY_SEED, model)?;
    let speed = d.mean_speed_mps.unwrap_or(f64::NAN);
    let est_err = d.est_err_vx_mps.unwrap_or(f64::NAN);
    let fell = d.fell.unwrap_or(false);
    let tracking_ok = flat.e_vx <= E_VX_MAX_MPS
        && flat.e_wz <= E_WZ_MAX_RAD_S
        && flat.trot_score >= TROT_MIN
        && flat.falls == 0;
    let gait_ok = gait.verdict == Verdict::Success;
    let deploy_ok = (DEPLOY_SPEED_MPS[0]..=DEPLOY_SPEED_MPS[1]).contains(&speed)
        && est_err <= EST_ERR_MAX_MPS
        && !fell
        && d.safe_mode_events == 0;
    let r = |v: f64| round_to(v, 4);
    let row = BarRow {
        iteration: at.0,
        env_steps: at.1,
        wall_s: round_to(at.2, 1),
        e_vx: r(flat.e_vx),
        e_wz: r(flat.e_wz),
        flat_falls: flat.falls,
        trot_score: r(flat.trot_score),
        verdict: gait.verdict,
        hills_episodes: 0,
        hills_falls: 0,
        deploy_speed_mps: r(speed),
        deploy_est_err_mps: r(est_err),
        deploy_est_err_no_rg_mps: r(d.est_err_vx_no_rg_mps.unwrap_or(f64::NAN)),
        deploy_fell: fell,
        tracking_ok,
        gait_ok,
        hills_ok: false,
        deploy_ok,
        all_ok: false,
    };
    Ok(row.with_hills(hills_episodes, hills_falls))
}

/// Episodes and falls of `rhyloc eval --terrain hills --pushes --seed N` over `seeds`.
fn hills(
    policy: &Policy,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
    seeds: std::ops::RangeInclusive<u64>,
) -> (usize, usize) {
    let (mut episodes, mut falls) = (0, 0);
    for seed in seeds {
        let p = Protocol::eval().with(TerrainKind::Hills, true, HILLS_EPISODE_S, seed);
        let r = crate::eval::evaluate(policy, model, &p, pool);
        episodes += r.episodes;
        falls += r.falls;
    }
    (episodes, falls)
}

impl BarRow {
    /// The row with `episodes` and `falls` of hills episodes added, and the hills and
    /// whole-bar verdicts recomputed.
    pub fn with_hills(mut self, episodes: usize, falls: usize) -> BarRow {
        self.hills_episodes += episodes;
        self.hills_falls += falls;
        self.hills_ok = self.hills_falls == 0;
        self.all_ok = self.tracking_ok && self.gait_ok && self.hills_ok && self.deploy_ok;
        self
    }
}

/// Measures the bar every `every_s` of training wall time and appends the rows to a run's
/// [`CURVE_FILE`] (the training loop calls [`CurveWriter::after_iteration`]); keeps the
/// latest policy that passes the full bar as [`BAR_POLICY_FILE`].
pub struct CurveWriter {
    dir: std::path::PathBuf,
    every_s: f64,
    /// Training wall time of the next measurement (s); set at the first call.
    next_s: Option<f64>,
}

impl CurveWriter {
    pub fn new(out_dir: &std::path::Path, every_s: f64) -> Self {
        CurveWriter {
            dir: out_dir.to_path_buf(),
            every_s,
            next_s: None,
        }
    }

    /// After an iteration: measures the bar if its time has come, and keeps the policy if
    /// it passes the full bar (the first call of a resumed run also drops the rows, and a
    /// kept policy, from after the checkpoint it resumed from).
    pub fn after_iteration(
        &mut self,
        policy: &Policy,
        model: &RobotModel,
        pool: &rayon::ThreadPool,
        at: (usize, u64, f64),
    ) -> Result<(), Error> {
        let (iteration, _, wall_s) = at;
        let next = match self.next_s {
            Some(n) => n,
            None => self.start(iteration.saturating_sub(1))?,
        };
        if wall_s < next {
            self.next_s = Some(next);
            return Ok(());
        }
        let row = measure(policy, model, pool, CURVE_HILLS_SEEDS, at)?;
        let seeds = CURVE_HILLS_SEEDS + 1..=FULL_HILLS_SEEDS;
        self.record(policy, row, || hills(policy, model, pool, seeds))?;
        self.next_s = Some(self.next_after(wall_s));
        Ok(())
    }

    /// Appends a measurement of `policy` to the curve; if it meets the whole bar, adds the
    /// hills episodes and falls `more_hills` counts on the full check's other seeds (3 to
    /// [`FULL_HILLS_SEEDS`] in training) and, if the bar still holds, keeps `policy`
    /// (replacing an earlier one).
    pub fn record(
        &self,
        policy: &Policy,
        row: BarRow,
        more_hills: impl FnOnce() -> (usize, usize),
    ) -> Result<(), Error> {
        crate::files::append_csv(&self.dir.join(CURVE_FILE), &row)?;
        if row.all_ok {
            let (episodes, falls) = more_hills();
            let full = row.with_hills(episodes, falls);
            if full.all_ok {
                keep_bar_policy(&self.dir, policy, &full)?;
            }
        }
        Ok(())
    }

    /// The first call, the run standing at checkpoint `from` (0 when fresh): the curve's
    /// rows and a kept policy from after it go; returns the next measurement's time (s),
    /// the one after the last row kept (fresh: the first at `every`).
    fn start(&self, from: usize) -> Result<f64, Error> {
        let path = self.dir.join(CURVE_FILE);
        crate::files::truncate_csv(&path, from)?;
        let kept = self.dir.join(BAR_POLICY_ROW_FILE);
        if kept.exists() && read_kept_row(&kept)?.iteration > from {
            for name in [BAR_POLICY_FILE, BAR_POLICY_ROW_FILE] {
                crate::files::remove_if_exists(&self.dir.join(name))?;
            }
        }
        let last_s = if path.exists() {
            let rows: Vec<BarRow> = crate::files::read_csv(&path, "cannot read")?;
            rows.last().map_or(0.0, |r| r.wall_s)
        } else {
            0.0
        };
        Ok(self.next_after(last_s))
    }

    /// The first multiple of the interval after `t_s` (s).
    fn next_after(&self, t_s: f64) -> f64 {
        ((t_s / self.every_s).floor() + 1.0) * self.every_s
    }
}

/// Writes `policy` as the run's [`BAR_POLICY_FILE`] and `row` as its [`BAR_POLICY_ROW_FILE`],
/// each atomically.
fn keep_bar_policy(dir: &std::path::Path, policy: &Policy, row: &BarRow) -> Result<(), Error> {
    policy.save(&dir.join(BAR_POLICY_FILE))?;
    let json = serde_json::to_vec_pretty(row).expect("a bar row serialises");
    crate::files::write_atomic(&dir.join(BAR_POLICY_ROW_FILE), &json)
}

/// The measurement of a run's kept policy ([`BAR_POLICY_ROW_FILE`]).
pub fn read_kept_row(path: &std::path::Path) -> Result<BarRow, Error> {
    let text = crate::files::read_text(path, "cannot read")?;
    serde_json::from_str(&text)
        .map_err(|e| Error::invalid(path.display().to_string(), format!("not a bar row: {e}")))
}

/// A criterion's name and whether a row passes it.
type Criterion = (&'static str, fn(&BarRow) -> bool);

/// When each criterion was first met along a curve: (criterion, the first row that met it).
pub fn first_met(rows: &[BarRow]) -> Vec<(&'static str, Option<&BarRow>)> {
    let crit: [Criterion; 5] = [
        ("tracking", |r| r.tracking_ok),
        ("gait", |r| r.gait_ok),
        ("hills", |r| r.hills_ok),
        ("deploy", |r| r.deploy_ok),
        ("all", |r| r.all_ok),
    ];
    crit.iter()
        .map(|(name, ok)| (*name, rows.iter().find(|r| ok(r))))
        .collect()
}

impl crate::report::Report for BarRow {
    fn text(&self) -> String {
        let mark = |ok: bool| if ok { "pass" } else { "FAIL" };
        [
            format!(
                "flat      e_vx {:.3} m/s (≤ {E_VX_MAX_MPS})  e_wz {:.3} rad/s (≤ {E_WZ_MAX_RAD_S})  trot {:.2} (≥ {TROT_MIN})  falls {}   {}",
                self.e_vx,
                self.e_wz,
                self.trot_score,
                self.flat_falls,
                mark(self.tracking_ok)
            ),
            format!("gait      {}   {}", self.verdict, mark(self.gait_ok)),
            format!(
                "hills     {} falls in {} episodes with pushes   {}",
                self.hills_falls,
                self.hills_episodes,
                mark(self.hills_ok)
            ),
            format!(
                "deploy    {:.3} m/s true at 1 m/s ({}–{})  estimator error {:.3} m/s (≤ {EST_ERR_MAX_MPS}; {:.3} without RG contacts)  fell {}   {}",
                self.deploy_speed_mps,
                DEPLOY_SPEED_MPS[0],
                DEPLOY_SPEED_MPS[1],
                self.deploy_est_err_mps,
                self.deploy_est_err_no_rg_mps,
                self.deploy_fell,
                mark(self.deploy_ok)
            ),
            format!(
                "bar       {}  (iteration {}, {} env steps)",
                mark(self.all_ok),
                self.iteration,
                self.env_steps
            ),
        ]
        .join("\n")
    }
}
