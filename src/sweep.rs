//! `rhyloc sweep`: the paper's many-policy experiments (Fig. 3: seeds, and ±30 % noise on
//! the weights of reward terms 6–8; Fig. 4: modes × seeds) as one `rhyloc train` command per
//! line of `DIR/jobs.txt`, so GNU parallel, `xargs -P` or a Slurm array runs them anywhere;
//! [`run_jobs`] runs them here. `DIR/sweep.json` describes every job for `rhyloc eval --sweep`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::action::ActionMode;
use crate::config::{Config, RewardWeights};
use crate::error::Error;
use crate::files::write_atomic;

/// Number of reward terms (paper Sec. III-E) and their names.
use crate::reward::{NUM_TERMS, TERM_NAMES};
/// Seed stream of the weight-noise draws (apart from the trainers' streams).
const NOISE_STREAM: u64 = 1 << 41;

/// What to sweep over.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// The base configuration every job starts from (and its file, for messages).
    pub config: Config,
    pub config_file: PathBuf,
    /// The `--set KEY=VALUE` overrides already in `config`, recorded in the plan.
    pub overrides: Vec<String>,
    pub seeds: Vec<u64>,
    /// Modes to train; empty = the config's own. Each mode gets the paper's c1..c4.
    pub modes: Vec<ActionMode>,
    /// Relative half-width of the uniform noise on the weights of `terms` (0 = none):
    /// w ← w·(1 + U(−noise, noise)).
    pub weight_noise: f64,
    /// 1-based reward terms the noise applies to.
    pub terms: Vec<usize>,
    /// Weight draws per seed and mode (needs noise when above 1).
    pub variants: usize,
    /// Iterations of every job (overrides `ppo.iterations`).
    pub iterations: Option<usize>,
    pub out: PathBuf,
    /// The `rhyloc` executable the job lines call.
    pub bin: String,
    /// The robot profile every job trains on (`--robot`); none = the bundled robot.
    pub robot: Option<PathBuf>,
}

/// One training job of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    pub name: String,
    pub mode: ActionMode,
    pub seed: u64,
    pub variant: usize,
    /// The weight of each noised term (1-based term number as the key).
    pub weights: BTreeMap<String, f64>,
    /// The noise factor 1 + U(−N, N) of each noised term; a scheduled term's curve is
    /// scaled by it.
    #[serde(default)]
    pub factors: BTreeMap<String, f64>,
    pub config: PathBuf,
    pub run: PathBuf,
    /// The job's total iterations: its run is finished when `run/last.safetensors` has
    /// them (0 in a sweep.json written before this field: any checkpoint is final).
    #[serde(default)]
    pub iterations: usize,
    pub command: String,
}

/// A finished job's verdict as `rhyloc eval --sweep` measured it, kept in the job's run
/// folder (`runs/NAME/verdict.json`): with it the run's checkpoints may be deleted (or left
/// on the machine that trained them) and the study still tabulates and continues.
pub const KEPT_VERDICT: &str = "verdict.json";

/// The iterations of the checkpoint whose verdict `run/verdict.json` keeps, if there is
/// such a file; an unreadable one is an error naming it (never a reason to retrain).
pub fn kept_verdict_iteration(run: &Path) -> Result<Option<usize>, Error> {
    let path = run.join(KEPT_VERDICT);
    if !path.exists() {
        return Ok(None);
    }
    let text = crate::files::read_text(&path, "cannot read the kept verdict")?;
    let bad = |msg: String| Error::Config {
        file: path.display().to_string(),
        msg,
    };
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let it = v
        .get("iteration")
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| bad("no `iteration` (a whole number) in the kept verdict".into()))?;
    Ok(Some(it as usize))
}

/// A job whose checkpoint is gone but whose kept verdict is of its full iterations: it is
/// finished and evaluated, and training it again would start it afresh.
pub fn kept_without_checkpoint(job: &Job) -> Result<bool, Error> {
    if job.run.join(crate::run_dir::LAST_CHECKPOINT).exists() {
        return Ok(false);
    }
    Ok(kept_verdict_iteration(&job.run)?.is_some_and(|it| it >= job.iterations))
}

/// `DIR/sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub base_config: PathBuf,
    /// `--set` overrides applied to the base config (none: the file as it is).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<String>,
    pub weight_noise: f64,
    pub terms: Vec<usize>,
    pub jobs: Vec<Job>,
}

/// Parses `A..B` (inclusive, as the shell's `{A..B}`) or `A,B,C`.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, Error> {
    let bad = |m: String| Error::invalid("seeds", m);
    let num = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| bad(format!("{s:?} is not a seed (a non-negative integer)")))
    };
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let (a, b) = (num(a)?, num(b.trim_start_matches('='))?);
        if b < a {
            return Err(bad(format!(
                "empty range {text:?}: the end is below the start"
            )));
        }
        if b - a >= 10_000 {
            return Err(bad(format!("{text:?} is more than 10000 seeds")));
        }
        (a..=b).collect()
    } else {
        text.split(',').map(num).collect::<Result<_, _>>()?
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() != seeds.len() {
        return Err(bad(format!("{text:?} names a seed twice")));
    }
    Ok(seeds)
}

/// Parses `--terms 6,7,8` (1-based term numbers).
pub fn parse_terms(text: &str) -> Result<Vec<usize>, Error> {
    let terms = text
        .split(',')
        .map(|s| match s.trim().parse::<usize>() {
            Ok(t) if (1..=NUM_TERMS).contains(&t) => Ok(t),
            _ => Err(Error::invalid(
                "terms",
                format!("{s:?} is not a reward term number in 1..={NUM_TERMS}"),
            )),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(terms)
}

/// Parses `--modes pos,inc,rhy_pos,rhy_inc`.
pub fn parse_modes(text: &str) -> Result<Vec<ActionMode>, Error> {
    text.split(',')
        .map(|s| {
            ActionMode::from_name(s.trim()).ok_or_else(|| {
                Error::invalid(
                    "modes",
                    format!("{s:?} is not a mode (pos, inc, rhy_pos, rhy_inc)"),
                )
            })
        })
        .collect()
}

/// Quotes `s` for `sh` when it holds anything but plain path characters.
fn shell_quote(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Every job of `spec` with its config, without touching the disk.
pub fn plan(spec: &SweepSpec) -> Result<(Manifest, Vec<Config>), Error> {
    if spec.seeds.is_empty() {
        return Err(Error::invalid("seeds", "no seeds"));
    }
    if !(spec.weight_noise.is_finite() && (0.0..1.0).contains(&spec.weight_noise)) {
        return Err(Error::invalid(
            "weight_noise",
            format!("must be in [0, 1), got {}", spec.weight_noise),
        ));
    }
    if spec.variants == 0 {
        return Err(Error::invalid("variants", "must be at least 1"));
    }
    if spec.variants > 1 && spec.weight_noise == 0.0 {
        return Err(Error::invalid(
            "variants",
            "more than one variant per seed needs `weight_noise` above 0 (they would be identical)",
        ));
    }
    if spec.weight_noise > 0.0 && spec.terms.is_empty() {
        return Err(Error::invalid("terms", "no terms to put the noise on"));
    }
    let modes = if spec.modes.is_empty() {
        vec![spec.config.env.mode]
    } else {
        spec.modes.clone()
    };
    let mut jobs = Vec::new();
    let mut configs = Vec::new();
    // Seed and variant outermost, mode innermost: jobs run in this order, so a study
    // stopped part-way has about as many finished jobs in every mode.
    for &seed in &spec.seeds {
        for variant in 0..spec.variants {
            for &mode in &modes {
                let mut cfg = spec.config.clone();
                if !spec.modes.is_empty() {
                    cfg.env.mode = mode;
                    cfg.reward.c = mode.paper_c();
                }
                cfg.env.seed = seed;
                if let Some(it) = spec.iterations {
                    cfg.ppo.iterations = it;
                }
                let mut name = format!("{}_s{seed}", mode.name());
                let mut weights = BTreeMap::new();
                let mut factors = BTreeMap::new();
                if spec.weight_noise > 0.0 {
                    // The same (seed, variant) draws the same factors in every mode, so the
                    // modes are compared on the same reward variants.
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(NOISE_STREAM + variant as u64);
                    let mut w = cfg.reward.weights.0;
                    for &t in &spec.terms {
                        let f = 1.0 + rng.random_range(-spec.weight_noise..=spec.weight_noise);
                        w[t - 1] *= f;
                        weights.insert(t.to_string(), w[t - 1]);
                        factors.insert(t.to_string(), f);
                        // A term whose weight follows a schedule gets its whole curve
                        // scaled by the same factor (the curve replaces the fixed weight).
                        if let Some(c) = cfg.schedule.reward_weights.get_mut(TERM_NAMES[t - 1]) {
                            c.0.iter_mut().for_each(|p| p[1] *= f);
                        }
                    }
                    cfg.reward.weights = RewardWeights(w);
                    name = format!("{name}_w{variant}");
                }
                let config = spec.out.join("configs").join(format!("{name}.toml"));
                cfg.validate(&config.display().to_string())?;
                let run = spec.out.join("runs").join(&name);
                // `--continue` makes the line safe to run again: an interrupted job
                // resumes from its last checkpoint, a finished one returns at once.
                let mut command = format!(
                    "{} train --config {} --out {} --quiet --continue --eval-every 0",
                    shell_quote(&spec.bin),
                    shell_quote(&config.display().to_string()),
                    shell_quote(&run.display().to_string()),
                );
                if let Some(it) = spec.iterations {
                    let _ = write!(command, " --iterations {it}");
                }
                if let Some(r) = &spec.robot {
                    let _ = write!(
                        command,
                        " --robot {}",
                        shell_quote(&r.display().to_string())
                    );
                }
                jobs.push(Job {
                    name,
                    mode,
                    seed,
                    variant,
                    weights,
                    factors,
                    config,
                    run,
                    iterations: cfg.ppo.iterations,
                    command,
                });
                configs.push(cfg);
            }
        }
    }
    let manifest = Manifest {
        base_config: spec.config_file.clone(),
        overrides: spec.overrides.clone(),
        weight_noise: spec.weight_noise,
        terms: spec.terms.clone(),
        jobs,
    };
    Ok((manifest, configs))
}

/// Plans `spec` and writes `DIR/configs/*.toml`, `DIR/jobs.txt` and `DIR/sweep.json`.
/// A folder that already holds a sweep must hold this one (the job lines' executable may
/// differ), so that running it again continues it rather than mixing two studies.
pub fn write(spec: &SweepSpec) -> Result<Manifest, Error> {
    let (manifest, configs) = plan(spec)?;
    if spec.out.join("sweep.json").exists() {
        let old = read_manifest(&spec.out)?;
        let plain = |m: &Manifest| {
            let mut m = m.clone();
            m.jobs.iter_mut().for_each(|j| j.command.clear());
            m
        };
        if plain(&old) != plain(&manifest) {
            return Err(Error::invalid(
                "out",
                format!(
                    "{} holds another sweep (its sweep.json plans other jobs); give a new folder to start a new one",
                    spec.out.display()
                ),
            ));
        }
    }
    crate::files::create_out_dir(&spec.out.join("configs"))?;
    let sets: String = spec
        .overrides
        .iter()
        .map(|o| format!(" --set {o}"))
        .collect();
    for (job, cfg) in manifest.jobs.iter().zip(&configs) {
        let text = format!(
            "# rhyloc sweep job {} (from {}{sets})\n{}",
            job.name,
            spec.config_file.display(),
            toml::to_string(cfg).map_err(|e| Error::invalid("config", e.to_string()))?
        );
        write_atomic(&job.config, text.as_bytes())?;
    }
    let lines: String = manifest
        .jobs
        .iter()
        .map(|j| format!("{}\n", j.command))
        .collect();
    write_atomic(&spec.out.join("jobs.txt"), lines.as_bytes())?;
    let json = serde_json::to_string_pretty(&manifest).expect("serialisable");
    write_atomic(&spec.out.join("sweep.json"), json.as_bytes())?;
    Ok(manifest)
}

/// Reads `DIR/sweep.json`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, Error> {
    let path = dir.join("sweep.json");
    let text = crate::files::read_text(&path, "cannot read the sweep (run `rhyloc sweep` first)")?;
    serde_json::from_str(&text).map_err(|e| Error::Config {
        file: path.display().to_string(),
        msg: e.to_string(),
    })
}

/// How one job ended under [`run_jobs`].
#[derive(Clone, Debug, Serialize)]
pub struct JobOutcome {
    pub name: String,
    pub ok: bool,
    /// Not run: its checkpoint is gone and its kept verdict is of its full iterations.
    pub kept: bool,
    pub exit_code: Option<i32>,
    pub log: PathBuf,
    pub wall_s: f64,
}

/// The CPUs of the `slot`-th of `slots` concurrent jobs: every `slots`-th allowed CPU, so
/// jobs do not pin their workers onto the same core.
#[cfg(target_os = "linux")]
fn slot_cpus(slot: usize, slots: usize) -> Vec<usize> {
    let all = crate::sim::parallel::allowed_cpus();
    if all.len() < slots {
        return Vec::new();
    }
    all.iter()
        .enumerate()
        .filter(|(i, _)| i % slots == slot)
        .map(|(_, &c)| c)
        .collect()
}

fn spawn(job: &Job, log: &Path, slot: usize, slots: usize) -> Result<Child, Error> {
    // Appended to, so that a job continued after an interruption keeps its first log.
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .map_err(|e| Error::Io {
            path: log.display().to_string(),
            what: "cannot create the job log".into(),
            source: e,
        })?;
    let err_file = file.try_clone().map_err(|e| Error::Io {
        path: log.display().to_string(),
        what: "cannot open the job log".into(),
        source: e,
    })?;
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(&job.command)
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(err_file);
    #[cfg(target_os = "linux")]
    if slots > 1 {
        use std::os::unix::process::CommandExt;
        let cpus = slot_cpus(slot, slots);
        if !cpus.is_empty() {
            // SAFETY: between fork and exec the closure only calls set_affinity, which
            // makes one system call on a cpu_set_t on its stack (no allocation).
            unsafe {
                cmd.pre_exec(move || {
                    crate::sim::parallel::set_affinity(&cpus);
                    Ok(())
                });
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (slot, slots);
    cmd.spawn().map_err(|e| Error::Io {
        path: "sh".into(),
        what: format!("cannot start job {}", job.name),
        source: e,
    })
}

/// Runs the jobs of `manifest`, `parallel` at a time (each on its share of the CPUs), with
/// each job's output in `dir/logs/NAME.log`. Every job runs even if one fails; the outcomes
/// say which did. The job lines continue an interrupted run and return at once for a
/// finished one (`train --continue`), so running a sweep again completes it; a job kept
/// only as its verdict ([`kept_without_checkpoint`]) is not started.
pub fn run_jobs(
    manifest: &Manifest,
    dir: &Path,
    parallel: usize,
    mut on_done: impl FnMut(&JobOutcome, usize, usize),
) -> Result<Vec<JobOutcome>, Error> {
    if parallel == 0 {
        return Err(Error::invalid("-j", "must be at least 1"));
    }
    let logs = dir.join("logs");
    crate::files::create_out_dir(&logs)?;
    let total = manifest.jobs.len();
    let mut pending = manifest.jobs.iter();
    let mut running: Vec<(usize, &Job, Child, PathBuf, std::time::Instant)> = Vec::new();
    let mut outcomes = Vec::new();
    loop {
        while running.len() < parallel {
            let Some(job) = pending.next() else { break };
            if kept_without_checkpoint(job)? {
                outcomes.push(JobOutcome {
                    name: job.name.clone(),
                    ok: true,
                    kept: true,
                    exit_code: None,
                    log: logs.join(format!("{}.log", job.name)),
                    wall_s: 0.0,
                });
                on_done(outcomes.last().expect("just pushed"), outcomes.len(), total);
                continue;
            }
            let used: Vec<usize> = running.iter().map(|r| r.0).collect();
            let slot = (0..parallel).find(|s| !used.contains(s)).unwrap_or(0);
            let log = logs.join(format!("{}.log", job.name));
            let child = spawn(job, &log, slot, parallel)?;
            running.push((slot, job, child, log, std::time::Instant::now()));
        }
        if running.is_empty() {
            break;
        }
        let mut k = 0;
        while k < running.len() {
            let status = running[k].2.try_wait().map_err(|e| Error::Io {
                path: running[k].3.display().to_string(),
                what: format!("cannot wait for job {}", running[k].1.name),
                source: e,
            })?;
            if let Some(status) = status {
                let (_, job, _, log, t0) = running.swap_remove(k);
                let o = JobOutcome {
                    name: job.name.clone(),
                    ok: status.success(),
                    kept: false,
                    exit_code: status.code(),
                    log,
                    wall_s: t0.elapsed().as_secs_f64(),
                };
                outcomes.push(o);
                on_done(outcomes.last().expect("just pushed"), outcomes.len(), total);
            } else {
                k += 1;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    Ok(outcomes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SweepSpec {
        SweepSpec {
            config: Config::default(),
            config_file: "configs/rhy_inc.toml".into(),
            overrides: Vec::new(),
            seeds: vec![0, 1, 2],
            modes: vec![],
            weight_noise: 0.0,
            terms: vec![6, 7, 8],
            variants: 1,
            iterations: Some(50),
            out: "sweeps/x".into(),
            bin: "rhyloc".into(),
            robot: None,
        }
    }

    #[test]
    fn a_noised_sweep_planned_again_in_its_folder_is_the_same_sweep() {
        // The noised weights go through sweep.json and back: the second plan must compare
        // equal to the first bit for bit, or a study could not be continued.
        let dir = std::env::temp_dir().join(format!("rhyloc-sweep-again-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let mut s = spec();
        s.out = dir.clone();
        s.weight_noise = 0.3;
        s.variants = 10;
        s.seeds = vec![0];
        let first = write(&s).unwrap();
        let again = write(&s).unwrap();
        assert_eq!(first, again);
        assert_eq!(read_manifest(&dir).unwrap(), first);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn seeds_parse_as_an_inclusive_range_or_a_list() {
        assert_eq!(parse_seeds("0..9").unwrap(), (0..10).collect::<Vec<_>>());
        assert_eq!(parse_seeds("3,5,8").unwrap(), vec![3, 5, 8]);
        assert_eq!(parse_seeds("4..4").unwrap(), vec![4]);
        for bad in ["9..0", "a..3", "1,1", "-1", ""] {
            let e = parse_seeds(bad).unwrap_err().to_string();
            assert!(e.starts_with("seeds:"), "{bad}: {e}");
        }
    }

    #[test]
    fn one_job_per_mode_seed_and_variant_with_its_own_seed_and_folder() {
        let mut s = spec();
        s.modes = vec![ActionMode::Pos, ActionMode::RhyInc];
        let (m, cfgs) = plan(&s).unwrap();
        assert_eq!(m.jobs.len(), 6);
        // Seed-major, so that every mode has its first seeds done first.
        let names: Vec<&str> = m.jobs.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "pos_s0",
                "rhy_inc_s0",
                "pos_s1",
                "rhy_inc_s1",
                "pos_s2",
                "rhy_inc_s2"
            ]
        );
        assert_eq!(cfgs[0].env.mode, ActionMode::Pos);
        assert_eq!(cfgs[0].reward.c, [0.6, 1.2, 1.2, 7.5]);
        assert_eq!(cfgs[3].env.seed, 1);
        assert_eq!(cfgs[3].env.mode, ActionMode::RhyInc);
        assert_eq!(cfgs[3].ppo.iterations, 50);
        assert_eq!(
            m.jobs[3].command,
            "rhyloc train --config sweeps/x/configs/rhy_inc_s1.toml --out sweeps/x/runs/rhy_inc_s1 --quiet --continue --eval-every 0 --iterations 50"
        );
    }

    #[test]
    fn weight_noise_touches_only_the_named_terms_within_its_range() {
        let mut s = spec();
        s.weight_noise = 0.3;
        s.variants = 4;
        let (m, cfgs) = plan(&s).unwrap();
        assert_eq!(m.jobs.len(), 12);
        let base = RewardWeights::default().0;
        let mut distinct = std::collections::BTreeSet::new();
        for (job, cfg) in m.jobs.iter().zip(&cfgs) {
            let w = cfg.reward.weights.0;
            for t in 0..NUM_TERMS {
                if [5, 6, 7].contains(&t) {
                    let f = w[t] / base[t];
                    assert!(
                        (0.7..=1.3).contains(&f),
                        "{}: term {} × {f}",
                        job.name,
                        t + 1
                    );
                    assert_eq!(job.weights[&(t + 1).to_string()], w[t]);
                } else {
                    assert_eq!(w[t], base[t]);
                }
            }
            distinct.insert(format!("{:?}", &w[5..8]));
        }
        assert_eq!(distinct.len(), 12, "every job draws its own weights");
    }

    #[test]
    fn weight_noise_scales_a_scheduled_terms_curve_by_the_same_factor() {
        let mut s = spec();
        s.weight_noise = 0.3;
        s.variants = 2;
        let curve = crate::schedule::Curve(vec![[0.0, 1.0], [4e6, 1.0], [6e6, 2.0]]);
        s.config
            .schedule
            .reward_weights
            .insert("foot_stance".into(), curve.clone());
        let (m, cfgs) = plan(&s).unwrap();
        for (job, cfg) in m.jobs.iter().zip(&cfgs) {
            let f = job.factors["7"];
            assert!((0.7..=1.3).contains(&f) && f != 1.0, "{}: {f}", job.name);
            let got = &cfg.schedule.reward_weights["foot_stance"].0;
            for (g, p) in got.iter().zip(&curve.0) {
                assert_eq!(g[0], p[0]);
                assert_eq!(g[1], p[1] * f, "{}", job.name);
            }
            // The fixed weight, which the curve replaces, carries the same factor.
            assert_eq!(job.weights["7"], RewardWeights::default().0[6] * f);
        }
    }

    #[test]
    fn bad_sweeps_are_refused_with_the_flag_named() {
        let mut s = spec();
        s.variants = 2;
        assert!(plan(&s).unwrap_err().to_string().starts_with("variants:"));
        let mut s = spec();
        s.weight_noise = 1.5;
        let e = plan(&s).unwrap_err().to_string();
        assert!(e.starts_with("weight_noise:"), "{e}");
        assert!(
            parse_terms("6,16")
                .unwrap_err()
                .to_string()
                .contains("\"16\"")
        );
        assert!(
            parse_modes("pos,trot")
                .unwrap_err()
                .to_string()
                .contains("\"trot\"")
        );
    }

    #[test]
    fn paths_with_spaces_are_quoted_for_the_shell() {
        assert_eq!(shell_quote("runs/a b"), "'runs/a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote("/usr/bin/rhyloc"), "/usr/bin/rhyloc");
    }
}
