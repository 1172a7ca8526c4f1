//! The observation (paper Sec. III-B, docs/spec.md §4): 60 values with the RG, 48 without, in
//! this order: command 3, base linear velocity (body) 3, base angular velocity (body) 3,
//! gravity direction (IMU frame) 3, q 12, q̇ 12, q_e = q̂ − q 12, (sin φ, cos φ) per leg 8,
//! RG frequencies 4. Built from an [`ObsState`], which training fills from the simulator's
//! delayed, noisy sensors and deployment from its state estimator: the same code for both
//! ([`super::PolicyRuntime::observe`]).

use rapier3d::math::Vector;

use crate::action::ActionMode;
use crate::rhythm::Rhythm;
use crate::robot::{NUM_JOINTS, NUM_LEGS};
use crate::sim::SensorFrame;

/// The robot state a policy sees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObsState {
    pub lin_vel_body: Vector,
    pub ang_vel_body: Vector,
    /// Unit gravity direction in the IMU frame.
    pub gravity_body: Vector,
    pub q_rad: [f32; NUM_JOINTS],
    pub qd_rad_s: [f32; NUM_JOINTS],
}

impl From<&SensorFrame> for ObsState {
    fn from(f: &SensorFrame) -> Self {
        ObsState {
            lin_vel_body: f.base_lin_vel_body,
            ang_vel_body: f.base_ang_vel_body,
            gravity_body: f.gravity_body,
            q_rad: f.q_rad,
            qd_rad_s: f.qd_rad_s,
        }
    }
}

/// Names of the observation entries, in order, for a mode (for CSV headers, ONNX metadata).
pub fn names(mode: ActionMode) -> Vec<String> {
    let mut n: Vec<String> = ["cmd_vx", "cmd_vy", "cmd_wz"].map(String::from).to_vec();
    for p in ["lin_vel", "ang_vel", "gravity"] {
        for a in ["x", "y", "z"] {
            n.push(format!("{p}_{a}"));
        }
    }
    for p in ["q", "qd", "q_err"] {
        for j in 0..NUM_JOINTS {
            n.push(format!(
                "{p}_{}_{}",
                crate::robot::LEG_NAMES[j / 3],
                crate::robot::JOINT_ROLES[j % 3]
            ));
        }
    }
    if mode.has_rg() {
        for leg in crate::robot::LEG_NAMES {
            n.push(format!("sin_phase_{leg}"));
            n.push(format!("cos_phase_{leg}"));
        }
        for leg in crate::robot::LEG_NAMES {
            n.push(format!("freq_{leg}"));
        }
    }
    n
}

/// Writes the observation of `mode` into `out` (length `mode.obs_dim()`).
pub fn build(
    mode: ActionMode,
    command: &[f32; 3],
    s: &ObsState,
    q_target: &[f32; NUM_JOINTS],
    rhythm: &Rhythm,
    out: &mut [f32],
) {
    assert_eq!(
        out.len(),
        mode.obs_dim(),
        "observation buffer for {}",
        mode.name()
    );
    let mut k = 0;
    let mut put = |v: f32| {
        out[k] = v;
        k += 1;
    };
    command.iter().for_each(|&v| put(v));
    for v in [s.lin_vel_body, s.ang_vel_body, s.gravity_body] {
        put(v.x);
        put(v.y);
        put(v.z);
    }
    s.q_rad.iter().for_each(|&v| put(v));
    s.qd_rad_s.iter().for_each(|&v| put(v));
    for (qt, q) in q_target.iter().zip(&s.q_rad) {
        put(qt - q);
    }
    if mode.has_rg() {
        for i in 0..NUM_LEGS {
            let (sin, cos) = rhythm.phase[i].sin_cos();
            put(sin);
            put(cos);
        }
        rhythm.freq_hz.iter().for_each(|&v| put(v));
    }
}
