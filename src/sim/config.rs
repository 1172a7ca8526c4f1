//! The simulator's settings (`[sim]`): physics, contacts, actuators, the ground, and
//! their range checks.

use serde::{Deserialize, Serialize};

use super::terrain::TerrainConfig;
use crate::error::Error;
use crate::per_role::PerRole;
use crate::robot::RobotModel;
use crate::robot::profile::RobotProfile;
use crate::settings::check_range;

/// Standard gravity (m/s²), the default of `SimConfig::gravity_m_s2`; world z is up.
pub const GRAVITY_M_S2: f64 = 9.81;

fn is_zero_per_role(v: &PerRole<f64>) -> bool {
    v.values() == [0.0; crate::per_role::NUM_ROLES]
}

/// Physics and actuators (docs/spec.md §2–3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Physics time step (s). docs/spec.md §3: 2000 Hz.
    pub dt_s: f64,
    /// PD stiffness (N·m/rad).
    pub kp: f64,
    /// PD damping (N·m·s/rad).
    pub kd: f64,
    /// Peak motor torque (N·m), one value or one per role (ab/ad, hip, knee): at stall, up
    /// to `rated_speed_rad_s`, and always when braking.
    pub torque_limit_nm: PerRole<f64>,
    /// No-load joint speed (rad/s), one value or one per role: the motor's torque in the
    /// direction of motion reaches zero here.
    pub speed_limit_rad_s: PerRole<f64>,
    /// Rated joint speed (rad/s), one value or one per role: the full peak torque is
    /// available along the motion up to here, then falls on a line to zero at
    /// `speed_limit_rad_s` (a voltage-limited DC motor). 0: the line starts at stall.
    #[serde(skip_serializing_if = "is_zero_per_role")]
    pub rated_speed_rad_s: PerRole<f64>,
    /// Which step advances the physics: `articulated`, the step built for one articulated
    /// robot on its ground (rapier's multibody dynamics, parry's contact queries, a contact
    /// and limit solve for the one body), or `pipeline`, rapier's general pipeline. Both
    /// compute the same physics (docs/simulator.md, "Step path").
    pub engine: Engine,
    /// rapier solver iterations per physics step. 1 is measured to stand, trot and take
    /// pushes at 2 kHz and costs ~2.5× less than rapier's default of 4 (docs/performance.md).
    pub solver_iterations: usize,
    /// Ground-contact stiffness as rapier's spring natural frequency (Hz). rapier's
    /// contact spring is k = m_eff·(2πf)², so a standing foot sinks as 1/f²: 0.6 mm at
    /// rapier's default 60 Hz, 0.1 mm at 150 (tests/sim.rs; docs/design.md, "Simulator").
    pub contact_frequency_hz: f64,
    /// Ground-contact damping ratio.
    pub contact_damping_ratio: f64,
    /// Reflected rotor inertia per joint role (ab/ad, hip, knee) in kg·m², N²·I_rotor:
    /// Cheetah-Software's rotor (63e-6 kg·m² about its spin axis) times the gear ratio
    /// squared (6, 6, 9.33). It acts in joint space, on the joint's relative acceleration
    /// only (MuJoCo's joint `armature`), not on the link's inertia tensor. Real actuators
    /// have it, and without it the 0.064 kg shank is so light that explicit PD damping
    /// (Kd·dt/I ≈ 1.3) makes an unloaded knee chatter at the step rate.
    pub armature_kgm2: [f64; 3],
    /// Enforce the URDF joint limits in rapier (targets are clamped to them either way).
    pub joint_limits: bool,
    /// Also collide thighs and shanks with the ground (off: only trunk and feet collide).
    pub leg_ground_collision: bool,
    /// Ground friction coefficient (feet and trunk against the terrain).
    pub friction: f64,
    /// Sensor history kept for latency (s); must cover the largest latency used.
    pub sensor_history_s: f64,
    /// Gravity's magnitude (m/s², along world −z); 0 for a robot in free fall (tests of the
    /// joint-space inertia).
    pub gravity_m_s2: f64,
    /// Hold the trunk fixed in the world (legged_gym's `fix_base_link`): the legs move in
    /// the air, for looking at a gait or measuring a leg.
    pub fix_base: bool,
    pub terrain: TerrainConfig,
}

impl Default for SimConfig {
    /// The paper's physics with the bundled robot's actuators, taken from its profile (the
    /// one home of a robot's numbers).
    fn default() -> Self {
        let robot = RobotProfile::bundled();
        let a = &robot.actuator;
        SimConfig {
            dt_s: 0.0005,
            kp: a.kp,
            kd: a.kd,
            torque_limit_nm: a
                .torque_limit_nm
                .expect("the bundled profile gives its torques"),
            speed_limit_rad_s: a
                .speed_limit_rad_s
                .expect("the bundled profile gives its speeds"),
            rated_speed_rad_s: a.rated_speed_rad_s.unwrap_or(PerRole::All(0.0)),
            engine: Engine::Articulated,
            solver_iterations: 1,
            contact_frequency_hz: 150.0,
            contact_damping_ratio: 1.0,
            armature_kgm2: robot.armature_kgm2(),
            joint_limits: true,
            leg_ground_collision: false,
            friction: 1.0,
            sensor_history_s: 0.04,
            gravity_m_s2: GRAVITY_M_S2,
            fix_base: false,
            terrain: TerrainConfig::default(),
        }
    }
}

/// The physics step path (`sim.engine`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The step built for one articulated robot (`sim::articulated`).
    #[default]
    Articulated,
    /// rapier's general pipeline (`PhysicsWorld::step`).
    Pipeline,
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Engine::Articulated => "articulated",
            Engine::Pipeline => "pipeline",
        })
    }
}

impl std::str::FromStr for Engine {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::settings::from_name("engine", s)
    }
}

impl SimConfig {
    /// The torque–speed curve of each role: peak, rated and no-load speed in range, and
    /// the rated speed below the no-load speed.
    fn validate_motor(&self, file: &str) -> Result<(), Error> {
        for r in 0..crate::per_role::NUM_ROLES {
            let torque = self.torque_limit_nm.role(r);
            let no_load = self.speed_limit_rad_s.role(r);
            let rated = self.rated_speed_rad_s.role(r);
            check_range(
                file,
                &self.torque_limit_nm.key("sim.torque_limit_nm", r),
                torque,
                0.0,
                1000.0,
            )?;
            check_range(
                file,
                &self.speed_limit_rad_s.key("sim.speed_limit_rad_s", r),
                no_load,
                0.1,
                1000.0,
            )?;
            check_range(
                file,
                &self.rated_speed_rad_s.key("sim.rated_speed_rad_s", r),
                rated,
                0.0,
                1000.0,
            )?;
            if rated >= no_load {
                return Err(Error::Config {
                    file: file.into(),
                    msg: format!(
                        "{} = {rated} must be below {} = {no_load}: the torque falls from \
                         the rated speed to zero at the no-load speed",
                        self.rated_speed_rad_s.key("sim.rated_speed_rad_s", r),
                        self.speed_limit_rad_s.key("sim.speed_limit_rad_s", r)
                    ),
                });
            }
        }
        Ok(())
    }

    /// Range checks; `file` names the source in messages.
    pub fn validate(&self, file: &str) -> Result<(), Error> {
        check_range(file, "sim.dt_s", self.dt_s, 1e-5, 0.01)?;
        check_range(file, "sim.kp", self.kp, 0.0, 1000.0)?;
        check_range(file, "sim.kd", self.kd, 0.0, 100.0)?;
        self.validate_motor(file)?;
        check_range(
            file,
            "sim.solver_iterations",
            self.solver_iterations as f64,
            1.0,
            64.0,
        )?;
        if self.engine == Engine::Articulated && self.solver_iterations != 1 {
            return Err(Error::Config {
                file: file.into(),
                msg: format!(
                    "sim.solver_iterations = {} needs sim.engine = \"pipeline\": the articulated step runs one substep",
                    self.solver_iterations
                ),
            });
        }
        check_range(
            file,
            "sim.contact_frequency_hz",
            self.contact_frequency_hz,
            1.0,
            2000.0,
        )?;
        check_range(
            file,
            "sim.contact_damping_ratio",
            self.contact_damping_ratio,
            0.0,
            100.0,
        )?;
        for (k, a) in self.armature_kgm2.iter().enumerate() {
            check_range(file, &format!("sim.armature_kgm2[{k}]"), *a, 0.0, 1.0)?;
        }
        check_range(file, "sim.friction", self.friction, 0.0, 5.0)?;
        check_range(file, "sim.gravity_m_s2", self.gravity_m_s2, 0.0, 100.0)?;
        check_range(
            file,
            "sim.sensor_history_s",
            self.sensor_history_s,
            0.0,
            1.0,
        )?;
        self.terrain.validate(file)
    }

    /// The settings that belong to the robot set to `profile`'s (gains, torque and speed
    /// limits, rotor inertia); `file` names the profile in messages.
    pub fn apply_robot(
        &mut self,
        profile: &RobotProfile,
        model: &RobotModel,
        file: &str,
    ) -> Result<(), Error> {
        let (torque, speed) = profile.limits(model, file)?;
        let sim = self;
        sim.kp = profile.actuator.kp;
        sim.kd = profile.actuator.kd;
        sim.torque_limit_nm = torque;
        sim.speed_limit_rad_s = speed;
        sim.rated_speed_rad_s = profile
            .actuator
            .rated_speed_rad_s
            .unwrap_or(PerRole::All(0.0));
        sim.armature_kgm2 = profile.armature_kgm2();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn applying_the_bundled_robot_to_the_defaults_changes_nothing() {
        let model = crate::robot::bundled().unwrap();
        let mut sim = SimConfig::default();
        sim.apply_robot(&RobotProfile::bundled(), &model, "bundled")
            .unwrap();
        assert_eq!(sim, SimConfig::default());
        // and the defaults pass their own checks
        sim.validate("defaults").unwrap();
    }
}
