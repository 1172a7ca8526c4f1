//! The networks PPO trains: an actor MLP with a Gaussian head and a critic MLP, both fed
//! the normalised observation (docs/spec.md §5).

use faer::Par;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::config::Config;
use crate::nn::{Activation, GaussianHead, Mlp, MlpCache, Normalizer};
use crate::policy::{Policy, RuntimeSpec};

#[derive(Clone, Debug, PartialEq)]
pub struct ActorCritic {
    pub normalizer: Normalizer,
    pub actor: Mlp<f32>,
    pub head: GaussianHead<f32>,
    pub critic: Mlp<f32>,
}

/// Reusable buffers for batched inference.
#[derive(Default)]
pub struct ActScratch {
    pub obs_norm: Vec<f32>,
    pub actor: MlpCache<f32>,
    pub critic: MlpCache<f32>,
}

/// What acting on a batch produced (each row-major, one row per environment).
#[derive(Clone, Debug, Default)]
pub struct Acted {
    pub actions: Vec<f32>,
    pub means: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
}

impl ActorCritic {
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        activation: Activation,
        init_std: f64,
        rng: &mut impl Rng,
    ) -> Self {
        let sizes = |out: usize| {
            let mut s = vec![obs_dim];
            s.extend_from_slice(hidden);
            s.push(out);
            s
        };
        ActorCritic {
            normalizer: Normalizer::new(obs_dim),
            actor: Mlp::new(&sizes(act_dim), activation, rng),
            head: GaussianHead::new(act_dim, init_std),
            critic: Mlp::new(&sizes(1), activation, rng),
        }
    }

    pub fn obs_dim(&self) -> usize {
        self.actor.n_in()
    }

    pub fn act_dim(&self) -> usize {
        self.actor.n_out()
    }

    /// Samples actions for `n` raw observations (row-major n × obs_dim); with
    /// `deterministic` the actions are the means.
    #[allow(clippy::too_many_arguments)]
    pub fn act(
        &self,
        obs: &[f32],
        n: usize,
        deterministic: bool,
        rng: &mut impl Rng,
        s: &mut ActScratch,
        out: &mut Acted,
        par: Par,
    ) {
        let (od, ad) = (self.obs_dim(), self.act_dim());
        s.obs_norm.resize(n * od, 0.0);
        self.normalizer.apply(obs, &mut s.obs_norm);
        self.actor.forward(&s.obs_norm, n, &mut s.actor, par);
        self.critic.forward(&s.obs_norm, n, &mut s.critic, par);
        out.means.clear();
        out.means.extend_from_slice(&s.actor.out);
        out.values.clear();
        out.values.extend_from_slice(&s.critic.out);
        out.actions.resize(n * ad, 0.0);
        out.log_probs.resize(n, 0.0);
        let mut eps = vec![0.0f32; ad];
        for i in 0..n {
            let mean = &out.means[i * ad..(i + 1) * ad];
            let a = &mut out.actions[i * ad..(i + 1) * ad];
            if deterministic {
                a.copy_from_slice(mean);
            } else {
                eps.iter_mut().for_each(|e| *e = StandardNormal.sample(rng));
                self.head.sample(mean, &eps, a);
            }
            out.log_probs[i] = self.head.log_prob(mean, a);
        }
    }

    /// The deployable part: normaliser and actor (copied), with the runtime contract and
    /// the run's config and counters.
    pub fn policy(
        &self,
        spec: &RuntimeSpec,
        config: &Config,
        iteration: usize,
        env_steps: u64,
    ) -> Policy {
        Policy {
            spec: spec.clone(),
            normalizer: self.normalizer.clone(),
            actor: self.actor.clone(),
            config: config.clone(),
            iteration,
            env_steps,
        }
    }

    /// V(s) for `n` raw observations.
    pub fn values(&self, obs: &[f32], n: usize, s: &mut ActScratch, par: Par) -> Vec<f32> {
        s.obs_norm.resize(n * self.obs_dim(), 0.0);
        self.normalizer.apply(obs, &mut s.obs_norm);
        self.critic.forward(&s.obs_norm, n, &mut s.critic, par);
        s.critic.out.clone()
    }

    /// Every trainable buffer, in a fixed order: actor, log σ, critic.
    pub fn params(&self) -> Vec<&[f32]> {
        let mut p = self.actor.params();
        p.push(&self.head.log_std);
        p.extend(self.critic.params());
        p
    }

    pub fn params_mut(&mut self) -> Vec<&mut [f32]> {
        let mut p = self.actor.params_mut();
        p.push(&mut self.head.log_std);
        p.extend(self.critic.params_mut());
        p
    }

    pub fn param_sizes(&self) -> Vec<usize> {
        self.params().iter().map(|b| b.len()).collect()
    }
}
