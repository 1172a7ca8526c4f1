//! The robot description, the shipped policy and the bench-walk task compiled into the
//! binary, so that every default works from any directory (`cargo install --path .`, then
//! `rhyloc deploy --sim` in an empty folder). Files given on the command line are read
//! from disk as usual; these are only the defaults.

use crate::Error;
use crate::config::Config;
use crate::ppo::checkpoint::Checkpoint;
use crate::robot::{self, RobotModel};

/// Where the bundled robot comes from in the source tree (named in messages).
pub const URDF_NAME: &str = crate::DEFAULT_URDF;
/// The bundled Mini Cheetah URDF.
pub const URDF: &str = include_str!("../assets/mini_cheetah.urdf");

/// Where the shipped policy comes from in the source tree.
pub const POLICY_NAME: &str = "assets/policies/rhy_inc.safetensors";
/// The shipped RHY+INC policy (a checkpoint).
pub const POLICY: &[u8] = include_bytes!("../assets/policies/rhy_inc.safetensors");

/// Where the bench-walk task comes from in the source tree.
pub const WALK_CONFIG_NAME: &str = "configs/walk_trot_mirror05.toml";
/// `rhyloc bench-walk`'s default task.
pub const WALK_CONFIG: &str = include_str!("../configs/walk_trot_mirror05.toml");

/// The bundled robot.
pub fn robot() -> Result<RobotModel, Error> {
    robot::urdf::parse(URDF, &format!("{URDF_NAME} (bundled)"))
}

/// The shipped policy.
pub fn policy() -> Result<Checkpoint, Error> {
    Checkpoint::from_bytes(POLICY, &format!("{POLICY_NAME} (bundled)"))
}

/// The bench-walk task.
pub fn walk_config() -> Result<Config, Error> {
    Config::parse(WALK_CONFIG, &format!("{WALK_CONFIG_NAME} (bundled)"))
}
