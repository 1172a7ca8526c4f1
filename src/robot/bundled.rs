//! The robots compiled into the binary: each profile of `assets/robots/` with its URDF, so
//! that a policy trained on one of them runs from any folder without `--robot` (the
//! policy file stores its profile; [`for_profile`] finds the URDF that goes with it).

use super::model::RobotModel;
use super::profile::{BUNDLED_PROFILE, BUNDLED_PROFILE_NAME, RobotProfile};
use super::urdf;
use crate::error::Error;

/// Where the bundled Mini Cheetah URDF comes from in the source tree (named in messages).
pub const BUNDLED_URDF_NAME: &str = "assets/mini_cheetah.urdf";
/// The bundled Mini Cheetah URDF, compiled in.
pub const BUNDLED_URDF: &str = include_str!("../../assets/mini_cheetah.urdf");

/// A bundled robot: its profile and URDF, each with its path in the source tree.
pub struct BundledRobot {
    pub profile_name: &'static str,
    pub profile: &'static str,
    pub urdf_name: &'static str,
    pub urdf: &'static str,
}

/// Every profile in `assets/robots/` (a test checks the folder against this list).
pub static BUNDLED_ROBOTS: [BundledRobot; 3] = [
    BundledRobot {
        profile_name: BUNDLED_PROFILE_NAME,
        profile: BUNDLED_PROFILE,
        urdf_name: BUNDLED_URDF_NAME,
        urdf: BUNDLED_URDF,
    },
    BundledRobot {
        profile_name: "assets/robots/mini_cheetah_cs.toml",
        profile: include_str!("../../assets/robots/mini_cheetah_cs.toml"),
        urdf_name: BUNDLED_URDF_NAME,
        urdf: BUNDLED_URDF,
    },
    BundledRobot {
        profile_name: "assets/robots/a1_class.toml",
        profile: include_str!("../../assets/robots/a1_class.toml"),
        urdf_name: "assets/a1_class.urdf",
        urdf: include_str!("../../assets/a1_class.urdf"),
    },
];

impl BundledRobot {
    /// Its profile, parsed.
    pub fn parsed_profile(&self) -> Result<RobotProfile, Error> {
        RobotProfile::parse(self.profile, &format!("{} (bundled)", self.profile_name))
    }

    /// Its URDF with `profile`'s additions, checked against the profile.
    pub fn model(&self, profile: &RobotProfile) -> Result<RobotModel, Error> {
        let opts = urdf::Options {
            dir: None,
            ..urdf::Options::of(profile, std::path::Path::new(self.urdf_name))
        };
        let model = urdf::parse_with(self.urdf, &format!("{} (bundled)", self.urdf_name), &opts)?;
        profile.check_model(&model, self.profile_name, true)?;
        Ok(model)
    }
}

/// The bundled robot whose profile is `profile`, if one is.
pub fn for_profile(profile: &RobotProfile) -> Option<&'static BundledRobot> {
    BUNDLED_ROBOTS
        .iter()
        .find(|b| b.parsed_profile().is_ok_and(|p| p == *profile))
}
