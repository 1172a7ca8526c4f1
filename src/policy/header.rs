//! What a policy file says about itself: its format names and its JSON header.

use serde::{Deserialize, Serialize};

use crate::nn::Activation;
use crate::runtime::spec::RuntimeSpec;

/// Format of a policy file.
pub const FORMAT: &str = "rhyloc-policy-1";
/// Format of a checkpoint (`ppo::checkpoint`), whose header holds a [`PolicyHeader`] at
/// `policy`. Named here so that reading a policy never needs the trainer.
pub const CHECKPOINT_FORMAT: &str = "rhyloc-checkpoint-2";

/// A policy's JSON header (in a policy file, and as `policy` in a checkpoint's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyHeader {
    pub format: String,
    pub spec: RuntimeSpec,
    pub activation: Activation,
    pub hidden: Vec<usize>,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub normalizer_eps: f64,
    pub normalizer_clip: f64,
    pub normalizer_count: f64,
    pub iteration: usize,
    pub env_steps: u64,
    /// The training run's configuration as TOML.
    pub config: String,
}
