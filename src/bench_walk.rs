//! `rhyloc bench-walk`: trains RHY+INC from scratch on the walking task and reports the
//! wall time at which the walking criterion is first met.
//!
//! Criterion, evaluated every `EVAL_EVERY_S` of training wall time with the deterministic
//! policy ([`Protocol::walking_criterion`]): 8 episodes of 5 s on flat ground, v̂x cycling
//! through 0.5, 1.0, 1.5 m/s, v̂y = ω̂z = 0, no noise, randomisation or pushes; e_vx = mean
//! |vx − v̂x| over the last 4 s of each episode ≤ 0.15 m/s for the episodes together, and
//! no falls, in two evaluations in a row.
//!
//! A stricter criterion with the gait is reported from the same evaluations:
//! e_vx ≤ 0.15 m/s at each command on its own and a trot score ≥ [`TROT_MIN`] at 1 m/s
//! (the mean over the 1 m/s episodes' scored windows), again twice in a row. Training goes
//! on until both are met or the budget runs out.

use std::path::PathBuf;

use serde::Serialize;

use crate::config::Config;
use crate::error::Error;
use crate::eval::protocol::{Protocol, WALK_VX};
use crate::files::round_to;
use crate::ppo::trainer::{Start, TrainOptions, train_with};
use crate::robot::RobotModel;

pub const EVAL_EVERY_S: f64 = 120.0;
pub const THRESHOLD_MPS: f64 = 0.15;
/// Evaluations in a row that must pass.
pub const IN_A_ROW: usize = 2;
/// Trot score the gait criterion asks for at 1 m/s.
pub const TROT_MIN: f64 = 0.8;
/// The command whose episodes give the trot score (m/s).
pub const TROT_COMMAND_MPS: f32 = 1.0;

/// Counts evaluations that pass in a row and keeps when the first streak of
/// [`IN_A_ROW`] began.
#[derive(Clone, Debug, Default)]
struct Streak {
    run: usize,
    start: Option<(f64, u64)>,
    met: Option<(f64, u64)>,
}

impl Streak {
    fn push(&mut self, passed: bool, at: (f64, u64)) {
        self.run = if passed { self.run + 1 } else { 0 };
        if self.run == 1 {
            self.start = Some(at);
        }
        if self.run >= IN_A_ROW && self.met.is_none() {
            self.met = self.start;
        }
    }
}

/// One evaluation of the criterion.
#[derive(Clone, Debug, Serialize)]
pub struct WalkEval {
    pub iteration: usize,
    pub env_steps: u64,
    /// Training wall time (collection + update) when evaluated (s).
    pub wall_s: f64,
    #[serde(flatten)]
    pub measured: Measured,
    /// The walking criterion (mean e_vx, no falls).
    pub passed: bool,
    /// Also e_vx ≤ threshold at each command and trot_score ≥ [`TROT_MIN`].
    pub gait_passed: bool,
}

/// The curve's file in the output folder.
pub const CURVE_FILE: &str = "walk_curve.csv";

/// One row of `walk_curve.csv`: one evaluation of the criterion.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct CurveRow {
    pub iteration: usize,
    pub env_steps: u64,
    pub wall_s: f64,
    pub e_vx: f64,
    /// e_vx at each of [`WALK_VX`] (m/s; the names follow it, a test checks).
    #[serde(rename = "e_vx_0.5")]
    pub e_vx_0_5: f64,
    #[serde(rename = "e_vx_1.0")]
    pub e_vx_1_0: f64,
    #[serde(rename = "e_vx_1.5")]
    pub e_vx_1_5: f64,
    pub falls: usize,
    #[serde(rename = "trot_score_1.0")]
    pub trot_score: f64,
    pub passed: bool,
    pub gait_passed: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct WalkReport {
    pub seed: u64,
    /// The training wall-time budget (s).
    pub budget_s: f64,
    /// Training wall time (s) at the first of the passing evaluations in a row, if met.
    pub met_at_wall_s: Option<f64>,
    pub met_at_env_steps: Option<u64>,
    /// The same for the gait criterion (each command, trot).
    pub gait_met_at_wall_s: Option<f64>,
    pub gait_met_at_env_steps: Option<u64>,
    pub iterations: usize,
    pub evaluations: Vec<WalkEval>,
}

/// What one evaluation measured.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Measured {
    /// Mean e_vx over all episodes (m/s).
    pub e_vx: f64,
    /// e_vx per command, in [`WALK_VX`] order (m/s).
    pub e_vx_per_command: [f64; 3],
    pub falls: usize,
    /// Mean trot score of the [`TROT_COMMAND_MPS`] episodes.
    pub trot_score: f64,
}

impl Measured {
    pub fn passed(&self) -> bool {
        self.e_vx <= THRESHOLD_MPS && self.falls == 0
    }

    pub fn gait_passed(&self) -> bool {
        self.passed()
            && self.e_vx_per_command.iter().all(|&e| e <= THRESHOLD_MPS)
            && self.trot_score >= TROT_MIN
    }
}

/// Evaluates the criterion for a policy.
pub fn criterion(
    policy: &crate::policy::Policy,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
) -> Measured {
    let r = Protocol::walking_criterion().run(policy, model, pool);
    // Per command (episode i ran WALK_VX[i % 3]): mean e_vx and mean trot score.
    let mut per = [0.0f64; 3];
    let mut trot = [0.0f64; 3];
    let mut count = [0usize; 3];
    for (i, e) in r.iter().enumerate() {
        let k = i % WALK_VX.len();
        per[k] += e.e_vx;
        trot[k] += e.trot_score;
        count[k] += 1;
    }
    for k in 0..3 {
        per[k] /= count[k].max(1) as f64;
        trot[k] /= count[k].max(1) as f64;
    }
    let trot_k = WALK_VX
        .iter()
        .position(|&c| c == TROT_COMMAND_MPS)
        .expect("TROT_COMMAND_MPS is one of WALK_VX");
    Measured {
        e_vx: r.iter().map(|e| e.e_vx).sum::<f64>() / r.len() as f64,
        e_vx_per_command: per,
        falls: r.iter().filter(|e| e.fell).count(),
        trot_score: trot[trot_k],
    }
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
    crate::files::create_out_dir(&out)?;
    let curve = out.join(CURVE_FILE);
    if curve.exists() {
        std::fs::remove_file(&curve).map_err(|e| Error::Io {
            path: curve.display().to_string(),
            what: "cannot replace".into(),
            source: e,
        })?;
    }
    let mut write_err: Option<Error> = None;
    let opts = TrainOptions {
        out_dir: out.clone(),
        iterations: Some(usize::MAX / 2),
        seed: Some(seed),
        progress: false,
        evaluate: crate::eval::tracking::evaluate,
    };
    let mut evals: Vec<WalkEval> = Vec::new();
    let mut next_eval = EVAL_EVERY_S;
    let mut walk = Streak::default();
    let mut gait = Streak::default();
    let summary = train_with(
        Start::Fresh(Box::new(cfg)),
        &opts,
        model,
        |policy, st, pool| {
            if st.wall_s < next_eval && st.wall_s < budget_s {
                return false;
            }
            next_eval += EVAL_EVERY_S;
            let m = criterion(policy, model, pool);
            let (passed, gait_passed) = (m.passed(), m.gait_passed());
            walk.push(passed, (st.wall_s, st.env_steps));
            gait.push(gait_passed, (st.wall_s, st.env_steps));
            let (e_vx, per, falls, trot) = (m.e_vx, m.e_vx_per_command, m.falls, m.trot_score);
            let row = CurveRow {
                iteration: st.iteration,
                env_steps: st.env_steps,
                wall_s: round_to(st.wall_s, 1),
                e_vx: round_to(e_vx, 4),
                e_vx_0_5: round_to(per[0], 4),
                e_vx_1_0: round_to(per[1], 4),
                e_vx_1_5: round_to(per[2], 4),
                falls,
                trot_score: round_to(trot, 3),
                passed,
                gait_passed,
            };
            if let Err(e) = crate::files::append_csv(&curve, &row) {
                write_err.get_or_insert(e);
                return true;
            }
            eprintln!(
                "rhyloc bench-walk: {:.0} s, iteration {}: e_vx {e_vx:.3} m/s ({:.3} / {:.3} / {:.3}), falls {falls}, trot {trot:.2}{}",
                st.wall_s,
                st.iteration,
                per[0],
                per[1],
                per[2],
                match (passed, gait_passed) {
                    (_, true) => ", passed with the gait",
                    (true, false) => ", passed",
                    _ => "",
                }
            );
            evals.push(WalkEval {
                iteration: st.iteration,
                env_steps: st.env_steps,
                wall_s: st.wall_s,
                measured: m,
                passed,
                gait_passed,
            });
            // A gait pass is also a walking pass, so the gait streak ends both searches.
            gait.met.is_some() || st.wall_s >= budget_s
        },
    )?;
    if let Some(e) = write_err {
        return Err(e);
    }
    Ok(WalkReport {
        seed,
        budget_s,
        met_at_wall_s: walk.met.map(|m| m.0),
        met_at_env_steps: walk.met.map(|m| m.1),
        gait_met_at_wall_s: gait.met.map(|m| m.0),
        gait_met_at_env_steps: gait.met.map(|m| m.1),
        iterations: summary.iterations,
        evaluations: evals,
    })
}

impl crate::report::Report for WalkReport {
    fn text(&self) -> String {
        let say = |what: &str, met: (Option<f64>, Option<u64>)| match met {
            (Some(s), Some(n)) => format!(
                "seed {}: {what} met after {:.1} min of training ({n} env steps)",
                self.seed,
                s / 60.0
            ),
            // A run stopped with Ctrl-C ends before its budget: say when.
            _ => format!(
                "seed {}: {what} not met (last evaluation at {:.1} min of training; {} iterations; budget {} min)",
                self.seed,
                self.evaluations.last().map_or(0.0, |e| e.wall_s) / 60.0,
                self.iterations,
                self.budget_s / 60.0
            ),
        };
        [
            say("criterion", (self.met_at_wall_s, self.met_at_env_steps)),
            say(
                &format!(
                    "criterion with the gait (each command, trot_score >= {TROT_MIN} at {TROT_COMMAND_MPS} m/s)"
                ),
                (self.gait_met_at_wall_s, self.gait_met_at_env_steps),
            ),
        ]
        .join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_columns_name_the_criterions_commands() {
        let dir = std::env::temp_dir().join(format!("rhyloc-curve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(CURVE_FILE);
        let row = CurveRow {
            iteration: 3,
            env_steps: 10,
            wall_s: 1.5,
            e_vx: 0.2,
            e_vx_0_5: 0.1,
            e_vx_1_0: 0.2,
            e_vx_1_5: 0.3,
            falls: 1,
            trot_score: 0.5,
            passed: false,
            gait_passed: false,
        };
        crate::files::append_csv(&path, &row).unwrap();
        let header = std::fs::read_to_string(&path).unwrap();
        let header = header.lines().next().unwrap().to_string();
        for v in WALK_VX {
            assert!(header.contains(&format!("e_vx_{v:.1},")), "{header}");
        }
        assert!(header.contains(&format!("trot_score_{TROT_COMMAND_MPS:.1}")));
        let back: Vec<CurveRow> = crate::files::read_csv(&path, "curve").unwrap();
        assert_eq!(back, [row]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn met_is_the_first_of_two_passes_in_a_row() {
        let mut s = Streak::default();
        for (k, passed) in [true, false, true, true, false, true, true]
            .into_iter()
            .enumerate()
        {
            s.push(passed, (k as f64 * 120.0, k as u64));
        }
        assert_eq!(s.met, Some((240.0, 2)), "a lone pass does not count");
    }

    #[test]
    fn the_gait_criterion_asks_each_command_and_the_trot() {
        let ok = Measured {
            e_vx: 0.12,
            e_vx_per_command: [0.10, 0.12, 0.14],
            falls: 0,
            trot_score: 0.85,
        };
        assert!(ok.passed() && ok.gait_passed());
        let one_command_off = Measured {
            e_vx_per_command: [0.16, 0.10, 0.10],
            ..ok
        };
        assert!(one_command_off.passed() && !one_command_off.gait_passed());
        let no_trot = Measured {
            trot_score: 0.79,
            ..ok
        };
        assert!(no_trot.passed() && !no_trot.gait_passed());
        let fell = Measured { falls: 1, ..ok };
        assert!(!fell.passed() && !fell.gait_passed());
    }
}
