//! Sensor noise of the training environment (Table I): uniform, ± the configured
//! amplitude, on every sensed value of the observation.

use rand::Rng;
use rapier3d::math::Vector;

use crate::config::NoiseConfig;
use crate::runtime::obs::ObsState;

fn jitter(rng: &mut impl Rng, amplitude: f64) -> f32 {
    if amplitude > 0.0 {
        rng.random_range(-amplitude..=amplitude) as f32
    } else {
        0.0
    }
}

/// Adds uniform noise of ±the configured amplitude to every sensed value (Table I).
pub fn add_noise(s: &mut ObsState, cfg: &NoiseConfig, rng: &mut impl Rng) {
    if !cfg.enabled {
        return;
    }
    for (v, a) in [
        (&mut s.lin_vel_body, cfg.lin_vel),
        (&mut s.ang_vel_body, cfg.ang_vel),
        (&mut s.gravity_body, cfg.gravity),
    ] {
        *v += Vector::new(jitter(rng, a), jitter(rng, a), jitter(rng, a));
    }
    for q in s.q_rad.iter_mut() {
        *q += jitter(rng, cfg.q);
    }
    for qd in s.qd_rad_s.iter_mut() {
        *qd += jitter(rng, cfg.qd);
    }
}
