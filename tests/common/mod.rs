//! Helpers shared by the integration tests.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rhyloc::config::Config;
use rhyloc::nn::{Activation, Adam};
use rhyloc::ppo::ActorCritic;
use rhyloc::ppo::checkpoint::{Checkpoint, TrainState};

/// A checkpoint with random networks, a fitted normaliser and non-zero Adam moments.
pub fn checkpoint(cfg: Config, obs_dim: usize) -> Checkpoint {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mode = cfg.env.mode;
    let mut ac = ActorCritic::new(
        obs_dim,
        mode.act_dim(),
        &cfg.ppo.hidden,
        Activation::Elu,
        0.8,
        &mut rng,
    );
    ac.normalizer.update(
        &(0..obs_dim * 5)
            .map(|k| (k as f32 * 0.3).sin())
            .collect::<Vec<_>>(),
    );
    let mut adam = Adam::new(3.5e-4, &ac.param_sizes());
    // A few real steps so the moments are not zero.
    let grads: Vec<Vec<f32>> = ac
        .params()
        .iter()
        .map(|b| b.iter().map(|v| v * 0.1 + 0.01).collect())
        .collect();
    for _ in 0..3 {
        let g: Vec<&[f32]> = grads.iter().map(|g| g.as_slice()).collect();
        adam.step(&mut ac.params_mut(), &g);
    }
    let rng2 = ChaCha8Rng::seed_from_u64(4);
    let robot = rhyloc::robot::bundled().unwrap();
    Checkpoint {
        spec: rhyloc::policy::RuntimeSpec::new(&cfg, &robot),
        config: cfg,
        state: TrainState {
            iteration: 7,
            env_steps: 12345,
            wall_s: 6.5,
            k_c: 0.31,
            learning_rate: adam.lr,
            adam_t: adam.t,
            rng_seed: rng2.get_seed(),
            rng_stream: 3,
            rng_word_pos: 999,
            normalizer_count: ac.normalizer.count,
            schedule_started: None,
        },
        ac,
        adam,
    }
}

/// Replaces rhyloc's JSON header inside a safetensors file.
#[allow(dead_code)] // not every test crate edits headers
pub fn rewrite_header(bytes: &[u8], f: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut outer: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let inner = outer["__metadata__"]["rhyloc"].as_str().unwrap();
    let mut h: serde_json::Value = serde_json::from_str(inner).unwrap();
    f(&mut h);
    outer["__metadata__"]["rhyloc"] = serde_json::Value::String(h.to_string());
    let mut text = outer.to_string();
    while !text.len().is_multiple_of(8) {
        text.push(' ');
    }
    let mut out = (text.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(text.as_bytes());
    out.extend_from_slice(&bytes[8 + n..]);
    out
}
