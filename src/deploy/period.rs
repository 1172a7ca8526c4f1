//! What one control period of the deploy loop did (for the log and for tests), the
//! estimate it acted on and a safe-mode entry.

use nalgebra::Vector3;
use serde::Serialize;

use super::driver::{ImuSample, MotorCommand, SensorFrame};
use super::safety::Notice;
use super::state::LoopState;
use crate::policy::PolicyRuntime;
use crate::robot::NUM_JOINTS;

/// A safe-mode entry.
#[derive(Clone, Debug, Serialize)]
pub struct SafeModeEvent {
    pub t_s: f64,
    pub reason: String,
}

/// What one control period did, for the log and for tests.
#[derive(Clone, Debug)]
pub struct Period<'a> {
    pub t_s: f64,
    pub command: [f32; 3],
    /// The observation and the action, when the policy acted this period.
    pub obs: Option<&'a [f32]>,
    pub action: Option<&'a [f32]>,
    /// The runtime after the action (rhythm stepped, q̂ updated).
    pub runtime: &'a PolicyRuntime,
    pub motor: &'a [MotorCommand; NUM_JOINTS],
    /// The frame and IMU sample acted on, and the estimate then; `None` before the first.
    pub sensed: Option<(&'a SensorFrame, &'a ImuSample, &'a Estimate)>,
    pub truth: Option<&'a crate::sim::RobotState>,
    /// What the checks noticed this period, and the safe-mode entry if it began now.
    pub notices: &'a [Notice],
    pub safe_mode_entered: Option<&'a SafeModeEvent>,
    /// The loop's state after this period.
    pub state: LoopState,
}

/// The Kalman filter's estimate in one period.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    /// Base velocity, body frame (m/s).
    pub vel_body: Vector3<f64>,
    /// Base position, world frame (m).
    pub pos_world: Vector3<f64>,
    /// The velocity of the filter without RG contacts (`--compare-estimators`).
    pub vel_body_no_rg: Option<Vector3<f64>>,
}
