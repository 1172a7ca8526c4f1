//! `rhyloc deploy --sim`: a policy at 100 Hz on the mock robot through the driver interface.

use std::path::PathBuf;

use rhyloc::config::TerrainKind;
use rhyloc::deploy::{self, StateSource};
use rhyloc::{Error, report};

use super::{check_range, load_robot_for};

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
    /// Simulated time (s) [default: 20; with --teleop 3600, until q]
    #[arg(long)]
    pub duration: Option<f64>,
    /// Drive it from the keyboard: arrows change vx and wz, a/d change vy, space stops,
    /// q quits (needs --realtime and a terminal)
    #[arg(long, requires = "realtime", conflicts_with_all = ["command", "schedule"])]
    pub teleop: bool,
    /// Write an MCAP log (Foxglove): the whole robot and the loop's channels
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Serve the same channels live to Foxglove over its WebSocket protocol [default
    /// address: 127.0.0.1:8765]; with --realtime at wall-clock speed
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = rhyloc::viz::recorder::LIVE_DEFAULT)]
    pub live: Option<String>,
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
    /// Sustained force on the base FX,FY@T0-T1 (N, world frame; s), like a rope; the
    /// rhythm before and during it is reported apart
    #[arg(long, allow_hyphen_values = true)]
    pub drag: Option<String>,
    /// Draw each leg's RG frequency and a gait diagram over time into this PNG (the drag
    /// window marked)
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Score speeds, estimator errors and the rhythm from this time on (s); later for a
    /// fast command the robot takes long to reach
    /// [default: 1]
    #[arg(long)]
    pub score_from: Option<f64>,
    /// Inject a fault: imu-drop:P, encoder-stuck:JOINT[@T], latency-spike:MS[@T],
    /// nan-frame:JOINT[@T], motor-silent:JOINT[@T] (repeatable)
    #[arg(long)]
    pub fault: Vec<String>,
    /// Inject N random faults a minute (at most 6): the five kinds in turn, one per slot of
    /// 60 / N s, drawn from --seed; the JSON's `faults` says what each kind did
    #[arg(long, value_name = "N")]
    pub random_faults: Option<f64>,
    /// The operator re-arms a latched safe mode after S seconds in it: the mock robot is
    /// set back on its feet and the loop starts again from its safe hold
    #[arg(long, value_name = "S")]
    pub rearm_after: Option<f64>,
    /// Where the policy's velocity and orientation come from: the Kalman filter, or
    /// the simulator's truth (a perfect estimator, to tell estimator error from policy error)
    #[arg(long, value_enum, default_value = "kalman")]
    pub estimator: StateSource,
    /// Seed (latency, noise, biases, initial RG phases, terrain)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// Run the policy on a robot that differs from the one it was trained on (other
    /// masses, inertias, link lengths or joint limits; a sim2sim check): without it such a
    /// robot is refused, with what differs. Joint axes must still agree
    #[arg(long)]
    pub allow_model_change: bool,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

/// The faults of `--fault` and `--random-faults N` over `duration_s`, drawn from `seed`.
fn faults_of(
    fault: &[String],
    random_faults: Option<f64>,
    duration_s: f64,
    seed: u64,
) -> Result<Vec<deploy::mock::Fault>, Error> {
    let mut faults: Vec<deploy::mock::Fault> = fault
        .iter()
        .map(|f| deploy::parse_fault(f))
        .collect::<Result<_, _>>()?;
    if let Some(n) = random_faults {
        let max = deploy::soak::MAX_FAULTS_PER_MIN;
        check_range("--random-faults", n, 0.01, max, " per minute")?;
        faults.extend(deploy::soak::random_schedule(n, duration_s, seed));
    }
    Ok(faults)
}

/// `--duration` without `--teleop` (s).
const DEFAULT_DURATION_S: f64 = 20.0;
/// `--duration` with `--teleop` (s): until the operator quits, at most an hour.
const TELEOP_DURATION_S: f64 = 3600.0;

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        sim: _,
        policy,
        command,
        schedule,
        duration,
        teleop,
        log,
        live,
        no_rg_contacts,
        compare_estimators,
        realtime,
        terrain,
        friction,
        drag,
        plot,
        score_from,
        fault,
        random_faults,
        rearm_after,
        estimator,
        seed,
        robot,
        allow_model_change,
        json,
    } = args;
    let duration = duration.unwrap_or(if teleop {
        TELEOP_DURATION_S
    } else {
        DEFAULT_DURATION_S
    });
    check_range("--duration", duration, 0.1, 3600.0, " s")?;
    let faults = faults_of(&fault, random_faults, duration, seed)?;
    if let Some(s) = rearm_after {
        check_range("--rearm-after", s, 0.1, 60.0, " s")?;
    }
    if let Some(s) = score_from {
        check_range("--score-from", s, 0.0, duration, " s")?;
    }
    let score_from = score_from.unwrap_or(deploy::SCORE_FROM_S);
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
            plot,
            score_from_s: score_from,
            operator: None,
            live_addr: live,
            rearm_after_s: rearm_after,
        },
        world: deploy::mock::MockWorld {
            terrain,
            friction,
            drag,
            faults,
            sensors: deploy::mock::MockSensors::default(),
            seed,
        },
        seed,
    };
    let mut opts = opts;
    let (policy, name) = match &opts.policy {
        Some(p) => (rhyloc::policy::Policy::load(p)?, p.display().to_string()),
        None => (
            rhyloc::bundled::policy()?,
            rhyloc::bundled::POLICY_NAME.to_string(),
        ),
    };
    let (model, model_changes) = load_robot_for(&robot, &policy, allow_model_change)?;
    // SIGINT / SIGTERM end the run at the next control step, the log finalised.
    rhyloc::signals::install();
    let trained = policy.trained_commands();
    if !teleop {
        let commands: Vec<(f64, [f32; 3])> = opts
            .run
            .schedule
            .iter()
            .map(|c| (c.t_s, c.command))
            .collect();
        if let Some(w) = policy.command_range_warning(&commands) {
            eprintln!("rhyloc: {w}");
        }
    }
    let keys = if teleop {
        // The keys stay inside the commands the policy was trained on.
        let ranges = trained.map(|r| r.map(|v| v as f32));
        // Start as space leaves it: the trained command nearest to standing.
        let start = ranges.map(|r| 0.0f32.clamp(r[0], r[1]));
        let operator = std::sync::Arc::new(deploy::teleop::LiveCommand::new(start));
        opts.run.operator = Some(operator.clone());
        Some((operator.clone(), deploy::teleop::spawn(operator, ranges)?))
    } else {
        None
    };
    let result = deploy::simulate(&policy, &name, &opts.run, &opts.world, opts.seed, &model);
    if let Some((operator, thread)) = keys {
        operator.quit();
        let _ = thread.join();
    }
    report::print_on_model(&result?, &model_changes, json);
    Ok(())
}
