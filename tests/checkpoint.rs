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
    let e = Checkpoint::from_bytes(&ck.to_bytes().unwrap(), "runs/x/last.safetensors")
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
