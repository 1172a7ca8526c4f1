//! The shipped policy and the bench-walk task compiled into the binary (the robot is
//! [`crate::robot::bundled`]), so that every default works from any directory (`cargo
//! install --path .`, then `rhyloc deploy --sim` in an empty folder). Files given on the
//! command line are read from disk as usual; these are only the defaults.

use crate::Error;
use std::path::Path;

use crate::config::Config;
use crate::config::chain::Chain;
use crate::policy::Policy;

/// Where the shipped policy comes from in the source tree.
pub const POLICY_NAME: &str = "assets/policies/rhy_inc.safetensors";
/// The shipped RHY+INC policy (a policy file).
pub const POLICY: &[u8] = include_bytes!("../assets/policies/rhy_inc.safetensors");

/// Where the bench-walk task comes from in the source tree.
pub const WALK_CONFIG_NAME: &str = "configs/bench_walk.toml";
/// Where the training recipe (`rhyloc train` without `--config`) comes from in the source tree.
pub const RECIPE_CONFIG_NAME: &str = "configs/recipe.toml";

/// The configs compiled into the binary, by their path in the source tree: the bench-walk
/// task, the recipe and every file a `base =` chain of them may name.
pub const CONFIGS: [(&str, &str); 8] = [
    (WALK_CONFIG_NAME, include_str!("../configs/bench_walk.toml")),
    (RECIPE_CONFIG_NAME, include_str!("../configs/recipe.toml")),
    ("configs/fast.toml", include_str!("../configs/fast.toml")),
    (
        "configs/rhy_inc.toml",
        include_str!("../configs/rhy_inc.toml"),
    ),
    (
        "configs/rhy_pos.toml",
        include_str!("../configs/rhy_pos.toml"),
    ),
    ("configs/inc.toml", include_str!("../configs/inc.toml")),
    ("configs/pos.toml", include_str!("../configs/pos.toml")),
    ("configs/quick.toml", include_str!("../configs/quick.toml")),
];

/// A [`crate::config::chain::Reader`] of [`CONFIGS`].
pub fn read_config(path: &Path) -> Result<String, Error> {
    CONFIGS
        .iter()
        .find(|(name, _)| Path::new(name) == path)
        .map(|(_, text)| text.to_string())
        .ok_or_else(|| Error::Config {
            file: path.display().to_string(),
            msg: "not among the configs compiled into the binary".into(),
        })
}

/// The shipped policy.
pub fn policy() -> Result<Policy, Error> {
    Policy::from_bytes(POLICY, &format!("{POLICY_NAME} (bundled)"))
}

/// A bundled config ([`WALK_CONFIG_NAME`], [`RECIPE_CONFIG_NAME`]) with `--set` overrides:
/// the config, the text it was read from and the name messages give it.
pub fn config(name: &str, sets: &[String]) -> Result<(Config, String, String), Error> {
    let chain = Chain::resolve::<Config>(Path::new(name), &read_config)?;
    let (cfg, text) = Config::resolve(&chain, sets)?;
    Ok((cfg, text, format!("{} (bundled)", chain.label())))
}
