//! The full training state in one safetensors file: the policy (its tensors and
//! [`PolicyHeader`], exactly as a policy file has them), the Gaussian head's log σ, the
//! critic, Adam's moments, and the training counters and RNG state. A checkpoint is
//! therefore also readable as a policy ([`Policy::from_bytes`]); a policy file is refused
//! here, since it has no critic or optimiser. Written atomically.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::actor_critic::ActorCritic;
use crate::config::Config;
use crate::error::Error;
use crate::nn::{Activation, Adam, GaussianHead};
use crate::policy::tensors::{TensorReader, TensorWriter};
use crate::policy::{self, Policy, PolicyHeader, RuntimeSpec, legacy};

/// Format version written into every checkpoint.
pub const FORMAT: &str = policy::CHECKPOINT_FORMAT;

/// Everything besides tensors, stored as one JSON metadata entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub format: String,
    pub policy: PolicyHeader,
    pub train_state: TrainState,
    pub adam_betas_eps: [f32; 3],
}

/// Counters and scalars of a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// Iterations completed.
    pub iteration: usize,
    pub env_steps: u64,
    pub wall_s: f64,
    pub k_c: f64,
    pub learning_rate: f32,
    pub adam_t: u64,
    /// The trainer's ChaCha8 stream: seed, stream and word position.
    pub rng_seed: [u8; 32],
    pub rng_stream: u64,
    pub rng_word_pos: u128,
    pub normalizer_count: f64,
    /// The schedule's axis value at which its gated clock started (`schedule.start_share`);
    /// absent while it has not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule_started: Option<f64>,
}

/// Everything a checkpoint holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub config: Config,
    /// The runtime contract of the policy it holds.
    pub spec: RuntimeSpec,
    pub ac: ActorCritic,
    pub adam: Adam<f32>,
    pub state: TrainState,
}

impl Checkpoint {
    /// The policy it holds (normaliser and actor copied).
    pub fn policy(&self) -> Policy {
        let s = &self.state;
        self.ac
            .policy(&self.spec, &self.config, s.iteration, s.env_steps)
    }

    /// Serialises to bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, Error> {
        let policy = self.policy();
        let mut t = TensorWriter::default();
        policy.write_tensors(&mut t);
        t.f32s("log_std", vec![self.ac.head.dim()], &self.ac.head.log_std);
        t.mlp("critic", &self.ac.critic);
        for (i, (m, v)) in self.adam.m.iter().zip(&self.adam.v).enumerate() {
            t.f32s(format!("adam.m.{i:02}"), vec![m.len()], m);
            t.f32s(format!("adam.v.{i:02}"), vec![v.len()], v);
        }
        t.serialize(&Header {
            format: FORMAT.into(),
            policy: policy.header()?,
            train_state: self.state.clone(),
            adam_betas_eps: [self.adam.beta1, self.adam.beta2, self.adam.eps],
        })
    }

    /// Writes atomically: `path.tmp`, flushed, then renamed over `path`.
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        crate::files::write_atomic(path, &self.to_bytes()?)
    }

    /// Reads a checkpoint, checking every tensor's shape against the networks its header
    /// describes.
    pub fn load(path: &Path) -> Result<Checkpoint, Error> {
        let file = path.display().to_string();
        let bytes = crate::files::read_bytes(path, "cannot read checkpoint")?;
        Checkpoint::from_bytes(&bytes, &file)
    }

    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Checkpoint, Error> {
        let mut r = TensorReader::parse(bytes, file)?;
        let policy_header = match r.format() {
            FORMAT => r.header_as("/policy")?,
            legacy::CHECKPOINT_FORMAT_V1 => legacy::policy_header(&r)?,
            policy::FORMAT => {
                return Err(r.error(
                    "is a policy file (actor and normaliser only, no critic or optimiser \
                     state): this needs a training checkpoint, such as a run's \
                     last.safetensors or checkpoints/iter_*.safetensors",
                ));
            }
            other => {
                return Err(r.error(format!(
                    "format '{other}' is not a rhyloc checkpoint ({FORMAT})"
                )));
            }
        };
        let state: TrainState = r.header_as("/train_state")?;
        let adam_betas_eps: [f32; 3] = r.header_as("/adam_betas_eps")?;
        let policy = Policy::from_header(policy_header, &mut r)?;
        let (od, ad) = (policy.obs_dim(), policy.act_dim());
        let activation: Activation = policy.actor.activation;
        let mut critic_sizes = vec![od];
        critic_sizes.extend(&policy.config.ppo.hidden);
        critic_sizes.push(1);
        let ac = ActorCritic {
            normalizer: policy.normalizer,
            actor: policy.actor,
            head: GaussianHead {
                log_std: r.f32s("log_std", &[ad])?,
            },
            critic: r.mlp("critic", &critic_sizes, activation)?,
        };
        let sizes = ac.param_sizes();
        let mut adam = Adam::new(state.learning_rate, &sizes);
        [adam.beta1, adam.beta2, adam.eps] = adam_betas_eps;
        adam.t = state.adam_t;
        for (i, &n) in sizes.iter().enumerate() {
            adam.m[i] = r.f32s(&format!("adam.m.{i:02}"), &[n])?;
            adam.v[i] = r.f32s(&format!("adam.v.{i:02}"), &[n])?;
        }
        Ok(Checkpoint {
            config: policy.config,
            spec: policy.spec,
            ac,
            adam,
            state,
        })
    }
}
