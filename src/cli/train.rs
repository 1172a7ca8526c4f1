//! `rhyloc train`: PPO training, fresh, resumed or initialised from a checkpoint.

use std::path::PathBuf;

use rhyloc::Error;
use rhyloc::config::Config;
use rhyloc::ppo::trainer::{self, Start, TrainOptions};

use super::load_robot;

#[derive(clap::Args)]
pub struct Args {
    /// Configuration file (configs/*.toml); not with --resume, which uses the checkpoint's
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    pub config: Option<PathBuf>,
    /// Output folder: metrics.csv, tracking.csv, checkpoints/, last.safetensors
    #[arg(long, default_value = "runs/latest")]
    pub out: PathBuf,
    /// Seed (overrides env.seed; fresh runs only)
    #[arg(long, conflicts_with = "resume")]
    pub seed: Option<u64>,
    /// Total iterations of the run (overrides ppo.iterations)
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Continue from a checkpoint
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Start --config's run from this checkpoint's networks, normaliser and optimiser
    /// (fine-tuning: same mode and layer sizes; iterations and curriculum start afresh)
    #[arg(long, requires = "config")]
    pub init: Option<PathBuf>,
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        config,
        out,
        seed,
        iterations,
        resume,
        init,
        robot: super::RobotArg { urdf },
        quiet,
    } = args;
    if iterations == Some(0) {
        return Err(Error::invalid("--iterations", "must be at least 1"));
    }
    let start = match (config, resume) {
        (Some(c), None) => {
            let config = Box::new(Config::load(&c)?);
            match init {
                Some(from) => Start::Init { config, from },
                None => Start::Fresh(config),
            }
        }
        (None, Some(r)) => Start::Resume(r),
        _ => unreachable!("clap enforces exactly one of --config and --resume"),
    };
    let model = load_robot(urdf)?;
    let opts = TrainOptions {
        out_dir: out,
        iterations,
        seed,
        progress: !quiet,
    };
    let s = trainer::train(start, &opts, &model)?;
    eprintln!(
        "rhyloc: {} after {} iterations: checkpoint {} (e_vx {:.3} m/s, e_wz {:.3} rad/s, {:.0} samples/s)",
        if s.interrupted { "interrupted" } else { "done" },
        s.iterations,
        s.checkpoint.display(),
        s.tracking.e_vx,
        s.tracking.e_wz,
        s.samples_per_s
    );
    Ok(())
}
