//! One file per command: its flags (`Args`, clap) and its `run`, which parses what clap
//! cannot check, calls the library and prints the report.

pub mod bench;
pub mod bench_walk;
pub mod config;
pub mod deploy;
pub mod eval;
pub mod export;
pub mod sim;
pub mod sweep;
pub mod train;

use std::path::PathBuf;

use rhyloc::config::{Engine, SimConfig};
use rhyloc::{Error, robot};

/// `--robot` and `--urdf`, shared by every command that simulates the robot.
#[derive(clap::Args)]
pub struct RobotArg {
    /// Robot profile (TOML: URDF, standing pose, PD gains, limits; docs/robots.md)
    /// [default: assets/robots/mini_cheetah.toml, bundled]
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Robot description, instead of the profile's URDF [default: the profile's]
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

/// The default simulator configuration with the robot profile's gains and limits and the
/// command line's overrides, checked.
pub fn sim_config(
    engine: Engine,
    solver_iterations: usize,
    model: &robot::RobotModel,
) -> Result<SimConfig, Error> {
    let mut cfg = SimConfig {
        engine,
        solver_iterations,
        ..SimConfig::default()
    };
    cfg.apply_robot(&model.profile, model, &model.source)?;
    cfg.validate("command line")?;
    Ok(cfg)
}

/// The robot of `--robot` and `--urdf`, or the bundled one.
pub fn load_robot(arg: &RobotArg) -> Result<robot::RobotModel, Error> {
    robot::load(arg.robot.as_deref(), arg.urdf.as_deref())
}

/// A finite `value` of `flag` in [lo, hi] (`unit` follows the bounds in the message).
pub fn check_range(flag: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<(), Error> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::invalid(
            flag,
            format!("must be in [{lo}, {hi}]{unit}, got {value}"),
        ))
    }
}
