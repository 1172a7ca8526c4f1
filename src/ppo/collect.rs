//! Collecting a rollout: normalise, act (batched over environments), step, store.

use faer::Par;
use rand::Rng;

use super::actor_critic::{ActScratch, Acted, ActorCritic};
use super::rollout::Rollout;
use crate::env::vec_env::VecEnv;

/// What one environment reported for one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Transition {
    pub reward: f32,
    pub terminated: bool,
    pub timed_out: bool,
}

/// A vectorised environment PPO can learn from: the locomotion `VecEnv`, or a small test task.
pub trait Environment {
    fn num_envs(&self) -> usize;
    fn obs_dim(&self) -> usize;
    fn act_dim(&self) -> usize;
    /// Current observations, row-major num_envs × obs_dim (after auto-reset).
    fn obs(&self) -> &[f32];
    /// Steps every environment with its row of `actions`, resetting those that end.
    fn step(&mut self, actions: &[f32]) -> Vec<Transition>;
}

impl Environment for VecEnv {
    fn num_envs(&self) -> usize {
        VecEnv::num_envs(self)
    }
    fn obs_dim(&self) -> usize {
        VecEnv::obs_dim(self)
    }
    fn act_dim(&self) -> usize {
        VecEnv::act_dim(self)
    }
    fn obs(&self) -> &[f32] {
        VecEnv::obs(self)
    }
    fn step(&mut self, actions: &[f32]) -> Vec<Transition> {
        VecEnv::step(self, actions)
            .iter()
            .map(|r| Transition {
                reward: r.reward,
                terminated: r.terminated,
                timed_out: r.timed_out,
            })
            .collect()
    }
}

/// Fills `buf` with `buf.steps` steps of every environment and computes its advantages.
/// The normaliser is updated with each batch of observations before it is applied.
#[allow(clippy::too_many_arguments)]
pub fn collect<E: Environment>(
    env: &mut E,
    ac: &mut ActorCritic,
    buf: &mut Rollout,
    gamma: f32,
    lambda: f32,
    reward_scale: f32,
    rng: &mut impl Rng,
    par: Par,
    mut on_step: impl FnMut(&E, &[Transition]),
) {
    let (n, od, ad) = (env.num_envs(), env.obs_dim(), env.act_dim());
    assert_eq!(
        (buf.envs, buf.obs_dim, buf.act_dim),
        (n, od, ad),
        "rollout shape"
    );
    let mut s = ActScratch::default();
    let mut acted = Acted::default();
    buf.collect_std = ac.head.log_std.iter().map(|l| l.exp()).collect();
    for t in 0..buf.steps {
        ac.normalizer.update(env.obs());
        ac.act(env.obs(), n, false, rng, &mut s, &mut acted, par);
        let rows = t * n..(t + 1) * n;
        buf.obs[rows.start * od..rows.end * od].copy_from_slice(&s.obs_norm);
        buf.obs_raw[rows.start * od..rows.end * od].copy_from_slice(env.obs());
        buf.actions[rows.start * ad..rows.end * ad].copy_from_slice(&acted.actions);
        buf.means[rows.start * ad..rows.end * ad].copy_from_slice(&acted.means);
        buf.log_probs[rows.clone()].copy_from_slice(&acted.log_probs);
        buf.values[rows.clone()].copy_from_slice(&acted.values);
        let tr = env.step(&acted.actions);
        for (k, x) in tr.iter().enumerate() {
            let i = rows.start + k;
            buf.rewards[i] = x.reward * reward_scale;
            buf.dones[i] = x.terminated || x.timed_out;
            buf.timeouts[i] = x.timed_out;
        }
        on_step(env, &tr);
    }
    let last = ac.values(env.obs(), n, &mut s, par);
    buf.compute_gae(&last, gamma, lambda);
}
