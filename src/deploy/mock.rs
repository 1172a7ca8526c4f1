//! The mock Mini Cheetah: the rapier robot at the physics rate behind the [`Driver`] trait,
//! with the motor PD inside the "motor", encoder and IMU noise, IMU bias, sensor latency and
//! injectable faults. Ground truth stays available for the log and the summary.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::driver::{Driver, DriverFault, ImuSample, MotorCommand, SensorFrame};
use crate::robot::NUM_JOINTS;
use crate::sim::{GRAVITY_M_S2, RobotState, Sim, Vector};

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
    /// Latency drawn once per run (SPEC/Table I: 16–28 ms).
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

/// A fault to inject (`--fault`).
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// Each frame loses its IMU sample with this probability.
    ImuDrop { probability: f64 },
    /// From `at_s` on, joint `joint`'s encoder repeats its last value (q̇ reads 0).
    EncoderStuck { joint: usize, at_s: f64 },
    /// From `at_s` for `for_s`, frames arrive `extra_ms` later than usual.
    LatencySpike {
        extra_ms: f64,
        at_s: f64,
        for_s: f64,
    },
}

/// A sustained force on the base (world frame), like the paper's rope test (Fig. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    pub force_world_n: [f64; 2],
    pub from_s: f64,
    pub to_s: f64,
}

/// What the simulator saw at one physics step (the mock's sensor history).
#[derive(Clone, Copy, Debug)]
struct Sample {
    t_s: f64,
    q: [f32; NUM_JOINTS],
    qd: [f32; NUM_JOINTS],
    rot: crate::sim::Rotation,
    gyro_body: Vector,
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
    stuck: Option<(usize, f32)>,
    drag_started: bool,
    truth: RobotState,
}

impl MockDriver {
    pub fn new(
        sim: Sim,
        sensors: MockSensors,
        faults: Vec<Fault>,
        drag: Option<Drag>,
        seed: u64,
    ) -> Self {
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
            stuck: None,
            drag_started: false,
            truth,
        };
        m.record();
        m
    }

    /// The simulator's true state now (for logging and scoring, never for control).
    pub fn truth(&self) -> &RobotState {
        &self.truth
    }

    pub fn latency_s(&self) -> f64 {
        self.latency_s
    }

    fn record(&mut self) {
        let s = self.sim.state();
        self.history.push_back(Sample {
            t_s: s.time_s,
            q: s.q_rad,
            qd: s.qd_rad_s,
            rot: s.base_rot_world,
            gyro_body: s.base_ang_vel_body,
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
                Fault::LatencySpike {
                    extra_ms,
                    at_s,
                    for_s,
                } if now >= at_s && now < at_s + for_s => extra_ms,
                _ => 0.0,
            })
            .sum();
        self.latency_s + extra_ms * 1e-3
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
        let want = now - self.current_latency_s(now);
        // The newest sample at least `latency` old.
        let Some(k) = self.history.iter().rposition(|s| s.t_s <= want + 1e-9) else {
            return Ok(None);
        };
        let s = self.history[k];
        let mut q = s.q;
        let mut qd = s.qd;
        let sn = self.sensors.clone();
        for j in 0..NUM_JOINTS {
            q[j] += self.noise(sn.q_noise_rad);
            qd[j] += self.noise(sn.qd_noise_rad_s);
        }
        let faults = self.faults.clone();
        let mut imu_lost = false;
        for f in &faults {
            match *f {
                Fault::ImuDrop { probability } => {
                    imu_lost |= self.rng.random_bool(probability.clamp(0.0, 1.0));
                }
                Fault::EncoderStuck { joint, at_s } if s.t_s >= at_s => {
                    let v = *self.stuck.get_or_insert((joint, q[joint]));
                    q[v.0] = v.1;
                    qd[v.0] = 0.0;
                }
                _ => {}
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
            let gyro = s.gyro_body + gb + n3(sn.gyro_noise_rad_s);
            let tilt = n3(sn.orientation_noise_rad);
            let rot = s.rot * crate::sim::Rotation::from_scaled_axis(tilt);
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
        self.sim.set_motor_commands(cmd);
        Ok(())
    }

    fn advance(&mut self, dt_s: f64) -> Result<(), DriverFault> {
        let steps = (dt_s / self.sim.dt_s()).round() as usize;
        self.accel_window = steps.max(1);
        for _ in 0..steps {
            if let Some(d) = self.drag {
                let t = self.sim.time_s();
                if !self.drag_started && t + 1e-9 >= d.from_s {
                    self.drag_started = true;
                    let f = Vector::new(d.force_world_n[0] as f32, d.force_world_n[1] as f32, 0.0);
                    self.sim.push(f, d.to_s - d.from_s);
                }
            }
            self.sim.step();
            self.record();
        }
        Ok(())
    }
}
