//! Scripted runs of the simulator without a policy: what `rhyloc sim` shows and what the
//! simulator tests assert (stand, scripted trot, a lateral push, a drop).

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::{SimConfig, TerrainKind};
use crate::error::Error;
use crate::robot::{JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS, RobotModel};
use crate::sim::{RESET_CLEARANCE_M, RobotState, Sim, Terrain};

/// Joint targets to follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Gait {
    /// Hold q_ref.
    Stand,
    /// Hold q_ref with an outer posture loop at the sampling rate: q̂ = q_ref + K (q_ref − q),
    /// K = [`BALANCE_POSTURE_GAIN`], which stiffens the stance (1 + K)-fold without changing
    /// the PD gains. A pure pose hold (`Stand`) at Kp = 78 topples under a 50 N, 0.2 s push.
    Balance,
    /// Diagonal legs in phase, pairs in anti-phase: sinusoidal hip swing and knee lift.
    Trot,
}

impl std::str::FromStr for Gait {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::settings::from_name("gait", s)
    }
}

/// Gain of the `Balance` posture loop.
pub const BALANCE_POSTURE_GAIN: f32 = 3.0;
/// Scripted trot: step frequency (Hz); its hip swing and knee lift are the robot
/// profile's (`[gait]`).
pub const TROT_FREQ_HZ: f32 = 2.5;
/// Time at which `push_newtons` starts (s) and how long it lasts (s), docs/spec.md §3.
pub const PUSH_START_S: f64 = 1.0;
pub const PUSH_DURATION_S: f64 = 0.2;
/// State is sampled at the policy rate (s).
pub const SAMPLE_PERIOD_S: f64 = 0.01;

/// What to run.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub terrain: TerrainKind,
    pub gait: Gait,
    pub seconds: f64,
    /// Lateral (+y, world) force at [`PUSH_START_S`] for [`PUSH_DURATION_S`]; 0 = none.
    pub push_newtons: f64,
    /// Start with the lowest foot this far above the ground (m).
    pub drop_height_m: f64,
    pub seed: u64,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            terrain: TerrainKind::Flat,
            gait: Gait::Stand,
            seconds: 10.0,
            push_newtons: 0.0,
            drop_height_m: 0.0,
            seed: 0,
        }
    }
}

impl Scenario {
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.seconds.is_finite() && self.seconds > 0.0 && self.seconds <= 3600.0) {
            return Err(Error::invalid(
                "seconds",
                format!("must be in (0, 3600], got {}", self.seconds),
            ));
        }
        if !(self.push_newtons.is_finite() && self.push_newtons.abs() <= 1000.0) {
            return Err(Error::invalid(
                "push_newtons",
                format!("must be in [-1000, 1000], got {}", self.push_newtons),
            ));
        }
        if !(self.drop_height_m.is_finite() && (0.0..=5.0).contains(&self.drop_height_m)) {
            return Err(Error::invalid(
                "drop_height_m",
                format!("must be in [0, 5] m, got {}", self.drop_height_m),
            ));
        }
        Ok(())
    }
}

/// What happened.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub terrain: TerrainKind,
    pub gait: Gait,
    /// The trunk touched the ground at some sample.
    pub fell: bool,
    pub base_height_final_m: f32,
    pub base_height_min_m: f32,
    pub max_tilt_rad: f32,
    /// Mean forward speed over the run: the base's world-x travel from the reset pose (which
    /// faces +x) to the end, over `sim_seconds` (m/s).
    pub forward_speed_mean_m_s: f32,
    pub sim_seconds: f64,
    /// Wall-clock physics throughput of this run (steps per second, one thread).
    pub physics_steps_per_s: f64,
}

/// Joint targets of `gait` at time `t_s` for the robot in state `s`.
pub fn gait_targets(model: &RobotModel, gait: Gait, t_s: f64, s: &RobotState) -> [f32; NUM_JOINTS] {
    let mut q = model.q_ref_rad().map(|v| v as f32);
    let g = &model.profile.gait;
    let (hip_amplitude_rad, knee_lift_rad) =
        (g.trot_hip_amplitude_rad as f32, g.trot_knee_lift_rad as f32);
    if gait == Gait::Balance {
        let q0 = q;
        for j in 0..NUM_JOINTS {
            q[j] += BALANCE_POSTURE_GAIN * (q0[j] - s.q_rad[j]);
        }
    }
    if gait == Gait::Trot {
        let phase = std::f32::consts::TAU * TROT_FREQ_HZ * t_s as f32;
        for leg in 0..NUM_LEGS {
            // FR and RL in phase, FL and RR half a cycle later.
            let offset = if leg == 0 || leg == 3 {
                0.0
            } else {
                std::f32::consts::PI
            };
            let psi = phase + offset;
            // ψ ∈ [0, π) swing: knee lifts, hip swings forward; [π, 2π) stance: hip back.
            let j = leg * JOINTS_PER_LEG;
            q[j + 1] -= hip_amplitude_rad * psi.cos();
            q[j + 2] += knee_lift_rad * psi.sin().max(0.0);
        }
    }
    q
}

/// Runs `sc` on `model` and reports.
pub fn run(model: &RobotModel, cfg: &SimConfig, sc: &Scenario) -> Result<Report, Error> {
    sc.validate()?;
    let terrain = Terrain::new(sc.terrain, &cfg.terrain, sc.seed);
    let mut sim = Sim::new(model, cfg, terrain);
    let q0 = model.q_ref_rad().map(|v| v as f32);
    sim.reset(
        rapier3d::math::Vector::ZERO,
        0.0,
        &q0,
        RESET_CLEARANCE_M.max(sc.drop_height_m as f32),
    );
    let x_start_m = sim.state().base_pos_world_m.x;
    let steps_per_sample = ((SAMPLE_PERIOD_S / cfg.dt_s).round() as usize).max(1);
    let samples = (sc.seconds / (steps_per_sample as f64 * cfg.dt_s)).round() as usize;
    let mut fell = false;
    let mut min_h = f32::MAX;
    let mut max_tilt = 0.0f32;
    let mut pushed = false;
    let started = Instant::now();
    for _ in 0..samples {
        if !pushed && sc.push_newtons != 0.0 && sim.time_s() >= PUSH_START_S {
            sim.push(
                rapier3d::math::Vector::new(0.0, sc.push_newtons as f32, 0.0),
                PUSH_DURATION_S,
            );
            pushed = true;
        }
        let s = sim.state();
        sim.set_q_target(&gait_targets(model, sc.gait, sim.time_s(), &s));
        sim.step_n(steps_per_sample);
        let s = sim.state();
        fell |= s.trunk_contact;
        min_h = min_h.min(s.base_height_m);
        max_tilt = max_tilt.max(s.tilt_rad());
    }
    let wall = started.elapsed().as_secs_f64();
    let s = sim.state();
    Ok(Report {
        terrain: sc.terrain,
        gait: sc.gait,
        fell,
        base_height_final_m: s.base_height_m,
        base_height_min_m: min_h,
        max_tilt_rad: max_tilt,
        forward_speed_mean_m_s: (s.base_pos_world_m.x - x_start_m) / sim.time_s() as f32,
        sim_seconds: sim.time_s(),
        physics_steps_per_s: (samples * steps_per_sample) as f64 / wall.max(1e-9),
    })
}

impl crate::report::Report for Report {
    fn text(&self) -> String {
        crate::report::field_lines(self)
    }
}
