//! The `rhyloc` command line: parse and dispatch; each command's flags and its run live in
//! `src/cli/` (one file per command), its report prints itself (`rhyloc::report`). Errors
//! are one line on stderr and a non-zero exit.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::{
    bench, bench_walk, config, deploy, eval, export, log_recover, robot_cmd, sim, sweep, train,
};
use rhyloc::Error;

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
    Sim(sim::Args),
    /// Train a policy with PPO.
    Train(train::Args),
    /// Evaluate a policy (tracking errors, falls, trot score; with --out the paper's figures)
    /// or training runs (--run: learning curves; --sweep: gait-verdict table of a sweep).
    Eval(eval::Args),
    /// Plan many trainings (seeds × modes × reward-weight noise) as one `rhyloc train`
    /// command per line of DIR/jobs.txt, for GNU parallel, xargs -P or a Slurm array; --run
    /// runs them here.
    Sweep(sweep::Args),
    /// Time to walk: train RHY+INC from scratch on the walking task until the walking
    /// criterion, and the stricter one with the gait (each command, trot score at 1 m/s), are
    /// met twice in a row (or the budget runs out).
    BenchWalk(bench_walk::Args),
    /// Run a policy on the virtual Mini Cheetah through the mock driver, with the state
    /// estimator in the loop, optionally logged to MCAP.
    Deploy(deploy::Args),
    /// Export a trained policy's actor (normaliser included) as an ONNX graph, with parity
    /// vectors in OUT.onnx.json and the runtime contract in its metadata; or write the
    /// policy of a checkpoint as a policy file.
    Export(export::Args),
    /// Measure simulator speed on this machine.
    Bench(bench::Args),
    /// Show a config file resolved (`base =` chain, overrides, robot profile).
    Config(config::Args),
    /// A robot profile: written from a URDF (init), or checked (its model and a 10 s stand).
    Robot(robot_cmd::Args),
    /// Recover a log cut short by a hard kill (`log recover FILE`).
    Log(log_recover::Args),
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Sim(a) => sim::run(a),
        Command::Train(a) => train::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::BenchWalk(a) => bench_walk::run(a),
        Command::Deploy(a) => deploy::run(a),
        Command::Export(a) => export::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Config(a) => config::run(a),
        Command::Robot(a) => robot_cmd::run(a),
        Command::Log(a) => log_recover::run(a),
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
    match run(cli).map_err(cli::with_flag_names) {
        // Stopped by SIGINT or SIGTERM at a control step, its files written: 128 + signal.
        Ok(()) => match rhyloc::signals::received() {
            Some(sig) => {
                eprintln!("rhyloc: stopped by {}", rhyloc::signals::name(sig));
                ExitCode::from(rhyloc::signals::exit_code(sig))
            }
            None => ExitCode::SUCCESS,
        },
        Err(e) => {
            eprintln!("rhyloc: error: {e}");
            ExitCode::FAILURE
        }
    }
}
