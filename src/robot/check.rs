//! A robot profile against the URDF it is loaded with: joint names, the pose inside the
//! limits, the standing height, and the motor limits taken from either.

use super::layout::{JOINT_ROLES, JOINTS_PER_LEG, LEG_NAMES, NUM_JOINTS};
use super::model::RobotModel;
use super::profile::{BASE_HEIGHT_TOL_M, RobotProfile};
use crate::error::Error;
use crate::per_role::PerRole;

/// A URDF limit (`v` of joint 0..12) per role (ab/ad, hip, knee) when it is one positive,
/// finite value per role on all four legs, as a profile that gives none takes it.
pub fn urdf_per_role(v: &dyn Fn(usize) -> f64) -> Option<[f64; JOINTS_PER_LEG]> {
    let roles: [f64; JOINTS_PER_LEG] = std::array::from_fn(v);
    (0..NUM_JOINTS)
        .all(|j| v(j) == roles[j % JOINTS_PER_LEG] && v(j) > 0.0 && v(j).is_finite())
        .then_some(roles)
}

impl RobotProfile {
    /// Peak torque and no-load speed per role: the profile's, or the URDF's when the four
    /// legs agree on each role. `file` names the profile in messages.
    pub fn limits(
        &self,
        model: &RobotModel,
        file: &str,
    ) -> Result<(PerRole<f64>, PerRole<f64>), Error> {
        let from_urdf = |what: &str, key: &str, v: &dyn Fn(usize) -> f64| {
            if let Some(roles) = urdf_per_role(v) {
                Ok(PerRole::from_values(roles))
            } else {
                let per: Vec<String> = (0..NUM_JOINTS)
                    .map(|j| format!("{} {}", model.joint(j).name, v(j)))
                    .collect();
                Err(Error::Config {
                    file: file.into(),
                    msg: format!(
                        "actuator.{key} is not given and the URDF's <limit {what}> is not one \
                         positive value per joint role on all four legs ({}); give it in the \
                         profile",
                        per.join(", ")
                    ),
                })
            }
        };
        let a = &self.actuator;
        let torque = match a.torque_limit_nm {
            Some(t) => t,
            None => from_urdf("effort", "torque_limit_nm", &|j| model.joint(j).effort_nm)?,
        };
        let speed = match a.speed_limit_rad_s {
            Some(s) => s,
            None => from_urdf("velocity", "speed_limit_rad_s", &|j| {
                model.joint(j).velocity_rad_s
            })?,
        };
        let rated = a.rated_speed_rad_s.unwrap_or(PerRole::All(0.0));
        for r in 0..JOINTS_PER_LEG {
            if rated.role(r) >= speed.role(r) {
                return Err(Error::Config {
                    file: file.into(),
                    msg: format!(
                        "actuator.rated_speed_rad_s = {rated} must be below the no-load speed \
                         {speed} (actuator.speed_limit_rad_s or the URDF's <limit velocity>) \
                         for every joint role"
                    ),
                });
            }
        }
        Ok((torque, speed))
    }

    /// Checks against the loaded URDF: joint names in `[joints]`, the pose inside the
    /// limits, the standing height (if `check_height`). `file` names the profile in
    /// messages.
    pub fn check_model(
        &self,
        model: &RobotModel,
        file: &str,
        check_height: bool,
    ) -> Result<(), Error> {
        let bad = |msg: String| Error::Config {
            file: file.into(),
            msg,
        };
        let names: Vec<&str> = (0..NUM_JOINTS)
            .map(|j| model.joint(j).name.as_str())
            .collect();
        let listed = self.joints.keys().map(|k| ("joints.", k.as_str()));
        let reversed = self
            .reversed_joints
            .iter()
            .map(|k| ("reversed_joints: ", k.as_str()));
        for (key, name) in listed.chain(reversed) {
            if !names.contains(&name) {
                return Err(bad(format!(
                    "{key}{name}: no such leg joint in {} (its leg joints: {})",
                    model.source,
                    names.join(", ")
                )));
            }
        }
        let q = self.q_ref_rad();
        for j in 0..NUM_JOINTS {
            let jt = model.joint(j);
            if !(q[j] > jt.lower_rad && q[j] < jt.upper_rad) {
                return Err(bad(format!(
                    "pose: {} ({} {}) = {} rad lies outside the joint's limits [{}, {}]",
                    jt.name,
                    LEG_NAMES[j / JOINTS_PER_LEG],
                    JOINT_ROLES[j % JOINTS_PER_LEG],
                    q[j],
                    jt.lower_rad,
                    jt.upper_rad
                )));
            }
        }
        if let Some(h) = self.base_height_m.filter(|_| check_height) {
            let fk = super::kinematics::standing_height_m(model, &q);
            if (fk - h).abs() > BASE_HEIGHT_TOL_M {
                return Err(bad(format!(
                    "base_height_m = {h} m, but the URDF's kinematics at the pose put the trunk \
                     {fk:.3} m over the ground (a knee bent the wrong way, or another pose?)"
                )));
            }
        }
        self.limits(model, file).map(|_| ())
    }
}
