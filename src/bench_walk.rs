//! `rhyloc bench-walk`: trains RHY+INC from scratch on the walking task and reports the
//! wall time at which the walking criterion is first met (issue 5).
//!
//! Criterion, evaluated every `EVAL_EVERY_S` of training wall time with the deterministic
//! policy: 8 episodes of 5 s on flat ground, v̂x cycling through 0.5, 1.0, 1.5 m/s,
//! v̂y = ω̂z = 0, no noise, randomisation or pushes; e_vx = mean |vx − v̂x| over the last 4 s
//! of each episode ≤ 0.15 m/s for the episodes together, and no falls, in two evaluations
//! in a row.

use std::io::Write;
use std::path::PathBuf;

use serde::Serialize;

use crate::config::{Config, TerrainKind};
use crate::error::Error;
use crate::eval::{EvalSetup, run_episodes};
use crate::ppo::trainer::{Start, TrainOptions, train_with};
use crate::robot::RobotModel;

pub const EVAL_EVERY_S: f64 = 120.0;
pub const EPISODES: usize = 8;
pub const COMMANDS_MPS: [f32; 3] = [0.5, 1.0, 1.5];
pub const EPISODE_S: f64 = 5.0;
pub const SCORED_LAST_S: f64 = 4.0;
pub const THRESHOLD_MPS: f64 = 0.15;
/// Evaluations in a row that must pass.
pub const IN_A_ROW: usize = 2;

/// One evaluation of the criterion.
#[derive(Clone, Debug, Serialize)]
pub struct WalkEval {
    pub iteration: usize,
    pub env_steps: u64,
    /// Training wall time (collection + update) when evaluated (s).
    pub wall_s: f64,
    pub e_vx: f64,
    /// e_vx per command (m/s), in [`COMMANDS_MPS`] order.
    pub e_vx_per_command: [f64; 3],
    pub falls: usize,
    pub passed: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct WalkReport {
    pub seed: u64,
    /// Training wall time (s) at the first of the passing evaluations in a row, if met.
    pub met_at_wall_s: Option<f64>,
    pub met_at_env_steps: Option<u64>,
    pub iterations: usize,
    pub evaluations: Vec<WalkEval>,
}

/// Evaluates the criterion for a policy.
pub fn criterion(
    ac: &crate::ppo::ActorCritic,
    cfg: &Config,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
) -> (f64, [f64; 3], usize) {
    let setup = EvalSetup {
        terrain: TerrainKind::Flat,
        pushes: false,
        episode_s: EPISODE_S,
        score_from_s: EPISODE_S - SCORED_LAST_S,
        seed: 777,
    };
    let commands: Vec<[f32; 3]> = (0..EPISODES)
        .map(|i| [COMMANDS_MPS[i % COMMANDS_MPS.len()], 0.0, 0.0])
        .collect();
    let r = run_episodes(ac, cfg, model, &setup, &commands, pool);
    let mut per = [0.0f64; 3];
    let mut count = [0usize; 3];
    for (i, e) in r.iter().enumerate() {
        per[i % 3] += e.e_vx;
        count[i % 3] += 1;
    }
    for k in 0..3 {
        per[k] /= count[k].max(1) as f64;
    }
    let mean = r.iter().map(|e| e.e_vx).sum::<f64>() / r.len() as f64;
    (mean, per, r.iter().filter(|e| e.fell).count())
}

/// Trains from `cfg` (seed `seed`) for at most `budget_s` of training wall time, evaluating
/// the criterion every [`EVAL_EVERY_S`]; writes `out/walk_curve.csv` and the run's files.
pub fn run(
    cfg: Config,
    seed: u64,
    budget_s: f64,
    out: PathBuf,
    model: &RobotModel,
) -> Result<WalkReport, Error> {
    crate::error::create_out_dir(&out)?;
    let curve = out.join("walk_curve.csv");
    let mut f = std::fs::File::create(&curve).map_err(|e| Error::Io {
        path: curve.display().to_string(),
        what: "cannot create".into(),
        source: e,
    })?;
    writeln!(
        f,
        "iteration,env_steps,wall_s,e_vx,e_vx_0.5,e_vx_1.0,e_vx_1.5,falls,passed"
    )
    .ok();
    let opts = TrainOptions {
        out_dir: out.clone(),
        iterations: Some(usize::MAX / 2),
        seed: Some(seed),
        progress: false,
    };
    let mut evals: Vec<WalkEval> = Vec::new();
    let mut next_eval = EVAL_EVERY_S;
    let mut streak = 0usize;
    let mut met: Option<(f64, u64)> = None;
    let mut first_of_streak: Option<(f64, u64)> = None;
    let summary = train_with(
        Start::Fresh(Box::new(cfg)),
        &opts,
        model,
        |ac, cfg, st, pool| {
            if st.wall_s < next_eval && st.wall_s < budget_s {
                return false;
            }
            next_eval += EVAL_EVERY_S;
            let (e_vx, per, falls) = criterion(ac, cfg, model, pool);
            let passed = e_vx <= THRESHOLD_MPS && falls == 0;
            streak = if passed { streak + 1 } else { 0 };
            if passed && streak == 1 {
                first_of_streak = Some((st.wall_s, st.env_steps));
            }
            if streak >= IN_A_ROW && met.is_none() {
                met = first_of_streak;
            }
            writeln!(
                f,
                "{},{},{:.1},{e_vx:.4},{:.4},{:.4},{:.4},{falls},{passed}",
                st.iteration, st.env_steps, st.wall_s, per[0], per[1], per[2]
            )
            .ok();
            eprintln!(
                "rhyloc bench-walk: {:.0} s, iteration {}: e_vx {e_vx:.3} m/s ({:.3} / {:.3} / {:.3}), falls {falls}{}",
                st.wall_s,
                st.iteration,
                per[0],
                per[1],
                per[2],
                if passed { ", passed" } else { "" }
            );
            evals.push(WalkEval {
                iteration: st.iteration,
                env_steps: st.env_steps,
                wall_s: st.wall_s,
                e_vx,
                e_vx_per_command: per,
                falls,
                passed,
            });
            met.is_some() || st.wall_s >= budget_s
        },
    )?;
    Ok(WalkReport {
        seed,
        met_at_wall_s: met.map(|m| m.0),
        met_at_env_steps: met.map(|m| m.1),
        iterations: summary.iterations,
        evaluations: evals,
    })
}
