//! `rhyloc sweep`: many trainings (seeds × modes × reward-weight noise) as job lines, and a
//! local runner.

use std::path::PathBuf;

use rhyloc::Error;
use rhyloc::config::Config;

#[derive(clap::Args)]
pub struct Args {
    /// Base configuration of every job
    #[arg(long)]
    pub config: PathBuf,
    /// Override one config key, as KEY=VALUE with a dotted key (env.rg_initial_phases=uniform,
    /// ppo.iterations=300, env.command.vx=[0.3,1.0]); repeatable. Every job's config has it
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Seeds: A..B (inclusive) or a list A,B,C
    #[arg(long, default_value = "0..9")]
    pub seeds: String,
    /// Modes to train (pos,inc,rhy_pos,rhy_inc), each with the paper's c1..c4
    /// [default: the config's mode]
    #[arg(long)]
    pub modes: Option<String>,
    /// Noise on the weights of --terms: w × (1 + U(-N, N)), drawn per job
    #[arg(long, default_value_t = 0.0)]
    pub reward_weight_noise: f64,
    /// Reward terms (1-based) the noise applies to
    #[arg(long, default_value = "6,7,8")]
    pub terms: String,
    /// Weight draws per seed and mode (with --reward-weight-noise)
    #[arg(long, default_value_t = 1)]
    pub variants: usize,
    /// Iterations of every job (overrides ppo.iterations)
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Output folder: jobs.txt, sweep.json, configs/, runs/, logs/
    #[arg(long)]
    pub out: PathBuf,
    /// The rhyloc executable the job lines call [default: this one]
    #[arg(long)]
    pub bin: Option<String>,
    /// Run the jobs here after writing them
    #[arg(long)]
    pub run: bool,
    /// Jobs at a time with --run (each gets its share of the cores)
    #[arg(short = 'j', long = "jobs", default_value_t = 1)]
    pub jobs: usize,
    /// Robot profile every job trains on [default: the bundled Mini Cheetah]
    #[arg(long)]
    pub robot: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        config,
        set,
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
        robot,
    } = args;
    if iterations == Some(0) {
        return Err(Error::invalid("--iterations", "must be at least 1"));
    }
    if jobs == 0 {
        return Err(Error::invalid("-j", "must be at least 1"));
    }
    let bin = match bin {
        Some(b) => b,
        None => std::env::current_exe()
            .map_err(|e| Error::invalid("--bin", format!("cannot find this executable: {e}")))?
            .display()
            .to_string(),
    };
    let (mut base, text) = Config::load_with_overrides(&config, &set)?;
    if let Some(r) = &robot {
        let model = rhyloc::robot::load(Some(r), None)?;
        let file = config.display().to_string();
        base.apply_robot(&model.profile, &model, Some(&text), &file)?;
    }
    let spec = rhyloc::sweep::SweepSpec {
        config: base,
        config_file: config,
        overrides: set,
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
        robot,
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
            if o.kept {
                eprintln!(
                    "rhyloc: job {k}/{n} {} kept, not run (no checkpoint; the verdict in its run folder's {} is of its full iterations)",
                    o.name,
                    rhyloc::sweep::KEPT_VERDICT
                );
            } else {
                eprintln!(
                    "rhyloc: job {k}/{n} {} {} after {:.0} s (log {})",
                    o.name,
                    if o.ok { "done" } else { "FAILED" },
                    o.wall_s,
                    o.log.display()
                );
            }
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
    Ok(())
}
