#![allow(clippy::needless_range_loop)] // joint-indexed arrays compared side by side
//! The articulated step (`sim.engine = "articulated"`) against rapier's pipeline
//! (`"pipeline"`): the same robot under the same joint targets, or the shipped policy,
//! follows the same trajectory bit for bit, on flat ground and on hills, through a push and
//! a drop (the articulated step does the pipeline's arithmetic in the pipeline's order);
//! snapshots continue exactly.

use rapier3d::math::Vector;
use rhyloc::config::{Engine, SimConfig, TerrainKind};
use rhyloc::robot::{self, NUM_JOINTS, NUM_LEGS, RobotModel};
use rhyloc::scenario::{self, Gait};
use rhyloc::sim::{RESET_CLEARANCE_M, RobotState, Sim, Terrain};

fn model() -> RobotModel {
    robot::urdf::load(&rhyloc::default_urdf_path()).expect("bundled URDF loads")
}

fn config(engine: Engine) -> SimConfig {
    SimConfig {
        engine,
        ..SimConfig::default()
    }
}

/// What a run does: the gait, the ground, a lateral push (N) at 1 s for 0.2 s, the height
/// the robot is dropped from (m).
#[derive(Clone, Copy)]
struct Run {
    gait: Gait,
    terrain: TerrainKind,
    push_n: f32,
    drop_m: f32,
    seconds: f64,
}

/// The state after every policy-rate sample of `run` on `engine`.
fn trajectory(model: &RobotModel, cfg: &SimConfig, run: Run) -> Vec<RobotState> {
    let terrain = Terrain::new(run.terrain, &cfg.terrain, 3);
    let mut sim = Sim::new(model, cfg, terrain);
    assert_eq!(sim.engine(), cfg.engine);
    let q0 = model.q_ref_rad().map(|v| v as f32);
    sim.reset(Vector::ZERO, 0.3, &q0, RESET_CLEARANCE_M.max(run.drop_m));
    let steps_per_sample = (scenario::SAMPLE_PERIOD_S / cfg.dt_s).round() as usize;
    let samples = (run.seconds / scenario::SAMPLE_PERIOD_S).round() as usize;
    let mut out = Vec::with_capacity(samples);
    for i in 0..samples {
        if run.push_n != 0.0 && i == (scenario::PUSH_START_S / scenario::SAMPLE_PERIOD_S) as usize {
            sim.push(Vector::new(0.0, run.push_n, 0.0), scenario::PUSH_DURATION_S);
        }
        let s = sim.state();
        sim.set_q_target(&scenario::gait_targets(model, run.gait, sim.time_s(), &s));
        sim.step_n(steps_per_sample);
        out.push(sim.state());
    }
    out
}

/// The largest joint-angle and trunk-position differences between the two engines over
/// `run`, and whether their foot contacts ever differed.
fn compare(run: Run) -> (f32, f32, usize) {
    let model = model();
    let a = trajectory(&model, &config(Engine::Pipeline), run);
    let b = trajectory(&model, &config(Engine::Articulated), run);
    let (mut dq, mut dp, mut contact_diffs) = (0.0f32, 0.0f32, 0);
    for (sa, sb) in a.iter().zip(&b) {
        for j in 0..NUM_JOINTS {
            dq = dq.max((sa.q_rad[j] - sb.q_rad[j]).abs());
        }
        dp = dp.max((sa.base_pos_world_m - sb.base_pos_world_m).length());
        contact_diffs += (0..NUM_LEGS)
            .filter(|&l| sa.foot_contact[l] != sb.foot_contact[l])
            .count();
    }
    (dq, dp, contact_diffs)
}

fn assert_same(run: Run) {
    let (dq, dp, contacts) = compare(run);
    assert!(
        dq == 0.0 && dp == 0.0 && contacts == 0,
        "joint angles differ by up to {dq:.3e} rad, the trunk by {dp:.3e} m ({contacts} foot-contact samples differ)"
    );
}

const TROT: Run = Run {
    gait: Gait::Trot,
    terrain: TerrainKind::Flat,
    push_n: 0.0,
    drop_m: 0.0,
    seconds: 2.0,
};

#[test]
fn the_scripted_trot_on_flat_ground_follows_the_pipeline() {
    assert_same(TROT);
}

#[test]
fn the_scripted_trot_on_hills_follows_the_pipeline() {
    assert_same(Run {
        terrain: TerrainKind::Hills,
        ..TROT
    });
}

#[test]
fn a_push_and_a_drop_follow_the_pipeline() {
    assert_same(Run {
        gait: Gait::Balance,
        push_n: 50.0,
        ..TROT
    });
    assert_same(Run {
        gait: Gait::Stand,
        drop_m: 0.3,
        ..TROT
    });
}

#[test]
fn an_articulated_snapshot_continues_bit_for_bit() {
    let model = model();
    let cfg = config(Engine::Articulated);
    let mut sim = Sim::new(
        &model,
        &cfg,
        Terrain::new(TerrainKind::Flat, &cfg.terrain, 0),
    );
    let step = |sim: &mut Sim| {
        let s = sim.state();
        sim.set_q_target(&scenario::gait_targets(
            &model,
            Gait::Trot,
            sim.time_s(),
            &s,
        ));
        sim.step_n(20);
    };
    for _ in 0..50 {
        step(&mut sim);
    }
    let bytes = sim.snapshot();
    let mut copy = Sim::from_snapshot(&bytes, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0))
        .expect("the snapshot restores");
    for _ in 0..50 {
        step(&mut sim);
        step(&mut copy);
    }
    assert_eq!(sim.state(), copy.state());
}

#[test]
fn more_than_one_substep_is_refused_for_the_articulated_step() {
    let cfg = SimConfig {
        engine: Engine::Articulated,
        solver_iterations: 2,
        ..SimConfig::default()
    };
    let e = cfg.validate("test.toml").unwrap_err().to_string();
    assert!(
        e.contains("sim.solver_iterations = 2") && e.contains("sim.engine"),
        "{e}"
    );
}

/// The shipped policy at 1 m/s for `seconds` on `engine`: the state after every policy step.
fn shipped_policy_run(engine: Engine, terrain: TerrainKind, seconds: f64) -> Vec<RobotState> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut policy =
        rhyloc::policy::Policy::load(&root.join("assets/policies/rhy_inc.safetensors")).unwrap();
    policy.config.sim.engine = engine;
    let model = rhyloc::robot::load(None, None).unwrap();
    let setup = rhyloc::eval::EvalSetup {
        terrain,
        pushes: false,
        episode_s: seconds,
        score_from_s: 0.0,
        seed: 1,
    };
    let mut states = Vec::new();
    rhyloc::eval::run_episode_observed(&policy, &model, &setup, [1.0, 0.0, 0.0], 0, &mut |_, s| {
        states.push(*s)
    });
    states
}

#[test]
fn the_shipped_policy_at_1_m_s_follows_the_pipeline() {
    for terrain in [TerrainKind::Flat, TerrainKind::Hills] {
        let a = shipped_policy_run(Engine::Pipeline, terrain, 2.0);
        let b = shipped_policy_run(Engine::Articulated, terrain, 2.0);
        assert_eq!(a.len(), b.len());
        let (mut dq, mut dp) = (0.0f32, 0.0f32);
        for (sa, sb) in a.iter().zip(&b) {
            for j in 0..NUM_JOINTS {
                dq = dq.max((sa.q_rad[j] - sb.q_rad[j]).abs());
            }
            dp = dp.max((sa.base_pos_world_m - sb.base_pos_world_m).length());
        }
        assert!(
            dq == 0.0 && dp == 0.0,
            "{terrain:?}: joint angles differ by up to {dq:.3e} rad, the trunk by {dp:.3e} m"
        );
        let moved = b.last().unwrap().base_pos_world_m - b[0].base_pos_world_m;
        assert!(
            moved.truncate().length() > 1.0,
            "{terrain:?}: it walks ({moved:?} in 2 s)"
        );
    }
}
