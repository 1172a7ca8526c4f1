//! One environment of the paper's MDP (docs/spec.md §4): the simulator plus the rhythm
//! generator, the joint-command layer, observation (latency, noise), reward, commands,
//! pushes, randomisation, termination and time-outs. [`vec_env::VecEnv`] runs many.

pub mod command;
pub mod curriculum;
pub mod mirror;
pub mod noise;
pub mod randomize;
pub mod vec_env;

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Vector;

use crate::action::ActionMode;
use crate::config::{
    CommandConfig, Config, DragConfig, NoiseConfig, PushConfig, RandomizationConfig, TerrainKind,
};
use crate::config::{CurriculumConfig, RewardConfig};
use crate::reward::{self, NUM_TERMS, RewardInput, RewardParams};
use crate::rhythm::Rhythm;
use crate::robot::{NUM_JOINTS, RobotModel};
use crate::runtime::PolicyRuntime;
use crate::runtime::obs::ObsState;
use crate::runtime::spec::RuntimeSpec;
use crate::sim::{RESET_CLEARANCE_M, Sim, Terrain};

/// Everything an environment needs that does not change between steps, shared by all.
#[derive(Clone, Debug)]
pub struct EnvParams {
    pub mode: ActionMode,
    /// What the policy runtime needs (the same contract a deployed policy carries).
    pub spec: RuntimeSpec,
    pub reward: RewardParams,
    pub physics_steps_per_policy_step: usize,
    pub physics_dt_s: f64,
    pub episode_steps: u32,
    pub hills_start_spread_m: f32,
    pub command: CommandConfig,
    /// A new command every this many policy steps of an episode (`env.command.resample_s`);
    /// 0: at resets only.
    pub command_resample_steps: u32,
    pub push: PushConfig,
    pub drag: DragConfig,
    pub randomization: RandomizationConfig,
    pub noise: NoiseConfig,
}

impl EnvParams {
    pub fn new(cfg: &Config, model: &RobotModel) -> Self {
        let e = &cfg.env;
        let substeps = (e.policy_dt_s / cfg.sim.dt_s).round() as usize;
        EnvParams {
            mode: e.mode,
            spec: RuntimeSpec::new(cfg, model),
            reward: reward_params(&cfg.reward, &cfg.curriculum),
            physics_steps_per_policy_step: substeps,
            physics_dt_s: cfg.sim.dt_s,
            episode_steps: (e.episode_s / e.policy_dt_s).round() as u32,
            hills_start_spread_m: e.hills_start_spread_m as f32,
            command: e.command.clone(),
            command_resample_steps: (e.command.resample_s / e.policy_dt_s).round() as u32,
            push: e.push.clone(),
            drag: e.drag.clone(),
            randomization: e.randomization.clone(),
            noise: e.noise.clone(),
        }
    }
}

/// What one policy step produced.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepResult {
    pub reward: f32,
    pub terms: [f32; NUM_TERMS],
    /// The trunk touched the ground: the episode ends, no bootstrapping.
    pub terminated: bool,
    /// The episode reached its length: it ends, but the value should be bootstrapped.
    pub timed_out: bool,
}

/// Time spent in the physics and in everything an environment does (step, reset,
/// observe), in ns, for `rhyloc bench`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepTiming {
    pub physics_ns: u64,
    pub total_ns: u64,
}

/// One environment.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Env {
    #[serde(with = "sim_bytes")]
    sim: Sim,
    rng: ChaCha8Rng,
    /// The rhythm and q̂, advanced by the same code as in deployment.
    runtime: PolicyRuntime,
    prev_action: Vec<f32>,
    command: [f32; 3],
    latency_steps: usize,
    step_in_episode: u32,
    next_push_s: f64,
    episode_start_s: f64,
    pub timing: StepTiming,
    /// The sustained pull under way or next (`env.drag`): kept apart in snapshots
    /// ([`vec_env::VecEnv::snapshot`]), so snapshots from before it still restore.
    #[serde(skip)]
    drag: DragState,
}

/// One sustained pull (`env.drag`): a horizontal force (N, world frame) from `from_s` until
/// `until_s` (simulated time, s).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DragState {
    pub force_world_n: [f32; 2],
    pub from_s: f64,
    pub until_s: f64,
}

impl DragState {
    /// The pull after one that ended at `after_s`: U(gap) later, for U(duration), of
    /// U(force) newtons in a uniformly drawn horizontal direction.
    fn draw(cfg: &DragConfig, after_s: f64, rng: &mut ChaCha8Rng) -> Self {
        let from_s = after_s + uniform(rng, cfg.gap_s);
        let until_s = from_s + uniform(rng, cfg.duration_s);
        let force_n = uniform(rng, cfg.force_n) as f32;
        let heading_rad = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        DragState {
            force_world_n: [force_n * heading_rad.cos(), force_n * heading_rad.sin()],
            from_s,
            until_s,
        }
    }

    /// The force to apply at simulated time `t_s` (zero outside the pull).
    fn force_at(&self, t_s: f64) -> Vector {
        if t_s + 1e-9 >= self.from_s && t_s + 1e-9 < self.until_s {
            Vector::new(self.force_world_n[0], self.force_world_n[1], 0.0)
        } else {
            Vector::ZERO
        }
    }
}

/// U(lo, hi), or lo when the range is empty.
fn uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

impl Env {
    /// Environment `index` of a run seeded with `seed`, on `terrain`.
    pub fn new(
        p: &EnvParams,
        model: &RobotModel,
        cfg: &Config,
        terrain: Terrain,
        seed: u64,
        index: u64,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index);
        let mut env = Env {
            sim: Sim::new(model, &cfg.sim, terrain),
            rng,
            runtime: PolicyRuntime::from_state(Rhythm::default(), p.spec.joints.q_ref),
            prev_action: vec![0.0; p.mode.act_dim()],
            command: [0.0; 3],
            latency_steps: 0,
            step_in_episode: 0,
            next_push_s: 0.0,
            episode_start_s: 0.0,
            timing: StepTiming::default(),
            drag: DragState::default(),
        };
        env.reset(p);
        env
    }

    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// Gives a restored environment its terrain back (snapshots do not carry it).
    pub fn set_terrain(&mut self, terrain: Terrain) {
        self.sim.set_terrain(terrain);
    }

    /// The actuator model (after a restore: snapshots hold only part of it).
    pub fn set_actuator(&mut self, actuator: crate::sim::Actuator) {
        self.sim.set_actuator(actuator);
    }

    pub fn rhythm(&self) -> &Rhythm {
        self.runtime.rhythm()
    }

    /// The policy runtime's state (rhythm and q̂).
    pub fn runtime(&self) -> &PolicyRuntime {
        &self.runtime
    }

    /// Simulated time at which this episode started (s).
    pub fn episode_start_s(&self) -> f64 {
        self.episode_start_s
    }

    pub fn command(&self) -> [f32; 3] {
        self.command
    }

    pub fn set_command(&mut self, command: [f32; 3]) {
        self.command = command;
    }

    pub fn q_target(&self) -> &[f32; NUM_JOINTS] {
        self.runtime.q_hat()
    }

    /// Starts a new episode: Table I draw, pose, heading, command, RG phases.
    pub fn reset(&mut self, p: &EnvParams) {
        let t0 = Instant::now();
        let draw = randomize::Draw::sample(&p.randomization, &mut self.rng);
        draw.apply(&mut self.sim);
        self.latency_steps = (draw.latency_s / p.physics_dt_s).round() as usize;
        let xy = if self.sim.terrain().kind() == TerrainKind::Hills {
            let s = p.hills_start_spread_m;
            Vector::new(
                self.rng.random_range(-s..=s),
                self.rng.random_range(-s..=s),
                0.0,
            )
        } else {
            Vector::ZERO
        };
        let yaw = self
            .rng
            .random_range(-std::f32::consts::PI..std::f32::consts::PI);
        self.sim
            .reset(xy, yaw, &p.spec.joints.q_ref, RESET_CLEARANCE_M);
        self.command = command::sample(&p.command, &mut self.rng);
        self.runtime.reset(&p.spec, &mut self.rng);
        self.prev_action.iter_mut().for_each(|v| *v = 0.0);
        self.step_in_episode = 0;
        self.episode_start_s = self.sim.time_s();
        self.next_push_s = self.episode_start_s + p.push.interval_s;
        if p.drag.enabled {
            self.drag = DragState::draw(&p.drag, self.episode_start_s, &mut self.rng);
        }
        self.timing.total_ns += t0.elapsed().as_nanos() as u64;
    }

    /// The observation the policy sees now: sensors `latency` ago, plus noise.
    pub fn observe(&mut self, p: &EnvParams, out: &mut [f32]) {
        let t0 = Instant::now();
        let mut s = ObsState::from(
            self.sim
                .sensors()
                .delayed(self.latency_steps.saturating_sub(1)),
        );
        noise::add_noise(&mut s, &p.noise, &mut self.rng);
        self.runtime.observe(&p.spec, &self.command, &s, out);
        self.timing.total_ns += t0.elapsed().as_nanos() as u64;
    }

    /// Applies `action`, advances one policy step and scores it with curriculum `k_c`.
    pub fn step(&mut self, p: &EnvParams, action: &[f32], k_c: f32) -> StepResult {
        let t0 = Instant::now();
        let q_hat = self.runtime.apply(&p.spec, action);
        self.sim.set_q_target(q_hat);
        if p.push.enabled && self.sim.time_s() + 1e-9 >= self.next_push_s {
            let s = self.sim.state();
            let lateral = s.base_rot_world * Vector::Y;
            let lateral = Vector::new(lateral.x, lateral.y, 0.0).normalize_or_zero();
            let f = uniform(&mut self.rng, p.push.force_n);
            let sign = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
            self.sim
                .push(lateral * (sign * f) as f32, p.push.duration_s);
            self.next_push_s += p.push.interval_s;
        }
        if p.drag.enabled {
            self.step_drag(p);
        }
        let t1 = Instant::now();
        self.sim.step_n(p.physics_steps_per_policy_step);
        let t2 = Instant::now();
        let s = self.sim.state();
        let abs_tau = self.sim.take_mean_abs_torque();
        let g = s.gravity_body;
        let roll = (-g.y).atan2(-g.z);
        let pitch = g.x.clamp(-1.0, 1.0).asin();
        let rhythm = self.runtime.rhythm();
        let rg_stance = rhythm.stance_all();
        let input = RewardInput {
            command: self.command,
            lin_vel_body: s.base_lin_vel_body,
            ang_vel_body: s.base_ang_vel_body,
            roll_pitch: [roll, pitch],
            foot_vel_world: s.foot_vel_world,
            foot_height_m: s.foot_height_m,
            stance: if p.mode.has_rg() {
                rg_stance
            } else {
                s.foot_contact
            },
            contact: s.foot_contact,
            rg_freq_hz: p.mode.has_rg().then_some(rhythm.freq_hz),
            q_rad: s.q_rad,
            q_ref_rad: p.spec.joints.q_ref,
            abs_tau_nm: abs_tau,
            qd_rad_s: s.qd_rad_s,
            action,
            prev_action: &self.prev_action,
        };
        let terms = reward::terms(&p.reward, &input, k_c);
        self.prev_action.copy_from_slice(action);
        self.step_in_episode += 1;
        let terminated = s.trunk_contact;
        let timed_out = !terminated && self.step_in_episode >= p.episode_steps;
        let every = p.command_resample_steps;
        if every > 0 && self.step_in_episode.is_multiple_of(every) && !terminated && !timed_out {
            // Scored on the old command; the next observation shows the new one.
            self.command = command::sample(&p.command, &mut self.rng);
        }
        let t3 = Instant::now();
        self.timing.physics_ns += (t2 - t1).as_nanos() as u64;
        self.timing.total_ns += (t3 - t0).as_nanos() as u64;
        StepResult {
            reward: terms.iter().sum(),
            terms,
            terminated,
            timed_out,
        }
    }

    /// Sets this policy step's sustained pull, drawing the next one once the last has ended.
    fn step_drag(&mut self, p: &EnvParams) {
        let t_s = self.sim.time_s();
        if t_s + 1e-9 >= self.drag.until_s {
            self.drag = DragState::draw(&p.drag, self.drag.until_s.max(t_s), &mut self.rng);
        }
        self.sim.set_steady_force(self.drag.force_at(t_s));
    }

    /// The sustained pull under way or next.
    pub fn drag(&self) -> DragState {
        self.drag
    }

    /// Puts a restored environment's pull back ([`Env::drag`] of the one snapshotted).
    pub fn set_drag(&mut self, drag: DragState) {
        self.drag = drag;
    }

    /// Policy steps taken in this episode.
    pub fn episode_steps(&self) -> u32 {
        self.step_in_episode
    }
}

/// The reward's weights and coefficients as the step loop uses them (f32), and which terms the
/// curriculum's k_c scales.
pub fn reward_params(cfg: &RewardConfig, curriculum: &CurriculumConfig) -> RewardParams {
    RewardParams {
        w: cfg.weights.0.map(|v| v as f32),
        c: cfg.c.map(|v| v as f32),
        coef_min: cfg.command_coef_min as f32,
        foot_height_threshold_m: cfg.foot_height_threshold_m as f32,
        scaled_by_k_c: scaled_by_k_c(curriculum),
    }
}

/// The terms k_c multiplies: [`reward::TERMS`]' curriculum terms less `curriculum.exempt`
/// (names checked by the config's validation).
fn scaled_by_k_c(cfg: &CurriculumConfig) -> [bool; NUM_TERMS] {
    let mut scaled = reward::curriculum_terms();
    for (i, name) in reward::TERM_NAMES.iter().enumerate() {
        if cfg.exempt.iter().any(|e| e == name) {
            scaled[i] = false;
        }
    }
    scaled
}

/// Whether environment `index` is on the hills, spreading a `fraction` of all
/// environments evenly over the indices.
pub fn on_hills(index: usize, fraction: f64) -> bool {
    ((index + 1) as f64 * fraction).floor() > (index as f64 * fraction).floor()
}

/// An environment's simulator inside its snapshot: [`Sim::snapshot`] bytes; the terrain is
/// put back by [`Env::set_terrain`].
mod sim_bytes {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::sim::{Sim, Terrain};

    pub fn serialize<S: Serializer>(sim: &Sim, s: S) -> Result<S::Ok, S::Error> {
        sim.snapshot().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Sim, D::Error> {
        let bytes = Vec::<u8>::deserialize(d)?;
        Sim::from_snapshot(&bytes, Terrain::Flat).map_err(serde::de::Error::custom)
    }
}
