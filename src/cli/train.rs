//! `rhyloc train`: PPO training, fresh, resumed or initialised from a checkpoint.

use std::path::PathBuf;

use rhyloc::Error;
use rhyloc::config::Config;
use rhyloc::ppo::trainer::{self, Start, TrainOptions};

use rhyloc::bar::CurveWriter;

use super::{check_range, load_robot};

#[derive(clap::Args)]
pub struct Args {
    /// Configuration file (configs/*.toml) [default: the bundled recipe, configs/recipe.toml];
    /// not with --resume, which uses the checkpoint's
    #[arg(long, conflicts_with = "resume")]
    pub config: Option<PathBuf>,
    /// Override one config key, as KEY=VALUE with a dotted key (env.rg_initial_phases=uniform,
    /// ppo.iterations=300, env.command.vx=[0.3,1.0]); repeatable. The run records the result.
    /// With --resume: the resumed run's config from its next iteration (not its mode, layer
    /// sizes, environment count, seed, physics or action scales)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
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
    #[arg(long, conflicts_with = "resume")]
    pub init: Option<PathBuf>,
    #[command(flatten)]
    pub robot: super::RobotArg,
    /// Stop after this much training wall time (minutes of collection and update; the
    /// bar evaluations are not counted), with a checkpoint, as Ctrl-C does
    #[arg(long)]
    pub minutes: Option<f64>,
    /// Measure the deployment bar (rhyloc eval --bar, on 2 hills seeds) every this many
    /// minutes of training wall time into OUT/bar_curve.csv; 0 = never
    #[arg(long, default_value_t = 5.0)]
    pub eval_every: f64,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
    /// With --config: if OUT already holds this config's run (OUT/last.safetensors),
    /// resume it, or do nothing if it has reached its iterations; else start afresh.
    /// Makes a job line safe to run again after an interruption (`rhyloc sweep`).
    #[arg(long = "continue", conflicts_with_all = ["init", "resume"])]
    pub continue_run: bool,
}

pub fn run(args: Args) -> Result<(), Error> {
    let Args {
        config,
        set,
        out,
        seed,
        iterations,
        resume,
        init,
        robot,
        minutes,
        eval_every,
        quiet,
        continue_run,
    } = args;
    if iterations == Some(0) {
        return Err(Error::invalid("--iterations", "must be at least 1"));
    }
    if let Some(m) = minutes {
        check_range("--minutes", m, 0.01, 1e6, " min")?;
    }
    check_range("--eval-every", eval_every, 0.0, 1e6, " min")?;
    let model = load_robot(&robot)?;
    let start = match resume {
        None => {
            let (config, text, file) = fresh_config(config.as_deref(), &set)?;
            let mut config = Box::new(config);
            config.apply_robot(&model.profile, &model, Some(&text), &file)?;
            let last = out.join(rhyloc::run_dir::LAST_CHECKPOINT);
            let total = iterations.unwrap_or(config.ppo.iterations);
            // A sweep job whose checkpoints are gone but whose verdict `eval --sweep` kept.
            let kept = match continue_run && !last.exists() {
                true => rhyloc::sweep::kept_verdict_iteration(&out)?,
                false => None,
            };
            match init {
                Some(from) => Start::Init { config, from },
                None if kept.is_some_and(|it| it >= total) => {
                    eprintln!(
                        "rhyloc: {} is trained and evaluated (its {} keeps the verdict of iteration {}; its checkpoints are gone): nothing to do",
                        out.display(),
                        rhyloc::sweep::KEPT_VERDICT,
                        kept.unwrap_or(0)
                    );
                    return Ok(());
                }
                None if continue_run && last.exists() => {
                    match continued(&config, seed, &last, total)? {
                        Some(done) => {
                            eprintln!(
                                "rhyloc: {} is trained ({done} of {total} iterations): nothing to do",
                                out.display()
                            );
                            return Ok(());
                        }
                        None => Start::Resume {
                            from: last,
                            overrides: Vec::new(),
                        },
                    }
                }
                None => Start::Fresh(config),
            }
        }
        Some(r) => Start::Resume {
            from: r,
            overrides: set,
        },
    };
    let out_dir = out.clone();
    let opts = TrainOptions {
        out_dir: out,
        iterations,
        seed,
        progress: !quiet,
        evaluate: rhyloc::eval::tracking::evaluate,
    };
    let budget_s = minutes.map_or(f64::INFINITY, |m| m * 60.0);
    let mut curve = (eval_every > 0.0).then(|| CurveWriter::new(&opts.out_dir, eval_every * 60.0));
    let mut curve_err: Option<Error> = None;
    let s = trainer::train_with(start, &opts, &model, |policy, st, pool| {
        if let (Some(c), None) = (curve.as_mut(), &curve_err) {
            let at = (st.iteration, st.env_steps, st.wall_s);
            curve_err = c.after_iteration(policy, &model, pool, at).err();
        }
        curve_err.is_some() || st.wall_s >= budget_s
    })?;
    if let Some(e) = curve_err {
        return Err(e);
    }
    eprintln!(
        "rhyloc: {} after {} iterations: checkpoint {} (e_vx {:.3} m/s, e_wz {:.3} rad/s, {:.0} samples/s)",
        if s.interrupted { "interrupted" } else { "done" },
        s.iterations,
        s.checkpoint.display(),
        s.tracking.e_vx,
        s.tracking.e_wz,
        s.samples_per_s
    );
    if eval_every > 0.0 {
        print_bar_summary(&out_dir)?;
    }
    Ok(())
}

/// The config of a fresh run with its `--set` overrides: `--config`'s file, or without it the
/// bundled recipe (announced on stderr); with the text it was read from and its name.
fn fresh_config(
    path: Option<&std::path::Path>,
    set: &[String],
) -> Result<(Config, String, String), Error> {
    match path {
        Some(c) => {
            let (config, text) = Config::load_with_overrides(c, set)?;
            Ok((config, text, c.display().to_string()))
        }
        None => {
            let name = rhyloc::bundled::RECIPE_CONFIG_NAME;
            eprintln!("rhyloc: no --config: training the bundled recipe ({name})");
            rhyloc::bundled::config(name, set)
        }
    }
}

/// The bar curve's summary after a run: when each part of the bar was first met, and the
/// policy kept as the latest that passed it all.
fn print_bar_summary(out_dir: &std::path::Path) -> Result<(), Error> {
    let curve = out_dir.join(rhyloc::bar::CURVE_FILE);
    if !curve.exists() {
        return Ok(());
    }
    let rows: Vec<rhyloc::bar::BarRow> = rhyloc::files::read_csv(&curve, "cannot read")?;
    for (name, row) in rhyloc::bar::first_met(&rows) {
        let when = row.map_or("not met".to_string(), |r| {
            format!(
                "first met at {:.1} min ({} env steps)",
                r.wall_s / 60.0,
                r.env_steps
            )
        });
        eprintln!("rhyloc: bar {name:8} {when}");
    }
    let kept = out_dir.join(rhyloc::bar::BAR_POLICY_ROW_FILE);
    if kept.exists() {
        let r = rhyloc::bar::read_kept_row(&kept)?;
        eprintln!(
            "rhyloc: bar policy {} (iteration {}, {:.1} min, {} env steps): the latest that passed the full bar",
            out_dir.join(rhyloc::bar::BAR_POLICY_FILE).display(),
            r.iteration,
            r.wall_s / 60.0,
            r.env_steps
        );
    } else {
        eprintln!("rhyloc: bar policy: none yet (no measurement passed the full bar)");
    }
    Ok(())
}

/// For `--continue`: the iterations of the run in `last` if it has reached `total`, `None`
/// if it should resume; refused if it was trained on another config than `config` (with
/// `seed` applied), iteration counts aside.
fn continued(
    config: &Config,
    seed: Option<u64>,
    last: &std::path::Path,
    total: usize,
) -> Result<Option<usize>, Error> {
    let ck = rhyloc::ppo::checkpoint::Checkpoint::load(last)?;
    let mut want = config.clone();
    if let Some(s) = seed {
        want.env.seed = s;
    }
    let mut have = ck.config.clone();
    want.ppo.iterations = 0;
    have.ppo.iterations = 0;
    if want != have {
        return Err(Error::invalid(
            "--continue",
            format!(
                "{} holds a run of another configuration; give another --out or remove it",
                last.display()
            ),
        ));
    }
    Ok((ck.state.iteration >= total).then_some(ck.state.iteration))
}
