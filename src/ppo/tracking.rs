//! What the trainer records of the learning curve at every checkpoint (`tracking.csv`,
//! Fig. 4): the tracking errors an injected evaluation returns
//! ([`super::trainer::TrainOptions::evaluate`]; `eval::tracking::evaluate` in the CLI).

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
    /// Mean tracking errors (m/s, rad/s) and falls of the learning curve (`eval::protocol::Protocol::learning_curve`).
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
