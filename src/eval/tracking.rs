//! Tracking errors of the deterministic policy on a fixed set of commands, as the paper
//! measures learning speed (Fig. 4, docs/spec.md §6): [`Protocol::learning_curve`], flat
//! ground, no noise, no pushes, no randomisation, the same seeds every time.

use super::protocol::{CURVE_VX, Protocol};
use crate::policy::Policy;
use crate::ppo::tracking::Tracking;
use crate::robot::RobotModel;

/// Runs the learning curve's 8 episodes with the policy's mean action: the trainer's
/// periodic evaluation ([`crate::ppo::trainer::TrainOptions::evaluate`]).
pub fn evaluate(policy: &Policy, model: &RobotModel, pool: &rayon::ThreadPool) -> Tracking {
    let r = Protocol::learning_curve().run(policy, model, pool);
    let k = CURVE_VX.len();
    Tracking {
        e_vx: r[..k].iter().map(|e| e.e_vx).sum::<f64>() / k as f64,
        e_wz: r[k..].iter().map(|e| e.e_wz).sum::<f64>() / (r.len() - k) as f64,
        falls: r.iter().filter(|e| e.fell).count(),
    }
}
