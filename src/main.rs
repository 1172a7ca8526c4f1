//! The `rhyloc` command line: parse, call the library, print. Errors are one line on
//! stderr and a non-zero exit.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use rhyloc::config::{Config, SimConfig, TerrainKind};
use rhyloc::ppo::trainer::{self, Start, TrainOptions};
use rhyloc::scenario::{Gait, Scenario};
use rhyloc::{Error, bench, robot, scenario};

#[derive(Parser)]
#[command(
    name = "rhyloc",
    version,
    about = "Rhythmic quadruped locomotion on a CPU"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate the robot on scripted joint targets (stand or trot), optionally pushed or dropped.
    Sim {
        /// Robot description [default: assets/mini_cheetah.urdf]
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Ground: flat or hills (fractal Perlin heightfield)
        #[arg(long, default_value = "flat")]
        terrain: TerrainKind,
        /// Joint targets: stand (hold q_ref) or trot (scripted sinusoidal trot)
        #[arg(long, default_value = "stand")]
        gait: Gait,
        /// Simulated time (s)
        #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
        seconds: f64,
        /// Lateral push (N, +y world) at t = 1 s for 0.2 s; 0 = none
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        push_newtons: f64,
        /// Start with the lowest foot this high above the ground (m)
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        drop_height: f64,
        /// Seed (terrain)
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// rapier solver iterations per physics step (accuracy against speed)
        #[arg(long, default_value_t = SimConfig::default().solver_iterations)]
        solver_iterations: usize,
        /// Print one JSON object instead of text
        #[arg(long)]
        json: bool,
    },
    /// Train a policy with PPO.
    Train {
        /// Configuration file (configs/*.toml); not with --resume, which uses the checkpoint's
        #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
        config: Option<PathBuf>,
        /// Output folder: metrics.csv, tracking.csv, checkpoints/, last.safetensors
        #[arg(long, default_value = "runs/latest")]
        out: PathBuf,
        /// Seed (overrides env.seed; fresh runs only)
        #[arg(long, conflicts_with = "resume")]
        seed: Option<u64>,
        /// Total iterations of the run (overrides ppo.iterations)
        #[arg(long)]
        iterations: Option<usize>,
        /// Continue from a checkpoint
        #[arg(long)]
        resume: Option<PathBuf>,
        /// Start --config's run from this checkpoint's networks, normaliser and optimiser
        /// (fine-tuning: same mode and layer sizes; iterations and curriculum start afresh)
        #[arg(long, requires = "config")]
        init: Option<PathBuf>,
        /// Robot description [default: assets/mini_cheetah.urdf]
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// No progress bar
        #[arg(long)]
        quiet: bool,
    },
    /// Evaluate a policy (tracking errors, falls, trot score; with --out the paper's figures)
    /// or training runs (--run: learning curves; --sweep: gait-verdict table of a sweep).
    Eval {
        /// A checkpoint written by `rhyloc train`
        #[arg(long, required_unless_present_any = ["run", "sweep"], conflicts_with_all = ["run", "sweep"])]
        checkpoint: Option<PathBuf>,
        /// A training run's folder (repeatable): learning curves of its checkpoints
        #[arg(long, conflicts_with = "sweep")]
        run: Vec<PathBuf>,
        /// A folder written by `rhyloc sweep`: the gait verdict of every job's final
        /// checkpoint, tabulated per mode (sweep.csv, sweep_runs.csv, sweep.png)
        #[arg(long)]
        sweep: Option<PathBuf>,
        /// Write CSV + PNG figures here (command tracking, gait verdict, foot trajectory,
        /// stride; or learning curves with --run)
        #[arg(long)]
        out: Option<PathBuf>,
        /// Ground: flat or hills (the tracking evaluation; --out, --run and --sweep use
        /// their own fixed episodes, so these four flags are refused with them)
        #[arg(long, default_value = "flat", conflicts_with_all = ["out", "run", "sweep"])]
        terrain: TerrainKind,
        /// Push the robot as in training (every 3 s, 20–50 N, 0.2 s)
        #[arg(long, conflicts_with_all = ["out", "run", "sweep"])]
        pushes: bool,
        /// Episode length (s)
        #[arg(long, default_value_t = 10.0, conflicts_with_all = ["out", "run", "sweep"])]
        seconds: f64,
        /// Seed of the hills, the pushes and the start states; more seeds, more episodes to
        /// count falls over [default: 12345, the learning curves' seed]
        #[arg(long, conflicts_with_all = ["out", "run", "sweep"])]
        seed: Option<u64>,
        /// Robot description [default: assets/mini_cheetah.urdf]
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Print one JSON object (with every episode) instead of text
        #[arg(long)]
        json: bool,
    },
    /// Plan many trainings (seeds × modes × reward-weight noise) as one `rhyloc train`
    /// command per line of DIR/jobs.txt, for GNU parallel, xargs -P or a Slurm array; --run
    /// runs them here.
    Sweep {
        /// Base configuration of every job
        #[arg(long)]
        config: PathBuf,
        /// Seeds: A..B (inclusive) or a list A,B,C
        #[arg(long, default_value = "0..9")]
        seeds: String,
        /// Modes to train (pos,inc,rhy_pos,rhy_inc), each with the paper's c1..c4
        /// [default: the config's mode]
        #[arg(long)]
        modes: Option<String>,
        /// Noise on the weights of --terms: w × (1 + U(-N, N)), drawn per job
        #[arg(long, default_value_t = 0.0)]
        reward_weight_noise: f64,
        /// Reward terms (1-based) the noise applies to
        #[arg(long, default_value = "6,7,8")]
        terms: String,
        /// Weight draws per seed and mode (with --reward-weight-noise)
        #[arg(long, default_value_t = 1)]
        variants: usize,
        /// Iterations of every job (overrides ppo.iterations)
        #[arg(long)]
        iterations: Option<usize>,
        /// Output folder: jobs.txt, sweep.json, configs/, runs/, logs/
        #[arg(long)]
        out: PathBuf,
        /// The rhyloc executable the job lines call [default: this one]
        #[arg(long)]
        bin: Option<String>,
        /// Run the jobs here after writing them
        #[arg(long)]
        run: bool,
        /// Jobs at a time with --run (each gets its share of the cores)
        #[arg(short = 'j', long = "jobs", default_value_t = 1)]
        jobs: usize,
    },
    /// Time to walk: train RHY+INC from scratch on the walking task until the walking
    /// criterion, and the stricter one with the gait (each command, trot score at 1 m/s), are
    /// met twice in a row (or the budget runs out).
    BenchWalk {
        /// Task configuration [default: configs/walk_trot_mirror05.toml, bundled] (it learned
        /// the trot as well on the simulator before the multibody: docs/notebook.md)
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Budget of training wall time (minutes)
        #[arg(long, default_value_t = 30.0)]
        minutes: f64,
        /// Output folder (the run's files and walk_curve.csv)
        #[arg(long, default_value = "runs/bench-walk")]
        out: PathBuf,
        /// Robot description [default: assets/mini_cheetah.urdf]
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Run a policy on the virtual Mini Cheetah through the mock driver, with the state
    /// estimator in the loop, optionally logged to MCAP.
    Deploy {
        /// Run against the simulated robot (the only driver so far; required)
        #[arg(long, required = true)]
        sim: bool,
        /// A checkpoint from `rhyloc train` [default: the shipped
        /// assets/policies/rhy_inc.safetensors, bundled]
        #[arg(long)]
        policy: Option<PathBuf>,
        /// Constant command vx,vy,wz (m/s, m/s, rad/s)
        #[arg(
            long,
            default_value = "1.0,0,0",
            allow_hyphen_values = true,
            conflicts_with = "schedule"
        )]
        command: String,
        /// Time-stamped commands: lines `t vx vy wz`
        #[arg(long)]
        schedule: Option<PathBuf>,
        /// Simulated time (s)
        #[arg(long, default_value_t = 20.0)]
        duration: f64,
        /// Write an MCAP log (Foxglove)
        #[arg(long)]
        log: Option<PathBuf>,
        /// The estimator gets no contact information (the paper's Fig. 6 ablation)
        #[arg(long)]
        no_rg_contacts: bool,
        /// Also run an estimator without RG contacts on the same data and report its error
        #[arg(long)]
        compare_estimators: bool,
        /// Pace the loop to the wall clock
        #[arg(long)]
        realtime: bool,
        /// Ground: flat or hills
        #[arg(long, default_value = "flat")]
        terrain: TerrainKind,
        /// Ground friction coefficient (icy ground: 0.2)
        #[arg(long)]
        friction: Option<f64>,
        /// Sustained force on the base FX,FY@T0-T1 (N, world frame; s), like a rope
        #[arg(long, allow_hyphen_values = true)]
        drag: Option<String>,
        /// Inject a fault: imu-drop:P, encoder-stuck:JOINT[@T], latency-spike:MS[@T] (repeatable)
        #[arg(long)]
        fault: Vec<String>,
        /// Where the policy's velocity and orientation come from: the Kalman filter, or
        /// the simulator's truth (a perfect estimator, to tell estimator error from policy error)
        #[arg(long, value_enum, default_value = "kalman")]
        estimator: rhyloc::deploy::StateSource,
        /// Seed (latency, noise, biases, initial RG phases, terrain)
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Robot description [default: assets/mini_cheetah.urdf]
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Export a trained policy's actor (normaliser included) as an ONNX graph, with parity
    /// vectors in OUT.onnx.json and the runtime contract in its metadata; or write the
    /// policy of a checkpoint as a policy file.
    Export {
        /// A policy file or a checkpoint written by `rhyloc train`
        #[arg(long)]
        policy: PathBuf,
        /// Where to write the ONNX model
        #[arg(long, required_unless_present = "policy_file")]
        onnx: Option<PathBuf>,
        /// Where to write the policy as a policy file (normaliser, actor, runtime contract)
        #[arg(long)]
        policy_file: Option<PathBuf>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Measure simulator speed on this machine.
    Bench {
        /// Robot description [default: assets/mini_cheetah.urdf]
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// rapier solver iterations per physics step
        #[arg(long, default_value_t = SimConfig::default().solver_iterations)]
        solver_iterations: usize,
        /// Print one JSON object instead of text
        #[arg(long)]
        json: bool,
    },
}

/// The default simulator configuration with the command line's overrides, checked.
fn sim_config(solver_iterations: usize) -> Result<SimConfig, Error> {
    let cfg = SimConfig {
        solver_iterations,
        ..SimConfig::default()
    };
    cfg.validate("command line")?;
    Ok(cfg)
}

/// The robot from `--urdf`, or the bundled one.
fn load_robot(urdf: Option<PathBuf>) -> Result<robot::RobotModel, Error> {
    match urdf {
        Some(path) => robot::urdf::load(&path),
        None => rhyloc::robot::bundled(),
    }
}

fn print<T: serde::Serialize>(value: &T, json: bool) {
    if json {
        println!(
            "{}",
            serde_json::to_string(value).expect("serialisable report")
        );
    } else {
        let v = serde_json::to_value(value).expect("serialisable report");
        for (k, v) in v.as_object().expect("report is an object") {
            println!("{k:32} {v}");
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Sim {
            urdf,
            terrain,
            gait,
            seconds,
            push_newtons,
            drop_height,
            seed,
            solver_iterations,
            json,
        } => {
            let sc = Scenario {
                terrain,
                gait,
                seconds,
                push_newtons,
                drop_height_m: drop_height,
                seed,
            };
            sc.validate()?;
            let model = load_robot(urdf)?;
            let report = scenario::run(&model, &sim_config(solver_iterations)?, &sc)?;
            print(&report, json);
        }
        Command::Train {
            config,
            out,
            seed,
            iterations,
            resume,
            init,
            urdf,
            quiet,
        } => {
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
        }
        Command::Eval {
            checkpoint,
            run,
            sweep,
            out,
            terrain,
            pushes,
            seconds,
            seed,
            urdf,
            json,
        } => {
            check_range("--seconds", seconds, 2.0, 3600.0, "")?;
            if let Some(dir) = sweep {
                let out = out.unwrap_or_else(|| dir.clone());
                let model = load_robot(urdf)?;
                let pool = rhyloc::sim::parallel::pinned_pool(0);
                let t = rhyloc::eval::sweep_table::sweep_table(&dir, &out, &model, &pool)?;
                if json {
                    println!("{}", serde_json::to_string(&t).expect("serialisable"));
                } else {
                    println!("mode      jobs  success  dragging  hanging  unfinished");
                    for m in &t.modes {
                        println!(
                            "{:<9} {:>4}  {:>7}  {:>8}  {:>7}  {:>10}",
                            m.mode,
                            m.jobs,
                            m.success,
                            m.failure_dragging,
                            m.failure_hanging,
                            m.unfinished
                        );
                    }
                    for f in &t.files {
                        println!("wrote {}", f.display());
                    }
                }
                return Ok(());
            }
            if !run.is_empty() {
                let out = out.unwrap_or_else(|| PathBuf::from("eval"));
                let (points, files) = rhyloc::eval::figures::learning_curves(&run, &out)?;
                if json {
                    println!("{}", serde_json::to_string(&points).expect("serialisable"));
                } else {
                    for f in files {
                        println!("wrote {}", f.display());
                    }
                }
                return Ok(());
            }
            let checkpoint =
                checkpoint.expect("clap requires --checkpoint without --run or --sweep");
            let policy = rhyloc::policy::Policy::load(&checkpoint)?;
            let model = load_robot(urdf)?;
            if let Some(why) = policy.spec.mismatch(&model) {
                return Err(Error::invalid(
                    "--checkpoint",
                    format!("{}: {why}", checkpoint.display()),
                ));
            }
            if let Some(out) = out {
                let pool = rhyloc::sim::parallel::pinned_pool(0);
                let f = rhyloc::eval::figures::policy_figures(&policy, &model, &out, &pool)?;
                let json_path = out.join("figures.json");
                rhyloc::files::write_atomic(
                    &json_path,
                    serde_json::to_string_pretty(&f)
                        .expect("serialisable")
                        .as_bytes(),
                )?;
                if json {
                    println!("{}", serde_json::to_string(&f).expect("serialisable"));
                } else {
                    for t in &f.tracking {
                        println!("tracking {}: mean error {:.3}", t.axis, t.mean_abs_error);
                    }
                    let pairs = &f.gait.pairs;
                    println!(
                        "gait: {:?}{}, {} (contacts agree: diagonal pairs {:.2}, front/hind pairs {:.2}, same side {:.2})",
                        f.gait.verdict,
                        f.gait.leg.map(|l| format!(" ({l})")).unwrap_or_default(),
                        f.gait.pattern,
                        pairs.diagonal,
                        pairs.lateral,
                        pairs.same_side
                    );
                    for (l, st) in f.gait.legs.iter().zip(&f.stance) {
                        println!(
                            "  {}: duty {:.2}, swing clearance {:.3} m, {} touchdowns, slides {:.2} m/s in contact{}",
                            l.leg,
                            l.duty_factor,
                            l.swing_clearance_m,
                            l.touchdowns,
                            st.slip_mps,
                            st.rg_agreement
                                .map(|a| format!(", contact = RG stance {:.0} %", 100.0 * a))
                                .unwrap_or_default()
                        );
                    }
                    for p in f.files.iter().chain([&json_path]) {
                        println!("wrote {}", p.display());
                    }
                }
                return Ok(());
            }
            let setup = rhyloc::eval::EvalSetup {
                terrain,
                pushes,
                episode_s: seconds,
                score_from_s: 1.0,
                seed: seed.unwrap_or(rhyloc::eval::tracking::SEED),
            };
            let pool = rhyloc::sim::parallel::pinned_pool(0);
            let report = rhyloc::eval::evaluate(&policy, &model, &setup, &pool);
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&report).expect("serialisable report")
                );
            } else {
                for e in &report.per_episode {
                    println!(
                        "command ({:.2}, {:.2}, {:.2})  e_vx {:.3}  e_wz {:.3}  fell {}  trot {:.2}",
                        e.command[0],
                        e.command[1],
                        e.command[2],
                        e.e_vx,
                        e.e_wz,
                        e.fell,
                        e.trot_score
                    );
                }
                println!(
                    "e_vx {:.3} m/s  e_wz {:.3} rad/s  falls {}/{}  trot_score {:.2}",
                    report.e_vx, report.e_wz, report.falls, report.episodes, report.trot_score
                );
            }
        }
        Command::Sweep {
            config,
            seeds,
            modes,
            reward_weight_noise,
            terms,
            variants,
            iterations,
            out,
            bin,
            run,
            jobs,
        } => {
            if iterations == Some(0) {
                return Err(Error::invalid("--iterations", "must be at least 1"));
            }
            if jobs == 0 {
                return Err(Error::invalid("-j", "must be at least 1"));
            }
            let bin = match bin {
                Some(b) => b,
                None => std::env::current_exe()
                    .map_err(|e| {
                        Error::invalid("--bin", format!("cannot find this executable: {e}"))
                    })?
                    .display()
                    .to_string(),
            };
            let spec = rhyloc::sweep::SweepSpec {
                config: Config::load(&config)?,
                config_file: config,
                seeds: rhyloc::sweep::parse_seeds(&seeds)?,
                modes: match modes {
                    Some(m) => rhyloc::sweep::parse_modes(&m)?,
                    None => Vec::new(),
                },
                weight_noise: reward_weight_noise,
                terms: rhyloc::sweep::parse_terms(&terms)?,
                variants,
                iterations,
                out: out.clone(),
                bin,
            };
            let manifest = rhyloc::sweep::write(&spec)?;
            println!(
                "wrote {} jobs to {} (and {}, {})",
                manifest.jobs.len(),
                out.join("jobs.txt").display(),
                out.join("sweep.json").display(),
                out.join("configs").display()
            );
            if run {
                let outcomes = rhyloc::sweep::run_jobs(&manifest, &out, jobs, |o, k, n| {
                    eprintln!(
                        "rhyloc: job {k}/{n} {} {} after {:.0} s (log {})",
                        o.name,
                        if o.ok { "done" } else { "FAILED" },
                        o.wall_s,
                        o.log.display()
                    );
                })?;
                let failed: Vec<String> = outcomes
                    .iter()
                    .filter(|o| !o.ok)
                    .map(|o| format!("{} (see {})", o.name, o.log.display()))
                    .collect();
                if !failed.is_empty() {
                    return Err(Error::invalid(
                        "sweep",
                        format!(
                            "{} of {} jobs failed: {}",
                            failed.len(),
                            outcomes.len(),
                            failed.join(", ")
                        ),
                    ));
                }
                println!(
                    "all {} jobs done; `rhyloc eval --sweep {}` tabulates them",
                    outcomes.len(),
                    out.display()
                );
            } else {
                println!(
                    "run them with e.g. `parallel -j 2 < {0}` or `xargs -P 2 -I{{}} sh -c '{{}}' < {0}`, then `rhyloc eval --sweep {1}`",
                    out.join("jobs.txt").display(),
                    out.display()
                );
            }
        }
        Command::BenchWalk {
            config,
            seed,
            minutes,
            out,
            urdf,
            json,
        } => {
            check_range("--minutes", minutes, 0.001, 600.0, " min")?;
            let cfg = match &config {
                Some(path) => Config::load(path)?,
                None => rhyloc::bundled::walk_config()?,
            };
            let model = load_robot(urdf)?;
            let r = rhyloc::bench_walk::run(cfg, seed, minutes * 60.0, out, &model)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&r).expect("serialisable report")
                );
            } else {
                let say = |what: &str, met: (Option<f64>, Option<u64>)| match met {
                    (Some(s), Some(n)) => println!(
                        "seed {}: {what} met after {:.1} min of training ({n} env steps)",
                        r.seed,
                        s / 60.0
                    ),
                    // A run stopped with Ctrl-C ends before its budget: say when.
                    _ => println!(
                        "seed {}: {what} not met (last evaluation at {:.1} min of training; {} iterations; budget {minutes} min)",
                        r.seed,
                        r.evaluations.last().map_or(0.0, |e| e.wall_s) / 60.0,
                        r.iterations
                    ),
                };
                say("criterion", (r.met_at_wall_s, r.met_at_env_steps));
                say(
                    &format!(
                        "criterion with the gait (each command, trot_score >= {} at {} m/s)",
                        rhyloc::bench_walk::TROT_MIN,
                        rhyloc::bench_walk::TROT_COMMAND_MPS
                    ),
                    (r.gait_met_at_wall_s, r.gait_met_at_env_steps),
                );
            }
        }
        Command::Deploy {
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
            urdf,
            json,
        } => {
            use rhyloc::deploy;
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
            let r = deploy::run_sim(&opts, &model)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&r).expect("serialisable report")
                );
            } else {
                let num = |v: Option<f64>| v.unwrap_or(f64::NAN);
                println!(
                    "{:.1} s: distance {:.2} m, mean speed {:.2} m/s, estimator error (vx) {:.3} m/s{}, safe-mode events {}{}, fell {}",
                    r.duration_s,
                    num(r.distance_m),
                    num(r.mean_speed_mps),
                    num(r.est_err_vx_mps),
                    r.est_err_vx_no_rg_mps
                        .map(|e| format!(" (without RG contacts {e:.3})"))
                        .unwrap_or_default(),
                    r.safe_mode_events,
                    r.safe_mode
                        .first()
                        .map(|e| format!(" (at {:.2} s: {})", e.t_s, e.reason))
                        .unwrap_or_default(),
                    r.fell.map_or("unknown".to_string(), |f| f.to_string())
                );
                if let Some(p) = &r.log {
                    println!("log: {}", p.display());
                }
            }
        }
        Command::Export {
            policy,
            onnx,
            policy_file,
            json,
        } => {
            let policy = rhyloc::policy::Policy::load(&policy)?;
            if let Some(path) = &policy_file {
                policy.save(path)?;
                if !json {
                    println!("wrote policy file {}", path.display());
                }
            }
            let Some(onnx) = onnx else {
                if json {
                    println!("{}", serde_json::json!({ "policy_file": policy_file }));
                }
                return Ok(());
            };
            let r = rhyloc::export::export_onnx(&policy, &onnx)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&r).expect("serialisable report")
                );
            } else {
                println!(
                    "wrote {} ({} bytes, opset {}, {} mode: obs [batch, {}] -> action [batch, {}]) and parity vectors {}",
                    r.onnx.display(),
                    r.bytes,
                    r.opset,
                    r.mode,
                    r.obs_dim,
                    r.act_dim,
                    r.parity.display()
                );
            }
        }
        Command::Bench {
            urdf,
            solver_iterations,
            json,
        } => {
            let cfg = Config {
                sim: sim_config(solver_iterations)?,
                ..Config::default()
            };
            let model = load_robot(urdf)?;
            let report = bench::run(&model, &cfg);
            print(&report, json);
        }
    }
    Ok(())
}

/// A finite `value` of `flag` in [lo, hi] (`unit` follows the bounds in the message).
fn check_range(flag: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<(), Error> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::invalid(
            flag,
            format!("must be in [{lo}, {hi}]{unit}, got {value}"),
        ))
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help, --version
            print!("{e}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // One line, like every other error; `--help` has the rest.
            // clap's first paragraph, joined into one line.
            let text = e.render().to_string();
            let first: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.is_empty())
                .collect();
            eprintln!("rhyloc: {} (see --help)", first.join(" "));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rhyloc: error: {e}");
            ExitCode::FAILURE
        }
    }
}
