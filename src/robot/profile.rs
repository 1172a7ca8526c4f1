//! A robot profile: the URDF and what a URDF does not say — the standing pose, the PD
//! gains and motor limits a policy is trained with, the reflected rotor inertia, the
//! action scale, the feet, limits for continuous joints — read from TOML (`--robot FILE`)
//! and stored in checkpoints and policy files. `assets/robots/mini_cheetah.toml` is the
//! bundled one; its values are the simulator's defaults, so without `--robot` nothing
//! changes. docs/robots.md describes every key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::axes::BaseAxes;
use super::layout::{JOINTS_PER_LEG, LEG_NAMES, NUM_JOINTS};
use crate::error::Error;
use crate::per_role::PerRole;
use crate::settings::{check_range, from_toml};

/// Where the bundled profile comes from in the source tree (named in messages).
pub const BUNDLED_PROFILE_NAME: &str = "assets/robots/mini_cheetah.toml";
/// The bundled Mini Cheetah profile, compiled in.
pub const BUNDLED_PROFILE: &str = include_str!("../../assets/robots/mini_cheetah.toml");

/// How far FK's standing height at the pose may lie from `base_height_m` (m): further
/// means a knee that bends the other way, a wrong pose or a wrong URDF.
pub const BASE_HEIGHT_TOL_M: f64 = 0.02;

/// A robot profile (see the module doc). Units are in the names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// Lower-case letters, digits, `_` and `-`; stored with every policy trained on it.
    pub name: String,
    /// The URDF, relative to the profile file's folder.
    pub urdf: String,
    /// Height of the trunk origin over flat ground at the pose, by the URDF's kinematics
    /// (m); a check on the pose and the knee's sign, not an input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_height_m: Option<f64>,
    /// Replace a link inertia that no mass distribution has (principal moments breaking
    /// the triangle inequality A + B ≥ C) with the nearest one that does, as MuJoCo's
    /// `balanceinertia` lets a model load ([`crate::robot::urdf::balanced_inertia`]); off:
    /// such a link is refused.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub balance_inertia: bool,
    /// Links with a mass but an all-zero inertia tensor (PyBullet's Laikago): take the
    /// inertia from the link's collision shapes at uniform density, about the URDF's centre
    /// of mass ([`crate::robot::shape_inertia`]), as PyBullet does by default and MuJoCo's
    /// `inertiafromgeom`; off: such a link is a point mass.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub inertia_from_collision: bool,
    /// Which of the URDF base link's axes point forward and up, when they are not +x and +z
    /// (`rhyloc robot init` detects them): the trunk frame is the base frame turned so that
    /// they do.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseAxes>,
    /// Leg joints whose URDF axis points against the same role's axis on the other legs
    /// (PyBullet's Laikago: the right ab/ad joints): rhyloc turns them about the opposite
    /// axis, so their angles and limits are the URDF's negated, every role shares one axis
    /// and the left–right mirror holds; a hardware driver negates them back.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reversed_joints: Vec<String>,
    pub pose: Pose,
    pub actuator: ActuatorSpec,
    #[serde(default)]
    pub action: ActionSpec,
    #[serde(default, skip_serializing_if = "FeetSpec::is_default")]
    pub feet: FeetSpec,
    #[serde(default, skip_serializing_if = "CollisionSpec::is_default")]
    pub collision: CollisionSpec,
    /// Joint limits by URDF joint name: required for a continuous leg joint, and may
    /// narrow a revolute one's.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub joints: BTreeMap<String, LimitSpec>,
    #[serde(default)]
    pub gait: GaitSpec,
}

/// The standing pose: one leg's (ab/ad, hip, knee) in rad for all legs, and any leg
/// given apart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub leg_rad: [f64; JOINTS_PER_LEG],
    #[serde(rename = "FR", default, skip_serializing_if = "Option::is_none")]
    pub fr: Option<[f64; JOINTS_PER_LEG]>,
    #[serde(rename = "FL", default, skip_serializing_if = "Option::is_none")]
    pub fl: Option<[f64; JOINTS_PER_LEG]>,
    #[serde(rename = "RR", default, skip_serializing_if = "Option::is_none")]
    pub rr: Option<[f64; JOINTS_PER_LEG]>,
    #[serde(rename = "RL", default, skip_serializing_if = "Option::is_none")]
    pub rl: Option<[f64; JOINTS_PER_LEG]>,
}

/// The PD loop and motor model of training (see `sim::Actuator`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// PD stiffness (N·m/rad).
    pub kp: f64,
    /// PD damping (N·m·s/rad).
    pub kd: f64,
    /// Peak torque (N·m), one value or one per role (ab/ad, hip, knee); left out: the
    /// URDF's `<limit effort>`, equal on the four legs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit_nm: Option<PerRole<f64>>,
    /// No-load speed (rad/s), where the torque in the direction of motion reaches zero, one
    /// value or one per role; left out: the URDF's `<limit velocity>`, equal on the four legs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_limit_rad_s: Option<PerRole<f64>>,
    /// Rated speed (rad/s) up to which the peak torque is available along the motion, one
    /// value or one per role; left out: 0, the torque falls from stall.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rated_speed_rad_s: Option<PerRole<f64>>,
    /// Reflected rotor inertia per role (ab/ad, hip, knee), kg·m²; or give
    /// `rotor_inertia_kgm2` and `gear_ratio`, and it is N²·I.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub armature_kgm2: Option<[f64; JOINTS_PER_LEG]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor_inertia_kgm2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_ratio: Option<[f64; JOINTS_PER_LEG]>,
    /// Damping of deploy's safe mode (N·m·s/rad; kp is 0 there).
    #[serde(default = "default_safe_mode_kd")]
    pub safe_mode_kd: f64,
}

fn default_safe_mode_kd() -> f64 {
    1.0
}

/// How actions become joint targets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActionSpec {
    /// POS and RHY+POS: q̂ = q_ref + scale·a (rad).
    pub pos_scale_rad: f64,
    /// INC and RHY+INC: q̇_max of Eq. 3, Δq_max = q̇_max·T (rad/s); left out: the slowest
    /// role's no-load speed (`actuator.speed_limit_rad_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub increment_speed_rad_s: Option<f64>,
}

impl Default for ActionSpec {
    fn default() -> Self {
        ActionSpec {
            pos_scale_rad: 0.5,
            increment_speed_rad_s: None,
        }
    }
}

/// Which links are the feet and how big, where the URDF leaves it open.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeetSpec {
    /// The foot links in FR, FL, RR, RL order (each fixed to its shank or the shank
    /// itself); left out: the sphere farthest from each shank's origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<[String; 4]>,
    /// A contact sphere of this radius at each foot link's origin, for feet that are
    /// meshes or bare links (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
}

impl FeetSpec {
    fn is_default(&self) -> bool {
        *self == FeetSpec::default()
    }
}

/// How mesh collision geometry is used: as one convex hull (the default, as rapier,
/// Isaac Gym and PyBullet do), or split into convex parts for the links named here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionSpec {
    /// URDF links whose collision meshes are split into convex parts (V-HACD), for a
    /// concave link one hull would fill in (a U-shaped bracket, a hollow shell).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub decompose: Vec<String>,
    /// At most this many parts per mesh.
    pub max_parts: u32,
}

/// [`CollisionSpec::max_parts`] when the profile leaves it out.
pub const DEFAULT_MAX_PARTS: u32 = 16;

impl Default for CollisionSpec {
    fn default() -> Self {
        CollisionSpec {
            decompose: Vec::new(),
            max_parts: DEFAULT_MAX_PARTS,
        }
    }
}

impl CollisionSpec {
    fn is_default(&self) -> bool {
        *self == CollisionSpec::default()
    }
}

/// A joint's limits (rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitSpec {
    pub lower_rad: f64,
    pub upper_rad: f64,
}

/// The scripted trot of `rhyloc sim --gait trot`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitSpec {
    /// Hip swing amplitude (rad).
    pub trot_hip_amplitude_rad: f64,
    /// The knee's extra bend at mid-swing (rad, signed: the direction that bends it).
    pub trot_knee_lift_rad: f64,
}

impl Default for GaitSpec {
    fn default() -> Self {
        GaitSpec {
            trot_hip_amplitude_rad: 0.15,
            trot_knee_lift_rad: 0.5,
        }
    }
}

impl RobotProfile {
    /// The bundled Mini Cheetah profile.
    /// Parsed once: every URDF load, runtime contract and robot check asks for it.
    pub fn bundled() -> RobotProfile {
        static BUNDLED: std::sync::OnceLock<RobotProfile> = std::sync::OnceLock::new();
        BUNDLED
            .get_or_init(|| {
                Self::parse(BUNDLED_PROFILE, BUNDLED_PROFILE_NAME)
                    .expect("the bundled profile is valid (tested)")
            })
            .clone()
    }

    /// Parses and range-checks profile text; `file` names it in messages.
    pub fn parse(text: &str, file: &str) -> Result<RobotProfile, Error> {
        let p: RobotProfile = from_toml(text, file)?;
        p.validate(file)?;
        Ok(p)
    }

    /// Reads a profile file.
    pub fn load(path: &Path) -> Result<RobotProfile, Error> {
        let text = crate::files::read_text(path, "cannot read robot profile")?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The profile as TOML (what checkpoints store).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a profile serialises")
    }

    /// The URDF's path for a profile read from `profile_file`.
    pub fn urdf_path(&self, profile_file: &Path) -> PathBuf {
        profile_file
            .parent()
            .unwrap_or(Path::new("."))
            .join(&self.urdf)
    }

    /// Checks that need no URDF: names, ranges, one way of giving the armature.
    pub fn validate(&self, file: &str) -> Result<(), Error> {
        let bad = |msg: String| Error::Config {
            file: file.into(),
            msg,
        };
        let name_ok = !self.name.is_empty()
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-');
        if !name_ok {
            return Err(bad(format!(
                "name = '{}': use lower-case letters, digits, '_' and '-'",
                self.name
            )));
        }
        for (k, v) in self.pose_entries() {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(bad(format!("pose.{k} = {v:?}: every angle must be finite")));
            }
        }
        let a = &self.actuator;
        check_range(file, "actuator.kp", a.kp, 0.0, 1000.0)?;
        check_range(file, "actuator.kd", a.kd, 0.0, 100.0)?;
        let per_role = [
            ("torque_limit_nm", a.torque_limit_nm, 0.01),
            ("speed_limit_rad_s", a.speed_limit_rad_s, 0.1),
            ("rated_speed_rad_s", a.rated_speed_rad_s, 0.0),
        ];
        for (key, v, lo) in per_role {
            let Some(v) = v else { continue };
            for (r, x) in v.values().iter().enumerate() {
                check_range(file, &v.key(&format!("actuator.{key}"), r), *x, lo, 1000.0)?;
            }
        }
        check_range(file, "actuator.safe_mode_kd", a.safe_mode_kd, 0.0, 100.0)?;
        match (a.armature_kgm2, a.rotor_inertia_kgm2, a.gear_ratio) {
            (Some(arm), None, None) => {
                for (k, v) in arm.iter().enumerate() {
                    check_range(file, &format!("actuator.armature_kgm2[{k}]"), *v, 0.0, 1.0)?;
                }
            }
            (None, Some(i), Some(n)) => {
                check_range(file, "actuator.rotor_inertia_kgm2", i, 0.0, 0.01)?;
                for (k, v) in n.iter().enumerate() {
                    check_range(file, &format!("actuator.gear_ratio[{k}]"), *v, 1.0, 100.0)?;
                }
            }
            _ => {
                return Err(bad(
                    "actuator: give armature_kgm2, or rotor_inertia_kgm2 and \
                     gear_ratio (one of the two ways)"
                        .into(),
                ));
            }
        }
        check_range(
            file,
            "action.pos_scale_rad",
            self.action.pos_scale_rad,
            0.01,
            std::f64::consts::PI,
        )?;
        if let Some(v) = self.action.increment_speed_rad_s {
            check_range(file, "action.increment_speed_rad_s", v, 0.1, 1000.0)?;
        }
        if let Some(r) = self.feet.radius_m {
            check_range(file, "feet.radius_m", r, 0.001, 0.2)?;
            if self.feet.links.is_none() {
                return Err(bad(
                    "feet.radius_m needs feet.links (the links whose origins \
                     the spheres sit at)"
                        .into(),
                ));
            }
        }
        if let Some(h) = self.base_height_m {
            check_range(file, "base_height_m", h, 0.01, 5.0)?;
        }
        if let Some(b) = self.base.filter(|b| !b.is_valid()) {
            return Err(bad(format!(
                "base: forward = \"{}\" and up = \"{}\" must be perpendicular axes",
                b.forward.name(),
                b.up.name()
            )));
        }
        for (i, name) in self.reversed_joints.iter().enumerate() {
            if self.reversed_joints[..i].contains(name) {
                return Err(bad(format!("reversed_joints names '{name}' twice")));
            }
        }
        check_range(
            file,
            "collision.max_parts",
            self.collision.max_parts as f64,
            1.0,
            256.0,
        )?;
        for (name, l) in &self.joints {
            if !(l.lower_rad.is_finite() && l.upper_rad.is_finite() && l.lower_rad < l.upper_rad) {
                return Err(bad(format!(
                    "joints.{name}: need finite lower_rad < upper_rad, got [{}, {}]",
                    l.lower_rad, l.upper_rad
                )));
            }
        }
        let g = &self.gait;
        check_range(
            file,
            "gait.trot_hip_amplitude_rad",
            g.trot_hip_amplitude_rad,
            -1.0,
            1.0,
        )?;
        check_range(
            file,
            "gait.trot_knee_lift_rad",
            g.trot_knee_lift_rad,
            -1.5,
            1.5,
        )
    }

    /// The pose's entries as (key, value), for messages.
    fn pose_entries(&self) -> Vec<(&'static str, [f64; JOINTS_PER_LEG])> {
        let p = &self.pose;
        let mut v = vec![("leg_rad", p.leg_rad)];
        for (k, o) in LEG_NAMES.into_iter().zip([p.fr, p.fl, p.rr, p.rl]) {
            if let Some(o) = o {
                v.push((k, o));
            }
        }
        v
    }

    /// The standing pose of all 12 joints, legs in [`LEG_NAMES`] order (rad).
    pub fn q_ref_rad(&self) -> [f64; NUM_JOINTS] {
        let p = &self.pose;
        let legs = [p.fr, p.fl, p.rr, p.rl].map(|o| o.unwrap_or(p.leg_rad));
        let mut q = [0.0; NUM_JOINTS];
        for (j, v) in q.iter_mut().enumerate() {
            *v = legs[j / JOINTS_PER_LEG][j % JOINTS_PER_LEG];
        }
        q
    }

    /// Reflected rotor inertia per role (kg·m²).
    pub fn armature_kgm2(&self) -> [f64; JOINTS_PER_LEG] {
        let a = &self.actuator;
        match (a.armature_kgm2, a.rotor_inertia_kgm2, a.gear_ratio) {
            (Some(arm), _, _) => arm,
            (None, Some(i), Some(n)) => n.map(|n| n * n * i),
            _ => unreachable!("validate requires one way"),
        }
    }

    /// A stable 64-bit fingerprint (FNV-1a) of the profile and the robot files' bytes.
    pub fn fingerprint(&self, robot_bytes: &[&[u8]]) -> u64 {
        let mut h = Fnv::new();
        h.write(self.to_toml().as_bytes());
        for b in robot_bytes {
            h.write(&(b.len() as u64).to_le_bytes());
            h.write(b);
        }
        h.0
    }
}

/// FNV-1a, 64 bit.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_profile_round_trips_through_toml() {
        let mut p = RobotProfile::bundled();
        p.pose.rr = Some([0.1, -0.9, 1.7]);
        p.joints.insert(
            "FR_knee".into(),
            LimitSpec {
                lower_rad: 0.2,
                upper_rad: 2.5,
            },
        );
        p.actuator.armature_kgm2 = None;
        p.actuator.rotor_inertia_kgm2 = Some(63e-6);
        p.actuator.gear_ratio = Some([6.0, 6.0, 9.33]);
        let back = RobotProfile::parse(&p.to_toml(), "round trip").unwrap();
        assert_eq!(back, p);
        let q = back.q_ref_rad();
        assert_eq!(&q[6..9], &[0.1, -0.9, 1.7]);
        assert!((back.armature_kgm2()[2] - 63e-6 * 9.33 * 9.33).abs() < 1e-15);
    }

    #[test]
    fn bad_profiles_are_named() {
        let base = BUNDLED_PROFILE;
        let cases = [
            (base.replace("kp = 78.0", "kp = -1.0"), "actuator.kp"),
            (
                base.replace("name = \"mini_cheetah\"", "name = \"Mini Cheetah\""),
                "name",
            ),
            (
                base.replace("kd = 2.0", "kd = 2.0\nkq = 1.0"),
                "unknown field",
            ),
            (
                base.replace(
                    "armature_kgm2 = [0.002268, 0.002268, 0.005484]",
                    "gear_ratio = [6.0, 6.0, 9.33]",
                ),
                "one of the two ways",
            ),
        ];
        for (text, want) in cases {
            let e = RobotProfile::parse(&text, "p.toml")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("p.toml: ") && e.contains(want), "{e}");
        }
    }
}
