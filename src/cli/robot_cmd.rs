//! `rhyloc robot init` and `rhyloc robot check`: a robot profile written from a URDF, and a
//! profile's model and a stand on it, before training.

use std::path::PathBuf;

use rhyloc::config::SimConfig;
use rhyloc::{Error, report, robot};

use super::sim_config;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub action: Action,
}

#[derive(clap::Subcommand)]
pub enum Action {
    /// Load PROFILE with its URDF, report the model (masses, inertias, leg lengths, joint
    /// limits, standing height) and stand the robot 10 s on flat ground; exits non-zero if
    /// it does not stand
    Check(CheckArgs),
    /// Write a robot profile for URDF: the legs by structure, the base's forward and up
    /// axes, reversed joints and a standing pose detected; PD gains, motor limits and
    /// armature provisional (marked in the file) and raised until the robot stands 10 s
    Init(InitArgs),
}

#[derive(clap::Args)]
pub struct InitArgs {
    /// The robot's URDF
    pub urdf: PathBuf,
    /// The profile to write (TOML); its `urdf` is the URDF's path relative to it
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing OUT
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Robot profile (TOML, docs/robots.md)
    pub profile: PathBuf,
    /// Robot description, instead of the profile's URDF [default: the profile's]
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    match args.action {
        Action::Check(a) => check(a),
        Action::Init(a) => init(a),
    }
}

fn init(a: InitArgs) -> Result<(), Error> {
    if a.out.exists() && !a.force {
        return Err(Error::invalid(
            "--out",
            format!("{} exists; pass --force to replace it", a.out.display()),
        ));
    }
    let d = SimConfig::default();
    let cfg = |m: &robot::RobotModel| sim_config(d.engine, d.solver_iterations, m);
    let r = rhyloc::robot_init::init(&a.urdf, &a.out, &cfg)?;
    report::print(&r, a.json);
    if r.check.stands {
        Ok(())
    } else {
        Err(Error::invalid(
            "robot init",
            format!(
                "{} is written, but the robot does not stand on it (tilt up to {} rad{}): \
                 check the pose and the gains by hand",
                a.out.display(),
                r.check.stand_max_tilt_rad,
                if r.check.fell {
                    ", the trunk touched the ground"
                } else {
                    ""
                }
            ),
        ))
    }
}

fn check(a: CheckArgs) -> Result<(), Error> {
    let model = robot::load(Some(&a.profile), a.urdf.as_deref())?;
    let d = SimConfig::default();
    let cfg = sim_config(d.engine, d.solver_iterations, &model)?;
    let r = rhyloc::robot_check::check(&model, &cfg)?;
    report::print(&r, a.json);
    if r.stands {
        Ok(())
    } else {
        Err(Error::invalid(
            "robot",
            format!(
                "{}: the robot does not stand on its pose and gains ({}, tilt up to {} rad): \
                 check the pose, the knee's sign and kp / kd",
                a.profile.display(),
                if r.fell {
                    "the trunk touched the ground"
                } else {
                    "no fall"
                },
                r.stand_max_tilt_rad
            ),
        ))
    }
}
