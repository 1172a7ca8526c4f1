//! One file per command: its flags (`Args`, clap) and its `run`, which parses what clap
//! cannot check, calls the library and prints the report.

pub mod bench;
pub mod bench_walk;
pub mod deploy;
pub mod eval;
pub mod export;
pub mod sim;
pub mod sweep;
pub mod train;

use std::path::PathBuf;

use rhyloc::config::SimConfig;
use rhyloc::{Error, robot};

/// `--urdf`, shared by every command that simulates the robot.
#[derive(clap::Args)]
pub struct RobotArg {
    /// Robot description [default: assets/mini_cheetah.urdf, bundled]
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

/// The default simulator configuration with the command line's overrides, checked.
pub fn sim_config(solver_iterations: usize) -> Result<SimConfig, Error> {
    let cfg = SimConfig {
        solver_iterations,
        ..SimConfig::default()
    };
    cfg.validate("command line")?;
    Ok(cfg)
}

/// The robot from `--urdf`, or the bundled one.
pub fn load_robot(urdf: Option<PathBuf>) -> Result<robot::RobotModel, Error> {
    match urdf {
        Some(path) => robot::urdf::load(&path),
        None => robot::bundled(),
    }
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
