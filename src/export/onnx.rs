//! The trained actor as an ONNX graph: raw observation in, the actor's mean out,
//! with the observation normaliser inside the graph so a runtime needs nothing else.
//!
//! ```text
//! obs [batch, D] ─ Sub(mean) ─ Div(std) ─ Clip(±clip) ─ Gemm ─ Elu ─ … ─ Gemm ─► action [batch, A]
//! ```
//!
//! Opset 17 (IR version 8): every op here exists unchanged since opset 13, so onnxruntime,
//! OpenVINO and tract all take it.

use prost::Message;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::onnx_proto::*;
use crate::config::Config;
use crate::nn::Activation;
use crate::ppo::actor_critic::{ActScratch, ActorCritic};
use crate::ppo::checkpoint::to_row_major;

pub const OPSET: i64 = 17;
pub const IR_VERSION: i64 = 8;
pub const INPUT: &str = "obs";
pub const OUTPUT: &str = "action";
/// Name of the dynamic batch dimension of input and output.
pub const BATCH_DIM: &str = "batch";

fn tensor(name: &str, dims: &[usize], values: &[f32]) -> TensorProto {
    TensorProto {
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: DATA_TYPE_FLOAT,
        name: name.into(),
        raw_data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    }
}

fn node(
    op: &str,
    name: &str,
    inputs: &[&str],
    output: &str,
    attrs: Vec<AttributeProto>,
) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.into()],
        name: name.into(),
        op_type: op.into(),
        attribute: attrs,
        ..Default::default()
    }
}

fn attr_int(name: &str, i: i64) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: ATTR_INT,
        i,
        ..Default::default()
    }
}

fn attr_float(name: &str, f: f32) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: ATTR_FLOAT,
        f,
        ..Default::default()
    }
}

/// A float tensor [batch, width] with a named dynamic batch.
fn batch_value(name: &str, width: usize, doc: &str) -> ValueInfoProto {
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TypeProtoTensor {
                elem_type: DATA_TYPE_FLOAT,
                shape: Some(TensorShapeProto {
                    dim: vec![
                        Dimension {
                            dim_value: None,
                            dim_param: Some(BATCH_DIM.into()),
                        },
                        Dimension {
                            dim_value: Some(width as i64),
                            dim_param: None,
                        },
                    ],
                }),
            }),
        }),
        doc_string: doc.into(),
    }
}

/// Names of the action entries, in order: RG frequency outputs (if any) then joint outputs.
pub fn action_names(cfg: &Config) -> Vec<String> {
    let mut n = Vec::new();
    if cfg.env.mode.has_rg() {
        n.extend(
            crate::robot::LEG_NAMES
                .iter()
                .map(|l| format!("rg_freq_{l}")),
        );
    }
    for leg in crate::robot::LEG_NAMES {
        for role in crate::robot::JOINT_ROLES {
            n.push(format!("joint_{leg}_{role}"));
        }
    }
    n
}

/// What the outputs mean, in words, for the model's metadata.
fn action_meaning(cfg: &Config) -> String {
    let e = &cfg.env;
    let dq_max = cfg.sim.speed_limit_rad_s * e.policy_dt_s;
    let rg = if e.mode.has_rg() {
        format!(
            "outputs 0-3: RG frequency f_i = {} * clip((o_i + 1) / 2, 0, 1) Hz, phase += 2*pi*f*{} s (stance while phase < pi); ",
            e.f_max_hz, e.policy_dt_s
        )
    } else {
        String::new()
    };
    let joints = if e.mode.incremental() {
        format!("joint targets q_hat += {dq_max:.6} * clip(o, -1, 1) rad per step")
    } else {
        format!(
            "joint targets q_hat = q_ref + {} * clip(o, -1, 1) rad",
            e.pos_scale_rad
        )
    };
    format!(
        "{rg}{joints}; q_hat clamped to the joint limits; PD kp {} kd {}",
        cfg.sim.kp, cfg.sim.kd
    )
}

/// The ONNX model of `ac`'s deterministic actor (mean action) for the run configured by `cfg`.
pub fn actor_model(ac: &ActorCritic, cfg: &Config, iteration: usize) -> ModelProto {
    let (od, ad) = (ac.obs_dim(), ac.act_dim());
    let norm = &ac.normalizer;
    let mean: Vec<f32> = norm.mean.iter().map(|&m| m as f32).collect();
    let std: Vec<f32> = norm
        .var
        .iter()
        .map(|&v| (v + norm.eps).sqrt() as f32)
        .collect();
    let clip = norm.clip as f32;
    let mut init = vec![
        tensor("obs_mean", &[od], &mean),
        tensor("obs_std", &[od], &std),
        tensor("obs_clip_min", &[], &[-clip]),
        tensor("obs_clip_max", &[], &[clip]),
    ];
    let mut nodes = vec![
        node(
            "Sub",
            "normalise_sub",
            &[INPUT, "obs_mean"],
            "obs_centred",
            vec![],
        ),
        node(
            "Div",
            "normalise_div",
            &["obs_centred", "obs_std"],
            "obs_scaled",
            vec![],
        ),
        node(
            "Clip",
            "normalise_clip",
            &["obs_scaled", "obs_clip_min", "obs_clip_max"],
            "obs_norm",
            vec![],
        ),
    ];
    let n_layers = ac.actor.layers.len();
    let mut x = "obs_norm".to_string();
    for (k, l) in ac.actor.layers.iter().enumerate() {
        let (w, b) = (format!("actor.{k}.weight"), format!("actor.{k}.bias"));
        init.push(tensor(&w, &[l.n_out, l.n_in], &to_row_major(l)));
        init.push(tensor(&b, &[l.n_out], &l.b));
        let last = k + 1 == n_layers;
        let y = if last {
            OUTPUT.to_string()
        } else {
            format!("actor.{k}.linear")
        };
        nodes.push(node(
            "Gemm",
            &format!("actor.{k}.gemm"),
            &[&x, &w, &b],
            &y,
            vec![attr_int("transB", 1)],
        ));
        x = y;
        if !last {
            let h = format!("actor.{k}.act");
            let act = match ac.actor.activation {
                Activation::Elu => node("Elu", &h, &[&x], &h, vec![attr_float("alpha", 1.0)]),
                Activation::Tanh => node("Tanh", &h, &[&x], &h, vec![]),
            };
            nodes.push(act);
            x = h;
        }
    }
    let obs_names = crate::env::obs::names(cfg.env.mode);
    let meta = [
        ("rhyloc.mode", cfg.env.mode.name().to_string()),
        ("rhyloc.obs_order", obs_names.join(",")),
        ("rhyloc.action_order", action_names(cfg).join(",")),
        ("rhyloc.action_meaning", action_meaning(cfg)),
        (
            "rhyloc.obs_normalisation",
            format!(
                "inside the graph: clip((obs - obs_mean) / obs_std, -{clip}, {clip}); feed raw observations"
            ),
        ),
        ("rhyloc.policy_dt_s", cfg.env.policy_dt_s.to_string()),
        (
            "rhyloc.q_ref",
            crate::robot::q_ref().map(|q| q.to_string()).join(","),
        ),
        ("rhyloc.iteration", iteration.to_string()),
    ];
    ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "rhyloc".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        doc_string: format!(
            "rhyloc {} actor: the deterministic policy (Gaussian mean), observation normaliser included",
            cfg.env.mode.name()
        ),
        graph: Some(GraphProto {
            node: nodes,
            name: format!("rhyloc_{}_actor", cfg.env.mode.name()),
            initializer: init,
            input: vec![batch_value(
                INPUT,
                od,
                "raw observation, order in metadata rhyloc.obs_order",
            )],
            output: vec![batch_value(
                OUTPUT,
                ad,
                "actor mean, order in metadata rhyloc.action_order",
            )],
            ..Default::default()
        }),
        metadata_props: meta
            .into_iter()
            .map(|(k, v)| StringStringEntryProto {
                key: k.into(),
                value: v,
            })
            .collect(),
        ..Default::default()
    }
}

/// The serialised model.
pub fn actor_onnx_bytes(ac: &ActorCritic, cfg: &Config, iteration: usize) -> Vec<u8> {
    actor_model(ac, cfg, iteration).encode_to_vec()
}

/// Parity vectors: raw observations and the actions rhyloc's own MLP gives for them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Parity {
    pub obs: Vec<Vec<f32>>,
    pub action: Vec<Vec<f32>>,
}

/// `n` observations spread like the training data: the normaliser's mean, draws from
/// N(mean, std²) and, last, a draw with every sixth entry 8 σ out, so the graph's clip at
/// ±5 σ is exercised (every entry out at once drives the actions to ±20, where f32
/// rounding alone reaches 1e-5).
pub fn parity_vectors(ac: &ActorCritic, n: usize, seed: u64) -> Parity {
    let norm = &ac.normalizer;
    let std: Vec<f64> = norm.var.iter().map(|&v| (v + norm.eps).sqrt()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let obs: Vec<Vec<f32>> = (0..n)
        .map(|k| {
            norm.mean
                .iter()
                .zip(&std)
                .enumerate()
                .map(|(i, (&m, &s))| {
                    let z: f64 = match k {
                        0 => 0.0,
                        _ if k + 1 == n && n > 2 && i % 6 == 0 => {
                            if i % 12 == 0 {
                                8.0
                            } else {
                                -8.0
                            }
                        }
                        _ => StandardNormal.sample(&mut rng),
                    };
                    (m + z * s) as f32
                })
                .collect()
        })
        .collect();
    let mut s = ActScratch::default();
    let action = obs
        .iter()
        .map(|o| ac.act_mean(o, &mut s).to_vec())
        .collect();
    Parity { obs, action }
}
