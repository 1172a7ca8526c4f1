//! The fixed evaluations rhyloc runs, each one named [`Protocol`]: which commands, how long,
//! which window is scored, on what ground, from which seed. Every figure a command reports
//! comes from one of these, so two figures are comparable exactly when their protocols are.

use serde::Serialize;

use super::episode::{EpisodeResult, EvalSetup, run_episodes};
use crate::config::TerrainKind;
use crate::policy::Policy;
use crate::robot::RobotModel;

/// A set of episodes of the deterministic policy: episode i runs `commands[i]` (v̂x, v̂y in
/// m/s, ω̂z in rad/s) with random stream i, under `setup`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Protocol {
    pub name: &'static str,
    pub commands: Vec<[f32; 3]>,
    #[serde(skip)]
    pub setup: EvalSetup,
}

/// Forward speeds of the learning curve (m/s) for e_vx, with v̂y = ω̂z = 0.
pub const CURVE_VX: [f32; 4] = [0.5, 1.0, 1.5, 2.0];
/// Yaw rates of the learning curve (rad/s) for e_wz, at v̂x = [`TURN_VX`].
pub const CURVE_WZ: [f32; 4] = [-1.0, -0.5, 0.5, 1.0];
/// Forward speed of every yaw-rate episode (m/s).
pub const TURN_VX: f32 = 0.5;
/// Seed of the learning curve's and `rhyloc eval`'s environments.
pub const EVAL_SEED: u64 = 12345;
/// `rhyloc eval`'s forward-speed grid (m/s) and yaw-rate grid (rad/s).
pub const EVAL_VX: [f32; 6] = [0.3, 0.6, 1.0, 1.4, 1.7, 2.0];
pub const EVAL_WZ: [f32; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];
/// Walking criterion: speeds cycled over its episodes (m/s), episodes, length and the
/// scored last part (s).
pub const WALK_VX: [f32; 3] = [0.5, 1.0, 1.5];
pub const WALK_EPISODES: usize = 8;
pub const WALK_EPISODE_S: f64 = 5.0;
pub const WALK_SCORED_LAST_S: f64 = 4.0;
/// Command grids of the tracking figure, per axis (v̂x, v̂y, ω̂z; the other two 0), and the
/// repeats per command (different initial RG phases and streams).
pub const GRID_VX: [f32; 8] = [0.3, 0.55, 0.8, 1.05, 1.3, 1.55, 1.8, 2.0];
pub const GRID_VY: [f32; 9] = [-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0];
pub const GRID_WZ: [f32; 9] = [-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0];
pub const GRIDS: [(&str, &[f32]); 3] = [("vx", &GRID_VX), ("vy", &GRID_VY), ("wz", &GRID_WZ)];
pub const REPEATS: usize = 5;
/// The gait-verdict episode's speed (m/s) and length (s).
pub const GAIT_VX: f32 = 1.0;
pub const GAIT_EPISODE_S: f64 = 10.0;

fn forward_then_turning(vx: &[f32], wz: &[f32]) -> Vec<[f32; 3]> {
    vx.iter()
        .map(|&v| [v, 0.0, 0.0])
        .chain(wz.iter().map(|&w| [TURN_VX, 0.0, w]))
        .collect()
}

fn flat(episode_s: f64, score_from_s: f64, seed: u64) -> EvalSetup {
    EvalSetup {
        terrain: TerrainKind::Flat,
        pushes: false,
        episode_s,
        score_from_s,
        seed,
    }
}

impl Protocol {
    /// The learning curve's measure (`tracking.csv`, the paper's Fig. 4): 4 forward speeds
    /// then 4 yaw rates, 3 s on flat ground scored from 1 s.
    pub fn learning_curve() -> Protocol {
        Protocol {
            name: "learning_curve",
            commands: forward_then_turning(&CURVE_VX, &CURVE_WZ),
            setup: flat(3.0, 1.0, EVAL_SEED),
        }
    }

    /// `rhyloc eval --checkpoint`: 6 forward speeds then 5 yaw rates, 10 s scored from 1 s;
    /// the command line may change the ground, pushes, length and seed.
    pub fn eval() -> Protocol {
        Protocol {
            name: "eval",
            commands: forward_then_turning(&EVAL_VX, &EVAL_WZ),
            setup: flat(10.0, 1.0, EVAL_SEED),
        }
    }

    /// `rhyloc bench-walk`'s walking criterion: 8 episodes cycling 0.5, 1, 1.5 m/s, 5 s,
    /// the last 4 s scored.
    pub fn walking_criterion() -> Protocol {
        Protocol {
            name: "walking_criterion",
            commands: (0..WALK_EPISODES)
                .map(|i| [WALK_VX[i % WALK_VX.len()], 0.0, 0.0])
                .collect(),
            setup: flat(WALK_EPISODE_S, WALK_EPISODE_S - WALK_SCORED_LAST_S, 777),
        }
    }

    /// The gait verdict's one episode (`eval --out`, `eval --sweep`): 1 m/s for 10 s.
    pub fn gait() -> Protocol {
        Protocol {
            name: "gait",
            commands: vec![[GAIT_VX, 0.0, 0.0]],
            setup: flat(GAIT_EPISODE_S, 1.0, 7),
        }
    }

    /// The figures' command-tracking episodes (`eval --out`, the paper's Fig. 5): every
    /// value of each axis's grid [`REPEATS`] times (in the order of
    /// [`tracking_figure_jobs`]), 6 s scored from 1 s.
    pub fn tracking_figure() -> Protocol {
        Protocol {
            name: "tracking_figure",
            commands: tracking_figure_jobs()
                .into_iter()
                .map(|(axis, value, _)| {
                    let mut c = [0.0; 3];
                    c[axis] = value;
                    c
                })
                .collect(),
            setup: flat(6.0, 1.0, 7),
        }
    }

    /// The same protocol on other ground, with or without pushes, for another length or
    /// from another seed (`rhyloc eval --terrain --pushes --seconds --seed`).
    pub fn with(mut self, terrain: TerrainKind, pushes: bool, episode_s: f64, seed: u64) -> Self {
        self.setup = EvalSetup {
            terrain,
            pushes,
            episode_s,
            seed,
            ..self.setup
        };
        self
    }

    /// The same protocol with one episode, at `command` (v̂x, v̂y in m/s, ω̂z in rad/s;
    /// `rhyloc eval --command`).
    pub fn only(mut self, command: [f32; 3]) -> Self {
        self.commands = vec![command];
        self
    }

    /// Runs every episode in parallel on `pool`.
    pub fn run(
        &self,
        policy: &Policy,
        model: &RobotModel,
        pool: &rayon::ThreadPool,
    ) -> Vec<EpisodeResult> {
        run_episodes(policy, model, &self.setup, &self.commands, pool)
    }
}

/// (axis, value, repeat) of each tracking-figure episode, axis 0–2 for v̂x, v̂y, ω̂z.
pub fn tracking_figure_jobs() -> Vec<(usize, f32, usize)> {
    let mut jobs = Vec::new();
    for (axis, (_, grid)) in GRIDS.iter().enumerate() {
        for &value in grid.iter() {
            for r in 0..REPEATS {
                jobs.push((axis, value, r));
            }
        }
    }
    jobs
}
