//! `rhyloc export --onnx`: the exported graph runs in a standard ONNX runtime (tract) and
//! gives the actions rhyloc's own MLP gives, to 1e-5; bad input is refused and writes nothing.

use std::path::{Path, PathBuf};

use prost::Message;
use rhyloc::action::ActionMode;
use rhyloc::config::Config;
use rhyloc::export::onnx::Parity;
use rhyloc::export::onnx_proto::ModelProto;
use rhyloc::export::{export_onnx_file, parity_path};
use tract_onnx::prelude::*;

mod common;
use common::checkpoint;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rhyloc-export-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `onnx` in tract on a batch of observations.
fn run_tract(onnx: &Path, obs: &[Vec<f32>]) -> Vec<Vec<f32>> {
    let (n, d) = (obs.len(), obs[0].len());
    let mut model = tract_onnx::onnx().model_for_path(onnx).unwrap();
    model.set_input_fact(0, f32::fact([n, d]).into()).unwrap();
    let plan = model.into_optimized().unwrap().into_runnable().unwrap();
    let flat: Vec<f32> = obs.concat();
    let input = Tensor::from_shape(&[n, d], &flat).unwrap();
    let out = plan.run(tvec![input.into()]).unwrap();
    let a = out[0].to_plain_array_view::<f32>().unwrap();
    assert_eq!(a.shape()[0], n);
    a.outer_iter()
        .map(|r| r.iter().copied().collect())
        .collect()
}

fn max_abs_diff(a: &[Vec<f32>], b: &[Vec<f32>]) -> f32 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// A checkpoint of `mode` with the paper's network size and a normaliser fitted to data
/// whose entries have very different scales (as real observations do).
fn trained_like(mode: ActionMode, dir: &Path) -> PathBuf {
    let mut cfg = Config::default();
    cfg.env.mode = mode;
    let mut ck = checkpoint(cfg, mode.obs_dim());
    let d = mode.obs_dim();
    let data: Vec<f32> = (0..d * 200)
        .map(|k| {
            let i = k % d;
            (1.0 + i as f32) * ((k as f32 * 0.37).sin() + 0.2 * i as f32)
        })
        .collect();
    ck.ac.normalizer.update(&data);
    let p = dir.join("policy.safetensors");
    ck.save(&p).unwrap();
    p
}

#[test]
fn exported_actor_matches_rhylocs_mlp_in_tract_for_every_batch_size() {
    for mode in [ActionMode::RhyInc, ActionMode::Inc] {
        let dir = tmp(mode.name());
        let policy = trained_like(mode, &dir);
        let onnx = dir.join("actor.onnx");
        let r = export_onnx_file(&policy, &onnx).unwrap();
        assert_eq!((r.obs_dim, r.act_dim), (mode.obs_dim(), mode.act_dim()));
        let parity: Parity =
            serde_json::from_slice(&std::fs::read(parity_path(&onnx)).unwrap()).unwrap();
        assert_eq!(parity.obs.len(), rhyloc::export::PARITY_VECTORS);
        assert!(parity.obs.iter().all(|o| o.len() == mode.obs_dim()));
        assert!(parity.action.iter().all(|a| a.len() == mode.act_dim()));
        // The whole batch at once, and one observation alone: the batch dimension is dynamic.
        let all = run_tract(&onnx, &parity.obs);
        let diff = max_abs_diff(&all, &parity.action);
        assert!(
            diff <= 1e-5,
            "{}: batch of 8 differs by {diff}",
            mode.name()
        );
        let one = run_tract(&onnx, &parity.obs[..1]);
        assert!(max_abs_diff(&one, &parity.action[..1]) <= 1e-5);
        // The actions are not trivially equal (the check could fail).
        assert!(max_abs_diff(&parity.action[..1], &parity.action[1..2]) > 1e-3);
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn the_graph_is_a_standard_model_with_normaliser_gemm_elu_and_metadata() {
    let dir = tmp("graph");
    let policy = trained_like(ActionMode::RhyInc, &dir);
    let onnx = dir.join("actor.onnx");
    export_onnx_file(&policy, &onnx).unwrap();
    let m = ModelProto::decode(std::fs::read(&onnx).unwrap().as_slice()).unwrap();
    assert_eq!(m.ir_version, 8);
    assert_eq!(m.opset_import[0].version, 17);
    let g = m.graph.as_ref().unwrap();
    let ops: Vec<&str> = g.node.iter().map(|n| n.op_type.as_str()).collect();
    assert_eq!(
        ops,
        ["Sub", "Div", "Clip", "Gemm", "Elu", "Gemm", "Elu", "Gemm"]
    );
    let input = &g.input[0];
    assert_eq!(input.name, "obs");
    let shape = &input
        .r#type
        .as_ref()
        .unwrap()
        .tensor_type
        .as_ref()
        .unwrap()
        .shape
        .as_ref()
        .unwrap()
        .dim;
    assert_eq!(shape[0].dim_param.as_deref(), Some("batch"));
    assert_eq!(shape[1].dim_value, Some(60));
    assert_eq!(g.output[0].name, "action");
    // PyTorch layout: weights [out, in].
    let w0 = g
        .initializer
        .iter()
        .find(|t| t.name == "actor.0.weight")
        .unwrap();
    assert_eq!(w0.dims, [256, 60]);
    let meta = |k: &str| {
        m.metadata_props
            .iter()
            .find(|p| p.key == k)
            .map(|p| p.value.clone())
            .unwrap_or_else(|| panic!("metadata {k} missing"))
    };
    assert_eq!(meta("rhyloc.mode"), "rhy_inc");
    let order = meta("rhyloc.obs_order");
    assert_eq!(order.split(',').count(), 60);
    assert!(
        order.starts_with("cmd_vx,cmd_vy,cmd_wz,lin_vel_x"),
        "{order}"
    );
    assert_eq!(meta("rhyloc.action_order").split(',').count(), 16);
    assert!(meta("rhyloc.rg").contains("rg_f_max_hz * clip((o_rg + 1) / 2, 0, 1)"));
    let dq: f64 = meta("rhyloc.dq_max_rad").parse().unwrap();
    assert!((dq - 10.6 * 0.01).abs() < 1e-6, "{dq}");
    assert_eq!(meta("rhyloc.q_ref_rad").split(',').count(), 12);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_frequency_floor_is_in_the_metadata_and_absent_without_one() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies/rhy_inc.safetensors");
    let mut policy = rhyloc::policy::Policy::load(&shipped).unwrap();
    let keys = |p: &rhyloc::policy::Policy| -> std::collections::HashMap<String, String> {
        rhyloc::export::onnx::metadata(p).into_iter().collect()
    };
    let paper = keys(&policy);
    assert!(!paper.contains_key("rhyloc.rg_f_min_hz"));
    assert!(paper["rhyloc.rg"].starts_with("f = rg_f_max_hz * clip((o_rg + 1) / 2, 0, 1)"));
    policy.spec.rg_f_min_hz = 0.75;
    let floor = keys(&policy);
    assert_eq!(floor["rhyloc.rg_f_min_hz"], "0.75");
    assert!(
        floor["rhyloc.rg"].starts_with(
            "f = rg_f_min_hz + (rg_f_max_hz - rg_f_min_hz) * clip((o_rg + 1) / 2, 0, 1)"
        ),
        "{}",
        floor["rhyloc.rg"]
    );
    // The floor travels in the policy file and comes back.
    let dir = tmp("floor");
    let file = dir.join("p.safetensors");
    policy.save(&file).unwrap();
    assert_eq!(
        rhyloc::policy::Policy::load(&file)
            .unwrap()
            .spec
            .rg_f_min_hz,
        0.75
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_missing_or_misshapen_policy_is_refused_and_nothing_is_written() {
    let dir = tmp("bad");
    let onnx = dir.join("actor.onnx");
    let e = export_onnx_file(&dir.join("none.safetensors"), &onnx)
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.safetensors: cannot read policy"), "{e}");
    // Networks for 48 observations under a config that says rhy_inc (60).
    let mut ck = checkpoint(Config::default(), 48);
    ck.config.env.mode = ActionMode::RhyInc;
    let bad = dir.join("bad.safetensors");
    std::fs::write(&bad, ck.to_bytes().unwrap()).unwrap();
    let e = export_onnx_file(&bad, &onnx).unwrap_err().to_string();
    assert!(
        e.contains("bad.safetensors: header says")
            && e.contains("obs_dim 48")
            && e.contains("obs_dim 60"),
        "{e}"
    );
    assert!(!onnx.exists() && !parity_path(&onnx).exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_shipped_policy_exports_to_the_committed_onnx_and_runs_in_tract_to_1e5() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies");
    let committed = root.join("rhy_inc.onnx");
    let parity: Parity =
        serde_json::from_slice(&std::fs::read(parity_path(&committed)).unwrap()).unwrap();
    let out = run_tract(&committed, &parity.obs);
    let diff = max_abs_diff(&out, &parity.action);
    assert!(diff <= 1e-5, "shipped ONNX differs by {diff}");
    // Re-exporting the shipped checkpoint gives the committed files byte for byte.
    let dir = tmp("shipped");
    let onnx = dir.join("rhy_inc.onnx");
    export_onnx_file(&root.join("rhy_inc.safetensors"), &onnx).unwrap();
    assert_eq!(
        std::fs::read(&onnx).unwrap(),
        std::fs::read(&committed).unwrap()
    );
    assert_eq!(
        std::fs::read(parity_path(&onnx)).unwrap(),
        std::fs::read(parity_path(&committed)).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}
