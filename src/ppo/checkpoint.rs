//! The full training state in one safetensors file: weights (PyTorch layout, `[out, in]`
//! row-major, so `safetensors.torch.load_file` reads them), normaliser, Adam moments, and
//! JSON metadata with the config, curriculum, learning rate, RNG state and counters.
//! Written to a temporary file and renamed, so a crash never leaves half a checkpoint.

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use super::actor_critic::ActorCritic;
use crate::config::Config;
use crate::error::Error;
use crate::nn::{Activation, Adam, GaussianHead, Mlp, Normalizer, mlp::Linear};

/// Format version written into every checkpoint.
pub const FORMAT: &str = "rhyloc-checkpoint-1";

/// The safetensors metadata key holding [`Header`] as JSON.
pub const META_KEY: &str = "rhyloc";

/// Everything besides tensors, stored as one JSON metadata entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    pub mode: String,
    pub activation: String,
    pub obs_dim: usize,
    pub act_dim: usize,
    /// The run's configuration as TOML.
    pub config: String,
    pub train_state: TrainState,
    pub normalizer_eps: f64,
    pub normalizer_clip: f64,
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
}

/// Everything a checkpoint holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub config: Config,
    pub ac: ActorCritic,
    pub adam: Adam<f32>,
    pub state: TrainState,
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Column-major (out × in) → row-major [out, in].
pub fn to_row_major(l: &Linear<f32>) -> Vec<f32> {
    let mut out = vec![0.0; l.w.len()];
    for r in 0..l.n_out {
        for c in 0..l.n_in {
            out[r * l.n_in + c] = l.w[c * l.n_out + r];
        }
    }
    out
}

fn from_row_major(data: &[f32], n_out: usize, n_in: usize) -> Vec<f32> {
    let mut w = vec![0.0; data.len()];
    for r in 0..n_out {
        for c in 0..n_in {
            w[c * n_out + r] = data[r * n_in + c];
        }
    }
    w
}

struct Tensors {
    names: Vec<String>,
    dtypes: Vec<Dtype>,
    shapes: Vec<Vec<usize>>,
    bytes: Vec<Vec<u8>>,
}

impl Tensors {
    fn push(&mut self, name: String, dtype: Dtype, shape: Vec<usize>, bytes: Vec<u8>) {
        self.names.push(name);
        self.dtypes.push(dtype);
        self.shapes.push(shape);
        self.bytes.push(bytes);
    }
}

fn mlp_tensors(t: &mut Tensors, prefix: &str, m: &Mlp<f32>) {
    for (k, l) in m.layers.iter().enumerate() {
        t.push(
            format!("{prefix}.{k}.weight"),
            Dtype::F32,
            vec![l.n_out, l.n_in],
            f32_bytes(&to_row_major(l)),
        );
        t.push(
            format!("{prefix}.{k}.bias"),
            Dtype::F32,
            vec![l.n_out],
            f32_bytes(&l.b),
        );
    }
}

impl Checkpoint {
    /// Serialises to bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, Error> {
        let mut t = Tensors {
            names: vec![],
            dtypes: vec![],
            shapes: vec![],
            bytes: vec![],
        };
        mlp_tensors(&mut t, "actor", &self.ac.actor);
        t.push(
            "log_std".into(),
            Dtype::F32,
            vec![self.ac.head.dim()],
            f32_bytes(&self.ac.head.log_std),
        );
        mlp_tensors(&mut t, "critic", &self.ac.critic);
        let norm = &self.ac.normalizer;
        t.push(
            "obs_norm.mean".into(),
            Dtype::F64,
            vec![norm.dim()],
            f64_bytes(&norm.mean),
        );
        t.push(
            "obs_norm.var".into(),
            Dtype::F64,
            vec![norm.dim()],
            f64_bytes(&norm.var),
        );
        for (i, (m, v)) in self.adam.m.iter().zip(&self.adam.v).enumerate() {
            t.push(
                format!("adam.m.{i:02}"),
                Dtype::F32,
                vec![m.len()],
                f32_bytes(m),
            );
            t.push(
                format!("adam.v.{i:02}"),
                Dtype::F32,
                vec![v.len()],
                f32_bytes(v),
            );
        }
        let views: Vec<(String, TensorView)> = (0..t.names.len())
            .map(|i| {
                let v = TensorView::new(t.dtypes[i], t.shapes[i].clone(), &t.bytes[i])
                    .expect("shapes match the data");
                (t.names[i].clone(), v)
            })
            .collect();
        let n = &self.ac.normalizer;
        let header = Header {
            format: FORMAT.into(),
            mode: self.config.env.mode.name().into(),
            activation: self.ac.actor.activation.name().into(),
            obs_dim: self.ac.obs_dim(),
            act_dim: self.ac.act_dim(),
            config: toml::to_string(&self.config)
                .map_err(|e| Error::invalid("checkpoint", e.to_string()))?,
            train_state: self.state.clone(),
            normalizer_eps: n.eps,
            normalizer_clip: n.clip,
            adam_betas_eps: [self.adam.beta1, self.adam.beta2, self.adam.eps],
        };
        // One metadata entry (safetensors keeps metadata in a hash map, so several entries
        // would be written in a random order and files would not be byte-identical).
        let mut meta = HashMap::new();
        meta.insert(
            META_KEY.into(),
            serde_json::to_string(&header).expect("serialisable header"),
        );
        safetensors::serialize(views, Some(meta))
            .map_err(|e| Error::invalid("checkpoint", e.to_string()))
    }

    /// Writes atomically: `path.tmp`, flushed, then renamed over `path`.
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        let bytes = self.to_bytes()?;
        write_atomic(path, &bytes)
    }

    /// Reads a checkpoint, checking every tensor's shape against the networks its
    /// config describes.
    pub fn load(path: &Path) -> Result<Checkpoint, Error> {
        let file = path.display().to_string();
        let bytes = crate::error::read_bytes(path, "cannot read checkpoint")?;
        Checkpoint::from_bytes(&bytes, &file)
    }

    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Checkpoint, Error> {
        let bad = |msg: String| Error::Config {
            file: file.into(),
            msg,
        };
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let (_, header) =
            SafeTensors::read_metadata(bytes).map_err(|e| bad(format!("bad header: {e}")))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let json = meta.get(META_KEY).ok_or_else(|| {
            bad(format!(
                "metadata '{META_KEY}' missing: not a rhyloc checkpoint"
            ))
        })?;
        let h: Header =
            serde_json::from_str(json).map_err(|e| bad(format!("metadata '{META_KEY}': {e}")))?;
        if h.format != FORMAT {
            return Err(bad(format!("format '{}' is not {FORMAT}", h.format)));
        }
        let config: Config = toml::from_str(&h.config)
            .map_err(|e| bad(format!("stored config: {}", e.message())))?;
        config.validate(file)?;
        let state = h.train_state.clone();
        let mode = config.env.mode;
        let (od, ad) = (mode.obs_dim(), mode.act_dim());
        let activation = Activation::from_name(&config.ppo.activation)
            .expect("Config::validate refuses unknown ppo.activation names");
        let tensor = |name: &str, shape: &[usize], dtype: Dtype| -> Result<Vec<u8>, Error> {
            let t = st
                .tensor(name)
                .map_err(|_| bad(format!("tensor '{name}' missing")))?;
            if t.shape() != shape || t.dtype() != dtype {
                return Err(bad(format!(
                    "tensor '{name}' is {:?} {:?}, expected {dtype:?} {shape:?} for mode {} with hidden {:?}",
                    t.dtype(),
                    t.shape(),
                    mode.name(),
                    config.ppo.hidden
                )));
            }
            Ok(t.data().to_vec())
        };
        let f32s = |b: Vec<u8>| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect()
        };
        let f64s = |b: Vec<u8>| -> Vec<f64> {
            b.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect()
        };
        let mlp = |prefix: &str, out: usize| -> Result<Mlp<f32>, Error> {
            let mut sizes = vec![od];
            sizes.extend(&config.ppo.hidden);
            sizes.push(out);
            let layers = sizes
                .windows(2)
                .enumerate()
                .map(|(k, s)| {
                    let (n_in, n_out) = (s[0], s[1]);
                    let w = f32s(tensor(
                        &format!("{prefix}.{k}.weight"),
                        &[n_out, n_in],
                        Dtype::F32,
                    )?);
                    let b = f32s(tensor(&format!("{prefix}.{k}.bias"), &[n_out], Dtype::F32)?);
                    Ok(Linear {
                        n_in,
                        n_out,
                        w: from_row_major(&w, n_out, n_in),
                        b,
                    })
                })
                .collect::<Result<Vec<_>, Error>>()?;
            Ok(Mlp { layers, activation })
        };
        let actor = mlp("actor", ad)?;
        let critic = mlp("critic", 1)?;
        // The header's description of the networks must agree with the stored config.
        let described = (h.mode.as_str(), h.activation.as_str(), h.obs_dim, h.act_dim);
        let derived = (mode.name(), activation.name(), od, ad);
        if described != derived {
            return Err(bad(format!(
                "header says mode {}, activation {}, obs_dim {}, act_dim {}, but its stored \
                 config gives mode {}, activation {}, obs_dim {}, act_dim {}",
                described.0,
                described.1,
                described.2,
                described.3,
                derived.0,
                derived.1,
                derived.2,
                derived.3
            )));
        }
        let head = GaussianHead {
            log_std: f32s(tensor("log_std", &[ad], Dtype::F32)?),
        };
        let normalizer = Normalizer {
            mean: f64s(tensor("obs_norm.mean", &[od], Dtype::F64)?),
            var: f64s(tensor("obs_norm.var", &[od], Dtype::F64)?),
            count: state.normalizer_count,
            eps: h.normalizer_eps,
            clip: h.normalizer_clip,
        };
        let ac = ActorCritic {
            normalizer,
            actor,
            head,
            critic,
        };
        let sizes = ac.param_sizes();
        let mut adam = Adam::new(state.learning_rate, &sizes);
        [adam.beta1, adam.beta2, adam.eps] = h.adam_betas_eps;
        adam.t = state.adam_t;
        for (i, &n) in sizes.iter().enumerate() {
            adam.m[i] = f32s(tensor(&format!("adam.m.{i:02}"), &[n], Dtype::F32)?);
            adam.v[i] = f32s(tensor(&format!("adam.v.{i:02}"), &[n], Dtype::F32)?);
        }
        Ok(Checkpoint {
            config,
            ac,
            adam,
            state,
        })
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write;
    let file = path.display().to_string();
    let io = |what: &str, e: std::io::Error| Error::Io {
        path: file.clone(),
        what: what.into(),
        source: e,
    };
    let tmp = path.with_extension("tmp");
    let mut f = std::fs::File::create(&tmp).map_err(|e| io("cannot create", e))?;
    f.write_all(bytes).map_err(|e| io("cannot write", e))?;
    f.sync_all().map_err(|e| io("cannot flush", e))?;
    std::fs::rename(&tmp, path).map_err(|e| io("cannot rename into place", e))
}
