//! Table I domain randomisation, drawn at each reset (docs/spec.md §4).

use rand::Rng;

use crate::config::RandomizationConfig;
use crate::robot::NUM_JOINTS;
use crate::sim::{NUM_BODIES, Sim};

/// One draw of the randomised physical parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// Per body (trunk, then the child of each joint).
    pub mass_scale: [f32; NUM_BODIES],
    pub inertia_scale: [f32; NUM_BODIES],
    /// Per motor.
    pub motor_strength: [f32; NUM_JOINTS],
    pub friction: f32,
    pub latency_s: f64,
}

fn u(rng: &mut impl Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

impl Draw {
    /// Nominal values (randomisation off): scales 1, the mean latency, the upper friction
    /// bound (a grippy floor).
    pub fn nominal(cfg: &RandomizationConfig) -> Self {
        Draw {
            mass_scale: [1.0; NUM_BODIES],
            inertia_scale: [1.0; NUM_BODIES],
            motor_strength: [1.0; NUM_JOINTS],
            friction: cfg.friction[1] as f32,
            latency_s: 0.5e-3 * (cfg.latency_ms[0] + cfg.latency_ms[1]),
        }
    }

    pub fn sample(cfg: &RandomizationConfig, rng: &mut impl Rng) -> Self {
        if !cfg.enabled {
            return Draw::nominal(cfg);
        }
        Draw {
            mass_scale: std::array::from_fn(|_| u(rng, cfg.mass_scale) as f32),
            inertia_scale: std::array::from_fn(|_| u(rng, cfg.inertia_scale) as f32),
            motor_strength: std::array::from_fn(|_| u(rng, cfg.motor_strength) as f32),
            friction: u(rng, cfg.friction) as f32,
            latency_s: u(rng, cfg.latency_ms) * 1e-3,
        }
    }

    /// Applies the physical part to `sim` (latency is the environment's).
    pub fn apply(&self, sim: &mut Sim) {
        sim.set_mass_scales(&self.mass_scale, &self.inertia_scale);
        sim.set_motor_strengths(&self.motor_strength);
        sim.set_friction(self.friction);
    }
}
