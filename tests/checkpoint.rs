//! Checkpoints: bit-for-bit round trip, refusal of another shape, atomic writes.

use rhyloc::action::ActionMode;
use rhyloc::config::Config;
use rhyloc::ppo::checkpoint::Checkpoint;

mod common;
use common::checkpoint;

#[test]
fn a_checkpoint_round_trips_bit_for_bit() {
    let mut cfg = Config::default();
    cfg.ppo.hidden = vec![32, 16];
    let ck = checkpoint(cfg, 60);
    let bytes = ck.to_bytes().unwrap();
    let back = Checkpoint::from_bytes(&bytes, "mem").unwrap();
    assert_eq!(
        back.to_bytes().unwrap(),
        bytes,
        "re-serialised bytes differ"
    );
    assert_eq!(back, ck);
    let dir = std::env::temp_dir().join(format!("rhyloc-ck-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("c.safetensors");
    ck.save(&path).unwrap();
    assert!(!dir.join("c.tmp").exists(), "temporary file left behind");
    assert_eq!(Checkpoint::load(&path).unwrap(), ck);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn weights_are_stored_in_pytorch_layout() {
    let mut cfg = Config::default();
    cfg.ppo.hidden = vec![4];
    let ck = checkpoint(cfg, 60);
    let bytes = ck.to_bytes().unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let w = st.tensor("actor.0.weight").unwrap();
    assert_eq!(w.shape(), &[4, 60]);
    // Row-major [out, in]: element (r, c) at r·60 + c equals our column-major W[c·4 + r].
    let (r, c) = (3, 17);
    let at = (r * 60 + c) * 4;
    let v = f32::from_le_bytes(w.data()[at..at + 4].try_into().unwrap());
    assert_eq!(v, ck.ac.actor.layers[0].w[c * 4 + r]);
}

#[test]
fn a_checkpoint_of_another_shape_is_refused() {
    // Networks for 48 observations (no RG) under a config that says rhy_inc (60).
    let mut cfg = Config::default();
    cfg.ppo.hidden = vec![8];
    let mut ck = checkpoint(cfg, 48);
    ck.config.env.mode = ActionMode::RhyInc;
    // The header describes the networks it holds (48 inputs), which disagrees with its
    // config: refused. Made to agree, the tensors' shapes are what is refused.
    let bytes = ck.to_bytes().unwrap();
    let e = Checkpoint::from_bytes(&bytes, "runs/x/last.safetensors")
        .unwrap_err()
        .to_string();
    assert!(e.contains("obs_dim 48") && e.contains("obs_dim 60"), "{e}");
    let agreeing = common::rewrite_header(&bytes, |h| h["policy"]["obs_dim"] = 60.into());
    let e = Checkpoint::from_bytes(&agreeing, "runs/x/last.safetensors")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(
            "runs/x/last.safetensors: tensor 'actor.0.weight' is F32 [8, 48], expected F32 [8, 60]"
        ),
        "{e}"
    );
    assert!(e.contains("rhy_inc"), "{e}");
    let e = Checkpoint::from_bytes(b"not a checkpoint at all", "f")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("f: not a safetensors file"), "{e}");
}

/// Replaces `from` by `to` (same length) in the safetensors header of `bytes`.
#[test]
fn a_header_that_disagrees_with_its_config_or_names_an_unknown_activation_is_refused() {
    let mut cfg = Config::default();
    cfg.ppo.hidden = vec![8];
    let obs = cfg.env.mode.obs_dim();
    let act = cfg.env.mode.act_dim();
    let bytes = checkpoint(cfg, obs).to_bytes().unwrap();
    assert!(Checkpoint::from_bytes(&bytes, "ok").is_ok());
    let wrong_dim = common::rewrite_header(&bytes, |h| h["policy"]["act_dim"] = (act + 1).into());
    let e = Checkpoint::from_bytes(&wrong_dim, "c.safetensors")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("c.safetensors: header says mode")
            && e.contains(&format!("act_dim {}, hidden", act + 1))
            && e.contains(&format!("act_dim {act}")),
        "{e}"
    );
    let unknown = common::rewrite_header(&bytes, |h| {
        let config = h["policy"]["config"].as_str().unwrap();
        assert!(config.contains(r#"activation = "elu""#), "{config}");
        h["policy"]["config"] = config
            .replace(r#"activation = "elu""#, r#"activation = "elx""#)
            .into();
    });
    let e = Checkpoint::from_bytes(&unknown, "c.safetensors")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown variant `elx`, expected `elu` or `tanh`") && e.contains("(line "),
        "{e}"
    );
}
