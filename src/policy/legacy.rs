//! Checkpoints of the first format (`rhyloc-checkpoint-1`) predate policy files: their
//! header has the network's description and the config but no [`RuntimeSpec`]. Every such
//! checkpoint was trained on the bundled Mini Cheetah (robot choice came later), so the
//! spec is derived from its config and that robot.

use super::header::{FORMAT, PolicyHeader};
use super::tensors::TensorReader;
use crate::config::Config;
use crate::error::Error;
use crate::runtime::spec::RuntimeSpec;

pub const CHECKPOINT_FORMAT_V1: &str = "rhyloc-checkpoint-1";

#[derive(serde::Deserialize)]
struct V1Header {
    activation: crate::nn::Activation,
    obs_dim: usize,
    act_dim: usize,
    config: String,
    train_state: V1TrainState,
    normalizer_eps: f64,
    normalizer_clip: f64,
}

#[derive(serde::Deserialize)]
struct V1TrainState {
    iteration: usize,
    env_steps: u64,
    normalizer_count: f64,
}

/// The [`PolicyHeader`] of a first-format checkpoint.
pub fn policy_header(r: &TensorReader) -> Result<PolicyHeader, Error> {
    let h: V1Header = r.header_as("")?;
    let config = Config::parse(&h.config, &format!("{} (stored config)", r.file))?;
    let model = crate::robot::bundled()?;
    Ok(PolicyHeader {
        format: FORMAT.into(),
        spec: RuntimeSpec::new(&config, &model),
        activation: h.activation,
        hidden: config.ppo.hidden.clone(),
        obs_dim: h.obs_dim,
        act_dim: h.act_dim,
        normalizer_eps: h.normalizer_eps,
        normalizer_clip: h.normalizer_clip,
        normalizer_count: h.train_state.normalizer_count,
        iteration: h.train_state.iteration,
        env_steps: h.train_state.env_steps,
        config: h.config,
    })
}
