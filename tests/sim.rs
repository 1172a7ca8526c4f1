#![allow(clippy::needless_range_loop)] // joint-indexed arrays compared side by side
//! The simulator's behaviour: the robot stands, trots, survives a push, lands a drop, on
//! flat ground and hills; readouts are consistent; stepping is deterministic.

use rapier3d::math::Vector;
use rhyloc::config::{SimConfig, TerrainConfig, TerrainKind};
use rhyloc::robot::{self, NUM_JOINTS, RobotModel};
use rhyloc::scenario::{self, Gait, Report, Scenario};
use rhyloc::sim::{Sim, Terrain, parallel};

/// The articulated step against rapier's pipeline (one test binary: each one links the
/// whole library).
#[path = "sim/articulated.rs"]
mod articulated;

fn model() -> RobotModel {
    robot::urdf::load(&rhyloc::default_urdf_path()).expect("bundled URDF loads")
}

fn run(sc: Scenario) -> Report {
    scenario::run(&model(), &SimConfig::default(), &sc).expect("scenario runs")
}

fn assert_stands(r: &Report) {
    assert!(!r.fell, "fell: {r:?}");
    assert!(
        (0.24..=0.32).contains(&r.base_height_final_m),
        "final base height out of 0.24–0.32 m: {r:?}"
    );
}

#[test]
fn stands_10s_on_flat() {
    let r = run(Scenario::default());
    assert_stands(&r);
    assert!(r.max_tilt_rad < 0.1, "{r:?}");
    assert!(
        r.forward_speed_mean_m_s.abs() < 1e-3,
        "a standing robot drifts: {r:?}"
    );
    assert!((r.sim_seconds - 10.0).abs() < 1e-3);
}

#[test]
fn stands_10s_on_hills() {
    for seed in [0, 1, 2] {
        let r = run(Scenario {
            terrain: TerrainKind::Hills,
            seed,
            ..Scenario::default()
        });
        assert_stands(&r);
        assert!(r.max_tilt_rad < 0.1, "seed {seed}: {r:?}");
    }
}

#[test]
fn trots_10s_on_flat_without_falling() {
    let r = run(Scenario {
        gait: Gait::Trot,
        ..Scenario::default()
    });
    assert!(!r.fell, "{r:?}");
    // Forward, at a walking pace: 2.5 strides/s of a few centimetres to about 0.2 m each.
    assert!(
        (0.1..0.5).contains(&r.forward_speed_mean_m_s),
        "scripted trot's mean speed: {r:?}"
    );
    assert!(r.base_height_min_m > 0.2, "{r:?}");
}

#[test]
fn trot_lifts_feet_and_moves_forward() {
    // The scripted trot must make and break contacts and carry the robot forward.
    let m = model();
    let cfg = SimConfig::default();
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    let mut airborne = [0usize; 4];
    let start = sim.state().base_pos_world_m;
    for _ in 0..300 {
        let s = sim.state();
        sim.set_q_target(&scenario::gait_targets(&m, Gait::Trot, sim.time_s(), &s));
        sim.step_n(20);
        for (l, c) in sim.state().foot_contact.iter().enumerate() {
            airborne[l] += usize::from(!c);
        }
    }
    for (l, n) in airborne.iter().enumerate() {
        assert!(
            (60..=240).contains(n),
            "leg {l} airborne in {n} of 300 samples"
        );
    }
    let moved = sim.state().base_pos_world_m - start;
    assert!(moved.x > 0.3, "3 s of trot moved the base by {moved:?}");
}

#[test]
fn survives_a_50n_lateral_push_for_0_2s() {
    for f in [50.0, -50.0] {
        let r = run(Scenario {
            gait: Gait::Balance,
            push_newtons: f,
            ..Scenario::default()
        });
        assert_stands(&r);
        assert!(
            r.max_tilt_rad > 0.1,
            "the push must really move the robot: {r:?}"
        );
    }
}

#[test]
fn a_pure_pose_hold_topples_under_a_60n_push_and_that_is_detected() {
    // Fall detection (trunk–ground contact) must fire when the robot really falls.
    let r = run(Scenario {
        gait: Gait::Stand,
        push_newtons: 60.0,
        ..Scenario::default()
    });
    assert!(r.fell, "{r:?}");
    assert!(r.max_tilt_rad > 1.0, "{r:?}");
}

#[test]
fn lands_a_drop_from_0_5m_and_stands() {
    for gait in [Gait::Stand, Gait::Balance] {
        let r = run(Scenario {
            gait,
            drop_height_m: 0.5,
            ..Scenario::default()
        });
        assert_stands(&r);
        assert!(
            r.base_height_min_m < 0.24,
            "a real landing compresses the legs: {r:?}"
        );
    }
}

#[test]
fn readouts_match_the_pose_it_was_placed_in() {
    let m = model();
    let cfg = SimConfig::default();
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    let mut q = robot::q_ref().map(|v| v as f32);
    q[0] = 0.2;
    q[4] = -0.5;
    q[8] = 2.0;
    q[9] = -0.3;
    sim.reset(Vector::new(1.0, -2.0, 0.0), 0.7, &q, 0.3);
    let s = sim.state();
    for j in 0..NUM_JOINTS {
        assert!(
            (s.q_rad[j] - q[j]).abs() < 1e-4,
            "joint {j}: {} vs {}",
            s.q_rad[j],
            q[j]
        );
        assert_eq!(s.qd_rad_s[j], 0.0);
    }
    assert!((s.base_pos_world_m.x - 1.0).abs() < 1e-6);
    assert!((s.base_pos_world_m.y + 2.0).abs() < 1e-6);
    let min_foot = s.foot_height_m.iter().cloned().fold(f32::MAX, f32::min);
    assert!(
        (min_foot - 0.3).abs() < 1e-4,
        "lowest foot {min_foot} m above ground"
    );
    assert!(!s.foot_contact.iter().any(|&c| c) && !s.trunk_contact);
    // Yaw 0.7 about z: the body x axis points at 0.7 rad.
    let x_world = s.base_rot_world * Vector::X;
    assert!((x_world.y.atan2(x_world.x) - 0.7).abs() < 1e-5);
}

/// Mean depth of the four standing feet below the ground after 1 s (m).
fn standing_sink_m(cfg: &SimConfig) -> f32 {
    let mut sim = Sim::new(
        &model(),
        cfg,
        Terrain::new(TerrainKind::Flat, &cfg.terrain, 0),
    );
    sim.step_n(2000);
    -sim.state().foot_height_m.iter().sum::<f32>() / 4.0
}

#[test]
fn contact_sink_goes_as_one_over_frequency_squared() {
    // rapier's contact spring is k = m·(2πf)², so a standing foot's static sink under the
    // same load goes as 1/f²: (150/60)² = 6.25 between rapier's default 60 Hz and the
    // configured 150 Hz, at which the feet stay within 2 mm of the ground.
    let at = |f: f64| {
        standing_sink_m(&SimConfig {
            contact_frequency_hz: f,
            ..SimConfig::default()
        })
    };
    let (sink_60, sink_150) = (at(60.0), at(150.0));
    let ratio = sink_60 / sink_150;
    assert!(
        sink_150 > 0.0 && sink_150 < 0.002,
        "150 Hz: feet {sink_150} m deep"
    );
    assert!(
        (ratio - 6.25).abs() < 0.3,
        "sink 60 Hz / 150 Hz = {ratio} ({sink_60} / {sink_150} m)"
    );
}

#[test]
fn standing_feet_touch_and_sit_on_the_ground() {
    let m = model();
    let cfg = SimConfig::default();
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    sim.step_n(2000);
    let s = sim.state();
    assert!(s.foot_contact.iter().all(|&c| c), "{:?}", s.foot_contact);
    for h in s.foot_height_m {
        assert!(h.abs() < 0.002, "foot height {h} m: feet sink or float");
    }
    for v in s.foot_vel_world {
        assert!(v.length() < 0.01, "standing foot moves at {v:?}");
    }
    // The PD holds the pose against gravity: knees sag a little, not much.
    let q_ref = robot::q_ref();
    for j in 0..NUM_JOINTS {
        assert!(
            (s.q_rad[j] as f64 - q_ref[j]).abs() < 0.08,
            "joint {j} at {}",
            s.q_rad[j]
        );
    }
    // Torques carry the weight: Σ|τ| clearly positive, none saturated.
    assert!(s.tau_nm.iter().map(|t| t.abs()).sum::<f32>() > 5.0);
    assert!(s.tau_nm.iter().all(|t| t.abs() < 18.0));
}

#[test]
fn a_raised_target_moves_the_joint_up_with_positive_velocity() {
    let m = model();
    let cfg = SimConfig::default();
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    sim.reset(Vector::ZERO, 0.0, &robot::q_ref().map(|v| v as f32), 1.0);
    let mut q = robot::q_ref().map(|v| v as f32);
    q[2] += 0.3; // FR knee
    sim.set_q_target(&q);
    sim.step_n(10);
    let s = sim.state();
    assert!(s.qd_rad_s[2] > 0.5, "knee velocity {}", s.qd_rad_s[2]);
    assert!(s.tau_nm[2] > 0.0);
    sim.step_n(400);
    let s = sim.state();
    assert!(
        (s.q_rad[2] - q[2]).abs() < 0.05,
        "knee at {} for target {}",
        s.q_rad[2],
        q[2]
    );
}

#[test]
fn hills_height_query_matches_the_collider_surface() {
    use rapier3d::parry::query::Ray;
    let cfg = TerrainConfig::default();
    let t = Terrain::new(TerrainKind::Hills, &cfg, 7);
    let Terrain::Hills(grid) = &t else {
        panic!("hills expected")
    };
    let max_h = grid.max_abs_height_m();
    assert!(max_h <= cfg.amplitude_m as f32 + 1e-6, "{max_h}");
    assert!(
        max_h > 0.3 * cfg.amplitude_m as f32,
        "hills are flat: {max_h}"
    );
    let c = t.collider();
    // Off the grid lines: parry's ray cast can miss exactly through a vertex.
    for k in 0..200 {
        let x = -14.987 + 0.1537 * k as f32;
        let y = 9.0113 - 0.0913 * k as f32;
        let ray = Ray::new(Vector::new(x, y, 1.0), Vector::new(0.0, 0.0, -1.0));
        let toi = c
            .shape
            .cast_ray(&c.position, &ray, 10.0, true)
            .expect("ray hits the heightfield");
        let surface = 1.0 - toi;
        let h = t.height_at(x, y);
        assert!(
            (surface - h).abs() < 1e-5,
            "at ({x}, {y}): collider {surface}, query {h}"
        );
    }
}

#[test]
fn same_seed_same_state_for_any_thread_count() {
    let m = model();
    let cfg = SimConfig::default();
    let make = || -> Vec<Sim> {
        (0..6)
            .map(|i| {
                let kind = if i % 2 == 0 {
                    TerrainKind::Flat
                } else {
                    TerrainKind::Hills
                };
                let mut s = Sim::new(&m, &cfg, Terrain::new(kind, &cfg.terrain, i));
                let mut q = robot::q_ref().map(|v| v as f32);
                q[(i as usize * 5) % NUM_JOINTS] += 0.2;
                s.set_q_target(&q);
                s.push(Vector::new(0.0, 10.0 * i as f32, 0.0), 0.1);
                s
            })
            .collect()
    };
    let states = |threads: usize| {
        let pool = parallel::pinned_pool(threads);
        let mut sims = make();
        parallel::step_all(&pool, &mut sims, 500);
        sims.iter().map(|s| s.state()).collect::<Vec<_>>()
    };
    let one = states(1);
    let two = states(2);
    let three = states(3);
    assert_eq!(one, two);
    assert_eq!(one, three);
    // …and the worlds really differ from each other.
    assert_ne!(one[0].q_rad, one[2].q_rad);
}

#[test]
fn motor_strength_and_friction_change_the_outcome() {
    let m = model();
    let cfg = SimConfig::default();
    let mut weak = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    weak.set_motor_strength(0.5);
    let mut strong = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    weak.step_n(2000);
    strong.step_n(2000);
    // Half the motor strength: the knees sag about twice as far.
    let sag = |s: &Sim| s.state().q_rad[2] - robot::Q_REF_LEG[2] as f32;
    assert!(
        sag(&weak) > 1.6 * sag(&strong),
        "{} vs {}",
        sag(&weak),
        sag(&strong)
    );

    // A lateral push slides the feet on ice but not on rubber.
    let slide = |mu: f32| {
        let mut s = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
        s.set_friction(mu);
        s.step_n(200);
        let before = s.state().foot_pos_world_m[0];
        s.push(Vector::new(40.0, 0.0, 0.0), 0.3);
        s.step_n(600);
        (s.state().foot_pos_world_m[0] - before).length()
    };
    let (ice, rubber) = (slide(0.05), slide(1.0));
    assert!(
        ice > 0.05 && rubber < 0.02,
        "ice {ice} m, rubber {rubber} m"
    );
}

#[test]
fn a_snapshot_continues_bit_for_bit() {
    let m = model();
    let cfg = SimConfig::default();
    for kind in [TerrainKind::Flat, TerrainKind::Hills] {
        let terrain = Terrain::new(kind, &cfg.terrain, 3);
        let mut a = Sim::new(&m, &cfg, terrain.clone());
        let drive = |s: &mut Sim, samples: usize| {
            for _ in 0..samples {
                let st = s.state();
                s.set_q_target(&scenario::gait_targets(&m, Gait::Trot, s.time_s(), &st));
                s.step_n(20);
            }
        };
        a.push(Vector::new(0.0, 30.0, 0.0), 0.6);
        drive(&mut a, 30);
        let mut b = Sim::from_snapshot(&a.snapshot(), terrain).unwrap();
        drive(&mut a, 100);
        drive(&mut b, 100);
        assert_eq!(a.state(), b.state(), "{kind:?}");
        assert_eq!(a.snapshot(), b.snapshot(), "{kind:?}");
    }
}

/// Snapshots keep the actuator layout of older checkpoints (kp, kd, one torque and one
/// speed); restoring environments puts a per-role, rated-speed motor back from the config.
#[test]
fn restored_environments_keep_a_per_role_motor() {
    use rhyloc::config::Config;
    use rhyloc::env::vec_env::VecEnv;
    use rhyloc::per_role::PerRole;
    use rhyloc::sim::Actuator;
    let m = robot::bundled().unwrap();
    let mut cfg = Config::default();
    (cfg.env.num_envs, cfg.env.threads) = (2, 1);
    cfg.sim.torque_limit_nm = PerRole::Roles([18.0, 18.0, 28.0]);
    cfg.sim.speed_limit_rad_s = PerRole::Roles([40.0, 40.0, 25.7]);
    cfg.sim.rated_speed_rad_s = PerRole::Roles([28.5, 28.5, 18.3]);
    let v = VecEnv::new(&cfg, &m);
    let want = Actuator::from_config(&cfg.sim);
    assert_eq!(*v.env(1).sim().actuator(), want);
    let bytes = v.snapshot();
    // The bare snapshot holds the ab/ad role's limits only.
    let bare = Sim::from_snapshot(&v.env(0).sim().snapshot(), Terrain::Flat).unwrap();
    assert_eq!(bare.actuator().torque_limit_nm, PerRole::All(18.0));
    let r = VecEnv::restore(&cfg, &m, &bytes).unwrap();
    for i in 0..2 {
        assert_eq!(*r.env(i).sim().actuator(), want);
    }
}
