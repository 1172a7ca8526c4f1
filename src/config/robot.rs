//! A training config's robot settings taken from the robot profile, and refused where the
//! config file sets one to another value.

use super::Config;
use crate::error::Error;
use crate::per_role::PerRole;
use crate::robot::profile::RobotProfile;
use crate::robot::{JOINTS_PER_LEG, RobotModel};

impl Config {
    /// This config's robot settings (`[sim]` kp, kd, torque_limit_nm,
    /// speed_limit_rad_s, rated_speed_rad_s, armature_kgm2 and `[env]` pos_scale_rad,
    /// increment_speed_rad_s) set to the profile's.
    /// `config_text` is the config file as written (`config_file` names it): a key it sets
    /// to another value than the profile's is refused, so one number has one home.
    pub fn apply_robot(
        &mut self,
        profile: &RobotProfile,
        model: &RobotModel,
        config_text: Option<&str>,
        config_file: &str,
    ) -> Result<(), Error> {
        let mut want = self.clone();
        want.sim.apply_robot(profile, model, &model.source)?;
        want.env.pos_scale_rad = profile.action.pos_scale_rad;
        want.env.increment_speed_rad_s = profile.action.increment_speed_rad_s;
        if let Some(text) = config_text {
            let raw: toml::Table = crate::settings::from_toml(text, config_file)?;
            let s = &want.sim;
            let arm = s.armature_kgm2.to_vec();
            let roles = |v: &PerRole<f64>| v.values().to_vec();
            let robot_keys: [(&str, &str, Vec<f64>, &str); 8] = [
                ("sim", "kp", vec![s.kp], "actuator.kp"),
                ("sim", "kd", vec![s.kd], "actuator.kd"),
                (
                    "sim",
                    "torque_limit_nm",
                    roles(&s.torque_limit_nm),
                    "actuator.torque_limit_nm",
                ),
                (
                    "sim",
                    "speed_limit_rad_s",
                    roles(&s.speed_limit_rad_s),
                    "actuator.speed_limit_rad_s",
                ),
                (
                    "sim",
                    "rated_speed_rad_s",
                    roles(&s.rated_speed_rad_s),
                    "actuator.rated_speed_rad_s",
                ),
                ("sim", "armature_kgm2", arm, "actuator.armature_kgm2"),
                (
                    "env",
                    "pos_scale_rad",
                    vec![want.env.pos_scale_rad],
                    "action.pos_scale_rad",
                ),
                (
                    "env",
                    "increment_speed_rad_s",
                    vec![want.increment_speed_rad_s()],
                    "action.increment_speed_rad_s",
                ),
            ];
            for (table, key, value, profile_key) in robot_keys {
                let Some(v) = raw.get(table).and_then(|t| t.get(key)) else {
                    continue;
                };
                let given: Vec<f64> = match v {
                    toml::Value::Array(a) => a.iter().filter_map(toml_f64).collect(),
                    v => toml_f64(v).into_iter().collect(),
                };
                // One number for a per-role key stands for all three roles.
                let given = if given.len() == 1 && value.len() == JOINTS_PER_LEG {
                    vec![given[0]; JOINTS_PER_LEG]
                } else {
                    given
                };
                if given != value {
                    return Err(Error::Config {
                        file: config_file.into(),
                        msg: format!(
                            "{table}.{key} = {v} differs from the robot profile '{}' ({profile_key} \
                             = {value:?}); the robot's gains and limits belong in its profile: \
                             remove the key or edit the profile",
                            profile.name
                        ),
                    });
                }
            }
        }
        *self = want;
        Ok(())
    }
}

fn toml_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_training_config_takes_the_profiles_motor_and_refuses_another() {
        let model = crate::robot::bundled().unwrap();
        // The bundled robot with Cheetah-Software's motor and the paper's Eq. 3 speed.
        let text = crate::robot::profile::BUNDLED_PROFILE
            .replace(
                "torque_limit_nm = 18.0",
                "torque_limit_nm = [18.0, 18.0, 28.0]",
            )
            .replace(
                "speed_limit_rad_s = 10.6",
                "speed_limit_rad_s = [40.0, 40.0, 25.7]\nrated_speed_rad_s = [28.5, 28.5, 18.3]",
            )
            .replace(
                "pos_scale_rad = 0.5",
                "pos_scale_rad = 0.5\nincrement_speed_rad_s = 10.6",
            );
        let p = RobotProfile::parse(&text, "cs.toml").unwrap();
        let apply = |p: &RobotProfile, config: &str| {
            let mut cfg = Config::default();
            cfg.apply_robot(p, &model, Some(config), "c.toml")
                .map(|()| cfg)
                .map_err(|e| e.to_string())
        };
        let cfg = apply(&p, "").unwrap();
        assert_eq!(cfg.sim.torque_limit_nm, PerRole::Roles([18.0, 18.0, 28.0]));
        assert_eq!(cfg.sim.rated_speed_rad_s.role(2), 18.3);
        assert_eq!(cfg.increment_speed_rad_s(), 10.6);
        let spec = crate::runtime::spec::RuntimeSpec::new(&cfg, &model);
        assert!((spec.joints.dq_max_rad - 0.106).abs() < 1e-7);
        assert_eq!(spec.actuator.speed_limit_rad_s.role(0), 40.0);
        // The same values written in the config pass; others are refused by key.
        apply(&p, "[sim]\ntorque_limit_nm = [18.0, 18.0, 28.0]\n").unwrap();
        apply(&p, "[env]\nincrement_speed_rad_s = 10.6\n").unwrap();
        for (config, key) in [
            ("[sim]\ntorque_limit_nm = 18.0\n", "sim.torque_limit_nm"),
            ("[sim]\nrated_speed_rad_s = 0.0\n", "sim.rated_speed_rad_s"),
            (
                "[env]\nincrement_speed_rad_s = 5.0\n",
                "env.increment_speed_rad_s",
            ),
        ] {
            let e = apply(&p, config).unwrap_err();
            assert!(
                e.contains(key) && e.contains("differs from the robot profile"),
                "{e}"
            );
        }
        // For the bundled profile one number stands for all three roles, and Eq. 3 takes
        // its 10.6 rad/s.
        let bundled = RobotProfile::bundled();
        apply(&bundled, "[sim]\ntorque_limit_nm = 18\n").unwrap();
        let cfg = apply(&bundled, "[env]\nincrement_speed_rad_s = 10.6\n").unwrap();
        assert_eq!(cfg.env.increment_speed_rad_s, None);
        assert_eq!(cfg.increment_speed_rad_s(), 10.6);
    }
}
