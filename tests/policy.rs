//! The policy as a unit: one runtime for training and deployment (the deploy loop on a
//! perfect estimator reproduces the training environment bit for bit), the ONNX metadata as
//! a complete contract (it alone rebuilds a logged deploy's observations), and policy files
//! and checkpoints told apart.

mod common;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use prost::Message;
use rhyloc::deploy::mock::{MockDriver, MockSensors, MockWorld};
use rhyloc::deploy::{self, LoopOptions, StateSource, TimedCommand};
use rhyloc::env::{Env, EnvParams};
use rhyloc::export::onnx_proto::ModelProto;
use rhyloc::policy::{ActScratch, Policy};
use rhyloc::ppo::checkpoint::Checkpoint;
use rhyloc::sim::{Sim, Terrain};
use tract_onnx::prelude::*;

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies/rhy_inc.safetensors")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rhyloc-policy-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Observation, action and q̂ of one period.
type Record = (Vec<f32>, Vec<f32>, [f32; 12]);

#[test]
fn deploy_on_a_perfect_estimator_reproduces_the_training_environment_exactly() {
    let model = rhyloc::robot::bundled().unwrap();
    let policy = Policy::load(&shipped()).unwrap();
    let mut cfg = policy.config.clone();
    cfg.env.noise.enabled = false;
    cfg.env.randomization.enabled = false;
    cfg.env.randomization.latency_ms = [20.0, 20.0];
    cfg.env.push.enabled = false;
    cfg.env.episode_s = 20.0;
    let p = EnvParams::new(&cfg, &model);
    assert_eq!(p.spec.joints, policy.spec.joints);
    let mut env = Env::new(&p, &model, &cfg, Terrain::Flat, 5, 0);
    let command = [0.8, 0.0, 0.3];
    env.set_command(command);
    // The mock starts from a copy of the environment's world and runtime state.
    let sim = Sim::from_snapshot(&env.sim().snapshot(), Terrain::Flat).unwrap();
    let world = MockWorld {
        sensors: MockSensors::perfect(20.0),
        ..MockWorld::flat(0)
    };
    let mut drv = MockDriver::new(sim, world);
    let runtime = env.runtime().clone();
    let start_x = env.sim().state().base_pos_world_m;

    let periods = 500; // 5 s at 100 Hz
    let mut trained: Vec<Record> = Vec::new();
    let (mut obs, mut s) = (vec![0.0; p.spec.obs_dim()], ActScratch::default());
    for _ in 0..periods {
        env.observe(&p, &mut obs);
        let a = policy.act(&obs, &mut s).to_vec();
        let r = env.step(&p, &a, 1.0);
        assert!(!r.terminated);
        trained.push((obs.clone(), a, *env.q_target()));
    }
    let moved = env.sim().state().base_pos_world_m - start_x;
    assert!(moved.length() > 2.0, "the robot walked: {moved:?}");

    let opts = LoopOptions {
        state_source: StateSource::Truth,
        ..LoopOptions::constant(command, periods as f64 * 0.01)
    };
    let mut deployed: Vec<Record> = Vec::new();
    let summary = deploy::run(&mut drv, &policy, &model, runtime, &opts, |period| {
        deployed.push((
            period.obs.expect("acted").to_vec(),
            period.action.expect("acted").to_vec(),
            *period.runtime.q_hat(),
        ));
    })
    .unwrap();
    assert_eq!(summary.safe_mode_events, 0, "{summary:?}");
    assert_eq!(deployed.len(), periods);
    for (k, (t, d)) in trained.iter().zip(&deployed).enumerate() {
        assert_eq!(t.0, d.0, "observation of period {k}");
        assert_eq!(t.1, d.1, "action of period {k}");
        assert_eq!(t.2, d.2, "joint targets of period {k}");
    }
}

/// The model's metadata as a map.
fn onnx_metadata(path: &Path) -> HashMap<String, String> {
    let m = ModelProto::decode(std::fs::read(path).unwrap().as_slice()).unwrap();
    m.metadata_props
        .into_iter()
        .map(|e| (e.key.trim_start_matches("rhyloc.").to_string(), e.value))
        .collect()
}

fn numbers(s: &str) -> Vec<f64> {
    s.split(',').map(|v| v.trim().parse().unwrap()).collect()
}

fn f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A 3 s deploy of the shipped policy logged to `log`, with a change of command at 1.5 s.
fn deploy_logged(log: &std::path::Path) {
    let opts = deploy::DeployOptions {
        policy: Some(shipped()),
        run: LoopOptions {
            schedule: vec![
                TimedCommand {
                    t_s: 0.0,
                    command: [1.0, 0.0, 0.0],
                },
                TimedCommand {
                    t_s: 1.5,
                    command: [0.6, 0.2, -0.5],
                },
            ],
            log: Some(log.to_path_buf()),
            ..LoopOptions::constant([1.0, 0.0, 0.0], 3.0)
        },
        world: MockWorld::flat(3),
        seed: 3,
    };
    deploy::run_sim(&opts, &rhyloc::robot::bundled().unwrap()).unwrap();
}

/// A log's JSON messages per period (log time), by topic; the robot's view (Foxglove's
/// protobuf schemas) left out.
fn json_messages_by_period(
    log: &std::path::Path,
) -> BTreeMap<u64, HashMap<String, serde_json::Value>> {
    let bytes = std::fs::read(log).unwrap();
    let mut periods: BTreeMap<u64, HashMap<String, serde_json::Value>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.message_encoding != "json" {
            continue;
        }
        let v = serde_json::from_slice(&m.data).unwrap();
        periods
            .entry(m.log_time)
            .or_default()
            .insert(m.channel.topic.clone(), v);
    }
    periods
}

/// Gravity's direction in the body frame, Rᵀ(0, 0, −1) for the orientation quaternion
/// `wxyz`: the third row of R, negated.
fn gravity_body(wxyz: &[f64]) -> [f64; 3] {
    let [w, x, y, z] = wxyz[..] else {
        panic!("a quaternion has 4 numbers, got {wxyz:?}")
    };
    [
        -2.0 * (x * z - w * y),
        -2.0 * (y * z + w * x),
        -(1.0 - 2.0 * (x * x + y * y)),
    ]
}

/// The ONNX file's graph in tract for one observation of `width` numbers.
fn tract_plan(onnx: &Path, width: usize) -> std::sync::Arc<TypedRunnableModel> {
    let mut model = tract_onnx::onnx().model_for_path(onnx).unwrap();
    model
        .set_input_fact(0, f32::fact([1, width]).into())
        .unwrap();
    model.into_optimized().unwrap().into_runnable().unwrap()
}

/// A logged deploy rebuilt from the ONNX metadata's documented rules and numbers alone
/// (no rhyloc code): each period's observation from the logged sensors and estimate plus
/// a q̂ and rhythm evolved from the logged actions; the graph run in tract on it gives the
/// logged action.
#[test]
fn the_onnx_metadata_alone_rebuilds_a_logged_deploys_observations() {
    let dir = tmp("meta");
    let onnx = dir.join("p.onnx");
    rhyloc::export::export_onnx_file(&shipped(), &onnx).unwrap();
    let log = dir.join("run.mcap");
    deploy_logged(&log);

    let meta = onnx_metadata(&onnx);
    let obs_order: Vec<&str> = meta["obs_order"].split(',').collect();
    let action_order: Vec<&str> = meta["action_order"].split(',').collect();
    let joints: Vec<&str> = meta["joint_order"].split(',').collect();
    let legs: Vec<&str> = joints
        .iter()
        .step_by(3)
        .map(|j| j.split('_').next().unwrap())
        .collect();
    let f_max = meta["rg_f_max_hz"].parse::<f64>().unwrap();
    // Absent: the paper's map, no floor.
    let f_min = meta
        .get("rg_f_min_hz")
        .map_or(0.0, |v| v.parse::<f64>().unwrap());
    let dq_max = meta["dq_max_rad"].parse::<f64>().unwrap();
    let dt = meta["policy_dt_s"].parse::<f64>().unwrap();
    let (q_ref, lo, hi) = (
        numbers(&meta["q_ref_rad"]),
        numbers(&meta["q_lower_rad"]),
        numbers(&meta["q_upper_rad"]),
    );
    assert_eq!(meta["mode"], "rhy_inc");
    assert!(meta["joint_targets"].contains("q_hat_prev + dq_max_rad"));
    assert!(meta["period"].contains("step the RG with the RG outputs first"));
    assert!(meta["initial_state"].contains("q_hat = q_ref_rad"));

    let periods = json_messages_by_period(&log);
    let model = tract_plan(&onnx, obs_order.len());

    let mut q_hat = q_ref.clone();
    let mut phase: Option<Vec<f64>> = None;
    let mut freq = vec![0.0; legs.len()];
    let mut checked = 0;
    for msgs in periods.values() {
        let Some(policy) = msgs.get("/policy") else {
            continue;
        };
        let logged = f64s(&policy["obs"]);
        let action = f64s(&policy["action"]);
        let at = |name: &str| obs_order.iter().position(|n| *n == name).unwrap();
        // The initial phases are random by the contract: read them off the first period.
        let ph = phase.get_or_insert_with(|| {
            legs.iter()
                .map(|l| {
                    let (s, c) = (
                        logged[at(&format!("sin_phase_{l}"))],
                        logged[at(&format!("cos_phase_{l}"))],
                    );
                    s.atan2(c).rem_euclid(std::f64::consts::TAU)
                })
                .collect()
        });
        let js = &msgs["/joint_states"];
        let (q, qd) = (f64s(&js["q_rad"]), f64s(&js["qd_rad_s"]));
        let imu = &msgs["/imu"];
        let gravity = gravity_body(&f64s(&imu["quat_wxyz"]));
        let gyro = f64s(&imu["gyro_rad_s"]);
        let vel = f64s(&msgs["/velocity"]["est_body"]);
        let c = &msgs["/command"];
        let mut rebuilt = vec![f64::NAN; obs_order.len()];
        for (i, name) in obs_order.iter().enumerate() {
            let axis = |n: &str| ["x", "y", "z"].iter().position(|a| *a == n).unwrap();
            let joint = |n: &str| joints.iter().position(|j| *j == n).unwrap();
            let leg = |n: &str| legs.iter().position(|l| *l == n).unwrap();
            rebuilt[i] = if let Some(k) = name.strip_prefix("cmd_") {
                c[k].as_f64().unwrap()
            } else if let Some(a) = name.strip_prefix("lin_vel_") {
                vel[axis(a)]
            } else if let Some(a) = name.strip_prefix("ang_vel_") {
                gyro[axis(a)]
            } else if let Some(a) = name.strip_prefix("gravity_") {
                gravity[axis(a)]
            } else if let Some(j) = name.strip_prefix("q_err_") {
                q_hat[joint(j)] - q[joint(j)]
            } else if let Some(j) = name.strip_prefix("qd_") {
                qd[joint(j)]
            } else if let Some(j) = name.strip_prefix("q_") {
                q[joint(j)]
            } else if let Some(l) = name.strip_prefix("sin_phase_") {
                ph[leg(l)].sin()
            } else if let Some(l) = name.strip_prefix("cos_phase_") {
                ph[leg(l)].cos()
            } else if let Some(l) = name.strip_prefix("freq_") {
                freq[leg(l)]
            } else {
                panic!("observation entry {name} is not documented")
            };
        }
        for (i, (r, l)) in rebuilt.iter().zip(&logged).enumerate() {
            assert!(
                (r - l).abs() < 1e-4,
                "period {checked}: {} rebuilt {r}, logged {l}",
                obs_order[i]
            );
        }
        // The graph on the logged observation gives the logged action.
        let flat: Vec<f32> = logged.iter().map(|&v| v as f32).collect();
        let input = Tensor::from_shape(&[1, flat.len()], &flat).unwrap();
        let out = model.run(tvec![input.into()]).unwrap();
        let out = out[0].to_plain_array_view::<f32>().unwrap();
        for (o, a) in out.iter().zip(&action) {
            assert!((*o as f64 - a).abs() < 1e-4, "action {o} vs logged {a}");
        }
        // Apply the action as the metadata says: the RG first, then q̂.
        for (k, name) in action_order.iter().enumerate() {
            let o = action[k];
            if let Some(l) = name.strip_prefix("rg_freq_") {
                let i = legs.iter().position(|x| *x == l).unwrap();
                freq[i] = f_min + (f_max - f_min) * ((o + 1.0) / 2.0).clamp(0.0, 1.0);
                ph[i] = (ph[i] + std::f64::consts::TAU * freq[i] * dt)
                    .rem_euclid(std::f64::consts::TAU);
            } else if let Some(j) = name.strip_prefix("joint_") {
                let i = joints.iter().position(|x| *x == j).unwrap();
                q_hat[i] = (q_hat[i] + dq_max * o.clamp(-1.0, 1.0)).clamp(lo[i], hi[i]);
            }
        }
        checked += 1;
    }
    assert!(checked >= 290, "{checked} periods checked");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn policy_files_and_checkpoints_are_told_apart() {
    let dir = tmp("kinds");
    let ck = common::checkpoint(rhyloc::config::Config::default(), 60);
    let ck_path = dir.join("ck.safetensors");
    ck.save(&ck_path).unwrap();
    let pol_path = dir.join("policy.safetensors");
    ck.policy().save(&pol_path).unwrap();
    // A checkpoint holds its policy, bit for bit.
    assert_eq!(Policy::load(&ck_path).unwrap(), ck.policy());
    assert_eq!(Policy::load(&pol_path).unwrap(), ck.policy());
    assert_eq!(Checkpoint::load(&ck_path).unwrap(), ck);
    // A policy file has no training state.
    let e = Checkpoint::load(&pol_path).unwrap_err().to_string();
    assert!(
        e.starts_with(&pol_path.display().to_string()) && e.contains("is a policy file"),
        "{e}"
    );
    // The policy file is the small part.
    let (p, c) = (
        std::fs::metadata(&pol_path).unwrap().len(),
        std::fs::metadata(&ck_path).unwrap().len(),
    );
    assert!(p * 4 < c, "policy {p} bytes, checkpoint {c}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_first_format_checkpoint_still_reads_as_a_checkpoint_and_as_a_policy() {
    let ck = common::checkpoint(rhyloc::config::Config::default(), 60);
    let v1 = common::rewrite_header(&ck.to_bytes().unwrap(), |h| {
        let p = h["policy"].clone();
        let mut ts = h["train_state"].clone();
        ts["normalizer_count"] = p["normalizer_count"].clone();
        *h = serde_json::json!({
            "format": "rhyloc-checkpoint-1",
            "mode": p["spec"]["joints"]["mode"],
            "activation": p["activation"],
            "obs_dim": p["obs_dim"],
            "act_dim": p["act_dim"],
            "config": p["config"],
            "train_state": ts,
            "normalizer_eps": p["normalizer_eps"],
            "normalizer_clip": p["normalizer_clip"],
            "adam_betas_eps": h["adam_betas_eps"],
        });
    });
    assert_eq!(Checkpoint::from_bytes(&v1, "v1").unwrap(), ck);
    assert_eq!(Policy::from_bytes(&v1, "v1").unwrap(), ck.policy());
}

#[test]
fn a_policy_header_that_disagrees_with_its_tensors_or_config_is_refused() {
    let ck = common::checkpoint(rhyloc::config::Config::default(), 60);
    let bytes = ck.policy().to_bytes().unwrap();
    let bigger = common::rewrite_header(&bytes, |h| {
        h["hidden"] = serde_json::json!([256, 256, 64]);
    });
    let e = Policy::from_bytes(&bigger, "p.safetensors")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("p.safetensors: header says") && e.contains("hidden [256, 256, 64]"),
        "{e}"
    );
    let unknown = common::rewrite_header(&bytes, |h| h["activation"] = "relu6".into());
    let e = Policy::from_bytes(&unknown, "p.safetensors")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("p.safetensors")
            && e.contains("unknown variant `relu6`, expected `elu` or `tanh`"),
        "{e}"
    );
    let odd = common::rewrite_header(&bytes, |h| h["format"] = "rhyloc-policy-9".into());
    let e = Policy::from_bytes(&odd, "p.safetensors")
        .unwrap_err()
        .to_string();
    assert!(e.contains("format 'rhyloc-policy-9'"), "{e}");
}
