//! The trained policy as a deployable unit: the observation normaliser, the actor (its
//! mean is the action) and the [`RuntimeSpec`] that says how to feed and read it, with the
//! configuration it was trained under. Saved as its own small safetensors file; every
//! checkpoint contains one. Evaluation, deployment and export depend on this module only.
//!
//! - [`spec`], [`obs`], [`runtime`]: the runtime contract, the observation and the state
//!   carried between periods, which live in [`crate::runtime`] (below the training
//!   environment, which shares them) and are re-exported here
//! - [`tensors`]: the safetensors reading and writing shared with checkpoints
//! - [`legacy`]: reading the policy out of first-format checkpoints
//! - [`header`]: the format names and the JSON header of a policy file

pub mod header;
pub mod legacy;
pub mod tensors;

pub use crate::runtime::{self, obs, spec};

use std::path::Path;

use faer::Par;

use crate::config::Config;
use crate::error::Error;
use crate::nn::{Mlp, MlpCache, Normalizer};
pub use crate::runtime::PolicyRuntime;
pub use crate::runtime::spec::RuntimeSpec;
pub use header::{CHECKPOINT_FORMAT, FORMAT, PolicyHeader};
use tensors::{TensorReader, TensorWriter};

/// A policy: normaliser, actor and runtime contract, and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Policy {
    pub spec: RuntimeSpec,
    pub normalizer: Normalizer,
    pub actor: Mlp<f32>,
    /// The training run's configuration (evaluation rebuilds its simulator from it).
    pub config: Config,
    /// Training iterations and environment steps behind it.
    pub iteration: usize,
    pub env_steps: u64,
}

/// How far (m/s or rad/s) a command may pass a trained range's end before it is outside:
/// f32 commands against f64 ranges differ by rounding.
const COMMAND_RANGE_SLACK: f64 = 1e-6;

/// `v` with at most three decimals, trailing zeros dropped (for messages).
fn short(v: f64) -> String {
    crate::report::decimal(v, 3)
}

/// Buffers reused by [`Policy::act`].
#[derive(Default)]
pub struct ActScratch {
    obs_norm: Vec<f32>,
    cache: MlpCache<f32>,
}

impl Policy {
    /// The actor's mean action for one raw observation.
    pub fn act<'a>(&self, obs: &[f32], s: &'a mut ActScratch) -> &'a [f32] {
        s.obs_norm.resize(self.actor.n_in(), 0.0);
        self.normalizer.apply(obs, &mut s.obs_norm);
        self.actor.forward(&s.obs_norm, 1, &mut s.cache, Par::Seq);
        &s.cache.out
    }

    pub fn obs_dim(&self) -> usize {
        self.actor.n_in()
    }

    pub fn act_dim(&self) -> usize {
        self.actor.n_out()
    }

    pub fn header(&self) -> Result<PolicyHeader, Error> {
        let n = &self.normalizer;
        Ok(PolicyHeader {
            format: FORMAT.into(),
            spec: self.spec.clone(),
            activation: self.actor.activation,
            hidden: self.actor.sizes()[1..self.actor.layers.len()].to_vec(),
            obs_dim: self.obs_dim(),
            act_dim: self.act_dim(),
            normalizer_eps: n.eps,
            normalizer_clip: n.clip,
            normalizer_count: n.count,
            iteration: self.iteration,
            env_steps: self.env_steps,
            config: toml::to_string(&self.config)
                .map_err(|e| Error::invalid("policy config", e.to_string()))?,
        })
    }

    /// Adds the policy's tensors (`actor.K.*`, `obs_norm.mean`, `obs_norm.var`).
    pub fn write_tensors(&self, t: &mut TensorWriter) {
        t.mlp("actor", &self.actor);
        let n = &self.normalizer;
        t.f64s("obs_norm.mean", vec![n.dim()], &n.mean);
        t.f64s("obs_norm.var", vec![n.dim()], &n.var);
    }

    pub fn to_bytes(&self) -> Result<Vec<u8>, Error> {
        let mut t = TensorWriter::default();
        self.write_tensors(&mut t);
        t.serialize(&self.header()?)
    }

    /// Writes atomically (a temporary file, then a rename).
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        crate::files::write_atomic(path, &self.to_bytes()?)
    }

    /// The command ranges it was trained on at the end of its training — v̂x and v̂y
    /// (m/s), ω̂z (rad/s), each [low, high]: the config's, with a task schedule's values
    /// at the policy's iterations or env steps where the schedule sets them.
    pub fn trained_commands(&self) -> [[f64; 2]; 3] {
        let at = self
            .config
            .schedule
            .progress(self.iteration, self.env_steps);
        let c = self.config.at(at).env.command;
        [c.vx, c.vy, c.wz]
    }

    /// One line (`None` if every command is inside): which of `commands` (time s, command)
    /// leave [`Policy::trained_commands`], and those ranges.
    pub fn command_range_warning(&self, commands: &[(f64, [f32; 3])]) -> Option<String> {
        const AXES: [(&str, &str); 3] = [("vx", "m/s"), ("vy", "m/s"), ("wz", "rad/s")];
        let ranges = self.trained_commands();
        let mut outside = Vec::new();
        for (t_s, cmd) in commands {
            for (k, (axis, unit)) in AXES.iter().enumerate() {
                let v = cmd[k] as f64;
                let [lo, hi] = ranges[k];
                if v < lo - COMMAND_RANGE_SLACK || v > hi + COMMAND_RANGE_SLACK {
                    outside.push(format!("{axis} {} {unit} at {} s", short(v), short(*t_s)));
                }
            }
        }
        if outside.is_empty() {
            return None;
        }
        let trained: Vec<String> = AXES
            .iter()
            .zip(ranges)
            .map(|((axis, unit), [lo, hi])| format!("{axis} {} to {} {unit}", short(lo), short(hi)))
            .collect();
        Some(format!(
            "warning: the policy was trained on {}; running the command outside it ({})",
            trained.join(", "),
            outside.join(", ")
        ))
    }

    /// Reads a policy file, or the policy inside a checkpoint.
    pub fn load(path: &Path) -> Result<Policy, Error> {
        let bytes = crate::files::read_bytes(path, "cannot read policy")?;
        Policy::from_bytes(&bytes, &path.display().to_string())
    }

    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Policy, Error> {
        let mut r = TensorReader::parse(bytes, file)?;
        let header: PolicyHeader = match r.format() {
            FORMAT => r.header_as("")?,
            CHECKPOINT_FORMAT => r.header_as("/policy")?,
            legacy::CHECKPOINT_FORMAT_V1 => legacy::policy_header(&r)?,
            other => {
                return Err(r.error(format!(
                    "format '{other}' is neither a policy ({FORMAT}) nor a checkpoint \
                     ({CHECKPOINT_FORMAT})"
                )));
            }
        };
        Policy::from_header(header, &mut r)
    }

    /// The policy described by `h`, its tensors read from `r` and checked against it.
    pub fn from_header(h: PolicyHeader, r: &mut TensorReader) -> Result<Policy, Error> {
        let config = Config::parse(&h.config, &format!("{} (stored config)", r.file))?;
        let activation = h.activation;
        let mode = h.spec.mode();
        // The header's description of the network must agree with itself and the config.
        let described = (mode, activation.name(), h.obs_dim, h.act_dim, &h.hidden);
        let derived = (
            config.env.mode,
            config.ppo.activation.name(),
            mode.obs_dim(),
            mode.act_dim(),
            &config.ppo.hidden,
        );
        if described != derived {
            return Err(r.error(format!(
                "header says mode {}, activation {}, obs_dim {}, act_dim {}, hidden {:?}, but \
                 its mode and stored config give mode {}, activation {}, obs_dim {}, act_dim \
                 {}, hidden {:?}",
                described.0.name(),
                described.1,
                described.2,
                described.3,
                described.4,
                derived.0.name(),
                derived.1,
                derived.2,
                derived.3,
                derived.4
            )));
        }
        r.described_as = format!("mode {} with hidden {:?}", mode.name(), h.hidden);
        let (od, ad) = (h.obs_dim, h.act_dim);
        let mut sizes = vec![od];
        sizes.extend(&h.hidden);
        sizes.push(ad);
        let actor = r.mlp("actor", &sizes, activation)?;
        let normalizer = Normalizer {
            mean: r.f64s("obs_norm.mean", &[od])?,
            var: r.f64s("obs_norm.var", &[od])?,
            count: h.normalizer_count,
            eps: h.normalizer_eps,
            clip: h.normalizer_clip,
        };
        Ok(Policy {
            spec: h.spec,
            normalizer,
            actor,
            config,
            iteration: h.iteration,
            env_steps: h.env_steps,
        })
    }
}
