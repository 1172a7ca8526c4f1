//! The interface between the deploy loop and a robot: Mini-Cheetah-like messages and the
//! trait a driver implements. The mock in [`super::mock`] is one; a hardware driver is one
//! new file implementing [`Driver`]. Only a simulated robot can also say what really
//! happened ([`GroundTruth`]), which the loop uses for scoring and never for control.

use crate::robot::NUM_JOINTS;
use crate::sim::RobotState;

/// One joint's command to its motor controller, which closes the PD loop itself:
/// τ = kp (q_des − q) + kd (q̇_des − q̇) + τ_ff.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct MotorCommand {
    pub q_des: f32,
    pub qd_des: f32,
    pub kp: f32,
    pub kd: f32,
    pub tau_ff: f32,
}

/// An IMU sample, body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ImuSample {
    /// Orientation body → world as (w, x, y, z).
    pub quat_wxyz: [f32; 4],
    pub gyro_rad_s: [f32; 3],
    /// Specific force (m/s²): a − g in the body frame, about +9.81 up when at rest.
    pub accel_m_s2: [f32; 3],
    /// When the IMU sampled (s, driver clock).
    pub stamp_s: f64,
}

impl ImuSample {
    /// The orientation body → world in f64.
    pub fn orientation(&self) -> nalgebra::UnitQuaternion<f64> {
        let [w, x, y, z] = self.quat_wxyz.map(|v| v as f64);
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
    }
}

/// What the robot reports each control period.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SensorFrame {
    /// When the encoders were sampled (s, driver clock).
    pub stamp_s: f64,
    pub q_rad: [f32; NUM_JOINTS],
    pub qd_rad_s: [f32; NUM_JOINTS],
    /// `None` when the IMU sample was lost.
    pub imu: Option<ImuSample>,
}

/// A driver-level failure (lost link, hardware error): the loop goes to safe mode.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverFault(pub String);

/// A robot the 100 Hz loop can drive: a mock now, hardware later.
pub trait Driver {
    /// The driver clock (s).
    fn now_s(&self) -> f64;
    /// The newest sensor frame, or `None` if none arrived this period.
    fn read(&mut self) -> Result<Option<SensorFrame>, DriverFault>;
    /// Sends one command per joint, legs FR, FL, RR, RL × (ab/ad, hip, knee).
    fn write(&mut self, cmd: &[MotorCommand; NUM_JOINTS]) -> Result<(), DriverFault>;
    /// Waits for (hardware) or simulates (mock) one control period of `dt_s`.
    fn advance(&mut self, dt_s: f64) -> Result<(), DriverFault>;
    /// The operator's re-arm after a latched safe mode: the robot has been set standing and
    /// the loop may start again from its safe state. The mock puts its robot back on its
    /// feet; a driver that cannot be re-armed from the loop refuses (the default).
    fn rearm(&mut self) -> Result<(), DriverFault> {
        Err(DriverFault(
            "this driver cannot be re-armed from the loop: restart the run".into(),
        ))
    }
    /// What really happened, if this driver knows (a simulated robot); `None` on hardware.
    fn ground_truth(&self) -> Option<&dyn GroundTruth> {
        None
    }
}

/// The true state of a simulated robot, for scoring a run and for running it on a perfect
/// estimator (`--estimator truth`).
pub trait GroundTruth {
    /// The robot's true state now.
    fn state(&self) -> RobotState;
    /// What perfect sensors read at `stamp_s` (the time of a [`SensorFrame`]): body
    /// velocities, gravity direction, q and q̇, without noise or bias.
    fn sensed_at(&self, stamp_s: f64) -> Option<crate::sim::SensorFrame>;
    /// The sensor latency of this run (s).
    fn latency_s(&self) -> f64;
}
