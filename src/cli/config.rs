//! `rhyloc config show`: a config file resolved as `train` would read it (its `base =`
//! chain merged, `--set` overrides applied, the robot profile's values in, `reward.c` from
//! the mode where no file sets it), printed as TOML without training.

use std::path::PathBuf;

use rhyloc::Error;
use rhyloc::config::Config;
use rhyloc::config::chain::{self, Chain};

use super::load_robot;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub action: Action,
}

#[derive(clap::Subcommand)]
pub enum Action {
    /// Print FILE fully resolved: what `train --config FILE` writes as its run's
    /// config.toml.
    Show(ShowArgs),
}

#[derive(clap::Args)]
pub struct ShowArgs {
    /// Configuration file (configs/*.toml)
    pub file: PathBuf,
    /// Override one config key, as KEY=VALUE with a dotted key, as `train --set`; repeatable
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    #[command(flatten)]
    pub robot: super::RobotArg,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Action::Show(a) = args.action;
    let model = load_robot(&a.robot)?;
    let chain = Chain::resolve::<Config>(&a.file, &chain::read_disk)?;
    let (mut cfg, text) = Config::resolve(&chain, &a.set)?;
    let file = a.file.display().to_string();
    cfg.apply_robot(&model.profile, &model, Some(&text), &file)?;
    let out = toml::to_string(&cfg).map_err(|e| Error::invalid("config", e.to_string()))?;
    println!(
        "# {} resolved (files, base first: {})",
        file,
        chain.files().join(", ")
    );
    print!("{out}");
    Ok(())
}
