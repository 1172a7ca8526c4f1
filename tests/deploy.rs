//! Deployment: leg kinematics against the simulator, the Kalman estimator on a scripted trot,
//! the deploy loop's faults and safe mode, and the MCAP log read back with the mcap crate.

use nalgebra::{UnitQuaternion, Vector3};
use rhyloc::config::{Config, SimConfig};
use rhyloc::deploy::estimator::{Estimator, EstimatorConfig, EstimatorInput};
use rhyloc::deploy::mock::MockWorld;
use rhyloc::deploy::{self, DeployOptions, LoopOptions};
use rhyloc::robot::kinematics::Kinematics;
use rhyloc::robot::{NUM_JOINTS, NUM_LEGS};
use rhyloc::scenario::{Gait, gait_targets};
use rhyloc::sim::{Sim, Terrain, Vector};

mod common;

fn model() -> rhyloc::robot::RobotModel {
    rhyloc::robot::urdf::load(&rhyloc::default_urdf_path()).unwrap()
}

/// The shipped policy's file.
fn shipped_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies/rhy_inc.safetensors")
}

/// A fresh runtime for `policy` (RG phases drawn with seed 0).
fn fresh_runtime(policy: &rhyloc::policy::Policy) -> rhyloc::policy::PolicyRuntime {
    use rand::SeedableRng;
    rhyloc::policy::PolicyRuntime::new(&policy.spec, &mut rand_chacha::ChaCha8Rng::seed_from_u64(0))
}

/// The shipped policy and a fresh runtime for it.
fn shipped_with_runtime() -> (rhyloc::policy::Policy, rhyloc::policy::PolicyRuntime) {
    let policy = rhyloc::policy::Policy::load(&shipped_path()).unwrap();
    let runtime = fresh_runtime(&policy);
    (policy, runtime)
}

fn quat(r: rhyloc::sim::Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ))
}

fn v3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

#[test]
fn leg_kinematics_put_the_feet_where_the_simulator_has_them() {
    let m = model();
    let kin = Kinematics::new(&m);
    let mut sim = Sim::new(&m, &SimConfig::default(), Terrain::Flat);
    let mut worst = 0.0f64;
    for k in 0..5 {
        let q: [f32; NUM_JOINTS] = std::array::from_fn(|j| {
            let base = [0.0, -0.8, 1.6][j % 3];
            base + 0.3 * ((k * 7 + j) as f32 * 1.3).sin()
        });
        sim.reset(Vector::ZERO, 0.4 * k as f32, &q, 0.3);
        let s = sim.state();
        let r = quat(s.base_rot_world);
        for l in 0..NUM_LEGS {
            let want = r.inverse() * (v3(s.foot_pos_world_m[l]) - v3(s.base_pos_world_m));
            let ql = [q[3 * l], q[3 * l + 1], q[3 * l + 2]].map(|v| v as f64);
            worst = worst.max((kin.foot_pos_body(l, ql) - want).norm());
        }
    }
    assert!(worst < 1e-4, "feet differ by {worst} m");
}

/// Feeds the estimator the simulator's exact IMU and joint readings while the scripted trot
/// walks; `contacts` chooses what it is told about the feet.
fn estimator_error_on_trot(with_contacts: bool, accel_bias: f64) -> f64 {
    let m = model();
    let cfg = SimConfig::default();
    let mut sim = Sim::new(&m, &cfg, Terrain::Flat);
    let s0 = sim.state();
    let q0 = s0.q_rad.map(|v| v as f64);
    let mut est = Estimator::new(
        EstimatorConfig::default(),
        Kinematics::new(&m),
        s0.base_pos_world_m.z as f64,
        quat(s0.base_rot_world),
        &q0,
    );
    let dt = 0.01;
    let mut v_prev = v3(s0.base_lin_vel_world);
    let (mut err, mut n) = (0.0, 0);
    for k in 0..600 {
        let s = sim.state();
        sim.set_q_target(&gait_targets(&m, Gait::Trot, s.time_s, &s));
        sim.step_n(20);
        let s = sim.state();
        let r = quat(s.base_rot_world);
        let v = v3(s.base_lin_vel_world);
        let a_world = (v - v_prev) / dt;
        v_prev = v;
        let accel_body =
            r.inverse() * (a_world + Vector3::new(0.0, 0.0, 9.81)) + Vector3::repeat(accel_bias);
        let contact_phase: [Option<f64>; NUM_LEGS] =
            std::array::from_fn(|l| s.foot_contact[l].then_some(0.5));
        est.step(&EstimatorInput {
            dt_s: dt,
            orientation: r,
            gyro_body: v3(s.base_ang_vel_body),
            accel_body,
            q: &s.q_rad.map(|v| v as f64),
            qd: &s.qd_rad_s.map(|v| v as f64),
            contact_phase: with_contacts.then_some(contact_phase),
        });
        if k >= 100 {
            let vb = r.inverse() * est.velocity_world();
            err += (vb.x - s.base_lin_vel_body.x as f64).abs();
            n += 1;
        }
    }
    err / n as f64
}

#[test]
fn the_estimator_tracks_a_trot_with_contacts_and_drifts_without() {
    let with = estimator_error_on_trot(true, 0.05);
    let without = estimator_error_on_trot(false, 0.05);
    assert!(with < 0.1, "with contacts: {with} m/s");
    assert!(
        without > 2.0 * with,
        "without contacts {without} vs with {with}"
    );
}

fn opts(policy: &std::path::Path, faults: &[&str], seconds: f64) -> DeployOptions {
    DeployOptions {
        policy: Some(policy.to_path_buf()),
        run: LoopOptions {
            compare_estimators: true,
            ..LoopOptions::constant([0.5, 0.0, 0.0], seconds)
        },
        world: MockWorld {
            faults: faults
                .iter()
                .map(|f| deploy::parse_fault(f).unwrap())
                .collect(),
            ..MockWorld::flat(1)
        },
        seed: 1,
    }
}

fn policy(dir: &std::path::Path) -> std::path::PathBuf {
    let ck = common::checkpoint(Config::default(), 60);
    let p = dir.join("policy.safetensors");
    ck.save(&p).unwrap();
    p
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rhyloc-deploy-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn faults_never_crash_the_loop_and_latch_the_safe_mode_with_a_reason() {
    let dir = tmp("faults");
    let p = policy(&dir);
    let m = model();
    // 10 % lost IMU frames: held over, counted, no safe mode from drops this short.
    let r = deploy::run_sim(&opts(&p, &["imu-drop:0.1"], 3.0), &m).unwrap();
    assert!(r.imu_frames_dropped > 10, "{r:?}");
    assert!(
        r.safe_mode.iter().all(|e| !e.reason.contains("IMU")),
        "{r:?}"
    );
    // A stuck encoder is found once it has read the same for STUCK_ENCODER_PERIODS (10)
    // periods after its onset reached the loop (sensor latency 16–28 ms): 1.1 to 1.14 s.
    let r = deploy::run_sim(&opts(&p, &["encoder-stuck:FR_knee@1"], 3.0), &m).unwrap();
    let e = r
        .safe_mode
        .iter()
        .find(|e| e.reason.contains("encoder FR_knee stuck"))
        .unwrap_or_else(|| panic!("{r:?}"));
    assert!(e.t_s >= 1.1 - 1e-9 && e.t_s < 1.15, "{e:?}");
    assert_eq!(r.safe_mode_events, 1, "latched: one event");
    // A corrupt frame (NaN) is refused when it reaches the loop, after the latency.
    let r = deploy::run_sim(&opts(&p, &["nan-frame:FR_knee@1"], 3.0), &m).unwrap();
    let e = &r.safe_mode[0];
    assert!(
        e.reason.contains("non-finite") && e.t_s >= 1.01 && e.t_s < 1.05,
        "{r:?}"
    );
    // A motor that stops answering is the driver's fault at once.
    let r = deploy::run_sim(&opts(&p, &["motor-silent:RL_hip@1"], 3.0), &m).unwrap();
    let e = &r.safe_mode[0];
    assert!(e.reason.contains("motor RL_hip does not answer"), "{r:?}");
    assert!((1.0..1.011).contains(&e.t_s), "{e:?}");
    // A 100 ms latency spike makes the frames stale: safe mode, said why.
    let r = deploy::run_sim(&opts(&p, &["latency-spike:100@1"], 3.0), &m).unwrap();
    assert!(
        r.safe_mode
            .first()
            .is_some_and(|e| e.reason.contains("stale") && e.t_s >= 1.0 && e.t_s < 1.1),
        "{r:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The soak, a minute of it: `deploy --sim --random-faults 6 --rearm-after 2 --log F`.
/// Every kind of fault comes, each ends in safe mode with its own reason, the operator's
/// re-arm starts the loop again after each, the process exits 0 (no panic), the log reads
/// back whole, and the resident memory stays within 25 % of where it started.
#[test]
fn a_minute_of_random_faults_each_caught_and_rearmed_with_the_log_whole() {
    let dir = tmp("soak");
    let log = dir.join("soak.mcap");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rhyloc"))
        .args([
            "deploy",
            "--sim",
            "--duration",
            "60",
            "--random-faults",
            "6",
        ])
        .args(["--rearm-after", "2", "--seed", "5", "--json", "--log"])
        .arg(&log)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = &r["faults"];
    let kinds = f["by_kind"].as_array().unwrap();
    assert_eq!(kinds.len(), 5);
    let injected: u64 = kinds.iter().map(|k| k["injected"].as_u64().unwrap()).sum();
    assert_eq!(injected, 6, "{f}");
    for k in kinds {
        assert!(k["injected"].as_u64().unwrap() >= 1, "{f}");
        assert_eq!(k["injected"], k["caught"], "{f}");
    }
    let entries = r["safe_mode_events"].as_u64().unwrap();
    assert_eq!(entries, 6, "one entry per fault: {r}");
    assert!(r["rearms"].as_u64().unwrap() >= entries - 1, "{r}");
    let rss = f["rss_kb"].as_array().unwrap();
    let (first, last) = (
        rss[0][1].as_f64().unwrap(),
        rss.last().unwrap()[1].as_f64().unwrap(),
    );
    assert!(last < 1.25 * first, "resident memory {first} → {last} kB");
    let bytes = std::fs::read(&log).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finalised log");
    let counted = summary.stats.expect("statistics").message_count;
    let mut streamed = 0usize;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        m.expect("a complete message");
        streamed += 1;
    }
    assert_eq!(streamed as u64, counted);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_mcap_log_reads_back_with_every_channel_and_monotonic_time() {
    use prost::Message;
    let dir = tmp("mcap");
    let p = policy(&dir);
    let log = dir.join("run.mcap");
    let mut o = opts(&p, &["imu-drop:0.2", "encoder-stuck:RL_hip@1.5"], 2.0);
    o.run.log = Some(log.clone());
    let m = model();
    let r = deploy::run_sim(&o, &m).unwrap();
    assert_eq!(r.log.as_deref(), Some(log.as_path()));
    let bytes = std::fs::read(&log).unwrap();
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    let mut last = 0u64;
    let mut tf_at = std::collections::BTreeMap::new();
    let mut contacts_at = std::collections::BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        assert!(
            msg.log_time >= last,
            "time went back on {}",
            msg.channel.topic
        );
        last = msg.log_time;
        let topic = msg.channel.topic.clone();
        *counts.entry(topic.clone()).or_default() += 1;
        if msg.channel.message_encoding != "json" {
            if topic == "/tf" {
                let schema = msg.channel.schema.as_ref().unwrap();
                assert_eq!(schema.name, "foxglove.FrameTransforms");
                let tf = foxglove::messages::FrameTransforms::decode(&msg.data[..]).unwrap();
                tf_at.insert(msg.log_time, tf);
            }
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        if topic == "/contacts" {
            contacts_at.insert(msg.log_time, v);
        }
    }
    for (topic, _) in deploy::log::TOPICS.iter().chain(&rhyloc::viz::TOPICS) {
        assert!(
            counts.get(*topic).copied().unwrap_or(0) > 0,
            "{topic} empty: {counts:?}"
        );
    }
    // One message per control period on the state topics, one transform per link in
    // each (and the estimated base).
    assert!(counts["/joint_states"] >= 190, "{counts:?}");
    assert_eq!(counts["/tf"], counts["/joint_states"]);
    assert!(last >= 1_900_000_000);
    // The feet the simulator has in contact sit on the ground, by the logged frames alone.
    let mut checked = 0;
    for (t, tf) in &tf_at {
        assert_eq!(tf.transforms.len(), 1 + 3 * NUM_LEGS + 1);
        let Some(c) = contacts_at.get(t) else {
            continue;
        };
        let parents: std::collections::BTreeMap<_, _> = tf
            .transforms
            .iter()
            .map(|x| (x.child_frame_id.as_str(), x))
            .collect();
        for (l, leg) in m.legs.iter().enumerate() {
            if c["true"][l].as_bool() != Some(true) {
                continue;
            }
            let mut frame = leg.bodies[2].link.as_str();
            let mut p = nalgebra::Point3::from(leg.foot.center_in_shank_m);
            while frame != "world" {
                let x = parents[frame];
                let (tr, ro) = (x.translation.unwrap(), x.rotation.unwrap());
                let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    ro.w, ro.x, ro.y, ro.z,
                ));
                p = q * p + Vector3::new(tr.x, tr.y, tr.z);
                frame = x.parent_frame_id.as_str();
            }
            assert!(
                (p.z - leg.foot.radius_m).abs() < 0.01,
                "a foot in contact at height {} (radius {})",
                p.z,
                leg.foot.radius_m
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_deploy_input_is_refused_with_what_is_wrong() {
    for (arg, want) in [
        ("imu-drop:1.5", "probability must be in [0, 1]"),
        ("encoder-stuck:XX_knee", "unknown joint 'XX_knee'"),
        ("encoder-stuck:12", "joint index must be 0–11"),
        ("latency-spike:abc", "'abc' is not a number"),
        ("melt:1", "unknown fault 'melt'"),
        ("imu-drop", "expected KIND:VALUE"),
        ("imu-drop:0.1@5", "imu-drop takes no @T"),
        (
            "encoder-stuck:FR_knee@nan",
            "time 'nan' must be a finite number of seconds ≥ 0",
        ),
        (
            "latency-spike:50@-1",
            "time '-1' must be a finite number of seconds ≥ 0",
        ),
        ("encoder-stuck:FR_knee@soon", "time 'soon' is not a number"),
    ] {
        let e = deploy::parse_fault(arg).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains(arg), "{arg}: {e}");
    }
    let d = deploy::parse_drag("-20,7.5@2-5").unwrap();
    assert_eq!(
        (d.force_world_n, d.from_s, d.to_s),
        ([-20.0, 7.5], 2.0, 5.0)
    );
    let e = deploy::parse_drag("-20@2-5").unwrap_err().to_string();
    assert!(e.contains("FX,FY@T0-T1"), "{e}");
    assert!(deploy::parse_drag("1,0@5-2").is_err());
    assert!(deploy::parse_command("1,0").is_err());
    let dir = tmp("sched");
    let f = dir.join("s.txt");
    std::fs::write(&f, "# t vx vy wz\n0 0.5 0 0\n2, 1.0, 0, 0.3\n").unwrap();
    let s = deploy::read_schedule(&f).unwrap();
    assert_eq!(s.len(), 2);
    assert_eq!(s[1].command, [1.0, 0.0, 0.3]);
    std::fs::write(&f, "0 0.5 0 0\n0 1 0 0\n").unwrap();
    let e = deploy::read_schedule(&f).unwrap_err().to_string();
    assert!(
        e.contains("s.txt") && e.contains("line 2") && e.contains("increase"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The shipped policy on the virtual robot: it walks at the commanded 1 m/s and
/// the estimator with RG contacts follows the true forward speed within 0.1 m/s, far closer
/// than the one without contacts run on the same data.
#[test]
fn the_shipped_policy_walks_at_1_mps_with_the_estimator_within_0_1() {
    let shipped = shipped_path();
    let mut o = opts(&shipped, &[], 10.0);
    o.run.schedule[0].command = [1.0, 0.0, 0.0];
    (o.seed, o.world.seed) = (0, 0);
    let r = deploy::run_sim(&o, &model()).unwrap();
    assert!(r.fell == Some(false) && r.safe_mode_events == 0, "{r:?}");
    assert!((r.mean_speed_mps.unwrap() - 1.0).abs() < 0.15, "{r:?}");
    let with = r.est_err_vx_mps.unwrap();
    assert!(with <= 0.1, "{r:?}");
    let without = r.est_err_vx_no_rg_mps.unwrap();
    assert!(without > 3.0 * with, "{r:?}");
}

/// The summary's speed and rhythm, recomputed from the periods the loop reports: only those
/// from `--score-from` on count, and only while the policy acts for the rhythm.
#[test]
fn scores_start_at_score_from_and_match_the_periods_they_come_from() {
    let m = rhyloc::robot::bundled().unwrap();
    let (policy, runtime) = shipped_with_runtime();
    let mut drv =
        deploy::mock::MockDriver::standing(&m, &policy.config.sim, MockWorld::flat(0)).unwrap();
    let opts = LoopOptions {
        score_from_s: 2.0,
        ..LoopOptions::constant([1.0, 0.0, 0.0], 3.0)
    };
    let (mut speeds, mut swing, mut legs) = (Vec::new(), 0usize, 0usize);
    let r = deploy::run(&mut drv, &policy, &m, runtime, &opts, |p| {
        if p.t_s < 2.0 {
            return;
        }
        speeds.push(p.truth.unwrap().base_lin_vel_body.x as f64);
        if p.action.is_some() {
            let rhythm = p.runtime.rhythm();
            legs += NUM_LEGS;
            swing += (0..NUM_LEGS).filter(|&l| !rhythm.stance(l)).count();
        }
    })
    .unwrap();
    assert_eq!(speeds.len(), 100, "1 s of periods at 100 Hz");
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    assert!((r.mean_speed_mps.unwrap() - mean).abs() < 1e-12, "{r:?}");
    let share = r.rhythm.run.unwrap().swing_share;
    assert!((share - swing as f64 / legs as f64).abs() < 1e-12, "{r:?}");
}

/// The mock's rope pulls: a 20 N drag against the walking direction from 1 s to 3 s slows
/// the robot while it lasts (world −x, the robot heading +x), and the same run without it
/// does not slow.
#[test]
fn the_mock_drag_pulls_the_robot_back_while_it_lasts() {
    let m = rhyloc::robot::bundled().unwrap();
    let policy = rhyloc::policy::Policy::load(&shipped_path()).unwrap();
    let window_vx = |drag: Option<deploy::mock::Drag>| {
        let runtime = fresh_runtime(&policy);
        let world = MockWorld {
            drag,
            ..MockWorld::flat(0)
        };
        let mut drv = deploy::mock::MockDriver::standing(&m, &policy.config.sim, world).unwrap();
        let opts = LoopOptions::constant([1.0, 0.0, 0.0], 3.0);
        let (mut sum, mut n) = (0.0f64, 0usize);
        deploy::run(&mut drv, &policy, &m, runtime, &opts, |p| {
            if p.t_s >= 1.5 {
                sum += p.truth.unwrap().base_lin_vel_world.x as f64;
                n += 1;
            }
        })
        .unwrap();
        sum / n as f64
    };
    let free = window_vx(None);
    let pulled = window_vx(Some(deploy::parse_drag("-20,0@1-3").unwrap()));
    assert!(free > 0.8, "walks at 1 m/s without the rope: {free}");
    assert!(pulled < free - 0.05, "pulled {pulled} m/s against {free}");
}

/// A driver that has no frame for its first `silent` reads, as a robot booting: otherwise
/// the mock.
struct Booting {
    mock: deploy::mock::MockDriver,
    silent: usize,
}

impl deploy::driver::Driver for Booting {
    fn now_s(&self) -> f64 {
        self.mock.now_s()
    }
    fn read(&mut self) -> Result<Option<deploy::driver::SensorFrame>, deploy::driver::DriverFault> {
        let frame = self.mock.read()?;
        if self.silent > 0 {
            self.silent -= 1;
            return Ok(None);
        }
        Ok(frame)
    }
    fn write(
        &mut self,
        cmd: &[deploy::driver::MotorCommand; NUM_JOINTS],
    ) -> Result<(), deploy::driver::DriverFault> {
        self.mock.write(cmd)
    }
    fn advance(&mut self, dt_s: f64) -> Result<(), deploy::driver::DriverFault> {
        self.mock.advance(dt_s)
    }
    fn ground_truth(&self) -> Option<&dyn deploy::driver::GroundTruth> {
        self.mock.ground_truth()
    }
}

/// The loop's state, whether the policy acted and whether the motors got damping only, in
/// every period of a 2 s run on a driver silent for its first `silent` reads, with a stuck
/// encoder at 1 s; and the time of the one safe-mode entry.
fn loop_states(silent: usize) -> (Vec<(f64, deploy::LoopState, bool, bool)>, f64) {
    let m = rhyloc::robot::bundled().unwrap();
    let (policy, runtime) = shipped_with_runtime();
    let world = MockWorld {
        faults: vec![deploy::parse_fault("encoder-stuck:FR_knee@1").unwrap()],
        ..MockWorld::flat(0)
    };
    let mock = deploy::mock::MockDriver::standing(&m, &policy.config.sim, world).unwrap();
    let mut drv = Booting { mock, silent };
    let opts = LoopOptions::constant([0.5, 0.0, 0.0], 2.0);
    let mut states = Vec::new();
    let r = deploy::run(&mut drv, &policy, &m, runtime, &opts, |p| {
        let damping_only = p.motor.iter().all(|c| c.kp == 0.0 && c.tau_ff == 0.0);
        states.push((p.t_s, p.state, p.action.is_some(), damping_only));
        if p.safe_mode_entered.is_some() {
            assert_eq!(
                p.state,
                deploy::LoopState::Damping,
                "entry at t = {}",
                p.t_s
            );
        }
    })
    .unwrap();
    assert_eq!(r.safe_mode.len(), 1, "latched: one entry; {r:?}");
    assert_eq!(states.len(), 200);
    (states, r.safe_mode[0].t_s)
}

/// Safe (the standing pose under PD, the policy idle) for the periods without a frame,
/// running from the first frame, damping only from the fault on, latched: the policy never
/// acts again. A driver silent for longer than the checker waits (`MAX_HELD_PERIODS`) goes
/// from safe straight to damping, and frames arriving later change nothing.
#[test]
fn the_loop_goes_safe_running_damping_and_stays_damping() {
    use deploy::LoopState as S;
    use deploy::safety::MAX_HELD_PERIODS;
    let wait = MAX_HELD_PERIODS as usize;
    for silent in [0, wait, wait + 2] {
        let (states, t_fault) = loop_states(silent);
        if silent > wait {
            // The fault is the silence itself: at the period after the checker's wait.
            assert!((t_fault - wait as f64 * 0.01).abs() < 1e-9, "{t_fault}");
        } else {
            assert!(t_fault > 1.0 && t_fault < 1.2, "{t_fault}");
        }
        for (i, &(t, s, acted, damping_only)) in states.iter().enumerate() {
            let expect = match i {
                _ if t >= t_fault - 1e-9 => S::Damping,
                i if i < silent => S::Safe,
                _ => S::Running,
            };
            assert_eq!(s, expect, "silent {silent}: period {i} at {t} s");
            assert_eq!(acted, s == S::Running, "period {i}");
            assert_eq!(damping_only, s == S::Damping, "period {i}");
        }
    }
}
