//! Evaluating a policy: command tracking, falls and the trot score of the deterministic
//! policy on fixed commands (docs/spec.md §6). [`tracking`] (the learning-curve measure) and
//! `rhyloc eval` both run their episodes through [`run_episode`]. Everything here takes a
//! [`Policy`]: evaluation never needs the trainer.

pub mod figures;
pub mod gait;
pub mod plot;
pub mod protocol;
pub mod record;
pub mod stride_figure;
pub mod sweep_table;
pub mod tracking;
pub mod video;

use rayon::prelude::*;
use serde::Serialize;

use crate::config::TerrainKind;
use crate::env::{Env, EnvParams};
use crate::policy::{ActScratch, Policy};
use crate::robot::{NUM_LEGS, RobotModel};
use crate::sim::Terrain;
use protocol::Protocol;

/// How the evaluation environments differ from the training ones: never noise or
/// randomisation; terrain and pushes as asked.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalSetup {
    pub terrain: TerrainKind,
    pub pushes: bool,
    pub episode_s: f64,
    /// Errors are averaged from this time on (s).
    pub score_from_s: f64,
    pub seed: u64,
}

/// One episode's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeResult {
    pub command: [f32; 3],
    /// Mean |v̂x − vx| (m/s) and |ω̂z − ωz| (rad/s) over the scored window.
    pub e_vx: f64,
    pub e_wz: f64,
    pub fell: bool,
    /// Trot score of the scored window (see [`trot_score`]).
    pub trot_score: f64,
}

/// Agreement of diagonal legs' contacts minus agreement of lateral pairs, clipped to
/// [0, 1]: 1 for a perfect trot (diagonals together, left and right apart), 0 for
/// standing, pronking, pacing or bounding.
pub fn trot_score(contacts: &[[bool; NUM_LEGS]]) -> f64 {
    if contacts.is_empty() {
        return 0.0;
    }
    let p = gait::PairAgreement::of(contacts);
    (p.diagonal - p.lateral).clamp(0.0, 1.0)
}

/// What happened at every policy step of the scored window of an episode.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub t_s: Vec<f64>,
    /// Base velocity (body frame): vx, vy (m/s), ωz (rad/s).
    pub vel_body: Vec<[f32; 3]>,
    pub contacts: Vec<[bool; NUM_LEGS]>,
    pub foot_height_m: Vec<[f32; NUM_LEGS]>,
    /// Horizontal speed of each foot over the ground (world frame, m/s).
    pub foot_speed_xy_mps: Vec<[f32; NUM_LEGS]>,
    /// Each foot relative to the base in the body frame (m).
    pub foot_body_m: Vec<[[f32; 3]; NUM_LEGS]>,
    pub rg_phase: Vec<[f32; NUM_LEGS]>,
    pub rg_freq_hz: Vec<[f32; NUM_LEGS]>,
}

/// Runs one episode of the deterministic policy under `command`.
pub fn run_episode(
    policy: &Policy,
    model: &RobotModel,
    setup: &EvalSetup,
    command: [f32; 3],
    index: u64,
) -> EpisodeResult {
    run_episode_traced(policy, model, setup, command, index).0
}

/// [`run_episode`], also returning the [`Trace`] of its scored window.
pub fn run_episode_traced(
    policy: &Policy,
    model: &RobotModel,
    setup: &EvalSetup,
    command: [f32; 3],
    index: u64,
) -> (EpisodeResult, Trace) {
    run_episode_observed(policy, model, setup, command, index, &mut |_, _| {})
}

/// [`run_episode_traced`], also calling `observe(t_s, state)` after every policy step of
/// the whole episode (t_s from the episode's start), as a recorder needs.
pub fn run_episode_observed(
    policy: &Policy,
    model: &RobotModel,
    setup: &EvalSetup,
    command: [f32; 3],
    index: u64,
    observe: &mut dyn FnMut(f64, &crate::sim::RobotState),
) -> (EpisodeResult, Trace) {
    let mut c = policy.config.clone();
    c.env.noise.enabled = false;
    c.env.randomization.enabled = false;
    c.env.push.enabled = setup.pushes;
    c.env.drag.enabled = false; // evaluations push (the paper's protocol), never pull
    c.env.episode_s = setup.episode_s + 1.0;
    c.env.hills_start_spread_m = 0.0;
    c.env.command.vx = [command[0] as f64; 2];
    c.env.command.vy = [command[1] as f64; 2];
    c.env.command.wz = [command[2] as f64; 2];
    c.env.command.resample_s = 0.0; // one command for the whole episode
    let p = EnvParams::new(&c, model);
    let terrain = Terrain::new(setup.terrain, &c.sim.terrain, setup.seed);
    let mut env = Env::new(&p, model, &c, terrain, setup.seed, index);
    let mut obs = vec![0.0; p.mode.obs_dim()];
    let mut s = ActScratch::default();
    let steps = (setup.episode_s / c.env.policy_dt_s).round() as usize;
    let from = (setup.score_from_s / c.env.policy_dt_s).round() as usize;
    let (mut ex, mut ew, mut n, mut fell) = (0.0f64, 0.0f64, 0usize, false);
    let mut tr = Trace::default();
    for t in 0..steps {
        env.observe(&p, &mut obs);
        let a = policy.act(&obs, &mut s).to_vec();
        let r = env.step(&p, &a, 1.0);
        let st = env.sim().state();
        observe((t + 1) as f64 * c.env.policy_dt_s, &st);
        if t >= from {
            ex += (st.base_lin_vel_body.x - command[0]).abs() as f64;
            ew += (st.base_ang_vel_body.z - command[2]).abs() as f64;
            n += 1;
            tr.t_s.push(st.time_s - env.episode_start_s());
            tr.vel_body.push([
                st.base_lin_vel_body.x,
                st.base_lin_vel_body.y,
                st.base_ang_vel_body.z,
            ]);
            tr.contacts.push(st.foot_contact);
            tr.foot_height_m.push(st.foot_height_m);
            tr.foot_speed_xy_mps.push(std::array::from_fn(|l| {
                let v = st.foot_vel_world[l];
                v.x.hypot(v.y)
            }));
            let inv = st.base_rot_world.inverse();
            tr.foot_body_m.push(std::array::from_fn(|l| {
                (inv * (st.foot_pos_world_m[l] - st.base_pos_world_m)).to_array()
            }));
            tr.rg_phase.push(env.rhythm().phase);
            tr.rg_freq_hz.push(env.rhythm().freq_hz);
        }
        if r.terminated {
            fell = true;
            env.reset(&p);
        }
    }
    let n = n.max(1) as f64;
    let result = EpisodeResult {
        command,
        e_vx: ex / n,
        e_wz: ew / n,
        fell,
        trot_score: trot_score(&tr.contacts),
    };
    (result, tr)
}

/// Runs `commands` in parallel on `pool`, episode i with random stream i.
pub fn run_episodes(
    policy: &Policy,
    model: &RobotModel,
    setup: &EvalSetup,
    commands: &[[f32; 3]],
    pool: &rayon::ThreadPool,
) -> Vec<EpisodeResult> {
    pool.install(|| {
        commands
            .par_iter()
            .enumerate()
            .map(|(i, cmd)| run_episode(policy, model, setup, *cmd, i as u64))
            .collect()
    })
}

/// The command whose episode gives the reported trot score (m/s).
pub const TROT_SCORE_VX: f32 = 1.0;

/// What `rhyloc eval --checkpoint` reports.
#[derive(Clone, Debug, Serialize)]
pub struct EvalReport {
    /// Mean of e_vx over the forward-speed grid (m/s).
    pub e_vx: f64,
    /// Mean of e_wz over the yaw-rate grid (rad/s).
    pub e_wz: f64,
    pub falls: usize,
    pub episodes: usize,
    /// Trot score of the v̂x = 1 m/s episode.
    pub trot_score: f64,
    pub terrain: TerrainKind,
    pub pushes: bool,
    pub episode_s: f64,
    pub per_episode: Vec<EpisodeResult>,
}

/// The tracking evaluation of `rhyloc eval`: `protocol` is [`Protocol::eval`], perhaps
/// on other ground ([`Protocol::with`]), or one episode of it ([`Protocol::only`]),
/// whose errors and trot score are then the report's.
pub fn evaluate(
    policy: &Policy,
    model: &RobotModel,
    protocol: &Protocol,
    pool: &rayon::ThreadPool,
) -> EvalReport {
    let r = protocol.run(policy, model, pool);
    let setup = &protocol.setup;
    let mean = |v: &[EpisodeResult], f: fn(&EpisodeResult) -> f64| {
        v.iter().map(f).sum::<f64>() / v.len() as f64
    };
    // The grid: forward speeds first, then yaw rates; one episode stands for both.
    let (forward, turning, trot) = if r.len() == 1 {
        (&r[..], &r[..], r[0].trot_score)
    } else {
        let k = protocol::EVAL_VX.len();
        let trot = r[..k]
            .iter()
            .find(|e| e.command[0] == TROT_SCORE_VX)
            .map_or(0.0, |e| e.trot_score);
        (&r[..k], &r[k..], trot)
    };
    EvalReport {
        e_vx: mean(forward, |e| e.e_vx),
        e_wz: mean(turning, |e| e.e_wz),
        falls: r.iter().filter(|e| e.fell).count(),
        episodes: r.len(),
        trot_score: trot,
        terrain: setup.terrain,
        pushes: setup.pushes,
        episode_s: setup.episode_s,
        per_episode: r,
    }
}

impl crate::report::Report for EvalReport {
    fn text(&self) -> String {
        let mut lines: Vec<String> = self
            .per_episode
            .iter()
            .map(|e| {
                format!(
                    "command ({:.2}, {:.2}, {:.2})  e_vx {:.3}  e_wz {:.3}  fell {}  trot {:.2}",
                    e.command[0], e.command[1], e.command[2], e.e_vx, e.e_wz, e.fell, e.trot_score
                )
            })
            .collect();
        lines.push(format!(
            "e_vx {:.3} m/s  e_wz {:.3} rad/s  falls {}/{}  trot_score {:.2}",
            self.e_vx, self.e_wz, self.falls, self.episodes, self.trot_score
        ));
        lines.join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trot_score_of_constructed_gaits() {
        let trot: Vec<[bool; 4]> = (0..100)
            .map(|t| {
                if t % 20 < 10 {
                    [true, false, false, true]
                } else {
                    [false, true, true, false]
                }
            })
            .collect();
        assert_eq!(trot_score(&trot), 1.0);
        let stand = vec![[true; 4]; 50];
        assert_eq!(trot_score(&stand), 0.0);
        let pace: Vec<[bool; 4]> = (0..100)
            .map(|t| {
                if t % 20 < 10 {
                    [true, false, true, false]
                } else {
                    [false, true, false, true]
                }
            })
            .collect();
        assert_eq!(trot_score(&pace), 0.0);
        let bound: Vec<[bool; 4]> = (0..100)
            .map(|t| {
                if t % 20 < 10 {
                    [true, true, false, false]
                } else {
                    [false, false, true, true]
                }
            })
            .collect();
        assert_eq!(trot_score(&bound), 0.0);
        // A trot with a short all-stance phase at each switch scores in between.
        let mut walkish = trot.clone();
        for (t, c) in walkish.iter_mut().enumerate() {
            if t % 10 < 2 {
                *c = [true; 4];
            }
        }
        let s = trot_score(&walkish);
        assert!(s > 0.5 && s < 1.0, "{s}");
    }
}
