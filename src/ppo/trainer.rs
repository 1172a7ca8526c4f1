//! The training loop, CleanRL-style and readable top to bottom: collect → update → log,
//! with checkpoints, tracking errors, resume, Ctrl-C and a NaN guard.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use faer::Par;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::checkpoint::{Checkpoint, TrainState};
use super::tracking::{Tracking, TrackingRow};
use super::{ActorCritic, Rollout, collect, update};
use crate::config::Config;
use crate::env::curriculum::Curriculum;
use crate::env::mirror;
use crate::env::vec_env::VecEnv;
use crate::error::Error;
use crate::files::write_atomic;
use crate::nn::Adam;
use crate::policy::{Policy, RuntimeSpec};
use crate::reward::{NUM_TERMS, TERM_NAMES};
use crate::robot::RobotModel;
use crate::run_dir::{CONFIG_FILE, LAST_CHECKPOINT, METRICS_FILE, POLICY_FILE, TRACKING_FILE};
use crate::sim::parallel;

/// Where a run starts from.
pub enum Start {
    Fresh(Box<Config>),
    /// Continues a checkpoint's run. `overrides` (`--set KEY=VALUE`, as
    /// [`Config::parse_with_overrides`] reads them) change its config from the next
    /// iteration on: a schedule, a coefficient, the task; not what the networks and the
    /// environments are ([`check_resumable`]).
    Resume {
        from: PathBuf,
        overrides: Vec<String>,
    },
    /// A new run of `config` whose networks, normaliser and Adam moments start from a
    /// checkpoint of the same shape (fine-tuning; a curriculum or learning schedule of its
    /// own). Iterations, k_c and the environments start afresh.
    Init {
        config: Box<Config>,
        from: PathBuf,
    },
}

#[derive(Clone, Debug)]
pub struct TrainOptions {
    pub out_dir: PathBuf,
    /// Total iterations of the run (overrides `ppo.iterations`).
    pub iterations: Option<usize>,
    /// Overrides `env.seed` (fresh runs only).
    pub seed: Option<u64>,
    /// Show a progress bar.
    pub progress: bool,
    /// The learning curve's tracking errors of a policy, measured at every checkpoint
    /// (`eval::tracking::evaluate`; injected, so that training does not depend on eval).
    pub evaluate: fn(&Policy, &RobotModel, &rayon::ThreadPool) -> Tracking,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct TrainSummary {
    pub iterations: usize,
    pub checkpoint: PathBuf,
    pub interrupted: bool,
    pub tracking: Tracking,
    pub samples_per_s: f64,
}

/// Set by Ctrl-C: the current iteration finishes, a checkpoint is written, training stops.
static STOP: AtomicBool = AtomicBool::new(false);

/// Seed stream of the trainer's own random numbers (environments use streams 0..N).
const TRAINER_STREAM: u64 = 1 << 40;

fn io_err(path: &Path, what: &str) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.display().to_string();
    let what = what.to_string();
    move |e| Error::Io {
        path,
        what,
        source: e,
    }
}

/// Brings a resumed run's metrics.csv to `header` ([`crate::files::upgrade_csv_header`]),
/// saying so when it had other columns.
fn upgrade_metrics_header(metrics: &Path, header: &str) -> Result<(), Error> {
    if let Some(dropped) = crate::files::upgrade_csv_header(metrics, header)? {
        let dropped = if dropped.is_empty() {
            String::new()
        } else {
            format!("; dropped: {}", dropped.join(", "))
        };
        eprintln!(
            "rhyloc: {} had another rhyloc version's columns: rewritten under this version's \
             header (new columns NaN in earlier rows){dropped}",
            metrics.display()
        );
    }
    Ok(())
}

fn append(path: &Path, header: &str, row: &str) -> Result<(), Error> {
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(io_err(path, "cannot open"))?;
    if new {
        writeln!(f, "{header}").map_err(io_err(path, "cannot write"))?;
    }
    writeln!(f, "{row}").map_err(io_err(path, "cannot write"))
}

/// A new run's networks, optimiser and state from its config (and an optional seed).
fn fresh(mut cfg: Config, seed: Option<u64>) -> (Config, ActorCritic, Adam<f32>, TrainState) {
    if let Some(s) = seed {
        cfg.env.seed = s;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.env.seed);
    rng.set_stream(TRAINER_STREAM);
    let activation = cfg.ppo.activation;
    let mode = cfg.env.mode;
    let mut ac = ActorCritic::new(
        mode.obs_dim(),
        mode.act_dim(),
        &cfg.ppo.hidden,
        activation,
        cfg.ppo.init_std,
        &mut rng,
    );
    if let Some(s) = cfg.ppo.init_std_rg {
        ac.head.log_std[mode.rg_outputs()].fill((s as f32).ln());
    }
    let adam = Adam::new(cfg.ppo.learning_rate as f32, &ac.param_sizes());
    let state = TrainState {
        iteration: 0,
        env_steps: 0,
        wall_s: 0.0,
        k_c: cfg
            .schedule
            .k_c
            .as_ref()
            .map_or(cfg.curriculum.k_c0, |c| c.at(0.0)),
        learning_rate: cfg.ppo.learning_rate as f32,
        adam_t: 0,
        rng_seed: rng.get_seed(),
        rng_stream: rng.get_stream(),
        rng_word_pos: rng.get_word_pos(),
        normalizer_count: 0.0,
        schedule_started: None,
    };
    (cfg, ac, adam, state)
}

/// One config key's value in the config asked for and in the checkpoint's, as text.
type KeyPair = (&'static str, String, String);

fn key_pair<T: std::fmt::Debug>(key: &'static str, want: &T, got: &T) -> KeyPair {
    (key, format!("{want:?}"), format!("{got:?}"))
}

/// The first key whose two values differ.
fn first_difference(keys: Vec<KeyPair>) -> Option<KeyPair> {
    keys.into_iter().find(|(_, want, got)| want != got)
}

/// `--init` needs networks of the shape the new config asks for.
/// `how` says how the run starts from the checkpoint, in the message ("initialised from it").
fn check_same_shape(
    cfg: &Config,
    from: &Config,
    path: &std::path::Path,
    how: &str,
) -> Result<(), Error> {
    let keys = vec![
        key_pair("env.mode", &cfg.env.mode, &from.env.mode),
        key_pair("ppo.hidden", &cfg.ppo.hidden, &from.ppo.hidden),
        key_pair("ppo.activation", &cfg.ppo.activation, &from.ppo.activation),
    ];
    match first_difference(keys) {
        Some((key, want, got)) => Err(Error::Config {
            file: path.display().to_string(),
            msg: format!("{how}: the checkpoint's {key} is {got}, the config asks for {want}"),
        }),
        None => Ok(()),
    }
}

/// The config of checkpoint `path` (`from`) with `--set` overrides applied, refused if an
/// override changes what the checkpoint's networks or environment snapshot are.
fn resumed_config(from: &Config, overrides: &[String], path: &Path) -> Result<Config, Error> {
    let file = path.display().to_string();
    let text = toml::to_string(from).map_err(|e| Error::invalid("config", e.to_string()))?;
    let (cfg, _) = Config::parse_with_overrides(&text, &file, overrides)?;
    check_resumable(&cfg, from, path)?;
    Ok(cfg)
}

/// What a resumed run cannot change: the networks' shape ([`check_same_shape`]), the
/// environments its snapshot holds (their number, seed and physics), and what the actions
/// mean (the policy period, the RG's f_max, the action scales, which are the robot
/// profile's).
fn check_resumable(cfg: &Config, from: &Config, path: &Path) -> Result<(), Error> {
    check_same_shape(cfg, from, path, "resumed with overrides")?;
    let (e, f) = (&cfg.env, &from.env);
    let keys = vec![
        key_pair("env.num_envs", &e.num_envs, &f.num_envs),
        key_pair("env.seed", &e.seed, &f.seed),
        key_pair("sim", &cfg.sim, &from.sim),
        key_pair("env.policy_dt_s", &e.policy_dt_s, &f.policy_dt_s),
        key_pair("env.f_max_hz", &e.f_max_hz, &f.f_max_hz),
        key_pair("env.f_min_hz", &e.f_min_hz, &f.f_min_hz),
        key_pair("env.pos_scale_rad", &e.pos_scale_rad, &f.pos_scale_rad),
        key_pair(
            "env.increment_speed_rad_s",
            &e.increment_speed_rad_s,
            &f.increment_speed_rad_s,
        ),
    ];
    match first_difference(keys) {
        Some((key, want, got)) => Err(Error::Config {
            file: path.display().to_string(),
            msg: format!(
                "a resumed run cannot change {key} (the checkpoint's is {got}, the \
                 override makes it {want}): start a new run, or initialise one from the checkpoint"
            ),
        }),
        None => Ok(()),
    }
}

/// Makes the run folder ready: `checkpoints/`, the metrics and tracking CSVs cut back to
/// `resumed_at` (the resumed iteration) so that a resumed run appends to its own past, and
/// the run's resolved config (after the `--init` note, if any). Returns the two CSV paths.
fn prepare_run_folder(
    out: &Path,
    cfg: &Config,
    init_note: Option<String>,
    resumed_at: Option<usize>,
) -> Result<(PathBuf, PathBuf), Error> {
    crate::files::create_out_dir(&out.join("checkpoints"))?;
    let metrics = out.join(METRICS_FILE);
    let tracking_csv = out.join(TRACKING_FILE);
    if let Some(iteration) = resumed_at {
        crate::files::truncate_csv(&metrics, iteration)?;
        crate::files::truncate_csv(&tracking_csv, iteration)?;
    }
    let config_text = init_note.unwrap_or_default()
        + &toml::to_string(cfg).map_err(|e| Error::invalid("config", e.to_string()))?;
    write_atomic(&out.join(CONFIG_FILE), config_text.as_bytes())?;
    Ok((metrics, tracking_csv))
}

/// The progress bar of a run of `total` iterations at `position`.
fn progress_bar(total: usize, position: usize) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(total as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} it  {msg}  ETA {eta}")
            .expect("valid template"),
    );
    b.set_position(position as u64);
    b
}

/// After iteration `state.iteration`: starts the schedule's clock once term 1's reward
/// reaches `schedule.start_share` of its weight (`share`; the message to print is
/// returned), and sets k_c for the next iteration, the schedule's or the paper's rule.
fn advance_curriculum(
    cfg: &Config,
    state: &mut TrainState,
    curriculum: &mut Curriculum,
    share: f64,
) -> Option<String> {
    let (it, sched) = (state.iteration, &cfg.schedule);
    let mut msg = None;
    if sched.start_share > 0.0 && state.schedule_started.is_none() && share >= sched.start_share {
        state.schedule_started = Some(sched.progress(it, state.env_steps));
        msg = Some(format!(
            "rhyloc: the schedule starts after iteration {it} ({} env steps): forward-velocity \
             reward at {share:.2} of its weight (start_share {})",
            state.env_steps, sched.start_share
        ));
    }
    match &sched.k_c {
        Some(c) => curriculum.k_c = c.at(sched.clock(it, state.env_steps, state.schedule_started)),
        None => curriculum.advance_gated(share, cfg.curriculum.k_c0),
    }
    msg
}

/// Trains; returns when the run's iterations are done, Ctrl-C was pressed, or
/// `after_iteration` (called after every iteration's update with the policy as it stands)
/// returned true, which ends the run there with a checkpoint, as Ctrl-C does.
/// Longer than most functions because it is the training loop, kept in one piece to be
/// read top to bottom as CleanRL's are; setup, the run folder, rollout sums, the
/// curriculum, metrics rows and checkpoints are their own functions.
#[allow(clippy::too_many_lines)]
pub fn train_with(
    start: Start,
    opts: &TrainOptions,
    model: &RobotModel,
    mut after_iteration: impl FnMut(&Policy, &TrainState, &rayon::ThreadPool) -> bool,
) -> Result<TrainSummary, Error> {
    let Begun {
        cfg,
        mut ac,
        mut adam,
        mut state,
        resume_from,
        init_note,
        trained_on,
    } = begin(start, opts.seed)?;
    if let Some((path, spec)) = &trained_on
        && let Some(why) = spec.mismatch(model)
    {
        return Err(Error::invalid(
            "checkpoint",
            format!("{}: {why}", path.display()),
        ));
    }
    let total = opts.iterations.unwrap_or(cfg.ppo.iterations);
    let out = &opts.out_dir;
    let (metrics, tracking_csv) = prepare_run_folder(
        out,
        &cfg,
        init_note,
        resume_from.is_some().then_some(state.iteration),
    )?;

    let mut rng = ChaCha8Rng::from_seed(state.rng_seed);
    rng.set_stream(state.rng_stream);
    rng.set_word_pos(state.rng_word_pos);
    let mut curriculum = Curriculum::new(&cfg.curriculum);
    curriculum.k_c = state.k_c;
    let mut venv = environments(&cfg, model, resume_from.as_deref(), out, state.iteration)?;
    venv.k_c = curriculum.k_c as f32;
    let spec: RuntimeSpec = venv.params().spec.clone();
    let pool = parallel::pinned_pool(cfg.env.threads);
    let par = Par::rayon(pool.current_num_threads());
    let mirrored = cfg.ppo.mirror_loss_coef > 0.0 || cfg.schedule.mirror_loss_coef.is_some();
    let mirror = mirrored.then(|| mirror::left_right(cfg.env.mode));
    let mut buf = Rollout::new(
        cfg.ppo.num_steps,
        venv.num_envs(),
        venv.obs_dim(),
        venv.act_dim(),
    );
    buf.rg_outputs = cfg.env.mode.rg_outputs();
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    STOP.store(false, Ordering::SeqCst);

    let bar = opts.progress.then(|| progress_bar(total, state.iteration));
    let mut events = crate::tensorboard::EventWriter::create(out)?;
    let mut last_tracking = Tracking::default();
    let mut last_ckpt = out.join(LAST_CHECKPOINT);
    let mut samples_per_s = 0.0;
    // The environment snapshot of the latest checkpoint only (they are large).
    let save_envs =
        |venv: &VecEnv, iteration: usize, previous: &mut Option<PathBuf>| -> Result<(), Error> {
            let path = env_snapshot_path(out, iteration);
            write_atomic(&path, &venv.snapshot())?;
            if let Some(p) = previous.take().filter(|p| *p != path) {
                std::fs::remove_file(p).ok();
            }
            *previous = Some(path);
            Ok(())
        };
    let mut previous_envs: Option<PathBuf> = None;
    // A resumed run's metrics.csv is brought to this version's columns before its first row.
    let first_iteration = state.iteration + 1;

    while state.iteration < total {
        let it = state.iteration + 1;
        let now = scheduled(&cfg, &state, &mut venv, &mut adam);
        if let Some(std_max) = now.ppo.action_std_max {
            // The rollout acts with the bound in force (it may have fallen since the update).
            ac.head.bound_std(std_max);
        }
        let t0 = Instant::now();
        let Sums {
            term_sums,
            reward_sum,
            steps,
            ep_ret,
            ep_len,
            episodes,
        } = pool.install(|| gather(&mut venv, &mut ac, &mut buf, &now, &mut rng, par));
        let t1 = Instant::now();
        let stats = pool.install(|| {
            update(
                &mut ac,
                &mut adam,
                &buf,
                &now.ppo,
                mirror.as_ref(),
                &mut rng,
                par,
            )
        });
        let t2 = Instant::now();
        check_finite(it, &stats, &ac, out)?;
        let collect_s = (t1 - t0).as_secs_f64();
        let update_s = (t2 - t1).as_secs_f64();
        state.iteration = it;
        state.env_steps += steps as u64;
        state.wall_s += collect_s + update_s;
        // Term 1's reward per step as a share of its weight: the gates' measure.
        let k1 = crate::reward::FORWARD_VELOCITY;
        let share = term_sums[k1] / steps.max(1) as f64 / now.reward.weights.0[k1];
        if let Some(msg) = advance_curriculum(&cfg, &mut state, &mut curriculum, share) {
            match &bar {
                Some(b) => b.println(msg),
                None => eprintln!("{msg}"),
            }
        }
        venv.k_c = curriculum.k_c as f32;
        state.k_c = curriculum.k_c;
        samples_per_s = steps as f64 / (collect_s + update_s);
        let n = steps.max(1) as f64;
        let mean = |s: f64, k: usize| if k > 0 { s / k as f64 } else { f64::NAN };
        let action_std =
            ac.head.log_std.iter().map(|l| l.exp() as f64).sum::<f64>() / ac.act_dim() as f64;
        let columns = metrics_columns(&IterationFigures {
            state: &state,
            samples_per_s,
            collect_s,
            update_s,
            env_steps_per_iteration: steps as f64,
            reward_per_step: reward_sum / n,
            episodes,
            mean_return: mean(ep_ret, episodes),
            mean_episode_length: mean(ep_len, episodes),
            term_means: term_sums.map(|s| s / n),
            stats: &stats,
            action_std,
            rg: super::rg_outputs::RgOutputStats::of(&buf, cfg.env.mode.rg_outputs()),
            k_c: curriculum.k_c,
            ppo: &now.ppo,
            env: &now.env,
        });
        if it == first_iteration {
            upgrade_metrics_header(&metrics, &csv_header(&columns))?;
        }
        append(&metrics, &csv_header(&columns), &csv_row(&columns))?;
        let mut tb = scalars(&columns);
        let policy = ac.policy(&spec, &cfg, state.iteration, state.env_steps);
        let caller_stop = after_iteration(&policy, &state, &pool);
        let stop = STOP.load(Ordering::SeqCst) || caller_stop;
        if it % cfg.ppo.checkpoint_every == 0 || it == total || stop {
            last_tracking = (opts.evaluate)(&policy, model, &pool);
            let row = TrackingRow::new(it, state.env_steps, state.wall_s, &last_tracking);
            crate::files::append_csv(&tracking_csv, &row)?;
            tb.extend(tracking_scalars(&row));
            save_envs(&venv, it, &mut previous_envs)?;
            let ck = checkpoint(&cfg, &spec, &ac, &adam, &state, &rng);
            last_ckpt = save_checkpoint(&ck, out)?;
        }
        events.scalars(it as i64, &tb)?;
        if let Some(b) = &bar {
            b.set_position(it as u64);
            b.set_message(format!(
                "{samples_per_s:.0} samples/s  reward/step {:.3}  return {:.1}  ep len {:.0}  e_vx {:.3}  e_wz {:.3}",
                reward_sum / n,
                mean(ep_ret, episodes),
                mean(ep_len, episodes),
                last_tracking.e_vx,
                last_tracking.e_wz
            ));
        }
        if stop {
            if let Some(b) = &bar {
                b.abandon_with_message(format!("stopped: checkpoint {}", last_ckpt.display()));
            }
            return Ok(TrainSummary {
                iterations: it,
                checkpoint: last_ckpt,
                interrupted: !caller_stop,
                tracking: last_tracking,
                samples_per_s,
            });
        }
    }
    if let Some(b) = &bar {
        b.finish();
    }
    Ok(TrainSummary {
        iterations: state.iteration,
        checkpoint: last_ckpt,
        interrupted: false,
        tracking: last_tracking,
        samples_per_s,
    })
}

/// The settings of the iteration after `state` ([`Config::at`]): sets the environments'
/// reward weights and, if scheduled, the optimiser's learning rate, and returns the config
/// whose PPO coefficients the iteration uses.
fn scheduled(cfg: &Config, state: &TrainState, venv: &mut VecEnv, adam: &mut Adam<f32>) -> Config {
    if cfg.schedule.is_empty() {
        return cfg.clone();
    }
    let now = cfg.at(cfg
        .schedule
        .clock(state.iteration, state.env_steps, state.schedule_started));
    venv.set_reward_weights(&now.reward.weights);
    venv.set_task(&now.env);
    if cfg.schedule.learning_rate.is_some() {
        adam.lr = now.ppo.learning_rate as f32;
    }
    now
}

/// Sums over one iteration's rollout: reward terms, reward, steps, finished episodes.
#[derive(Default)]
struct Sums {
    term_sums: [f64; NUM_TERMS],
    reward_sum: f64,
    steps: usize,
    ep_ret: f64,
    ep_len: f64,
    episodes: usize,
}

/// Collects one iteration's rollout into `buf` (GAE included) and sums what it saw.
fn gather(
    venv: &mut VecEnv,
    ac: &mut ActorCritic,
    buf: &mut Rollout,
    cfg: &Config,
    rng: &mut ChaCha8Rng,
    par: Par,
) -> Sums {
    let mut s = Sums::default();
    collect(
        venv,
        ac,
        buf,
        cfg.ppo.gamma as f32,
        cfg.ppo.lambda as f32,
        cfg.ppo.reward_scale as f32,
        rng,
        par,
        |env, tr| {
            for r in env.last_results() {
                for (sum, t) in s.term_sums.iter_mut().zip(r.terms) {
                    *sum += t as f64;
                }
            }
            s.reward_sum += tr.iter().map(|t| t.reward as f64).sum::<f64>();
            s.steps += tr.len();
            for e in env.finished() {
                s.ep_ret += e.ret as f64;
                s.ep_len += e.length as f64;
                s.episodes += 1;
            }
        },
    );
    s
}

/// How a run begins: its config, networks, optimiser and counters, and where it resumes
/// from (a resumed run) or what it was initialised from (a note for config.toml).
struct Begun {
    cfg: Config,
    ac: ActorCritic,
    adam: Adam<f32>,
    state: TrainState,
    resume_from: Option<PathBuf>,
    init_note: Option<String>,
    /// A resumed or initialised run's checkpoint (its path and runtime contract), whose
    /// robot the run's must be.
    trained_on: Option<(PathBuf, RuntimeSpec)>,
}

fn begin(start: Start, seed: Option<u64>) -> Result<Begun, Error> {
    Ok(match start {
        Start::Fresh(cfg) => {
            let (cfg, ac, adam, state) = fresh(*cfg, seed);
            Begun {
                cfg,
                ac,
                adam,
                state,
                resume_from: None,
                init_note: None,
                trained_on: None,
            }
        }
        Start::Init { config, from } => {
            let (cfg, _, _, state) = fresh(*config, seed);
            let ck = Checkpoint::load(&from)?;
            check_same_shape(&cfg, &ck.config, &from, "initialised from it")?;
            let mut adam = ck.adam;
            adam.lr = cfg.ppo.learning_rate as f32;
            let init_note = Some(format!(
                "# initialised from {} (iteration {}, {} env steps)\n",
                from.display(),
                ck.state.iteration,
                ck.state.env_steps
            ));
            Begun {
                cfg,
                ac: ck.ac,
                adam,
                state,
                resume_from: None,
                init_note,
                trained_on: Some((from, ck.spec)),
            }
        }
        Start::Resume {
            from: path,
            overrides,
        } => {
            let ck = Checkpoint::load(&path)?;
            let (cfg, init_note) = if overrides.is_empty() {
                (ck.config, None)
            } else {
                let cfg = resumed_config(&ck.config, &overrides, &path)?;
                let note = format!(
                    "# resumed from {} (iteration {}, {} env steps) with the overrides {}\n",
                    path.display(),
                    ck.state.iteration,
                    ck.state.env_steps,
                    overrides.join(", ")
                );
                (cfg, Some(note))
            };
            Begun {
                cfg,
                ac: ck.ac,
                adam: ck.adam,
                state: ck.state,
                resume_from: Some(path.clone()),
                init_note,
                trained_on: Some((path, ck.spec)),
            }
        }
    })
}

/// The run's environments: a fresh run builds them; a resumed one restores the snapshot
/// written with its checkpoint, so it continues exactly as an uninterrupted run would.
fn environments(
    cfg: &Config,
    model: &RobotModel,
    resume_from: Option<&Path>,
    out: &Path,
    iteration: usize,
) -> Result<VecEnv, Error> {
    let resumed = resume_from.is_some();
    let snapshot = resumed
        .then(|| find_env_snapshot(resume_from, out, iteration))
        .flatten();
    match snapshot {
        Some(path) => {
            let bytes = crate::files::read_bytes(&path, "cannot read environment snapshot")?;
            VecEnv::restore(cfg, model, &bytes).map_err(|e| Error::Config {
                file: path.display().to_string(),
                msg: e,
            })
        }
        None => {
            if resumed {
                eprintln!(
                    "rhyloc: no environment snapshot for iteration {iteration} next to the checkpoint: environments start afresh"
                );
            }
            Ok(VecEnv::new(cfg, model))
        }
    }
}

/// The checkpoint of the run as it stands (counters, learning rate and RNG position taken
/// from the optimiser and the generator).
fn checkpoint(
    cfg: &Config,
    spec: &RuntimeSpec,
    ac: &ActorCritic,
    adam: &Adam<f32>,
    state: &TrainState,
    rng: &ChaCha8Rng,
) -> Checkpoint {
    let mut st = state.clone();
    st.rng_seed = rng.get_seed();
    st.rng_stream = rng.get_stream();
    st.rng_word_pos = rng.get_word_pos();
    st.learning_rate = adam.lr;
    st.adam_t = adam.t;
    st.normalizer_count = ac.normalizer.count;
    Checkpoint {
        config: cfg.clone(),
        spec: spec.clone(),
        ac: ac.clone(),
        adam: adam.clone(),
        state: st,
    }
}

/// Writes `checkpoints/iter_N`, `last.safetensors` and the run's policy file; returns the
/// first's path.
fn save_checkpoint(ck: &Checkpoint, out: &Path) -> Result<PathBuf, Error> {
    let path = out
        .join("checkpoints")
        .join(format!("iter_{:06}.safetensors", ck.state.iteration));
    ck.save(&path)?;
    ck.save(&out.join(LAST_CHECKPOINT))?;
    ck.policy().save(&out.join(POLICY_FILE))?;
    Ok(path)
}

/// What one iteration's metrics.csv row reports (columns: [`metrics_columns`]).
struct IterationFigures<'a> {
    state: &'a TrainState,
    samples_per_s: f64,
    collect_s: f64,
    update_s: f64,
    /// Environment steps the rollout collected (environments × steps).
    env_steps_per_iteration: f64,
    reward_per_step: f64,
    episodes: usize,
    mean_return: f64,
    mean_episode_length: f64,
    term_means: [f64; NUM_TERMS],
    stats: &'a crate::ppo::UpdateStats,
    action_std: f64,
    /// The RG outputs over the rollout (NaN without an RG).
    rg: super::rg_outputs::RgOutputStats,
    k_c: f64,
    /// The PPO settings in force (scheduled coefficients included).
    ppo: &'a crate::config::PpoConfig,
    /// The task in force (scheduled command ranges, push force, noise included).
    env: &'a crate::config::EnvConfig,
}

/// How a metrics.csv column is written.
#[derive(Clone, Copy)]
enum Fmt {
    Int,
    Fixed(usize),
    Sci,
}

/// One metrics.csv column: its name, its TensorBoard group, its value and format.
struct Column {
    name: String,
    group: &'static str,
    value: f64,
    fmt: Fmt,
}

/// metrics.csv's columns in order, declared once: the CSV header, the CSV row and the
/// TensorBoard scalars (`group/name`) all come from this list.
fn metrics_columns(f: &IterationFigures) -> Vec<Column> {
    let st = f.state;
    let col = |name: &str, group, value: f64, fmt| Column {
        name: name.into(),
        group,
        value,
        fmt,
    };
    let mut c = vec![
        col("iteration", "", st.iteration as f64, Fmt::Int),
        col("env_steps", "perf", st.env_steps as f64, Fmt::Int),
        col("wall_s", "perf", st.wall_s, Fmt::Fixed(3)),
        col("samples_per_s", "perf", f.samples_per_s, Fmt::Fixed(1)),
        col("collect_s", "perf", f.collect_s, Fmt::Fixed(4)),
        col("update_s", "perf", f.update_s, Fmt::Fixed(4)),
        col(
            "collect_env_steps_per_s",
            "perf",
            f.env_steps_per_iteration / f.collect_s,
            Fmt::Fixed(1),
        ),
        col("mean_reward", "train", f.reward_per_step, Fmt::Fixed(6)),
        col("episodes", "train", f.episodes as f64, Fmt::Int),
        col("mean_return", "train", f.mean_return, Fmt::Fixed(4)),
        col(
            "mean_episode_length",
            "train",
            f.mean_episode_length,
            Fmt::Fixed(2),
        ),
    ];
    for (t, m) in TERM_NAMES.iter().zip(f.term_means) {
        c.push(col(&format!("reward_{t}"), "reward", m, Fmt::Fixed(6)));
    }
    let s = f.stats;
    for (name, v) in [
        ("policy_loss", s.policy_loss),
        ("value_loss", s.value_loss),
        ("entropy", s.entropy),
        ("kl", s.kl),
        ("clip_fraction", s.clip_fraction),
        ("grad_norm", s.grad_norm),
        ("learning_rate", s.learning_rate),
        ("action_std", f.action_std),
        ("k_c", f.k_c),
        ("mirror_loss", s.mirror_loss),
        ("rg_bounds_loss", s.rg_bounds_loss),
        ("smoothness_loss", s.smoothness_loss),
        ("entropy_coef", f.ppo.entropy_coef),
        ("mirror_loss_coef", f.ppo.mirror_loss_coef),
    ] {
        c.push(col(name, "ppo", v, Fmt::Sci));
    }
    for (name, v) in [
        ("rg_out_mean", f.rg.mean),
        ("rg_out_std", f.rg.std),
        ("rg_bound_share", f.rg.bound_share),
        ("rg_mean_bound_share", f.rg.mean_bound_share),
        ("rg_mean_high_share", f.rg.mean_high_share),
    ] {
        c.push(col(name, "rg", v, Fmt::Fixed(4)));
    }
    let e = f.env;
    for (name, v) in [
        ("command_vx_max", e.command.vx[1]),
        ("command_vy_max", e.command.vy[1]),
        ("command_wz_max", e.command.wz[1]),
        ("push_force_max_n", e.push.force_n[1]),
        ("noise_qd", e.noise.qd),
    ] {
        c.push(col(name, "task", v, Fmt::Fixed(4)));
    }
    c
}

/// The learning curve's figures as TensorBoard scalars.
fn tracking_scalars(r: &TrackingRow) -> Vec<(String, f64)> {
    [
        ("e_vx", r.e_vx),
        ("e_wz", r.e_wz),
        ("falls", r.falls as f64),
    ]
    .map(|(k, v)| (format!("tracking/{k}"), v))
    .to_vec()
}

fn csv_header(c: &[Column]) -> String {
    c.iter()
        .map(|c| c.name.as_str())
        .collect::<Vec<_>>()
        .join(",")
}

fn csv_row(c: &[Column]) -> String {
    c.iter()
        .map(|c| match c.fmt {
            Fmt::Int => format!("{}", c.value as u64),
            Fmt::Fixed(d) => format!("{:.d$}", c.value),
            Fmt::Sci => format!("{:.6e}", c.value),
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// The columns as TensorBoard scalars (the iteration is the event's step).
fn scalars(c: &[Column]) -> Vec<(String, f64)> {
    c.iter()
        .filter(|c| !c.group.is_empty())
        .map(|c| (format!("{}/{}", c.group, c.name), c.value))
        .collect()
}

fn nan_error(iteration: usize, what: &str, out: &Path) -> Error {
    Error::invalid(
        format!("iteration {iteration}"),
        format!(
            "{what} is not finite; training stopped, the last good checkpoint is {} (if any)",
            out.join(LAST_CHECKPOINT).display()
        ),
    )
}

/// Where the environment snapshot of `iteration` is written.
pub fn env_snapshot_path(out: &Path, iteration: usize) -> PathBuf {
    out.join("checkpoints")
        .join(format!("envs_{iteration:06}.bin"))
}

/// The environment snapshot of `iteration`: next to the checkpoint, in its run folder's
/// `checkpoints/`, or in the output folder's.
fn find_env_snapshot(checkpoint: Option<&Path>, out: &Path, iteration: usize) -> Option<PathBuf> {
    let name = format!("envs_{iteration:06}.bin");
    let mut candidates = Vec::new();
    if let Some(dir) = checkpoint.and_then(Path::parent) {
        candidates.push(dir.join(&name));
        candidates.push(dir.join("checkpoints").join(&name));
    }
    candidates.push(env_snapshot_path(out, iteration));
    candidates.into_iter().find(|p| p.exists())
}

/// The NaN guard: a non-finite loss or parameter stops training before anything is saved.
pub fn check_finite(
    iteration: usize,
    stats: &super::UpdateStats,
    ac: &ActorCritic,
    out: &Path,
) -> Result<(), Error> {
    for (name, v) in [
        ("policy_loss", stats.policy_loss),
        ("value_loss", stats.value_loss),
        ("kl", stats.kl),
        ("entropy", stats.entropy),
    ] {
        if !v.is_finite() {
            return Err(nan_error(iteration, name, out));
        }
    }
    if ac.params().iter().any(|b| b.iter().any(|v| !v.is_finite())) {
        return Err(nan_error(iteration, "a network parameter", out));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::Activation;
    use rand::SeedableRng;

    #[test]
    fn init_std_rg_sets_only_the_rg_outputs_and_only_with_the_rg() {
        let mut cfg = Config::default();
        cfg.ppo.hidden = vec![8];
        cfg.ppo.init_std = 0.8;
        cfg.ppo.init_std_rg = Some(0.25);
        let (_, ac, _, _) = fresh(cfg.clone(), None);
        let std: Vec<f32> = ac.head.log_std.iter().map(|l| l.exp()).collect();
        assert_eq!(std.len(), 16);
        assert!(std[..4].iter().all(|s| (s - 0.25).abs() < 1e-6), "{std:?}");
        assert!(std[4..].iter().all(|s| (s - 0.8).abs() < 1e-6), "{std:?}");
        cfg.env.mode = crate::action::ActionMode::Inc;
        let (_, ac, _, _) = fresh(cfg, None);
        assert_eq!(ac.head.log_std.len(), 12);
        assert!(ac.head.log_std.iter().all(|l| (l.exp() - 0.8).abs() < 1e-6));
    }

    #[test]
    fn the_nan_guard_names_the_iteration_and_the_quantity() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut ac = ActorCritic::new(3, 2, &[4], Activation::Elu, 1.0, &mut rng);
        let out = Path::new("runs/x");
        let ok = crate::ppo::UpdateStats::default();
        check_finite(5, &ok, &ac, out).unwrap();
        let bad = crate::ppo::UpdateStats {
            value_loss: f64::NAN,
            ..ok
        };
        let e = check_finite(12, &bad, &ac, out).unwrap_err().to_string();
        assert!(
            e.starts_with("iteration 12: value_loss is not finite"),
            "{e}"
        );
        assert!(e.contains("runs/x/last.safetensors"), "{e}");
        ac.critic.layers[0].w[1] = f32::INFINITY;
        let e = check_finite(3, &ok, &ac, out).unwrap_err().to_string();
        assert!(
            e.starts_with("iteration 3: a network parameter is not finite"),
            "{e}"
        );
    }
}
