//! Velocity commands (v̂x, v̂y, ω̂z), sampled uniformly per episode (docs/spec.md §4) and,
//! with `env.command.resample_s`, again within it.

use rand::Rng;

use crate::config::CommandConfig;

fn uniform(rng: &mut impl Rng, r: [f64; 2]) -> f32 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1]) as f32
    } else {
        r[0] as f32
    }
}

/// A command in the body frame: forward (m/s), lateral (m/s), yaw rate (rad/s).
pub fn sample(cfg: &CommandConfig, rng: &mut impl Rng) -> [f32; 3] {
    [
        uniform(rng, cfg.vx),
        uniform(rng, cfg.vy),
        uniform(rng, cfg.wz),
    ]
}
