//! `rhyloc sim`: the robot on scripted joint targets, optionally pushed or dropped.

use rhyloc::config::{Engine, SimConfig, TerrainKind};
use rhyloc::scenario::{self, Gait, Scenario};
use rhyloc::{Error, report};

use super::{load_robot, sim_config};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// Ground: flat or hills (fractal Perlin heightfield)
    #[arg(long, default_value = "flat")]
    pub terrain: TerrainKind,
    /// Joint targets: stand (hold q_ref) or trot (scripted sinusoidal trot)
    #[arg(long, default_value = "stand")]
    pub gait: Gait,
    /// Simulated time (s)
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub seconds: f64,
    /// Lateral push (N, +y world) at t = 1 s for 0.2 s; 0 = none
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub push_newtons: f64,
    /// Start with the lowest foot this high above the ground (m)
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub drop_height: f64,
    /// Seed (terrain)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// rapier solver iterations per physics step (accuracy against speed)
    #[arg(long, default_value_t = SimConfig::default().solver_iterations)]
    pub solver_iterations: usize,
    /// Physics step path: articulated (the robot's own step) or pipeline (rapier's general
    /// pipeline); the same physics
    #[arg(long, default_value_t = SimConfig::default().engine)]
    pub engine: Engine,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        robot,
        terrain,
        gait,
        seconds,
        push_newtons,
        drop_height,
        seed,
        solver_iterations,
        engine,
        json,
    } = args;
    let sc = Scenario {
        terrain,
        gait,
        seconds,
        push_newtons,
        drop_height_m: drop_height,
        seed,
    };
    sc.validate()?;
    let model = load_robot(&robot)?;
    let report = scenario::run(&model, &sim_config(engine, solver_iterations, &model)?, &sc)?;
    report::print(&report, json);
    Ok(())
}
