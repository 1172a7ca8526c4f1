//! Tracking errors of the deterministic policy on a fixed set of commands, as the paper
//! measures learning speed (Fig. 4, docs/spec.md §6): flat ground, no noise, no pushes, no
//! randomisation, the same seeds every time.

use super::{EvalSetup, run_episodes};
use crate::config::TerrainKind;
use crate::policy::Policy;
use crate::robot::RobotModel;

/// Forward-speed commands (m/s) for e_vx, with v̂y = ω̂z = 0.
pub const VX_COMMANDS: [f32; 4] = [0.5, 1.0, 1.5, 2.0];
/// Yaw-rate commands (rad/s) for e_wz, with v̂x = 0.5 m/s, v̂y = 0.
pub const WZ_COMMANDS: [f32; 4] = [-1.0, -0.5, 0.5, 1.0];
/// Episode length (s) and the start of the scored window (s).
pub const EPISODE_S: f64 = 3.0;
pub const SCORE_FROM_S: f64 = 1.0;
/// Seed of the evaluation environments.
pub const SEED: u64 = 12345;

/// Mean absolute errors (m/s and rad/s) and the falls among the episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Tracking {
    pub e_vx: f64,
    pub e_wz: f64,
    pub falls: usize,
}

/// Runs the 8 fixed episodes with the policy's mean action.
pub fn evaluate(policy: &Policy, model: &RobotModel, pool: &rayon::ThreadPool) -> Tracking {
    let setup = EvalSetup {
        terrain: TerrainKind::Flat,
        pushes: false,
        episode_s: EPISODE_S,
        score_from_s: SCORE_FROM_S,
        seed: SEED,
    };
    let commands: Vec<[f32; 3]> = VX_COMMANDS
        .iter()
        .map(|&v| [v, 0.0, 0.0])
        .chain(WZ_COMMANDS.iter().map(|&w| [0.5, 0.0, w]))
        .collect();
    let r = run_episodes(policy, model, &setup, &commands, pool);
    let k = VX_COMMANDS.len();
    Tracking {
        e_vx: r[..k].iter().map(|e| e.e_vx).sum::<f64>() / k as f64,
        e_wz: r[k..].iter().map(|e| e.e_wz).sum::<f64>() / (r.len() - k) as f64,
        falls: r.iter().filter(|e| e.fell).count(),
    }
}
