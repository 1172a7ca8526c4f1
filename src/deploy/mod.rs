//! `rhyloc deploy --sim`: the paper's deployment stack against a virtual robot.
//!
//! - [`driver`]: the trait a robot implements and its Mini-Cheetah-like messages
//! - [`mock`]: the rapier robot behind that trait, with noise, bias, latency and faults
//! - [`estimator`]: the linear Kalman filter with RG-phase contacts
//! - [`log`]: the MCAP log
//!
//! The 100 Hz loop: read → check → estimate → observation (the training code) → actor mean
//! → rhythm → increments → motor commands → write. Any fault latches a damping safe mode.

pub mod driver;
pub mod estimator;
pub mod log;
pub mod mock;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::action::JointCommand;
use crate::config::TerrainKind;
use crate::env::obs::{self, ObsState};
use crate::error::Error;
use crate::ppo::actor_critic::ActScratch;
use crate::ppo::checkpoint::Checkpoint;
use crate::rhythm::Rhythm;
use crate::robot::{self, LEG_NAMES, NUM_JOINTS, NUM_LEGS, RobotModel, kinematics::Kinematics};
use crate::sim::{Sim, Terrain, Vector};
use driver::{Driver, ImuSample, MotorCommand, SensorFrame};
use estimator::{Estimator, EstimatorConfig, EstimatorInput};
use log::{FrameTransform, McapLog, Quat, Timestamp, Xyz};
use mock::{Drag, Fault, MockDriver, MockSensors};

/// A frame older than this (s) is stale (nominal latency is 16–28 ms).
pub const STALE_AFTER_S: f64 = 0.05;
/// Control periods the loop may run on a held (last good) frame before it gives up.
pub const MAX_HELD_PERIODS: u32 = 3;
/// Control periods the loop may run on a held IMU sample before it gives up.
pub const MAX_HELD_IMU_PERIODS: u32 = 5;
/// Identical encoder readings in a row that mean the encoder is stuck (noise never repeats).
pub const STUCK_ENCODER_PERIODS: u32 = 10;
/// How far beyond its limits (rad) a joint may read before the loop stops.
pub const JOINT_LIMIT_MARGIN_RAD: f32 = 0.2;
/// Damping of the safe mode (N·m·s/rad); kp is 0.
pub const SAFE_MODE_KD: f32 = 1.0;
/// Tracking errors are scored from this time on (s), after the start-up transient.
pub const SCORE_FROM_S: f64 = 1.0;

/// A command from a schedule: from `t_s` on, (v̂x, v̂y, ω̂z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedCommand {
    pub t_s: f64,
    pub command: [f32; 3],
}

#[derive(Clone, Debug)]
pub struct DeployOptions {
    /// A checkpoint file, or `None` for the shipped policy bundled into the binary.
    pub policy: Option<PathBuf>,
    /// Piecewise-constant commands, sorted by time, the first at 0.
    pub schedule: Vec<TimedCommand>,
    pub duration_s: f64,
    pub log: Option<PathBuf>,
    pub no_rg_contacts: bool,
    pub compare_estimators: bool,
    pub realtime: bool,
    pub terrain: TerrainKind,
    pub friction: Option<f64>,
    pub drag: Option<Drag>,
    pub faults: Vec<Fault>,
    pub seed: u64,
}

/// A safe-mode entry.
#[derive(Clone, Debug, Serialize)]
pub struct SafeModeEvent {
    pub t_s: f64,
    pub reason: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct DeploySummary {
    pub duration_s: f64,
    /// Horizontal distance of the true base from its start (m).
    pub distance_m: f64,
    /// Mean true forward speed (body x) from 1 s on (m/s).
    pub mean_speed_mps: f64,
    /// Mean |v_est − v_true| forward (body x) from 1 s on, outside safe mode.
    pub est_err_vx_mps: f64,
    /// The same for the estimator without RG contacts (`--compare-estimators`).
    pub est_err_vx_no_rg_mps: Option<f64>,
    pub mean_est_vx_mps: f64,
    pub mean_est_vx_no_rg_mps: Option<f64>,
    /// Mean RG frequency over legs and time (Hz), and while dragged (`--drag`).
    pub mean_rg_freq_hz: f64,
    pub mean_rg_freq_dragged_hz: Option<f64>,
    pub safe_mode_events: usize,
    pub safe_mode: Vec<SafeModeEvent>,
    pub imu_frames_dropped: u32,
    pub frames_missing_or_stale: u32,
    pub latency_ms: f64,
    pub fell: bool,
    pub log: Option<PathBuf>,
}

/// Parses `--fault` values: `imu-drop:P`, `encoder-stuck:JOINT[@T]` (JOINT an index 0–11 or
/// a name like FR_knee), `latency-spike:MS[@T]` (for 1 s from T, default 5 s).
pub fn parse_fault(s: &str) -> Result<Fault, Error> {
    let bad = |m: String| Error::invalid(format!("--fault {s}"), m);
    let (kind, arg) = s.split_once(':').ok_or_else(|| {
        bad("expected KIND:VALUE (imu-drop:P, encoder-stuck:JOINT, latency-spike:MS)".into())
    })?;
    let (value, at) = match arg.split_once('@') {
        Some((v, t)) => (
            v,
            Some(
                t.parse::<f64>()
                    .map_err(|_| bad(format!("time '{t}' is not a number")))?,
            ),
        ),
        None => (arg, None),
    };
    let num = |v: &str| {
        v.parse::<f64>()
            .map_err(|_| bad(format!("'{v}' is not a number")))
    };
    match kind {
        "imu-drop" => {
            let p = num(value)?;
            if !(0.0..=1.0).contains(&p) {
                return Err(bad(format!("probability must be in [0, 1], got {p}")));
            }
            Ok(Fault::ImuDrop { probability: p })
        }
        "encoder-stuck" => {
            let joint = match value.parse::<usize>() {
                Ok(j) if j < NUM_JOINTS => j,
                Ok(j) => return Err(bad(format!("joint index must be 0–11, got {j}"))),
                Err(_) => joint_index(value).ok_or_else(|| {
                    bad(format!(
                        "unknown joint '{value}' (0–11 or LEG_ROLE like FR_knee)"
                    ))
                })?,
            };
            Ok(Fault::EncoderStuck {
                joint,
                at_s: at.unwrap_or(3.0),
            })
        }
        "latency-spike" => {
            let ms = num(value)?;
            if !(0.0..=1000.0).contains(&ms) {
                return Err(bad(format!(
                    "extra latency must be in [0, 1000] ms, got {ms}"
                )));
            }
            Ok(Fault::LatencySpike {
                extra_ms: ms,
                at_s: at.unwrap_or(5.0),
                for_s: 1.0,
            })
        }
        other => Err(bad(format!(
            "unknown fault '{other}' (imu-drop, encoder-stuck, latency-spike)"
        ))),
    }
}

/// `FR_knee` → 2, etc.
pub fn joint_index(name: &str) -> Option<usize> {
    let (leg, role) = name.split_once('_')?;
    let l = LEG_NAMES.iter().position(|n| n.eq_ignore_ascii_case(leg))?;
    let r = robot::JOINT_ROLES
        .iter()
        .position(|n| n.eq_ignore_ascii_case(role))?;
    Some(l * robot::JOINTS_PER_LEG + r)
}

/// Parses `--drag FX,FY@T0-T1` (N, world frame; s).
pub fn parse_drag(s: &str) -> Result<Drag, Error> {
    let bad = || {
        Error::invalid(
            format!("--drag {s}"),
            "expected FX,FY@T0-T1 (newtons, seconds)",
        )
    };
    let (f, t) = s.split_once('@').ok_or_else(bad)?;
    let (fx, fy) = f.split_once(',').ok_or_else(bad)?;
    let (t0, t1) = t.split_once('-').ok_or_else(bad)?;
    let p = |v: &str| v.trim().parse::<f64>().ok().filter(|x| x.is_finite());
    let (fx, fy, t0, t1) = (
        p(fx).ok_or_else(bad)?,
        p(fy).ok_or_else(bad)?,
        p(t0).ok_or_else(bad)?,
        p(t1).ok_or_else(bad)?,
    );
    if t1 <= t0 || t0 < 0.0 {
        return Err(Error::invalid(format!("--drag {s}"), "needs 0 ≤ T0 < T1"));
    }
    Ok(Drag {
        force_world_n: [fx, fy],
        from_s: t0,
        to_s: t1,
    })
}

/// Parses `--command vx,vy,wz`.
pub fn parse_command(s: &str) -> Result<[f32; 3], Error> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            Error::invalid(
                format!("--command {s}"),
                "expected vx,vy,wz (m/s, m/s, rad/s)",
            )
        })?;
    match v[..] {
        [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([a, b, c]),
        _ => Err(Error::invalid(
            format!("--command {s}"),
            "expected three numbers vx,vy,wz",
        )),
    }
}

/// Reads a schedule: one `t vx vy wz` per line (spaces or commas), `#` comments, times
/// increasing from 0.
pub fn read_schedule(path: &Path) -> Result<Vec<TimedCommand>, Error> {
    let text = crate::error::read_text(path, "cannot read schedule")?;
    let file = path.display().to_string();
    let mut out: Vec<TimedCommand> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = |m: &str| Error::Config {
            file: file.clone(),
            msg: format!("line {}: {m}", n + 1),
        };
        let v: Vec<f64> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad("expected numbers: t vx vy wz"))?;
        let [t, vx, vy, wz] = v[..] else {
            return Err(bad("expected four numbers: t vx vy wz"));
        };
        if !v.iter().all(|x| x.is_finite()) || t < 0.0 {
            return Err(bad("times must be ≥ 0 and values finite"));
        }
        if out.last().is_some_and(|p| t <= p.t_s) {
            return Err(bad("times must increase"));
        }
        out.push(TimedCommand {
            t_s: t,
            command: [vx as f32, vy as f32, wz as f32],
        });
    }
    match out.first() {
        None => Err(Error::Config {
            file,
            msg: "no commands".into(),
        }),
        Some(f) if f.t_s > 0.0 => {
            let mut v = vec![TimedCommand {
                t_s: 0.0,
                command: [0.0; 3],
            }];
            v.extend(out);
            Ok(v)
        }
        _ => Ok(out),
    }
}

fn command_at(schedule: &[TimedCommand], t: f64) -> [f32; 3] {
    schedule
        .iter()
        .rev()
        .find(|c| c.t_s <= t + 1e-9)
        .map_or([0.0; 3], |c| c.command)
}

fn quat_of(imu: &ImuSample) -> UnitQuaternion<f64> {
    let [w, x, y, z] = imu.quat_wxyz.map(|v| v as f64);
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
}

fn v3(a: [f32; 3]) -> Vector3<f64> {
    Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

fn to_f64(a: &[f32; NUM_JOINTS]) -> [f64; NUM_JOINTS] {
    a.map(|v| v as f64)
}

/// Damping only: what a motor does in the safe mode.
fn safe_commands() -> [MotorCommand; NUM_JOINTS] {
    [MotorCommand {
        kd: SAFE_MODE_KD,
        ..Default::default()
    }; NUM_JOINTS]
}

/// Why a frame cannot be used, if it cannot.
fn check_frame(f: &SensorFrame, lo: &[f32; NUM_JOINTS], hi: &[f32; NUM_JOINTS]) -> Option<String> {
    let imu_ok = f.imu.is_none_or(|i| {
        i.quat_wxyz
            .iter()
            .chain(&i.gyro_rad_s)
            .chain(&i.accel_m_s2)
            .all(|v| v.is_finite())
    });
    if !f.q_rad.iter().chain(&f.qd_rad_s).all(|v| v.is_finite()) || !imu_ok {
        return Some("non-finite sensor value".into());
    }
    for j in 0..NUM_JOINTS {
        let q = f.q_rad[j];
        if q < lo[j] - JOINT_LIMIT_MARGIN_RAD || q > hi[j] + JOINT_LIMIT_MARGIN_RAD {
            return Some(format!(
                "joint {} reads {q:.3} rad, beyond its limits [{:.2}, {:.2}]",
                joint_name(j),
                lo[j],
                hi[j]
            ));
        }
    }
    None
}

fn joint_name(j: usize) -> String {
    format!(
        "{}_{}",
        LEG_NAMES[j / robot::JOINTS_PER_LEG],
        robot::JOINT_ROLES[j % robot::JOINTS_PER_LEG]
    )
}

/// Runs the policy on the mock robot; returns the summary (the log, if asked, is written).
pub fn run(opts: &DeployOptions, model: &RobotModel) -> Result<DeploySummary, Error> {
    let (ck, policy_name) = match &opts.policy {
        Some(path) => (Checkpoint::load(path)?, path.display().to_string()),
        None => (
            crate::bundled::policy()?,
            crate::bundled::POLICY_NAME.to_string(),
        ),
    };
    let cfg = ck.config.clone();
    let mode = cfg.env.mode;
    if !mode.has_rg() && !opts.no_rg_contacts {
        return Err(Error::invalid(
            "--policy",
            format!(
                "{policy_name}: mode {} has no rhythm generator, so no RG contacts: add --no-rg-contacts",
                mode.name()
            ),
        ));
    }
    let mut sim_cfg = cfg.sim.clone();
    if let Some(mu) = opts.friction {
        sim_cfg.friction = mu;
    }
    sim_cfg.validate("command line")?;
    let terrain = Terrain::new(opts.terrain, &sim_cfg.terrain, opts.seed);
    let mut sim = Sim::new(model, &sim_cfg, terrain);
    let q_ref = robot::q_ref().map(|v| v as f32);
    sim.reset(Vector::ZERO, 0.0, &q_ref, crate::sim::RESET_CLEARANCE_M);
    let start = sim.state();
    let mut drv = MockDriver::new(
        sim,
        MockSensors::default(),
        opts.faults.clone(),
        opts.drag,
        opts.seed,
    );
    let (lo, hi) = model.joint_limits();
    let (lo, hi) = (lo.map(|v| v as f32), hi.map(|v| v as f32));
    let jc = JointCommand {
        mode,
        pos_scale_rad: cfg.env.pos_scale_rad as f32,
        dq_max_rad: (cfg.sim.speed_limit_rad_s * cfg.env.policy_dt_s) as f32,
        q_ref,
        q_lower: lo,
        q_upper: hi,
    };
    let dt = cfg.env.policy_dt_s;
    let kin = Kinematics::new(model);
    let orientation0 = {
        let r = start.base_rot_world;
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        ))
    };
    let q0 = to_f64(&start.q_rad);
    let h0 = start.base_pos_world_m.z as f64;
    let mut est = Estimator::new(
        EstimatorConfig::default(),
        kin.clone(),
        h0,
        orientation0,
        &q0,
    );
    let mut est_no_rg = opts
        .compare_estimators
        .then(|| Estimator::new(EstimatorConfig::default(), kin, h0, orientation0, &q0));
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut rhythm = if mode.has_rg() {
        Rhythm::random(&mut rng)
    } else {
        Rhythm::default()
    };
    let mut log = opts.log.as_deref().map(McapLog::create).transpose()?;
    let mut q_hat = q_ref;
    let mut scratch = ActScratch::default();
    let mut obs_buf = vec![0.0f32; mode.obs_dim()];
    let mut safe: Vec<SafeModeEvent> = Vec::new();
    let mut last_frame: Option<SensorFrame> = None;
    let mut last_imu: Option<ImuSample> = None;
    let (mut held, mut held_imu) = (0u32, 0u32);
    let mut same_q = [0u32; NUM_JOINTS];
    let (mut dropped_imu, mut missing) = (0u32, 0u32);
    let (mut err_sum, mut err_no_rg_sum, mut est_sum, mut est_no_rg_sum, mut err_n) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
    let (mut speed_sum, mut speed_n) = (0.0f64, 0usize);
    let (mut freq_sum, mut freq_n, mut drag_freq_sum, mut drag_freq_n) =
        (0.0f64, 0usize, 0.0f64, 0usize);
    let mut fell = false;
    let periods = (opts.duration_s / dt).round() as usize;
    let wall0 = Instant::now();
    for k in 0..periods {
        let t = drv.now_s();
        let command = command_at(&opts.schedule, t);
        let mut fault: Option<String> = None;
        // Read and check.
        let frame = match drv.read() {
            Err(e) => {
                fault = Some(format!("driver: {}", e.0));
                None
            }
            Ok(Some(f)) if t - f.stamp_s <= STALE_AFTER_S => Some(f),
            Ok(other) => {
                missing += 1;
                if let Some(l) = log.as_mut() {
                    let age_ms = other.map(|f| (t - f.stamp_s) * 1e3);
                    l.write(
                        "/faults",
                        t,
                        &serde_json::json!({"kind": "stale-or-missing-frame", "age_ms": age_ms}),
                    )?;
                }
                held += 1;
                if held > MAX_HELD_PERIODS {
                    fault = Some(match other {
                        Some(f) => format!(
                            "sensor frames stale: newest is {:.0} ms old (limit {:.0} ms) for {} periods",
                            (t - f.stamp_s) * 1e3,
                            STALE_AFTER_S * 1e3,
                            held
                        ),
                        None => format!("no sensor frame for {held} periods"),
                    });
                }
                None
            }
        };
        if let Some(f) = &frame {
            held = 0;
            if let Some(prev) = &last_frame {
                for (j, same) in same_q.iter_mut().enumerate() {
                    *same = if f.q_rad[j] == prev.q_rad[j] {
                        *same + 1
                    } else {
                        0
                    };
                    if *same >= STUCK_ENCODER_PERIODS && fault.is_none() {
                        fault = Some(format!(
                            "encoder {} stuck at {:.3} rad for {} periods",
                            joint_name(j),
                            f.q_rad[j],
                            *same
                        ));
                    }
                }
            }
            if fault.is_none() {
                fault = check_frame(f, &lo, &hi);
            }
            match f.imu {
                Some(i) => {
                    last_imu = Some(i);
                    held_imu = 0;
                }
                None => {
                    dropped_imu += 1;
                    if let Some(l) = log.as_mut() {
                        l.write("/faults", t, &serde_json::json!({"kind": "imu-dropped"}))?;
                    }
                    held_imu += 1;
                    if held_imu > MAX_HELD_IMU_PERIODS && fault.is_none() {
                        fault = Some(format!("IMU lost for {held_imu} periods"));
                    }
                }
            }
            last_frame = Some(*f);
        }
        let in_safe = !safe.is_empty();
        if let Some(reason) = fault.filter(|_| !in_safe) {
            eprintln!("rhyloc deploy: t = {t:.2} s: safe mode: {reason}");
            if let Some(l) = log.as_mut() {
                l.write(
                    "/safe_mode",
                    t,
                    &serde_json::json!({"t_s": t, "reason": reason}),
                )?;
            }
            safe.push(SafeModeEvent { t_s: t, reason });
        }
        let truth = *drv.truth();
        let (Some(f), Some(imu)) = (last_frame, last_imu) else {
            // Nothing to act on yet: hold the pose.
            let cmds = if safe.is_empty() {
                pd_commands(&q_hat, &cfg)
            } else {
                safe_commands()
            };
            drv.write(&cmds)
                .map_err(|e| Error::invalid("driver", e.0))?;
            drv.advance(dt).map_err(|e| Error::invalid("driver", e.0))?;
            continue;
        };
        // Estimate (both estimators see the same data).
        let r = quat_of(&imu);
        let (q, qd) = (to_f64(&f.q_rad), to_f64(&f.qd_rad_s));
        let contacts: [Option<f64>; NUM_LEGS] = std::array::from_fn(|l| {
            rhythm
                .stance(l)
                .then(|| rhythm.phase[l] as f64 / std::f64::consts::PI)
        });
        let input = |cp| EstimatorInput {
            dt_s: dt,
            orientation: r,
            gyro_body: v3(imu.gyro_rad_s),
            accel_body: v3(imu.accel_m_s2),
            q: &q,
            qd: &qd,
            contact_phase: cp,
        };
        est.step(&input((!opts.no_rg_contacts).then_some(contacts)));
        if let Some(e2) = est_no_rg.as_mut() {
            e2.step(&input(None));
        }
        let v_est_body = r.inverse() * est.velocity_world();
        // Act, unless in safe mode.
        let cmds = if safe.is_empty() {
            let g = r.inverse() * Vector3::new(0.0, 0.0, -1.0);
            let s = ObsState {
                lin_vel_body: Vector::new(
                    v_est_body.x as f32,
                    v_est_body.y as f32,
                    v_est_body.z as f32,
                ),
                ang_vel_body: Vector::from_array(imu.gyro_rad_s),
                gravity_body: Vector::new(g.x as f32, g.y as f32, g.z as f32),
                q_rad: f.q_rad,
                qd_rad_s: f.qd_rad_s,
            };
            obs::build(mode, &command, &s, &q_hat, &rhythm, &mut obs_buf);
            let a = ck.ac.act_mean(&obs_buf, &mut scratch).to_vec();
            if a.iter().all(|v| v.is_finite()) {
                let (rg_out, joint_out) = mode.split(&a);
                if mode.has_rg() {
                    rhythm.step(&rg_out, cfg.env.f_max_hz as f32, dt as f32);
                }
                q_hat = jc.targets(&joint_out, &q_hat);
                pd_commands(&q_hat, &cfg)
            } else {
                let reason = "policy output is not finite".to_string();
                eprintln!("rhyloc deploy: t = {t:.2} s: safe mode: {reason}");
                safe.push(SafeModeEvent { t_s: t, reason });
                safe_commands()
            }
        } else {
            safe_commands()
        };
        drv.write(&cmds)
            .map_err(|e| Error::invalid("driver", e.0))?;
        // Score against the truth at the time of the frame's decision.
        fell |= truth.trunk_contact;
        let v_true_body = truth.base_lin_vel_body;
        if t >= SCORE_FROM_S {
            speed_sum += v_true_body.x as f64;
            speed_n += 1;
            if safe.is_empty() {
                err_sum += (v_est_body.x - v_true_body.x as f64).abs();
                est_sum += v_est_body.x;
                if let Some(e2) = &est_no_rg {
                    let v2 = r.inverse() * e2.velocity_world();
                    err_no_rg_sum += (v2.x - v_true_body.x as f64).abs();
                    est_no_rg_sum += v2.x;
                }
                err_n += 1;
                let fm = rhythm.freq_hz.iter().map(|&v| v as f64).sum::<f64>() / NUM_LEGS as f64;
                freq_sum += fm;
                freq_n += 1;
                if opts.drag.is_some_and(|d| t >= d.from_s && t < d.to_s) {
                    drag_freq_sum += fm;
                    drag_freq_n += 1;
                }
            }
        }
        if let Some(l) = log.as_mut() {
            write_log(
                l,
                t,
                &truth,
                &est,
                est_no_rg.as_ref(),
                &f,
                &imu,
                &rhythm,
                &command,
                &cmds,
                &q_hat,
            )?;
        }
        drv.advance(dt).map_err(|e| Error::invalid("driver", e.0))?;
        if opts.realtime {
            let due = Duration::from_secs_f64((k + 1) as f64 * dt);
            if let Some(wait) = due.checked_sub(wall0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }
    let end = *drv.truth();
    let d = end.base_pos_world_m - start.base_pos_world_m;
    let mean = |s: f64, n: usize| if n > 0 { s / n as f64 } else { f64::NAN };
    let log_path = log.map(McapLog::finish).transpose()?;
    Ok(DeploySummary {
        duration_s: periods as f64 * dt,
        distance_m: (d.x as f64).hypot(d.y as f64),
        mean_speed_mps: mean(speed_sum, speed_n),
        est_err_vx_mps: mean(err_sum, err_n),
        est_err_vx_no_rg_mps: est_no_rg.as_ref().map(|_| mean(err_no_rg_sum, err_n)),
        mean_est_vx_mps: mean(est_sum, err_n),
        mean_est_vx_no_rg_mps: est_no_rg.as_ref().map(|_| mean(est_no_rg_sum, err_n)),
        mean_rg_freq_hz: mean(freq_sum, freq_n),
        mean_rg_freq_dragged_hz: opts.drag.map(|_| mean(drag_freq_sum, drag_freq_n)),
        safe_mode_events: safe.len(),
        safe_mode: safe,
        imu_frames_dropped: dropped_imu,
        frames_missing_or_stale: missing,
        latency_ms: drv.latency_s() * 1e3,
        fell,
        log: log_path,
    })
}

/// The normal motor commands: PD on q̂ with the training gains.
fn pd_commands(
    q_hat: &[f32; NUM_JOINTS],
    cfg: &crate::config::Config,
) -> [MotorCommand; NUM_JOINTS] {
    std::array::from_fn(|j| MotorCommand {
        q_des: q_hat[j],
        qd_des: 0.0,
        kp: cfg.sim.kp as f32,
        kd: cfg.sim.kd as f32,
        tau_ff: 0.0,
    })
}

#[allow(clippy::too_many_arguments)]
fn write_log(
    l: &mut McapLog,
    t: f64,
    truth: &crate::sim::RobotState,
    est: &Estimator,
    est_no_rg: Option<&Estimator>,
    f: &SensorFrame,
    imu: &ImuSample,
    rhythm: &Rhythm,
    command: &[f32; 3],
    cmds: &[MotorCommand; NUM_JOINTS],
    q_hat: &[f32; NUM_JOINTS],
) -> Result<(), Error> {
    let p = truth.base_pos_world_m;
    let r = truth.base_rot_world;
    let quat = Quat {
        x: r.x as f64,
        y: r.y as f64,
        z: r.z as f64,
        w: r.w as f64,
    };
    l.write(
        "/tf",
        t,
        &FrameTransform {
            timestamp: Timestamp::of(t),
            parent_frame_id: "world".into(),
            child_frame_id: "base".into(),
            translation: Xyz {
                x: p.x as f64,
                y: p.y as f64,
                z: p.z as f64,
            },
            rotation: quat,
        },
    )?;
    let pe = est.position_world();
    let qi = quat_of(imu);
    l.write(
        "/tf_estimated",
        t,
        &FrameTransform {
            timestamp: Timestamp::of(t),
            parent_frame_id: "world".into(),
            child_frame_id: "base_estimated".into(),
            translation: Xyz {
                x: pe.x,
                y: pe.y,
                z: pe.z,
            },
            rotation: Quat {
                x: qi.i,
                y: qi.j,
                z: qi.k,
                w: qi.w,
            },
        },
    )?;
    l.write(
        "/joint_states",
        t,
        &serde_json::json!({
            "stamp_s": f.stamp_s, "q_rad": f.q_rad, "qd_rad_s": f.qd_rad_s,
            "q_true_rad": truth.q_rad, "tau_nm": truth.tau_nm, "q_hat_rad": q_hat,
        }),
    )?;
    l.write("/imu", t, imu)?;
    let ve = est.velocity_world();
    let vb = qi.inverse() * ve;
    let vt = truth.base_lin_vel_world;
    let mut vel = serde_json::json!({
        "est_world": [ve.x, ve.y, ve.z], "true_world": [vt.x, vt.y, vt.z],
        "est_body_x": vb.x, "true_body_x": truth.base_lin_vel_body.x,
    });
    if let Some(e2) = est_no_rg {
        let v2 = qi.inverse() * e2.velocity_world();
        vel["est_no_rg_body_x"] = serde_json::json!(v2.x);
    }
    l.write("/velocity", t, &vel)?;
    l.write(
        "/rhythm",
        t,
        &serde_json::json!({"phase_rad": rhythm.phase, "freq_hz": rhythm.freq_hz}),
    )?;
    l.write(
        "/contacts",
        t,
        &serde_json::json!({"rg": rhythm.stance_all(), "true": truth.foot_contact}),
    )?;
    l.write(
        "/command",
        t,
        &serde_json::json!({"vx": command[0], "vy": command[1], "wz": command[2]}),
    )?;
    l.write("/motor_command", t, cmds)?;
    Ok(())
}
