//! `rhyloc bench`: how fast this machine runs rhyloc's parts.
//!
//! Simulator figures are taken on the scripted trot (feet making and breaking contact, as
//! in training), not on a standing robot whose contacts rapier can recycle: standing is
//! reported too, as `physics_step_us_stand`, and is cheaper.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use rand::{Rng, SeedableRng};

use crate::Error;
use crate::config::{Config, SimConfig, TerrainKind};
use crate::env::vec_env::VecEnv;
use crate::robot::RobotModel;
use crate::scenario::{Gait, SAMPLE_PERIOD_S, gait_targets};
use crate::sim::{Sim, Terrain, parallel};

/// Repetitions whose median is reported.
pub const REPEATS: usize = 15;
/// Physics steps per timed repetition of the one-robot figure (1 s of simulated time).
pub const STEPS_PER_REPEAT: usize = 2000;
/// Robots in the throughput figures.
pub const THROUGHPUT_ROBOTS: usize = 32;
/// Simulated seconds per robot in one throughput repetition.
pub const THROUGHPUT_SECONDS: f64 = 0.25;
/// Repetitions of the throughput figures (median reported).
pub const THROUGHPUT_REPEATS: usize = 15;

#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Median wall time of one physics step (µs): one robot trotting on flat ground, one
    /// thread, dt 0.5 ms.
    pub physics_step_us: f64,
    /// The same for a robot standing still.
    pub physics_step_us_stand: f64,
    /// The trot with thighs and shanks colliding with the ground too
    /// (`sim.leg_ground_collision`), as primitives.
    pub physics_step_us_legs_collide: f64,
    /// The same with every collision shape but the feet a convex hull (what a mesh
    /// collides as): each primitive's tessellation, 16 segments around, as a hull.
    pub physics_step_us_legs_collide_hulls: f64,
    /// Physics steps per second of `robots` trotting robots on one thread.
    pub physics_steps_per_s_one_core: f64,
    /// The same robots over `threads` pinned workers (by default one per core).
    pub physics_steps_per_s_all_cores: f64,
    /// Median over alternating repetitions of all_cores / one_core.
    pub parallel_speedup: f64,
    /// Workers of the parallel figures (`--threads`; by default the cores available).
    pub threads: usize,
    pub robots: usize,
    pub solver_iterations: usize,
    /// Policy steps per second over all cores: `rhy_inc` with the paper's full configuration
    /// (Table I randomisation, noise, latency, pushes, half on hills), uniform random
    /// actions, auto-reset, `env_count` environments.
    pub env_steps_per_s: f64,
    /// Share of the environments' time spent outside the physics (observation, noise,
    /// reward, rhythm, action, pushes, resets).
    pub env_non_physics_fraction: f64,
    pub env_count: usize,
    /// One PPO update at the paper's size: 32768 samples (1024 × 32), 4 minibatches of
    /// 8192, 5 epochs, actor 60-256-256-16 and critic 60-256-256-1, all cores (median of 3).
    pub ppo_update_s: f64,
    /// Actor mean (normaliser + MLP) for one observation, one thread (median of 2000).
    pub policy_infer_us: f64,
    /// One video frame of `eval --video` (render + encode; not the physics), one thread,
    /// the scripted trot on hills (median of [`VIDEO_FRAMES`]): H.264 at 640 × 360 (ms).
    pub video_frame_ms_mp4: f64,
    /// The same as a GIF frame at 480 × 270 (ms).
    pub video_frame_ms_gif: f64,
}

/// Frames of each video figure (median reported).
pub const VIDEO_FRAMES: usize = 100;

/// Median ms to render and encode one frame of a robot trotting on hills, as `eval
/// --video` does, for each format (MP4, GIF). The files go to the temporary folder and
/// are removed.
pub fn video_frame_ms(model: &RobotModel, cfg: &SimConfig) -> Result<(f64, f64), crate::Error> {
    use crate::video::{Renderer, encode::VideoWriter, frame_period, scene};
    let (steps, frame_s) = frame_period(SAMPLE_PERIOD_S);
    let per_sample = (SAMPLE_PERIOD_S / cfg.dt_s).round() as usize;
    let figure = |ext: &str| -> Result<f64, crate::Error> {
        let path = std::env::temp_dir().join(format!("rhyloc-bench-{}.{ext}", std::process::id()));
        let terrain = Terrain::new(TerrainKind::Hills, &cfg.terrain, 0);
        let mut sim = Sim::new(model, cfg, terrain.clone());
        let mut out = VideoWriter::create(&path, frame_s)?;
        let mut r = Renderer::new(model, terrain, out.size());
        let mut times = Vec::with_capacity(VIDEO_FRAMES);
        for k in 0..VIDEO_FRAMES {
            for _ in 0..steps {
                sim.set_q_target(&gait_targets(model, Gait::Trot, sim.time_s(), &sim.state()));
                sim.step_n(per_sample);
            }
            let st = sim.state();
            let caption = scene::caption(k as f64 * frame_s, [1.0, 0.0, 0.0], &st);
            let t = Instant::now();
            let rgb = r.frame(&st, frame_s, &caption)?;
            out.push(rgb)?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        out.finish()?;
        std::fs::remove_file(&path).ok();
        Ok(median(times))
    };
    Ok((figure("mp4")?, figure("gif")?))
}

/// Median seconds of one PPO update at the paper's size, and median µs of one inference of
/// the deployed policy ([`crate::policy::Policy::act`]) for `model`.
pub fn ppo_figures(model: &RobotModel, threads: usize) -> (f64, f64) {
    use crate::nn::{Activation, Adam};
    use crate::ppo::{ActorCritic, PpoConfig, Rollout, update};
    let cfg = PpoConfig::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut ac = ActorCritic::new(60, 16, &cfg.hidden, Activation::Elu, 1.0, &mut rng);
    let mut buf = Rollout::new(32, 1024, 60, 16);
    let mut r = || rng.random_range(-1.0f32..1.0);
    for v in buf
        .obs
        .iter_mut()
        .chain(buf.actions.iter_mut())
        .chain(buf.means.iter_mut())
    {
        *v = r();
    }
    for i in 0..buf.len() {
        buf.values[i] = r();
        buf.returns[i] = r();
        buf.advantages[i] = r();
        buf.log_probs[i] = -20.0 + r();
    }
    buf.collect_std = vec![1.0; 16];
    let mut opt = Adam::new(cfg.learning_rate as f32, &ac.param_sizes());
    let pool = parallel::pinned_pool(threads);
    let par = faer::Par::rayon(pool.current_num_threads());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let times = (0..3)
        .map(|_| {
            let t = Instant::now();
            pool.install(|| update(&mut ac, &mut opt, &buf, &cfg, None, &mut rng, par));
            t.elapsed().as_secs_f64()
        })
        .collect();
    let update_s = median(times);
    let config = Config::default();
    let spec = crate::runtime::spec::RuntimeSpec::new(&config, model);
    let policy = ac.policy(&spec, &config, 0, 0);
    let mut s = crate::policy::ActScratch::default();
    let obs: Vec<f32> = (0..60).map(|k| (k as f32 * 0.37).sin()).collect();
    for _ in 0..200 {
        policy.act(&obs, &mut s);
    }
    let infer = (0..2000)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(policy.act(std::hint::black_box(&obs), &mut s));
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    (update_s, median(infer))
}

/// Environments in the `env_steps_per_s` figure.
pub const ENV_COUNT: usize = 256;
/// Policy steps per timed repetition of the environment figure, and repetitions.
pub const ENV_STEPS_PER_REPEAT: usize = 50;
pub const ENV_REPEATS: usize = 5;

/// Environment throughput and the non-physics share of its time (medians over repeats).
pub fn env_steps(model: &RobotModel, cfg: &Config) -> (f64, f64) {
    let mut env = VecEnv::new(cfg, model);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut actions = vec![0.0f32; env.num_envs() * env.act_dim()];
    let mut run = |env: &mut VecEnv, steps: usize| {
        env.take_timing();
        let t = Instant::now();
        for _ in 0..steps {
            actions
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..=1.0));
            env.step(&actions);
        }
        let rate = (steps * env.num_envs()) as f64 / t.elapsed().as_secs_f64();
        let timing = env.take_timing();
        let non_physics = 1.0 - timing.physics_ns as f64 / timing.total_ns.max(1) as f64;
        (rate, non_physics)
    };
    run(&mut env, ENV_STEPS_PER_REPEAT / 5);
    let (rates, shares): (Vec<f64>, Vec<f64>) = (0..ENV_REPEATS)
        .map(|_| run(&mut env, ENV_STEPS_PER_REPEAT))
        .unzip();
    (median(rates), median(shares))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn new_sim(model: &RobotModel, cfg: &SimConfig) -> Sim {
    Sim::new(model, cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0))
}

/// Median µs per physics step of one robot following `gait`, after 0.5 s of warm-up.
pub fn physics_step_us(model: &RobotModel, cfg: &SimConfig, gait: Gait) -> f64 {
    let mut sim = new_sim(model, cfg);
    let per_sample = (SAMPLE_PERIOD_S / cfg.dt_s).round() as usize;
    let run = |sim: &mut Sim, steps: usize| {
        for _ in 0..steps / per_sample {
            sim.set_q_target(&gait_targets(model, gait, sim.time_s(), &sim.state()));
            sim.step_n(per_sample);
        }
    };
    run(&mut sim, STEPS_PER_REPEAT / 2);
    let times = (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            run(&mut sim, STEPS_PER_REPEAT);
            t.elapsed().as_secs_f64() * 1e6 / STEPS_PER_REPEAT as f64
        })
        .collect();
    median(times)
}

/// `model` with every collision shape but the feet replaced by the convex hull of its
/// tessellation: the robot as a URDF with collision meshes would give it.
pub fn as_hulls(model: &RobotModel) -> Result<RobotModel, crate::Error> {
    use crate::robot::{Body, Origin, Shape, mesh};
    let hull_of = |b: &mut Body, foot: Option<&crate::robot::Foot>| -> Result<(), crate::Error> {
        for c in &mut b.colliders {
            if crate::viz::scene::is_foot(&c.shape, &c.origin, foot) {
                continue;
            }
            let tris: mesh::Triangles =
                crate::video::shapes::tessellate(&c.shape, &Origin::default())
                    .iter()
                    .map(|t| t.map(|p| [p.x, p.y, p.z]))
                    .collect();
            let hull = mesh::hull(&tris).map_err(|e| Error::invalid("bench", e))?;
            c.shape = Shape::ConvexHull {
                hull: std::sync::Arc::new(hull),
            };
        }
        Ok(())
    };
    let mut m = model.clone();
    hull_of(&mut m.trunk, None)?;
    for leg in &mut m.legs {
        let foot = leg.foot.clone();
        for b in &mut leg.bodies {
            hull_of(b, Some(&foot))?;
        }
    }
    Ok(m)
}

/// Physics steps per second of `robots` trotting robots on one thread and on all cores,
/// measured in alternation (1, all, 1, all, …) so that both see the same machine load;
/// returns the medians and the median of the per-pair ratios. `threads`: the parallel
/// pool's workers (0: one per core).
pub fn throughput(
    model: &RobotModel,
    cfg: &SimConfig,
    robots: usize,
    threads: usize,
) -> (f64, f64, f64) {
    let pools = [parallel::pinned_pool(1), parallel::pinned_pool(threads)];
    let mut sims: Vec<Sim> = (0..robots).map(|_| new_sim(model, cfg)).collect();
    let per_sample = (SAMPLE_PERIOD_S / cfg.dt_s).round() as usize;
    let samples = (THROUGHPUT_SECONDS / SAMPLE_PERIOD_S).round() as usize;
    // One policy step per fork-join, as a vectorised environment does: each world reads
    // its state, sets its targets and runs its physics steps on its worker.
    let run = |pool: &rayon::ThreadPool, sims: &mut [Sim], samples: usize| {
        let t = Instant::now();
        for _ in 0..samples {
            pool.install(|| {
                sims.par_iter_mut().for_each(|s| {
                    s.set_q_target(&gait_targets(model, Gait::Trot, s.time_s(), &s.state()));
                    s.step_n(per_sample);
                })
            });
        }
        (sims.len() * samples * per_sample) as f64 / t.elapsed().as_secs_f64()
    };
    run(&pools[1], &mut sims, samples / 4);
    let (mut one, mut all, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..THROUGHPUT_REPEATS {
        let a = run(&pools[0], &mut sims, samples);
        let b = run(&pools[1], &mut sims, samples);
        one.push(a);
        all.push(b);
        ratio.push(b / a);
    }
    (median(one), median(all), median(ratio))
}

/// All figures, the parallel ones on `threads` workers (0: one per core); `cfg.sim` is
/// used for the simulator figures too.
pub fn run(model: &RobotModel, full: &Config, threads: usize) -> Result<BenchReport, crate::Error> {
    let threads = if threads == 0 {
        parallel::available_cores()
    } else {
        threads
    };
    let cfg = &full.sim;
    let trot_us = physics_step_us(model, cfg, Gait::Trot);
    let stand_us = physics_step_us(model, cfg, Gait::Stand);
    let legs = SimConfig {
        leg_ground_collision: true,
        ..cfg.clone()
    };
    let legs_us = physics_step_us(model, &legs, Gait::Trot);
    let hulls_us = physics_step_us(&as_hulls(model)?, &legs, Gait::Trot);
    let (one, all, speedup) = throughput(model, cfg, THROUGHPUT_ROBOTS, threads);
    let env_cfg = Config {
        env: crate::config::EnvConfig {
            num_envs: ENV_COUNT,
            threads,
            ..full.env.clone()
        },
        ..full.clone()
    };
    let (env_rate, non_physics) = env_steps(model, &env_cfg);
    let (ppo_update_s, policy_infer_us) = ppo_figures(model, threads);
    let (video_frame_ms_mp4, video_frame_ms_gif) = video_frame_ms(model, cfg)?;
    Ok(BenchReport {
        physics_step_us: trot_us,
        physics_step_us_stand: stand_us,
        physics_step_us_legs_collide: legs_us,
        physics_step_us_legs_collide_hulls: hulls_us,
        physics_steps_per_s_one_core: one,
        physics_steps_per_s_all_cores: all,
        parallel_speedup: speedup,
        threads,
        robots: THROUGHPUT_ROBOTS,
        solver_iterations: cfg.solver_iterations,
        env_steps_per_s: env_rate,
        env_non_physics_fraction: non_physics,
        env_count: ENV_COUNT,
        ppo_update_s,
        policy_infer_us,
        video_frame_ms_mp4,
        video_frame_ms_gif,
    })
}

impl crate::report::Report for BenchReport {
    fn text(&self) -> String {
        crate::report::field_lines(self)
    }
}
