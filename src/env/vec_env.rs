//! N environments stepped in parallel with auto-reset (docs/spec.md §4).
//!
//! Each environment has its own random stream (the run's seed, stream = its index) and is
//! stepped by one thread at a time, so a run is the same for any thread count.

use rayon::prelude::*;

use super::{DragState, Env, EnvParams, StepResult, StepTiming, on_hills};
use crate::config::{Config, TerrainKind};
use crate::reward::NUM_TERMS;
use crate::robot::RobotModel;
use crate::sim::{Terrain, parallel};

/// An episode that ended during the last step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Episode {
    pub env: usize,
    pub ret: f32,
    pub length: u32,
    pub timed_out: bool,
    /// Σ of each reward term over the episode.
    pub terms: [f32; NUM_TERMS],
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Slot {
    env: Env,
    ret: f32,
    terms: [f32; NUM_TERMS],
    last: StepResult,
    finished: Option<Episode>,
}

pub struct VecEnv {
    params: EnvParams,
    slots: Vec<Slot>,
    pool: rayon::ThreadPool,
    obs_dim: usize,
    act_dim: usize,
    /// Observations of all environments, row-major N × obs_dim (after auto-reset).
    obs: Vec<f32>,
    /// Curriculum factor applied to reward terms 4–15.
    pub k_c: f32,
}

impl VecEnv {
    pub fn new(cfg: &Config, model: &RobotModel) -> Self {
        let params = EnvParams::new(cfg, model);
        let n = cfg.env.num_envs;
        let hills = Terrain::new(TerrainKind::Hills, &cfg.sim.terrain, cfg.env.seed);
        let flat = Terrain::Flat;
        let pool = parallel::pinned_pool(cfg.env.threads);
        let slots: Vec<Slot> = pool.install(|| {
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let terrain = if on_hills(i, cfg.env.hills_fraction) {
                        hills.clone()
                    } else {
                        flat.clone()
                    };
                    Slot {
                        env: Env::new(&params, model, cfg, terrain, cfg.env.seed, i as u64),
                        ret: 0.0,
                        terms: [0.0; NUM_TERMS],
                        last: StepResult::default(),
                        finished: None,
                    }
                })
                .collect()
        });
        let (obs_dim, act_dim) = (params.mode.obs_dim(), params.mode.act_dim());
        let mut v = VecEnv {
            params,
            slots,
            pool,
            obs_dim,
            act_dim,
            obs: vec![0.0; n * obs_dim],
            k_c: cfg.curriculum.k_c0 as f32,
        };
        v.observe_all();
        v
    }

    fn observe_all(&mut self) {
        let p = &self.params;
        let dim = self.obs_dim;
        let slots = &mut self.slots;
        let obs = &mut self.obs;
        self.pool.install(|| {
            slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(dim))
                .for_each(|(s, o)| s.env.observe(p, o));
        });
    }

    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    pub fn params(&self) -> &EnvParams {
        &self.params
    }

    /// The reward weights of every environment's next steps (a schedule's).
    pub fn set_reward_weights(&mut self, w: &crate::config::RewardWeights) {
        self.params.reward.w = w.0.map(|v| v as f32);
    }

    /// The task of every environment's next episodes and steps (a schedule's): command
    /// ranges, pushes and observation noise.
    pub fn set_task(&mut self, env: &crate::config::EnvConfig) {
        self.params.command = env.command.clone();
        self.params.push = env.push.clone();
        self.params.drag = env.drag.clone();
        self.params.noise = env.noise.clone();
    }

    /// Current observations, N × obs_dim.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    pub fn env(&self, i: usize) -> &Env {
        &self.slots[i].env
    }

    /// Steps every environment with its row of `actions` (N × act_dim); environments whose
    /// episode ended are reset and observed afresh. Returns the step results.
    pub fn step(&mut self, actions: &[f32]) -> Vec<StepResult> {
        assert_eq!(
            actions.len(),
            self.slots.len() * self.act_dim,
            "actions: N × act_dim"
        );
        let p = &self.params;
        let (od, ad, k_c) = (self.obs_dim, self.act_dim, self.k_c);
        let slots = &mut self.slots;
        let obs = &mut self.obs;
        self.pool.install(|| {
            slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(od))
                .zip(actions.par_chunks(ad))
                .enumerate()
                .for_each(|(i, ((s, o), a))| {
                    let r = s.env.step(p, a, k_c);
                    s.ret += r.reward;
                    for (acc, t) in s.terms.iter_mut().zip(r.terms) {
                        *acc += t;
                    }
                    s.finished = None;
                    if r.terminated || r.timed_out {
                        s.finished = Some(Episode {
                            env: i,
                            ret: s.ret,
                            length: s.env.episode_steps(),
                            timed_out: r.timed_out,
                            terms: s.terms,
                        });
                        s.ret = 0.0;
                        s.terms = [0.0; NUM_TERMS];
                        s.env.reset(p);
                    }
                    s.last = r;
                    s.env.observe(p, o);
                });
        });
        self.slots.iter().map(|s| s.last).collect()
    }

    /// The step results of the last step, one per environment.
    pub fn last_results(&self) -> impl Iterator<Item = &StepResult> {
        self.slots.iter().map(|s| &s.last)
    }

    /// Episodes that ended in the last step.
    pub fn finished(&self) -> impl Iterator<Item = &Episode> {
        self.slots.iter().filter_map(|s| s.finished.as_ref())
    }

    /// The complete state of every environment (bincode): with the same configuration,
    /// [`VecEnv::restore`] continues exactly where this left off. The environments, their
    /// observations and k_c come first, each environment's sustained pull after them (a
    /// later addition: snapshots that end before it restore with no pull under way).
    pub fn snapshot(&self) -> Vec<u8> {
        let mut bytes = bincode::serialize(&(&self.slots, &self.obs, self.k_c))
            .expect("environments serialise");
        let drags: Vec<DragState> = self.slots.iter().map(|s| s.env.drag()).collect();
        bincode::serialize_into(&mut bytes, &drags).expect("pulls serialise");
        bytes
    }

    /// Rebuilds environments from [`VecEnv::snapshot`] bytes taken under `cfg`.
    pub fn restore(cfg: &Config, model: &RobotModel, bytes: &[u8]) -> Result<Self, String> {
        let mut reader = std::io::Cursor::new(bytes);
        let (mut slots, obs, k_c): (Vec<Slot>, Vec<f32>, f32) =
            bincode::deserialize_from(&mut reader).map_err(|e| e.to_string())?;
        let drags: Vec<DragState> = if (reader.position() as usize) < bytes.len() {
            bincode::deserialize_from(&mut reader).map_err(|e| e.to_string())?
        } else {
            vec![DragState::default(); slots.len()]
        };
        if drags.len() != slots.len() {
            return Err(format!(
                "the snapshot holds {} environments but {} pulls",
                slots.len(),
                drags.len()
            ));
        }
        let params = EnvParams::new(cfg, model);
        let n = cfg.env.num_envs;
        let (obs_dim, act_dim) = (params.mode.obs_dim(), params.mode.act_dim());
        if slots.len() != n || obs.len() != n * obs_dim {
            return Err(format!(
                "the snapshot holds {} environments with {} observation values, the config {} with {}",
                slots.len(),
                obs.len(),
                n,
                n * obs_dim
            ));
        }
        let hills = Terrain::new(TerrainKind::Hills, &cfg.sim.terrain, cfg.env.seed);
        let actuator = crate::sim::Actuator::from_config(&cfg.sim);
        for (i, (s, d)) in slots.iter_mut().zip(drags).enumerate() {
            s.env.set_terrain(if on_hills(i, cfg.env.hills_fraction) {
                hills.clone()
            } else {
                Terrain::Flat
            });
            s.env.set_actuator(actuator);
            s.env.set_drag(d);
        }
        Ok(VecEnv {
            params,
            slots,
            pool: parallel::pinned_pool(cfg.env.threads),
            obs_dim,
            act_dim,
            obs,
            k_c,
        })
    }

    /// Sum of all environments' step timing, and resets it.
    pub fn take_timing(&mut self) -> StepTiming {
        let mut t = StepTiming::default();
        for s in &mut self.slots {
            t.physics_ns += s.env.timing.physics_ns;
            t.total_ns += s.env.timing.total_ns;
            s.env.timing = StepTiming::default();
        }
        t
    }
}
