//! Tracking errors of the deterministic policy on a fixed set of commands, as the paper
//! measures learning speed (Fig. 4, SPEC.md §6): flat ground, no noise, no pushes, no
//! randomisation, the same seeds every time.

use rayon::prelude::*;

use super::actor_critic::{ActScratch, ActorCritic};
use crate::config::Config;
use crate::env::{Env, EnvParams};
use crate::robot::RobotModel;
use crate::sim::Terrain;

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
pub fn evaluate(
    ac: &ActorCritic,
    cfg: &Config,
    model: &RobotModel,
    pool: &rayon::ThreadPool,
) -> Tracking {
    let mut c = cfg.clone();
    c.env.noise.enabled = false;
    c.env.push.enabled = false;
    c.env.randomization.enabled = false;
    c.env.hills_fraction = 0.0;
    c.env.episode_s = EPISODE_S + 1.0;
    let commands: Vec<[f32; 3]> = VX_COMMANDS
        .iter()
        .map(|&v| [v, 0.0, 0.0])
        .chain(WZ_COMMANDS.iter().map(|&w| [0.5, 0.0, w]))
        .collect();
    let results: Vec<(f64, bool)> = pool.install(|| {
        commands
            .par_iter()
            .enumerate()
            .map(|(i, cmd)| {
                let mut ci = c.clone();
                ci.env.command.vx = [cmd[0] as f64; 2];
                ci.env.command.vy = [cmd[1] as f64; 2];
                ci.env.command.wz = [cmd[2] as f64; 2];
                let p = EnvParams::new(&ci, model);
                let mut env = Env::new(&p, model, &ci, Terrain::Flat, SEED, i as u64);
                let mut obs = vec![0.0; p.mode.obs_dim()];
                let mut s = ActScratch::default();
                let steps = (EPISODE_S / ci.env.policy_dt_s).round() as usize;
                let from = (SCORE_FROM_S / ci.env.policy_dt_s).round() as usize;
                let (mut err, mut n, mut fell) = (0.0f64, 0usize, false);
                for t in 0..steps {
                    env.observe(&p, &mut obs);
                    let a = ac.act_mean(&obs, &mut s).to_vec();
                    let r = env.step(&p, &a, 1.0);
                    if r.terminated {
                        fell = true;
                        env.reset(&p);
                    }
                    if t >= from {
                        let st = env.sim().state();
                        err += if i < VX_COMMANDS.len() {
                            (st.base_lin_vel_body.x - cmd[0]).abs() as f64
                        } else {
                            (st.base_ang_vel_body.z - cmd[2]).abs() as f64
                        };
                        n += 1;
                    }
                }
                (err / n.max(1) as f64, fell)
            })
            .collect()
    });
    let k = VX_COMMANDS.len();
    let mean = |r: &[(f64, bool)]| r.iter().map(|x| x.0).sum::<f64>() / r.len() as f64;
    Tracking {
        e_vx: mean(&results[..k]),
        e_wz: mean(&results[k..]),
        falls: results.iter().filter(|r| r.1).count(),
    }
}
