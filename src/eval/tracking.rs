//! Tracking errors of the deterministic policy on a fixed set of commands, as the paper
//! measures learning speed (Fig. 4, docs/spec.md §6): [`Protocol::learning_curve`], flat
//! ground, no noise, no pushes, no randomisation, the same seeds every time.

use super::protocol::{CURVE_VX, Protocol};
use crate::policy::Policy;
use crate::robot::RobotModel;

/// Mean absolute errors (m/s and rad/s) and the falls among the episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Tracking {
    pub e_vx: f64,
    pub e_wz: f64,
    pub falls: usize,
}

/// One row of a run's `tracking.csv` (written at every checkpoint, read by `eval --run` and
/// `eval --sweep`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackingRow {
    pub iteration: usize,
    pub env_steps: u64,
    /// Training wall time so far (s).
    pub wall_s: f64,
    /// Mean tracking errors (m/s, rad/s) and falls of [`Protocol::learning_curve`].
    pub e_vx: f64,
    pub e_wz: f64,
    pub falls: usize,
}

impl TrackingRow {
    /// The row for `t` after `iteration` iterations, rounded as the file keeps it.
    pub fn new(iteration: usize, env_steps: u64, wall_s: f64, t: &Tracking) -> Self {
        use crate::files::round_to;
        TrackingRow {
            iteration,
            env_steps,
            wall_s: round_to(wall_s, 3),
            e_vx: round_to(t.e_vx, 5),
            e_wz: round_to(t.e_wz, 5),
            falls: t.falls,
        }
    }
}

/// Runs the learning curve's 8 episodes with the policy's mean action.
pub fn evaluate(policy: &Policy, model: &RobotModel, pool: &rayon::ThreadPool) -> Tracking {
    let r = Protocol::learning_curve().run(policy, model, pool);
    let k = CURVE_VX.len();
    Tracking {
        e_vx: r[..k].iter().map(|e| e.e_vx).sum::<f64>() / k as f64,
        e_wz: r[k..].iter().map(|e| e.e_wz).sum::<f64>() / (r.len() - k) as f64,
        falls: r.iter().filter(|e| e.fell).count(),
    }
}
