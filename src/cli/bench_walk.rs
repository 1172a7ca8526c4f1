//! `rhyloc bench-walk`: time to walk, and to trot, training the walking task from scratch.

use std::path::PathBuf;

use rhyloc::config::Config;
use rhyloc::{Error, report};

use super::{check_range, load_robot};

#[derive(clap::Args)]
pub struct Args {
    /// Task configuration [default: configs/bench_walk.toml, bundled] (it learned
    /// the trot as well on the simulator before the multibody: docs/notebook.md)
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override one config key, as KEY=VALUE with a dotted key (env.rg_initial_phases=uniform,
    /// ppo.iterations=300, env.command.vx=[0.3,1.0]); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Budget of training wall time (minutes)
    #[arg(long, default_value_t = 30.0)]
    pub minutes: f64,
    /// Output folder (the run's files and walk_curve.csv)
    #[arg(long, default_value = "runs/bench-walk")]
    pub out: PathBuf,
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        config,
        set,
        seed,
        minutes,
        out,
        robot,
        json,
    } = args;
    check_range("--minutes", minutes, 0.001, 600.0, " min")?;
    let model = load_robot(&robot)?;
    let (mut cfg, text, file) = match &config {
        Some(path) => {
            let (cfg, text) = Config::load_with_overrides(path, &set)?;
            (cfg, text, path.display().to_string())
        }
        None => rhyloc::bundled::config(rhyloc::bundled::WALK_CONFIG_NAME, &set)?,
    };
    cfg.apply_robot(&model.profile, &model, Some(&text), &file)?;
    let r = rhyloc::bench_walk::run(cfg, seed, minutes * 60.0, out, &model)?;
    report::print(&r, json);
    Ok(())
}
