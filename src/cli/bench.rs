//! `rhyloc bench`: simulator, environment, PPO and inference speed on this machine.

use rhyloc::config::{Config, Engine, SimConfig};
use rhyloc::{Error, bench, report};

use super::{load_robot, sim_config};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// rapier solver iterations per physics step
    #[arg(long, default_value_t = SimConfig::default().solver_iterations)]
    pub solver_iterations: usize,
    /// Physics step path: articulated (the robot's own step) or pipeline (rapier's general
    /// pipeline); the same physics
    #[arg(long, default_value_t = SimConfig::default().engine)]
    pub engine: Engine,
    /// Workers of the parallel figures (physics throughput, environments, PPO update);
    /// 0: one per core
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        robot,
        solver_iterations,
        engine,
        threads,
        json,
    } = args;
    let model = load_robot(&robot)?;
    let mut cfg = Config {
        sim: sim_config(engine, solver_iterations, &model)?,
        ..Config::default()
    };
    cfg.env.pos_scale_rad = model.profile.action.pos_scale_rad;
    super::check_range("--threads", threads as f64, 0.0, 1024.0, "")?;
    let report = bench::run(&model, &cfg, threads)?;
    report::print(&report, json);
    Ok(())
}
