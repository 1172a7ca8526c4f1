//! Evaluating a policy: command tracking, falls and the trot score of the deterministic
//! policy on fixed commands (docs/spec.md §6). [`tracking`] (the learning-curve measure) and
//! `rhyloc eval` both run their episodes through [`run_episode`]. Everything here takes a
//! [`Policy`]: evaluation never needs the trainer.

pub mod episode;
pub mod figures;
pub mod gait;
pub mod protocol;
pub mod record;
pub mod stride_figure;
pub mod sweep_table;
pub mod tracking;
pub mod video;

use serde::Serialize;

use crate::config::TerrainKind;
use crate::policy::Policy;
use crate::robot::RobotModel;
pub use episode::{
    EpisodeResult, EvalSetup, Trace, run_episode, run_episode_observed, run_episode_traced,
    run_episodes, trot_score,
};
use protocol::Protocol;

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
