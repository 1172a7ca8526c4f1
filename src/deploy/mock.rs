//! The mock Mini Cheetah: the rapier robot at the physics rate behind the [`Driver`] trait,
//! with the motor PD inside the "motor", encoder and IMU noise, IMU bias, sensor latency and
//! injectable faults, in a world ([`MockWorld`]: terrain, friction, a rope's drag) of its
//! own. Ground truth is available through [`GroundTruth`] for scoring and logging.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::driver::{Driver, DriverFault, GroundTruth, ImuSample, MotorCommand, SensorFrame};
use crate::config::{SimConfig, TerrainKind};
use crate::error::Error;
use crate::robot::{NUM_JOINTS, RobotModel};
use crate::sim::{self, GRAVITY_M_S2, MotorGains, RobotState, Sim, Terrain, Vector};

/// Slack (s) on the drag's start and end times against the physics clock, whose steps are
/// `n · dt` rounded: a rope set to start at 2 s starts on the step at 2 s.
const DRAG_TIME_EPS_S: f64 = 1e-9;

/// Sensor imperfections of the mock (uniform noise of ± these amplitudes, fixed biases drawn
/// once per run within ± the bias amplitudes).
#[derive(Clone, Debug, PartialEq)]
pub struct MockSensors {
    pub q_noise_rad: f64,
    pub qd_noise_rad_s: f64,
    pub gyro_noise_rad_s: f64,
    pub gyro_bias_rad_s: f64,
    pub accel_noise_m_s2: f64,
    pub accel_bias_m_s2: f64,
    /// Orientation noise as a small random rotation (rad per axis).
    pub orientation_noise_rad: f64,
    /// Latency drawn once per run (Table I: 16–28 ms).
    pub latency_ms: [f64; 2],
}

impl Default for MockSensors {
    fn default() -> Self {
        MockSensors {
            q_noise_rad: 0.002,
            qd_noise_rad_s: 0.1,
            gyro_noise_rad_s: 0.02,
            gyro_bias_rad_s: 0.01,
            accel_noise_m_s2: 0.1,
            accel_bias_m_s2: 0.05,
            orientation_noise_rad: 0.002,
            latency_ms: [16.0, 28.0],
        }
    }
}

impl MockSensors {
    /// Perfect sensors: no noise, no bias, a fixed latency (ms).
    pub fn perfect(latency_ms: f64) -> Self {
        MockSensors {
            q_noise_rad: 0.0,
            qd_noise_rad_s: 0.0,
            gyro_noise_rad_s: 0.0,
            gyro_bias_rad_s: 0.0,
            accel_noise_m_s2: 0.0,
            accel_bias_m_s2: 0.0,
            orientation_noise_rad: 0.0,
            latency_ms: [latency_ms; 2],
        }
    }
}

/// A fault to inject (`--fault`, `--random-faults`), each from `at_s` for `for_s` (s of
/// driver time; `f64::INFINITY` for the rest of the run).
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// Each frame loses its IMU sample with this probability.
    ImuDrop {
        probability: f64,
        at_s: f64,
        for_s: f64,
    },
    /// Joint `joint`'s encoder repeats the value it had when the fault began (q̇ reads 0).
    EncoderStuck { joint: usize, at_s: f64, for_s: f64 },
    /// Frames arrive `extra_ms` later than usual.
    LatencySpike {
        extra_ms: f64,
        at_s: f64,
        for_s: f64,
    },
    /// Frames carry NaN for joint `joint`'s angle and the IMU's rates (a corrupt message).
    NanFrame { joint: usize, at_s: f64, for_s: f64 },
    /// Motor `joint` stops answering: its commands are not applied (it goes limp) and the
    /// driver reports the missing reply on every read.
    MotorSilent { joint: usize, at_s: f64, for_s: f64 },
}

/// The fault kinds, as `--fault` and the soak report name them.
pub const FAULT_KINDS: [&str; 5] = [
    "imu-drop",
    "encoder-stuck",
    "latency-spike",
    "nan-frame",
    "motor-silent",
];

impl Fault {
    /// Its kind, one of [`FAULT_KINDS`].
    pub fn kind(&self) -> &'static str {
        FAULT_KINDS[match self {
            Fault::ImuDrop { .. } => 0,
            Fault::EncoderStuck { .. } => 1,
            Fault::LatencySpike { .. } => 2,
            Fault::NanFrame { .. } => 3,
            Fault::MotorSilent { .. } => 4,
        }]
    }

    /// When it begins and how long it lasts (s).
    pub fn window_s(&self) -> (f64, f64) {
        match *self {
            Fault::ImuDrop { at_s, for_s, .. }
            | Fault::EncoderStuck { at_s, for_s, .. }
            | Fault::LatencySpike { at_s, for_s, .. }
            | Fault::NanFrame { at_s, for_s, .. }
            | Fault::MotorSilent { at_s, for_s, .. } => (at_s, for_s),
        }
    }

    /// Whether it is on at driver time `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        let (at, len) = self.window_s();
        t_s >= at && t_s < at + len
    }
}

/// A sustained force on the base (world frame), like the paper's rope test (Fig. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    pub force_world_n: [f64; 2],
    pub from_s: f64,
    pub to_s: f64,
}

/// The mock robot's world: everything about a deploy run that is not the loop's.
#[derive(Clone, Debug, PartialEq)]
pub struct MockWorld {
    pub terrain: TerrainKind,
    /// Ground friction, instead of the training config's.
    pub friction: Option<f64>,
    pub drag: Option<Drag>,
    pub faults: Vec<Fault>,
    pub sensors: MockSensors,
    /// Seeds the terrain, the latency draw, biases and noise.
    pub seed: u64,
}

impl MockWorld {
    /// Flat ground, the training config's friction, no drag or faults, the default sensors.
    pub fn flat(seed: u64) -> Self {
        MockWorld {
            terrain: TerrainKind::Flat,
            friction: None,
            drag: None,
            faults: Vec::new(),
            sensors: MockSensors::default(),
            seed,
        }
    }
}

/// What the simulator saw at one physics step (the mock's sensor history).
#[derive(Clone, Copy, Debug)]
struct Sample {
    t_s: f64,
    /// What perfect sensors read (body velocities, gravity, q, q̇).
    truth: sim::SensorFrame,
    rot: sim::Rotation,
    lin_vel_world: Vector,
}

pub struct MockDriver {
    sim: Sim,
    sensors: MockSensors,
    faults: Vec<Fault>,
    drag: Option<Drag>,
    rng: ChaCha8Rng,
    latency_s: f64,
    gyro_bias: Vector,
    accel_bias: Vector,
    history: VecDeque<Sample>,
    /// Physics steps over which the accelerometer averages (one control period).
    accel_window: usize,
    /// The standing pose a re-arm puts the robot in (rad).
    q_stand: [f32; NUM_JOINTS],
    /// Each stuck encoder's frozen reading, while its fault lasts.
    stuck: [Option<f32>; NUM_JOINTS],
    truth: RobotState,
}

impl MockDriver {
    /// The robot `model` standing at the origin of `world`, simulated with `sim_cfg` (a
    /// policy's training config).
    pub fn standing(
        model: &RobotModel,
        sim_cfg: &SimConfig,
        world: MockWorld,
    ) -> Result<Self, Error> {
        let mut sim_cfg = sim_cfg.clone();
        if let Some(mu) = world.friction {
            sim_cfg.friction = mu;
        }
        sim_cfg.validate("command line")?;
        let terrain = Terrain::new(world.terrain, &sim_cfg.terrain, world.seed);
        let mut sim = Sim::new(model, &sim_cfg, terrain);
        let q_ref = model.q_ref_rad().map(|v| v as f32);
        sim.reset(Vector::ZERO, 0.0, &q_ref, sim::RESET_CLEARANCE_M);
        Ok(MockDriver::new(sim, world))
    }

    /// The mock around `sim` as it is now; a re-arm stands the robot in its joint targets
    /// of now.
    pub fn new(sim: Sim, world: MockWorld) -> Self {
        let MockWorld {
            sensors,
            faults,
            drag,
            seed,
            ..
        } = world;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [lo, hi] = sensors.latency_ms;
        let latency_s = if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        } * 1e-3;
        let mut bias = |a: f64| {
            let mut c = || {
                if a > 0.0 {
                    rng.random_range(-a..=a) as f32
                } else {
                    0.0
                }
            };
            Vector::new(c(), c(), c())
        };
        let gyro_bias = bias(sensors.gyro_bias_rad_s);
        let accel_bias = bias(sensors.accel_bias_m_s2);
        let truth = sim.state();
        let q_stand = *sim.q_target();
        let mut m = MockDriver {
            sim,
            sensors,
            faults,
            drag,
            rng,
            latency_s,
            gyro_bias,
            accel_bias,
            history: VecDeque::new(),
            accel_window: 20,
            q_stand,
            stuck: [None; NUM_JOINTS],
            truth,
        };
        m.record();
        m
    }

    fn record(&mut self) {
        let s = self.sim.state();
        self.history.push_back(Sample {
            t_s: s.time_s,
            truth: sim::SensorFrame {
                base_lin_vel_body: s.base_lin_vel_body,
                base_ang_vel_body: s.base_ang_vel_body,
                gravity_body: s.gravity_body,
                q_rad: s.q_rad,
                qd_rad_s: s.qd_rad_s,
            },
            rot: s.base_rot_world,
            lin_vel_world: s.base_lin_vel_world,
        });
        self.truth = s;
        // Enough for the longest latency plus a spike plus the accelerometer window.
        while self.history.len() > 1200 {
            self.history.pop_front();
        }
    }

    fn current_latency_s(&self, now: f64) -> f64 {
        let extra_ms: f64 = self
            .faults
            .iter()
            .map(|f| match *f {
                Fault::LatencySpike { extra_ms, .. } if f.active(now) => extra_ms,
                _ => 0.0,
            })
            .sum();
        self.latency_s + extra_ms * 1e-3
    }

    /// Whether motor `j` is not answering at driver time `t_s`.
    fn motor_silent(&self, j: usize, t_s: f64) -> bool {
        self.faults
            .iter()
            .any(|f| matches!(*f, Fault::MotorSilent { joint, .. } if joint == j) && f.active(t_s))
    }

    /// The first motor not answering at `t_s`.
    fn silent_motor(&self, t_s: f64) -> Option<usize> {
        (0..NUM_JOINTS).find(|&j| self.motor_silent(j, t_s))
    }

    fn noise(&mut self, a: f64) -> f32 {
        if a > 0.0 {
            self.rng.random_range(-a..=a) as f32
        } else {
            0.0
        }
    }
}

impl Driver for MockDriver {
    fn now_s(&self) -> f64 {
        self.sim.time_s()
    }

    fn read(&mut self) -> Result<Option<SensorFrame>, DriverFault> {
        let now = self.now_s();
        if let Some(j) = self.silent_motor(now) {
            return Err(DriverFault(format!(
                "motor {} does not answer",
                crate::runtime::spec::joint_names()[j]
            )));
        }
        let want = now - self.current_latency_s(now);
        // The newest sample at least `latency` old; before the run the robot stood as it
        // started, so early reads get the first sample.
        let k = self
            .history
            .iter()
            .rposition(|s| s.t_s <= want + 1e-9)
            .unwrap_or(0);
        let s = self.history[k];
        let mut q = s.truth.q_rad;
        let mut qd = s.truth.qd_rad_s;
        let sn = self.sensors.clone();
        for j in 0..NUM_JOINTS {
            q[j] += self.noise(sn.q_noise_rad);
            qd[j] += self.noise(sn.qd_noise_rad_s);
        }
        let faults = self.faults.clone();
        let mut imu_lost = false;
        let mut corrupt = false;
        let mut stuck_now = [false; NUM_JOINTS];
        for f in faults.iter().filter(|f| f.active(s.t_s)) {
            match *f {
                Fault::ImuDrop { probability, .. } => {
                    imu_lost |= self.rng.random_bool(probability.clamp(0.0, 1.0));
                }
                Fault::EncoderStuck { joint, .. } => {
                    q[joint] = *self.stuck[joint].get_or_insert(q[joint]);
                    qd[joint] = 0.0;
                    stuck_now[joint] = true;
                }
                Fault::NanFrame { joint, .. } => {
                    q[joint] = f32::NAN;
                    corrupt = true;
                }
                _ => {}
            }
        }
        for (j, v) in self.stuck.iter_mut().enumerate() {
            if !stuck_now[j] {
                *v = None;
            }
        }
        let imu = (!imu_lost).then(|| {
            let before = self.history[k.saturating_sub(self.accel_window)];
            let dt = (s.t_s - before.t_s).max(1e-9) as f32;
            let a_world = (s.lin_vel_world - before.lin_vel_world) / dt;
            let specific = s.rot.inverse() * (a_world + Vector::new(0.0, 0.0, GRAVITY_M_S2 as f32));
            let (ab, gb) = (self.accel_bias, self.gyro_bias);
            let mut n3 = |a: f64| Vector::new(self.noise(a), self.noise(a), self.noise(a));
            let accel = specific + ab + n3(sn.accel_noise_m_s2);
            let mut gyro = s.truth.base_ang_vel_body + gb + n3(sn.gyro_noise_rad_s);
            if corrupt {
                gyro = Vector::splat(f32::NAN);
            }
            let tilt = n3(sn.orientation_noise_rad);
            let rot = s.rot * sim::Rotation::from_scaled_axis(tilt);
            ImuSample {
                quat_wxyz: [rot.w, rot.x, rot.y, rot.z],
                gyro_rad_s: gyro.to_array(),
                accel_m_s2: accel.to_array(),
                stamp_s: s.t_s,
            }
        });
        Ok(Some(SensorFrame {
            stamp_s: s.t_s,
            q_rad: q,
            qd_rad_s: qd,
            imu,
        }))
    }

    fn write(&mut self, cmd: &[MotorCommand; NUM_JOINTS]) -> Result<(), DriverFault> {
        if cmd.iter().any(|c| {
            ![c.q_des, c.qd_des, c.kp, c.kd, c.tau_ff]
                .iter()
                .all(|v| v.is_finite())
        }) {
            return Err(DriverFault("motor command is not finite".into()));
        }
        let now = self.now_s();
        let mut gains = cmd.map(|c| MotorGains {
            q_des: c.q_des,
            qd_des: c.qd_des,
            kp: c.kp,
            kd: c.kd,
            tau_ff: c.tau_ff,
        });
        for (j, g) in gains.iter_mut().enumerate() {
            if self.motor_silent(j, now) {
                // A motor that does not answer takes no command: no torque.
                (g.kp, g.kd, g.tau_ff) = (0.0, 0.0, 0.0);
            }
        }
        self.sim.set_motor_commands(&gains);
        Ok(())
    }

    fn rearm(&mut self) -> Result<(), DriverFault> {
        // The operator sets the robot back on its feet where it lies, facing its heading.
        let s = self.sim.state();
        let heading = s.base_rot_world * Vector::X;
        let yaw = heading.y.atan2(heading.x);
        let q_ref = self.q_stand;
        self.sim
            .reset(s.base_pos_world_m, yaw, &q_ref, sim::RESET_CLEARANCE_M);
        self.record();
        Ok(())
    }

    fn ground_truth(&self) -> Option<&dyn GroundTruth> {
        Some(self)
    }

    fn advance(&mut self, dt_s: f64) -> Result<(), DriverFault> {
        let steps = (dt_s / self.sim.dt_s()).round() as usize;
        self.accel_window = steps.max(1);
        for _ in 0..steps {
            if let Some(d) = self.drag {
                // The rope pulls through the simulator's steady force, the one training's
                // pulls use, leaving the push slot to pushes.
                let t = self.sim.time_s() + DRAG_TIME_EPS_S;
                let f = if (d.from_s..d.to_s).contains(&t) {
                    Vector::new(d.force_world_n[0] as f32, d.force_world_n[1] as f32, 0.0)
                } else {
                    Vector::ZERO
                };
                self.sim.set_steady_force(f);
            }
            self.sim.step();
            self.record();
        }
        Ok(())
    }
}

impl GroundTruth for MockDriver {
    fn state(&self) -> RobotState {
        self.truth
    }

    fn sensed_at(&self, stamp_s: f64) -> Option<sim::SensorFrame> {
        self.history
            .iter()
            .rev()
            .find(|s| (s.t_s - stamp_s).abs() < 1e-9)
            .map(|s| s.truth)
    }

    fn latency_s(&self) -> f64 {
        self.latency_s
    }
}
