//! `rhyloc deploy --sim`: a policy at 100 Hz on the mock robot through the driver interface.

use std::path::PathBuf;

use rhyloc::config::TerrainKind;
use rhyloc::deploy::{self, StateSource};
use rhyloc::{Error, report};

use super::{check_range, load_robot};

#[derive(clap::Args)]
pub struct Args {
    /// Run against the simulated robot (the only driver so far; required)
    #[arg(long, required = true)]
    pub sim: bool,
    /// A checkpoint from `rhyloc train` [default: the shipped
    /// assets/policies/rhy_inc.safetensors, bundled]
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Constant command vx,vy,wz (m/s, m/s, rad/s)
    #[arg(
        long,
        default_value = "1.0,0,0",
        allow_hyphen_values = true,
        conflicts_with = "schedule"
    )]
    pub command: String,
    /// Time-stamped commands: lines `t vx vy wz`
    #[arg(long)]
    pub schedule: Option<PathBuf>,
    /// Simulated time (s)
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Write an MCAP log (Foxglove)
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// The estimator gets no contact information (the paper's Fig. 6 ablation)
    #[arg(long)]
    pub no_rg_contacts: bool,
    /// Also run an estimator without RG contacts on the same data and report its error
    #[arg(long)]
    pub compare_estimators: bool,
    /// Pace the loop to the wall clock
    #[arg(long)]
    pub realtime: bool,
    /// Ground: flat or hills
    #[arg(long, default_value = "flat")]
    pub terrain: TerrainKind,
    /// Ground friction coefficient (icy ground: 0.2)
    #[arg(long)]
    pub friction: Option<f64>,
    /// Sustained force on the base FX,FY@T0-T1 (N, world frame; s), like a rope
    #[arg(long, allow_hyphen_values = true)]
    pub drag: Option<String>,
    /// Inject a fault: imu-drop:P, encoder-stuck:JOINT[@T], latency-spike:MS[@T] (repeatable)
    #[arg(long)]
    pub fault: Vec<String>,
    /// Where the policy's velocity and orientation come from: the Kalman filter, or
    /// the simulator's truth (a perfect estimator, to tell estimator error from policy error)
    #[arg(long, value_enum, default_value = "kalman")]
    pub estimator: StateSource,
    /// Seed (latency, noise, biases, initial RG phases, terrain)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        sim: _,
        policy,
        command,
        schedule,
        duration,
        log,
        no_rg_contacts,
        compare_estimators,
        realtime,
        terrain,
        friction,
        drag,
        fault,
        estimator,
        seed,
        robot: super::RobotArg { urdf },
        json,
    } = args;
    check_range("--duration", duration, 0.1, 3600.0, " s")?;
    let schedule = match schedule {
        Some(p) => deploy::read_schedule(&p)?,
        None => vec![deploy::TimedCommand {
            t_s: 0.0,
            command: deploy::parse_command(&command)?,
        }],
    };
    let drag = drag.as_deref().map(deploy::parse_drag).transpose()?;
    let opts = deploy::DeployOptions {
        policy,
        run: deploy::LoopOptions {
            schedule,
            duration_s: duration,
            log,
            no_rg_contacts,
            compare_estimators,
            realtime,
            state_source: estimator,
            marked_window_s: drag.map(|d| [d.from_s, d.to_s]),
        },
        world: deploy::mock::MockWorld {
            terrain,
            friction,
            drag,
            faults: fault
                .iter()
                .map(|f| deploy::parse_fault(f))
                .collect::<Result<_, _>>()?,
            sensors: deploy::mock::MockSensors::default(),
            seed,
        },
        seed,
    };
    let model = load_robot(urdf)?;
    report::print(&deploy::run_sim(&opts, &model)?, json);
    Ok(())
}
