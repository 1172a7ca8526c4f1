//! `rhyloc deploy`: the paper's deployment stack on any robot behind [`Driver`].
//!
//! - [`driver`]: the trait a robot implements, its messages, optional ground truth
//! - [`mock`]: the rapier robot behind that trait, with noise, bias, latency and faults
//! - [`safety`]: checks on every frame; any fault latches a damping safe mode
//! - [`state`]: the loop's states (safe, running, damping, stopped) and their transitions
//! - [`estimator`]: the linear Kalman filter with RG-phase contacts
//! - [`log`]: the MCAP log
//! - [`period`]: what one control period did, the estimate acted on, a safe-mode entry
//! - [`parse`]: command-line values and schedule files
//! - [`rhythm_stats`]: the RG in stance and swing, swing and flight shares, `--plot`
//! - [`soak`]: a random fault schedule and what each fault did (`--random-faults`)
//!
//! The 100 Hz loop ([`run`]): read → check → estimate → observation → actor mean → rhythm
//! → q̂ → motor commands → write, with the observation and the action handled by the same
//! [`PolicyRuntime`] as in training.

pub mod driver;
pub mod estimator;
pub mod log;
pub mod mock;
pub mod parse;
pub mod period;
pub mod rhythm_stats;
pub mod safety;
pub mod soak;
pub mod state;
pub mod teleop;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::error::Error;
use crate::policy::{ActScratch, Policy, PolicyRuntime, RuntimeSpec};
use crate::robot::{NUM_JOINTS, NUM_LEGS, RobotModel, kinematics::Kinematics};
use crate::runtime::obs::ObsState;
use crate::sim::Vector;
use driver::{Driver, ImuSample, MotorCommand, SensorFrame};
use estimator::{Estimator, EstimatorConfig, EstimatorInput};
use log::McapLog;
use mock::{MockDriver, MockWorld};
pub use parse::{
    TimedCommand, command_at, joint_index, parse_command, parse_drag, parse_fault, read_schedule,
};
pub use period::{Estimate, Period, SafeModeEvent};
use rhythm_stats::RhythmStats;
pub use rhythm_stats::{RhythmReport, RhythmShare};
use safety::Safety;
pub use state::{LoopEvent, LoopState};

/// Speeds, estimator errors and the rhythm are scored from this time on (s) unless
/// `LoopOptions::score_from_s` says otherwise: after the start-up transient.
pub const SCORE_FROM_S: f64 = 1.0;

/// Where the policy's velocity and orientation come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum StateSource {
    /// The Kalman filter (IMU and leg kinematics, with RG contacts unless turned off).
    Kalman,
    /// The driver's ground truth at the frame's time: a perfect estimator (mock only).
    Truth,
}

/// How the loop runs (everything that is not the robot or its world).
#[derive(Clone, Debug)]
pub struct LoopOptions {
    /// Piecewise-constant commands, sorted by time, the first at 0.
    pub schedule: Vec<TimedCommand>,
    pub duration_s: f64,
    pub log: Option<PathBuf>,
    pub no_rg_contacts: bool,
    pub compare_estimators: bool,
    pub realtime: bool,
    pub state_source: StateSource,
    /// A time window (s) whose rhythm is reported apart (the drag of a rope).
    pub marked_window_s: Option<[f64; 2]>,
    /// Draw the rhythm's trace (RG frequencies, gait diagram) into this PNG (`--plot`).
    pub plot: Option<PathBuf>,
    /// Score from this time on (s; `--score-from`): later for a run that takes long to
    /// reach its speed.
    pub score_from_s: f64,
    /// Commands from an operator (`--teleop`) instead of the schedule; the run ends early
    /// when the operator quits.
    pub operator: Option<std::sync::Arc<teleop::LiveCommand>>,
    /// Serve the log's channels live to Foxglove at `HOST:PORT` (`--live`).
    pub live_addr: Option<String>,
    /// The operator re-arms a latched safe mode after this long in it (s; `--rearm-after`):
    /// the driver sets the robot up standing and the loop starts again from its safe hold,
    /// with a fresh checker, estimator and policy state. `None`: the latch holds to the end.
    pub rearm_after_s: Option<f64>,
}

impl LoopOptions {
    /// A constant `command` for `duration_s` on the Kalman filter with RG contacts; no
    /// log, no comparison, as fast as it runs.
    pub fn constant(command: [f32; 3], duration_s: f64) -> Self {
        LoopOptions {
            schedule: vec![TimedCommand { t_s: 0.0, command }],
            duration_s,
            log: None,
            no_rg_contacts: false,
            compare_estimators: false,
            realtime: false,
            state_source: StateSource::Kalman,
            marked_window_s: None,
            plot: None,
            score_from_s: SCORE_FROM_S,
            operator: None,
            live_addr: None,
            rearm_after_s: None,
        }
    }
}

/// `rhyloc deploy --sim`: the policy, the loop, and the mock robot's world.
#[derive(Clone, Debug)]
pub struct DeployOptions {
    /// A policy file or checkpoint, or `None` for the shipped policy bundled into the binary.
    pub policy: Option<PathBuf>,
    pub run: LoopOptions,
    pub world: MockWorld,
    /// Seeds the initial RG phases.
    pub seed: u64,
}

/// What a run did. The fields from ground truth are `None` on a driver without it.
#[derive(Clone, Debug, Serialize)]
pub struct DeploySummary {
    pub duration_s: f64,
    /// Scores start here (s): speeds, estimator errors, the rhythm.
    pub score_from_s: f64,
    /// Horizontal distance of the true base from its start (m).
    pub distance_m: Option<f64>,
    /// Mean true forward speed (body x) from the scoring start (1 s by default) on (m/s).
    pub mean_speed_mps: Option<f64>,
    /// Mean |v_est − v_true| forward (body x) from the scoring start on, outside safe mode.
    pub est_err_vx_mps: Option<f64>,
    /// The same for the estimator without RG contacts (`--compare-estimators`).
    pub est_err_vx_no_rg_mps: Option<f64>,
    pub mean_est_vx_mps: f64,
    pub mean_est_vx_no_rg_mps: Option<f64>,
    /// The RG's frequency in stance and swing, the swing share and the flight share, over
    /// the run, before the marked window (`--drag`) and in it.
    pub rhythm: RhythmReport,
    /// How many times the safe mode was entered: 0 or 1, the damping state being latched,
    /// unless the operator re-arms it (`--rearm-after`).
    pub safe_mode_events: usize,
    /// The entries, with their times and reasons.
    pub safe_mode: Vec<SafeModeEvent>,
    /// Re-arms of a latched safe mode (`--rearm-after`).
    pub rearms: usize,
    pub imu_frames_dropped: u32,
    pub frames_missing_or_stale: u32,
    pub latency_ms: Option<f64>,
    pub fell: Option<bool>,
    pub log: Option<PathBuf>,
    /// With injected faults: what each kind did, the entries by reason, resident memory.
    pub faults: Option<soak::FaultReport>,
}

/// `rhyloc deploy --sim`: the policy on the mock robot; returns the summary (the log, if
/// asked, is written).
pub fn run_sim(opts: &DeployOptions, model: &RobotModel) -> Result<DeploySummary, Error> {
    let (policy, name) = match &opts.policy {
        Some(path) => (Policy::load(path)?, path.display().to_string()),
        None => (
            crate::bundled::policy()?,
            crate::bundled::POLICY_NAME.to_string(),
        ),
    };
    simulate(&policy, &name, &opts.run, &opts.world, opts.seed, model)
}

/// [`run_sim`] with a policy in memory; `name` names it in messages.
pub fn simulate(
    policy: &Policy,
    name: &str,
    run_opts: &LoopOptions,
    world: &MockWorld,
    seed: u64,
    model: &RobotModel,
) -> Result<DeploySummary, Error> {
    // Other limits, masses or lengths are the caller's to allow (a sim2sim check:
    // `robot::compare::ModelCheck`); another profile never runs.
    if let Some(why) = policy.spec.profile_mismatch(model) {
        return Err(Error::invalid("policy", format!("{name}: {why}")));
    }
    let mut drv = MockDriver::standing(model, &policy.config.sim, world.clone())?;
    let runtime = PolicyRuntime::new(&policy.spec, &mut ChaCha8Rng::seed_from_u64(seed));
    let terrain = crate::sim::Terrain::new(world.terrain, &policy.config.sim.terrain, world.seed);
    let sinks = crate::viz::recorder::Sinks {
        log: run_opts.log.clone(),
        live: run_opts.live_addr.clone(),
    };
    let mut log = (sinks.any())
        .then(|| McapLog::create(&sinks, model, terrain))
        .transpose()?;
    if let Some(url) = log.as_ref().and_then(McapLog::live_url) {
        eprintln!("rhyloc deploy: live on {url} (Foxglove: Open connection)");
    }
    // Resident memory for the fault report, every `soak::RSS_EVERY_S` of a run with faults.
    let sample_rss = !world.faults.is_empty();
    let mut rss: Vec<[f64; 2]> = soak::rss_kb()
        .filter(|_| sample_rss)
        .map(|kb| [0.0, kb as f64])
        .into_iter()
        .collect();
    let mut summary = run(&mut drv, policy, model, runtime, run_opts, |p| {
        if let Some(l) = log.as_mut() {
            log::write_period(l, p);
        }
        let next = rss.last().map_or(0.0, |r| r[0]) + soak::RSS_EVERY_S;
        if sample_rss
            && p.t_s >= next
            && let Some(kb) = soak::rss_kb()
        {
            rss.push([p.t_s, kb as f64]);
        }
    })
    .map_err(|e| match e {
        Error::Invalid { what, msg } if what == "policy" => {
            Error::invalid("policy", format!("{name}: {msg}"))
        }
        other => other,
    })?;
    summary.log = log.map(McapLog::finish).transpose()?.flatten();
    if !world.faults.is_empty() {
        if let Some(kb) = soak::rss_kb() {
            rss.push([summary.duration_s, kb as f64]);
        }
        let s = &summary;
        summary.faults = Some(soak::report(&world.faults, &s.safe_mode, s.rearms, rss));
    }
    Ok(summary)
}

/// Mean of pushed values; NaN when empty.
#[derive(Clone, Copy, Debug, Default)]
struct Mean {
    sum: f64,
    n: usize,
}

impl Mean {
    fn push(&mut self, v: f64) {
        self.sum += v;
        self.n += 1;
    }

    fn get(&self) -> f64 {
        if self.n > 0 {
            self.sum / self.n as f64
        } else {
            f64::NAN
        }
    }
}

/// The run's scores (see [`DeploySummary`]).
#[derive(Default)]
struct Score {
    speed: Mean,
    err: Mean,
    err_no_rg: Mean,
    est: Mean,
    est_no_rg: Mean,
    /// The rhythm, for a mode with one.
    rhythm: Option<RhythmStats>,
    fell: bool,
    /// Periods before this time (s) are not scored.
    from_s: f64,
}

impl Score {
    /// Scores from `opts.score_from_s` on, with the rhythm's window `opts.marked_window_s`
    /// if the mode `has_rg`.
    fn new(spec: &RuntimeSpec, opts: &LoopOptions) -> Self {
        let f_range_hz = [spec.rg_f_min_hz, spec.rg_f_max_hz];
        let mut rhythm = RhythmStats::new(opts.marked_window_s, spec.policy_dt_s, f_range_hz);
        if opts.plot.is_some() {
            rhythm = rhythm.keeping_trace();
        }
        Score {
            rhythm: spec.mode().has_rg().then_some(rhythm),
            from_s: opts.score_from_s,
            ..Default::default()
        }
    }

    /// Scores one period at `t_s`: against the truth at the time of the frame's decision,
    /// the estimate and the rhythm only while the policy acts.
    fn record(
        &mut self,
        t_s: f64,
        truth: Option<&crate::sim::RobotState>,
        est: &Estimate,
        runtime: &PolicyRuntime,
        acting: bool,
    ) {
        if let Some(tr) = truth {
            self.fell |= tr.trunk_contact;
        }
        if t_s < self.from_s {
            return;
        }
        let vx_true = truth.map(|tr| tr.base_lin_vel_body.x as f64);
        if let Some(v) = vx_true {
            self.speed.push(v);
        }
        if !acting {
            return;
        }
        self.est.push(est.vel_body.x);
        if let Some(v) = vx_true {
            self.err.push((est.vel_body.x - v).abs());
        }
        if let Some(v2) = est.vel_body_no_rg {
            self.est_no_rg.push(v2.x);
            if let Some(v) = vx_true {
                self.err_no_rg.push((v2.x - v).abs());
            }
        }
        // A fallen robot has no gait: its feet off the ground are not a flight phase.
        if let Some(r) = self.rhythm.as_mut().filter(|_| !self.fell) {
            r.push(
                t_s,
                runtime.rhythm(),
                truth.map(|tr| &tr.foot_contact),
                vx_true,
            );
        }
    }

    fn summary(self, s: SummaryInputs) -> DeploySummary {
        let with_truth = |m: &Mean| s.truth_end.as_ref().map(|_| m.get());
        DeploySummary {
            duration_s: s.duration_s,
            score_from_s: self.from_s,
            distance_m: s.start.zip(s.truth_end.as_ref()).map(|(a, (b, _))| {
                let d = b.base_pos_world_m - a.base_pos_world_m;
                (d.x as f64).hypot(d.y as f64)
            }),
            mean_speed_mps: with_truth(&self.speed),
            est_err_vx_mps: with_truth(&self.err),
            est_err_vx_no_rg_mps: if s.compared {
                with_truth(&self.err_no_rg)
            } else {
                None
            },
            mean_est_vx_mps: self.est.get(),
            mean_est_vx_no_rg_mps: s.compared.then(|| self.est_no_rg.get()),
            rhythm: self
                .rhythm
                .as_ref()
                .map(RhythmStats::report)
                .unwrap_or_default(),
            safe_mode_events: s.entries.len(),
            safe_mode: s.entries,
            rearms: s.rearms,
            imu_frames_dropped: s.safety.imu_frames_dropped,
            frames_missing_or_stale: s.safety.frames_missing_or_stale,
            latency_ms: s.truth_end.as_ref().map(|(_, l)| l * 1e3),
            fell: s.truth_end.map(|_| self.fell),
            log: None,
            faults: None,
        }
    }
}

/// What the summary needs besides the scores.
struct SummaryInputs<'a> {
    duration_s: f64,
    start: Option<crate::sim::RobotState>,
    truth_end: Option<(crate::sim::RobotState, f64)>,
    compared: bool,
    /// Every entry into the damping state, in order.
    entries: Vec<SafeModeEvent>,
    rearms: usize,
    safety: &'a Safety,
}

/// The Kalman filter, and the one without RG contacts it is compared with.
struct Estimation {
    kalman: Estimator,
    no_rg: Option<Estimator>,
    use_rg_contacts: bool,
}

impl Estimation {
    /// Starts at rest from the first frame: orientation from the IMU, the feet on the
    /// ground (z = 0) where the leg kinematics put them.
    fn start(kin: Kinematics, f: &SensorFrame, imu: &ImuSample, opts: &LoopOptions) -> Self {
        let r = imu.orientation();
        let q = to_f64(&f.q_rad);
        let h0 = -(0..NUM_LEGS)
            .map(|l| (r * kin.foot_pos_body(l, estimator::leg(&q, l))).z)
            .sum::<f64>()
            / NUM_LEGS as f64;
        let cfg = EstimatorConfig::default;
        Estimation {
            kalman: Estimator::new(cfg(), kin.clone(), h0, r, &q),
            no_rg: opts
                .compare_estimators
                .then(|| Estimator::new(cfg(), kin, h0, r, &q)),
            use_rg_contacts: !opts.no_rg_contacts,
        }
    }

    /// Both filters see the same data; RG stance progress gives the contacts.
    fn step(&mut self, dt_s: f64, f: &SensorFrame, imu: &ImuSample, runtime: &PolicyRuntime) {
        let rhythm = runtime.rhythm();
        let contacts: [Option<f64>; NUM_LEGS] = std::array::from_fn(|l| {
            rhythm
                .stance(l)
                .then(|| rhythm.phase[l] as f64 / std::f64::consts::PI)
        });
        let (q, qd) = (to_f64(&f.q_rad), to_f64(&f.qd_rad_s));
        let input = |cp| EstimatorInput {
            dt_s,
            orientation: imu.orientation(),
            gyro_body: v3(imu.gyro_rad_s),
            accel_body: v3(imu.accel_m_s2),
            q: &q,
            qd: &qd,
            contact_phase: cp,
        };
        self.kalman
            .step(&input(self.use_rg_contacts.then_some(contacts)));
        if let Some(e) = self.no_rg.as_mut() {
            e.step(&input(None));
        }
    }
}

/// Refuses options the policy or the driver cannot serve: RG contacts or a rhythm plot
/// without a rhythm generator, the true state on a driver without ground truth.
fn check_loop_options(
    spec: &RuntimeSpec,
    opts: &LoopOptions,
    has_ground_truth: bool,
) -> Result<(), Error> {
    if !spec.mode().has_rg() && !opts.no_rg_contacts {
        return Err(Error::invalid(
            "policy",
            format!(
                "mode {} has no rhythm generator, so no RG contacts: set `no_rg_contacts`",
                spec.mode().name()
            ),
        ));
    }
    if !spec.mode().has_rg() && opts.plot.is_some() {
        return Err(Error::invalid(
            "plot",
            format!(
                "mode {} has no rhythm generator to plot",
                spec.mode().name()
            ),
        ));
    }
    if opts.state_source == StateSource::Truth && !has_ground_truth {
        return Err(Error::invalid(
            "state_source truth",
            "this driver has no ground truth (only a simulated robot has)",
        ));
    }
    Ok(())
}

/// Runs `policy` on `drv` from the runtime state `runtime` for `opts.duration_s`, calling
/// `on_period` after every control period. `model` gives the estimator its leg kinematics.
/// Faults latch the safe mode (damping only) and the run continues to its end. Longer than
/// most functions here because it is the control loop, kept in one piece to be read top to
/// bottom as Cheetah-Software's is; checks, estimation, scoring and logging are elsewhere.
#[allow(clippy::too_many_lines)]
pub fn run<D: Driver>(
    drv: &mut D,
    policy: &Policy,
    model: &RobotModel,
    mut runtime: PolicyRuntime,
    opts: &LoopOptions,
    mut on_period: impl FnMut(&Period),
) -> Result<DeploySummary, Error> {
    let spec = &policy.spec;
    let safe_kd = spec.profile()?.actuator.safe_mode_kd as f32;
    check_loop_options(spec, opts, drv.ground_truth().is_some())?;
    let truth_source = opts.state_source == StateSource::Truth;
    let dt = spec.policy_dt_s;
    let kin = Kinematics::new(model);
    let start = drv.ground_truth().map(|g| g.state());
    let mut safety = Safety::new(spec.joints.q_lower, spec.joints.q_upper);
    let mut estimation: Option<Estimation> = None;
    let mut scratch = ActScratch::default();
    let mut obs_buf = vec![0.0f32; spec.obs_dim()];
    let mut action: Vec<f32> = Vec::new();
    let mut entries: Vec<SafeModeEvent> = Vec::new();
    let mut rearms = 0;
    let fresh_runtime = runtime.clone();
    let mut state = LoopState::Safe;
    let mut score = Score::new(spec, opts);
    let mut notices = Vec::new();
    let periods = (opts.duration_s / dt).round() as usize;
    let wall0 = Instant::now();
    let driver_err = |e: driver::DriverFault| Error::invalid("driver", e.0);
    let mut ran = 0;
    // The loop's only way out is the state machine's: the end of the duration, the
    // operator's quit or a stopping signal (`crate::signals`) is its End event, and Stopped
    // ends the loop.
    loop {
        let quit = opts.operator.as_ref().is_some_and(|l| l.has_quit());
        if ran == periods || quit || crate::signals::received().is_some() {
            state = state.next(LoopEvent::End);
        }
        if state == LoopState::Stopped {
            break;
        }
        ran += 1;
        let t = drv.now_s();
        let rearm_due = opts
            .rearm_after_s
            .zip(entries.last())
            .is_some_and(|(after, last)| state.is_damping() && t - last.t_s >= after);
        if rearm_due {
            drv.rearm().map_err(driver_err)?;
            state = state.next(LoopEvent::Rearm);
            safety = safety.rearmed();
            estimation = None;
            runtime = fresh_runtime.clone();
            rearms += 1;
            eprintln!("rhyloc deploy: t = {t:.2} s: re-armed");
        }
        let command = match &opts.operator {
            Some(live) => live.get(),
            None => command_at(&opts.schedule, t),
        };
        notices.clear();
        let read = drv.read();
        let mut entered_now = false;
        if let Some(reason) = safety.check(t, read, &mut notices) {
            entered_now = fault(&mut state, &mut entries, t, reason);
        }
        let truth = drv.ground_truth().map(|g| g.state());
        let Some((f, imu)) = safety.latest() else {
            // Nothing to act on yet: hold the pose.
            state = state.next(LoopEvent::NotSensed);
            let cmds = if state.is_damping() {
                safe_commands(safe_kd)
            } else {
                pd_commands(runtime.q_hat(), spec)
            };
            drv.write(&cmds).map_err(driver_err)?;
            on_period(&Period {
                t_s: t,
                command,
                obs: None,
                action: None,
                runtime: &runtime,
                motor: &cmds,
                sensed: None,
                truth: truth.as_ref(),
                notices: &notices,
                safe_mode_entered: entries.last().filter(|_| entered_now),
                state,
            });
            drv.advance(dt).map_err(driver_err)?;
            continue;
        };
        let est = estimation.get_or_insert_with(|| Estimation::start(kin.clone(), &f, &imu, opts));
        est.step(dt, &f, &imu, &runtime);
        let r = imu.orientation();
        let v_est_body = r.inverse() * est.kalman.velocity_world();
        let v_no_rg_body = est.no_rg.as_ref().map(|e| r.inverse() * e.velocity_world());
        let estimate = Estimate {
            vel_body: v_est_body,
            pos_world: est.kalman.position_world(),
            vel_body_no_rg: v_no_rg_body,
        };
        state = state.next(LoopEvent::Sensed);
        // Act, unless damping.
        let mut acted = false;
        let cmds = if state.policy_acts() {
            let s = match drv.ground_truth().filter(|_| truth_source) {
                Some(g) => true_obs_state(g, &f)?,
                None => estimated_obs_state(&f, &imu, &v_est_body),
            };
            runtime.observe(spec, &command, &s, &mut obs_buf);
            action.clear();
            action.extend_from_slice(policy.act(&obs_buf, &mut scratch));
            if action.iter().all(|v| v.is_finite()) {
                acted = true;
                pd_commands(runtime.apply(spec, &action), spec)
            } else {
                let reason = "policy output is not finite".to_string();
                entered_now |= fault(&mut state, &mut entries, t, reason);
                safe_commands(safe_kd)
            }
        } else {
            safe_commands(safe_kd)
        };
        drv.write(&cmds).map_err(driver_err)?;
        score.record(t, truth.as_ref(), &estimate, &runtime, !state.is_damping());
        on_period(&Period {
            t_s: t,
            command,
            obs: acted.then_some(&obs_buf[..]),
            action: acted.then_some(&action[..]),
            runtime: &runtime,
            motor: &cmds,
            sensed: Some((&f, &imu, &estimate)),
            truth: truth.as_ref(),
            notices: &notices,
            safe_mode_entered: entries.last().filter(|_| entered_now),
            state,
        });
        drv.advance(dt).map_err(driver_err)?;
        if opts.realtime {
            let due = Duration::from_secs_f64(ran as f64 * dt);
            if let Some(wait) = due.checked_sub(wall0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }
    let truth_end = drv.ground_truth().map(|g| (g.state(), g.latency_s()));
    if let (Some(p), Some(r)) = (&opts.plot, &score.rhythm) {
        r.save_plot(p)?;
    }
    Ok(score.summary(SummaryInputs {
        duration_s: ran as f64 * dt,
        start,
        truth_end,
        compared: opts.compare_estimators,
        entries,
        rearms,
        safety: &safety,
    }))
}

/// A fault at `t_s`: the state takes the Fault event. Returns whether this fault is what
/// latched the damping state, and then records it, with its reason, in `entries`; later
/// faults while damping change nothing.
fn fault(
    state: &mut LoopState,
    entries: &mut Vec<SafeModeEvent>,
    t_s: f64,
    reason: String,
) -> bool {
    let was_damping = state.is_damping();
    *state = state.next(LoopEvent::Fault);
    let entered = state.is_damping() && !was_damping;
    if entered {
        eprintln!("rhyloc deploy: t = {t_s:.2} s: safe mode: {reason}");
        entries.push(SafeModeEvent { t_s, reason });
    }
    entered
}

/// What the policy sees from the estimate: the filter's velocity, the gyro, gravity from
/// the IMU's orientation, the encoders.
fn estimated_obs_state(f: &SensorFrame, imu: &ImuSample, v_est_body: &Vector3<f64>) -> ObsState {
    let g = imu.orientation().inverse() * Vector3::new(0.0, 0.0, -1.0);
    ObsState {
        lin_vel_body: Vector::new(
            v_est_body.x as f32,
            v_est_body.y as f32,
            v_est_body.z as f32,
        ),
        ang_vel_body: Vector::from_array(imu.gyro_rad_s),
        gravity_body: Vector::new(g.x as f32, g.y as f32, g.z as f32),
        q_rad: f.q_rad,
        qd_rad_s: f.qd_rad_s,
    }
}

/// What the policy sees from a perfect estimator: the true body velocities and gravity at
/// the frame's time, the encoders.
fn true_obs_state(g: &dyn driver::GroundTruth, f: &SensorFrame) -> Result<ObsState, Error> {
    let s = g.sensed_at(f.stamp_s).ok_or_else(|| {
        Error::invalid(
            "state_source truth",
            format!(
                "the driver has no true state at the frame's time {:.4} s",
                f.stamp_s
            ),
        )
    })?;
    Ok(ObsState {
        lin_vel_body: s.base_lin_vel_body,
        ang_vel_body: s.base_ang_vel_body,
        gravity_body: s.gravity_body,
        q_rad: f.q_rad,
        qd_rad_s: f.qd_rad_s,
    })
}

fn v3(a: [f32; 3]) -> Vector3<f64> {
    Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

fn to_f64(a: &[f32; NUM_JOINTS]) -> [f64; NUM_JOINTS] {
    a.map(|v| v as f64)
}

/// Damping only (`kd` N·m·s/rad, the robot profile's `safe_mode_kd`): what a motor does
/// in the safe mode.
fn safe_commands(kd: f32) -> [MotorCommand; NUM_JOINTS] {
    [MotorCommand {
        kd,
        ..Default::default()
    }; NUM_JOINTS]
}

/// The normal motor commands: PD on q̂ (rad) with the policy's training gains.
fn pd_commands(
    q_hat: &[f32; NUM_JOINTS],
    spec: &crate::runtime::spec::RuntimeSpec,
) -> [MotorCommand; NUM_JOINTS] {
    std::array::from_fn(|j| MotorCommand {
        q_des: q_hat[j],
        qd_des: 0.0,
        kp: spec.actuator.kp,
        kd: spec.actuator.kd,
        tau_ff: 0.0,
    })
}

impl crate::report::Report for DeploySummary {
    fn text(&self) -> String {
        let num = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let mut s = format!(
            "{:.1} s: distance {:.2} m, mean speed {:.2} m/s, estimator error (vx) {:.3} m/s{}, safe-mode events {}{}, fell {}",
            self.duration_s,
            num(self.distance_m),
            num(self.mean_speed_mps),
            num(self.est_err_vx_mps),
            self.est_err_vx_no_rg_mps
                .map(|e| format!(" (without RG contacts {e:.3})"))
                .unwrap_or_default(),
            self.safe_mode_events,
            self.safe_mode
                .first()
                .map(|e| format!(" (first at {:.2} s: {})", e.t_s, e.reason))
                .unwrap_or_default(),
            self.fell.map_or("unknown".to_string(), |f| f.to_string())
        );
        let r = &self.rhythm;
        if let Some(run) = &r.run {
            s += &format!("\nrhythm: {run}");
        }
        if let (Some(b), Some(w)) = (&r.before_window, &r.in_window) {
            s += &format!("\nbefore the window: {b}\nin the window: {w}");
        }
        if let Some(f) = &self.faults {
            let kinds: Vec<String> = f
                .by_kind
                .iter()
                .map(|k| format!("{} {}/{}", k.kind, k.caught, k.injected))
                .collect();
            s += &format!(
                "\nfaults caught / injected: {}; re-arms {}; resident memory {} kB at the start, {} kB at the end",
                kinds.join(", "),
                f.rearms,
                f.rss_kb.first().map_or(f64::NAN, |r| r[1]),
                f.rss_kb.last().map_or(f64::NAN, |r| r[1])
            );
        }
        if let Some(p) = &self.log {
            s += &format!("\nlog: {}", p.display());
        }
        s
    }
}
