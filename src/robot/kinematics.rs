//! Leg kinematics from the robot model alone (no simulator): foot positions and velocities
//! in the body frame, as a state estimator on hardware computes them.

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};

use super::layout::{JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS};
use super::model::RobotModel;

/// Step of the central differences of [`Kinematics::foot_vel_body`] (rad).
const FD_STEP_RAD: f64 = 1e-6;

/// A joint's fixed frame in its parent and its axis.
type JointFrame = (Isometry3<f64>, Unit<Vector3<f64>>);

/// Each leg's joint frames (parent → joint origin, axis) and foot centre in the shank.
#[derive(Clone, Debug)]
pub struct Kinematics {
    legs: [[JointFrame; JOINTS_PER_LEG]; NUM_LEGS],
    feet: [Point3<f64>; NUM_LEGS],
}

impl Kinematics {
    pub fn new(model: &RobotModel) -> Self {
        let legs = std::array::from_fn(|l| {
            std::array::from_fn(|k| {
                let j = &model.legs[l].joints[k];
                let axis = Unit::new_normalize(Vector3::new(j.axis[0], j.axis[1], j.axis[2]));
                (j.origin.isometry(), axis)
            })
        });
        let feet = std::array::from_fn(|l| Point3::from(model.legs[l].foot.center_in_shank_m));
        Kinematics { legs, feet }
    }

    /// Foot centre of `leg` in the body (trunk) frame for its joint angles `q` (rad).
    pub fn foot_pos_body(&self, leg: usize, q: [f64; JOINTS_PER_LEG]) -> Vector3<f64> {
        let mut pose = Isometry3::identity();
        for (k, (origin, axis)) in self.legs[leg].iter().enumerate() {
            pose = pose * origin * UnitQuaternion::from_axis_angle(axis, q[k]);
        }
        (pose * self.feet[leg]).coords
    }

    /// Frame of joint `k` (0 ab/ad, 1 hip, 2 knee) of `leg` in the body frame, before its
    /// own rotation, for the leg's joint angles `q` (rad).
    fn joint_frame(&self, leg: usize, k: usize, q: [f64; JOINTS_PER_LEG]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        for (i, (origin, axis)) in self.legs[leg].iter().enumerate().take(k) {
            pose = pose * origin * UnitQuaternion::from_axis_angle(axis, q[i]);
        }
        pose * self.legs[leg][k].0
    }

    /// Origin of joint `k` of `leg` in the body frame for the leg's joint angles `q` (rad).
    pub fn joint_pos_body(&self, leg: usize, k: usize, q: [f64; JOINTS_PER_LEG]) -> Vector3<f64> {
        self.joint_frame(leg, k, q).translation.vector
    }

    /// Axis of joint `k` of `leg` in the body frame for the leg's joint angles `q` (rad).
    pub fn joint_axis_body(&self, leg: usize, k: usize, q: [f64; JOINTS_PER_LEG]) -> Vector3<f64> {
        self.joint_frame(leg, k, q).rotation * self.legs[leg][k].1.into_inner()
    }

    /// Foot velocity relative to the trunk, in the body frame: J(q) q̇ by central differences.
    pub fn foot_vel_body(
        &self,
        leg: usize,
        q: [f64; JOINTS_PER_LEG],
        qd: [f64; JOINTS_PER_LEG],
    ) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        for k in 0..JOINTS_PER_LEG {
            let (mut a, mut b) = (q, q);
            a[k] += FD_STEP_RAD;
            b[k] -= FD_STEP_RAD;
            let column =
                (self.foot_pos_body(leg, a) - self.foot_pos_body(leg, b)) / (2.0 * FD_STEP_RAD);
            v += column * qd[k];
        }
        v
    }
}

/// Height of the trunk origin over flat ground (m) when the robot stands level in joint
/// pose `q` (rad) on its lowest foot: −min over feet of (foot centre z − foot radius).
pub fn standing_height_m(model: &RobotModel, q: &[f64; NUM_JOINTS]) -> f64 {
    let k = Kinematics::new(model);
    (0..NUM_LEGS)
        .map(|l| {
            let leg_q = std::array::from_fn(|i| q[l * JOINTS_PER_LEG + i]);
            let p = k.foot_pos_body(l, leg_q);
            -(p.z - model.legs[l].foot.radius_m)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}
