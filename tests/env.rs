//! The environment: observation layout per mode, configs, latency, increments, pushes,
//! randomisation, time-outs vs terminations, determinism across thread counts.

use rapier3d::math::Vector;
use rhyloc::action::ActionMode;
use rhyloc::config::Config;
use rhyloc::env::vec_env::VecEnv;
use rhyloc::env::{Env, EnvParams, on_hills};
use rhyloc::policy::obs::{self, ObsState};
use rhyloc::rhythm::Rhythm;
use rhyloc::robot::{self, RobotModel};
use rhyloc::sim::Terrain;

fn model() -> RobotModel {
    robot::urdf::load(&rhyloc::default_urdf_path()).unwrap()
}

/// A calm configuration: flat, no noise, no pushes, no randomisation.
fn calm(mode: ActionMode, n: usize) -> Config {
    let mut c = Config::default();
    c.env.mode = mode;
    c.env.num_envs = n;
    c.env.hills_fraction = 0.0;
    c.env.noise.enabled = false;
    c.env.push.enabled = false;
    c.env.randomization.enabled = false;
    c
}

#[test]
fn observation_order_and_size_for_every_mode() {
    let s = ObsState {
        lin_vel_body: Vector::new(1.0, 2.0, 3.0),
        ang_vel_body: Vector::new(4.0, 5.0, 6.0),
        gravity_body: Vector::new(7.0, 8.0, 9.0),
        q_rad: std::array::from_fn(|j| 10.0 + j as f32),
        qd_rad_s: std::array::from_fn(|j| 30.0 + j as f32),
    };
    let q_target: [f32; 12] = std::array::from_fn(|j| 100.0 + 2.0 * j as f32);
    let rhythm = Rhythm {
        phase: [0.0, 1.0, 2.0, 3.0],
        freq_hz: [0.5, 1.5, 2.5, 3.5],
    };
    for mode in ActionMode::ALL {
        let mut out = vec![f32::NAN; mode.obs_dim()];
        obs::build(mode, &[0.1, 0.2, 0.3], &s, &q_target, &rhythm, &mut out);
        assert!(
            out.iter().all(|v| v.is_finite()),
            "{mode:?}: every slot written"
        );
        let names = obs::names(mode);
        assert_eq!(names.len(), out.len());
        let unique: std::collections::BTreeSet<_> = names.iter().collect();
        assert_eq!(unique.len(), names.len(), "{mode:?}: a name twice");
        assert_eq!(&out[0..3], &[0.1, 0.2, 0.3]);
        assert_eq!(&out[3..12], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        assert_eq!(out[12], 10.0);
        assert_eq!(out[23], 21.0);
        assert_eq!(out[24], 30.0);
        assert_eq!(out[35], 41.0);
        // q_e = q̂ − q
        assert_eq!(out[36], 100.0 - 10.0);
        assert_eq!(out[47], 122.0 - 21.0);
        if mode.has_rg() {
            for i in 0..4 {
                let p = rhythm.phase[i];
                assert_eq!(out[48 + 2 * i], p.sin());
                assert_eq!(out[49 + 2 * i], p.cos());
                assert_eq!(out[56 + i], rhythm.freq_hz[i]);
            }
        }
    }
    let names = obs::names(ActionMode::RhyInc);
    assert_eq!(names[12], "q_FR_abad");
    assert_eq!(names[47], "q_err_RL_knee");
    assert_eq!(names[48], "sin_phase_FR");
    assert_eq!(names[59], "freq_RL");
}

#[test]
fn bundled_configs_parse_with_the_paper_values() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let want = [
        ("pos", [0.6, 1.2, 1.2, 7.5]),
        ("inc", [0.7, 1.0, 1.0, 1.0]),
        ("rhy_pos", [0.8, 1.2, 1.2, 7.5]),
        ("rhy_inc", [1.0, 1.0, 1.0, 1.0]),
    ];
    for (name, c) in want {
        let cfg = Config::load(&dir.join(format!("{name}.toml"))).unwrap();
        assert_eq!(cfg.env.mode.name(), name);
        assert_eq!(cfg.reward.c, c);
        assert_eq!(cfg.env.num_envs, 1024);
        assert_eq!(cfg.env.hills_fraction, 0.5);
        assert!(cfg.env.randomization.enabled && cfg.env.push.enabled && cfg.env.noise.enabled);
    }
    // The defaults are the paper's RHY+INC configuration.
    assert_eq!(
        Config::load(&dir.join("rhy_inc.toml")).unwrap(),
        Config::default()
    );
    let quick = Config::load(&dir.join("quick.toml")).unwrap();
    assert!(quick.env.num_envs <= 64);
    // Every shipped config loads, experiments included (the notebook's commands name them).
    let mut n = 0;
    for sub in [dir.clone(), dir.join("experiments")] {
        for entry in std::fs::read_dir(&sub).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                Config::load(&path).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
    }
    assert!(n >= 15, "{n} configs");
}

#[test]
fn the_configs_compiled_into_the_binary_are_the_files_and_resolve_alike() {
    use rhyloc::config::chain::{Chain, read_disk};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, text) in rhyloc::bundled::CONFIGS {
        let disk = std::fs::read_to_string(root.join(name)).unwrap();
        assert_eq!(
            text, disk,
            "{name}: the binary's copy differs from the file"
        );
        let bundled =
            Chain::resolve::<Config>(std::path::Path::new(name), &rhyloc::bundled::read_config)
                .unwrap_or_else(|e| panic!("{e}"));
        // Every base a bundled config names is bundled too: both chains read the same files.
        let on_disk = Chain::resolve::<Config>(&root.join(name), &read_disk).unwrap();
        assert_eq!(bundled.links.len(), on_disk.links.len(), "{name}");
        assert_eq!(
            Config::resolve(&bundled, &[]).unwrap().0,
            Config::resolve(&on_disk, &[]).unwrap().0,
            "{name}"
        );
    }
}

#[test]
fn reward_c_is_the_modes_unless_a_file_of_the_chain_sets_it() {
    for (mode, c) in [
        ("pos", [0.6, 1.2, 1.2, 7.5]),
        ("inc", [0.7, 1.0, 1.0, 1.0]),
        ("rhy_pos", [0.8, 1.2, 1.2, 7.5]),
        ("rhy_inc", [1.0, 1.0, 1.0, 1.0]),
    ] {
        let cfg = Config::parse(&format!("[env]\nmode = \"{mode}\"\n"), "t").unwrap();
        assert_eq!(cfg.reward.c, c, "{mode}");
        let set = Config::parse(
            &format!("[env]\nmode = \"{mode}\"\n[reward]\nc = [2.0, 1.0, 1.0, 1.0]\n"),
            "t",
        )
        .unwrap();
        assert_eq!(set.reward.c, [2.0, 1.0, 1.0, 1.0], "{mode}");
    }
    // A --set of the mode changes the coefficients with it.
    let (cfg, _) = Config::parse_with_overrides("", "t", &["env.mode=inc".into()]).unwrap();
    assert_eq!(cfg.reward.c, [0.7, 1.0, 1.0, 1.0]);
}

#[test]
fn a_config_file_with_an_unknown_key_is_refused_with_file_key_and_line() {
    let path = std::env::temp_dir().join(format!("rhyloc-bad-{}.toml", std::process::id()));
    std::fs::write(&path, "[env]\nmode = \"rhy_inc\"\nnum_env = 8\n").unwrap();
    let e = Config::load(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(e.starts_with(&path.display().to_string()), "{e}");
    assert!(
        e.contains("unknown field `num_env`") && e.contains("(line 3)"),
        "{e}"
    );
    let e = Config::load(std::path::Path::new("nope.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("nope.toml: cannot read config"), "{e}");
}

#[test]
fn simulator_keys_out_of_range_are_refused_with_file_key_and_range() {
    for (text, key) in [
        ("[sim]\ngravity_m_s2 = -9.81\n", "sim.gravity_m_s2"),
        (
            "[sim]\narmature_kgm2 = [0.002, -0.001, 0.005]\n",
            "sim.armature_kgm2[1]",
        ),
    ] {
        let path = std::env::temp_dir().join(format!("rhyloc-sim-{}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let e = Config::load(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).ok();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
        assert!(e.contains(key) && e.contains("out of range"), "{e}");
    }
    // fix_base is a boolean.
    let path = std::env::temp_dir().join(format!("rhyloc-fix-{}.toml", std::process::id()));
    std::fs::write(&path, "[sim]\nfix_base = 1\n").unwrap();
    let e = Config::load(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(
        e.contains("expected a boolean") && e.contains("(line 2)"),
        "{e}"
    );
}

#[test]
fn observations_are_the_sensors_of_latency_ago() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 1);
    cfg.env.randomization.enabled = true;
    cfg.env.randomization.latency_ms = [20.0, 20.0]; // exactly two policy steps
    let p = EnvParams::new(&cfg, &m);
    let mut env = Env::new(&p, &m, &cfg, Terrain::Flat, 0, 0);
    let mut history = Vec::new();
    let mut o = vec![0.0; 60];
    let mut action = vec![0.0f32; 16];
    for t in 0..12 {
        action[4 + (t % 12)] = 0.8; // move the joints so the history changes
        env.step(&p, &action, 1.0);
        history.push(env.sim().state().q_rad);
        env.observe(&p, &mut o);
        if t >= 2 {
            assert_eq!(
                &o[12..24],
                &history[t - 2][..],
                "step {t}: obs q is the state 20 ms ago"
            );
            assert_ne!(&o[12..24], &history[t][..]);
        }
    }
}

#[test]
fn increments_move_targets_by_at_most_dq_max() {
    let m = model();
    let cfg = calm(ActionMode::RhyInc, 1);
    let p = EnvParams::new(&cfg, &m);
    assert!((p.spec.joints.dq_max_rad - 0.106).abs() < 1e-6);
    let mut env = Env::new(&p, &m, &cfg, Terrain::Flat, 0, 0);
    let mut a = vec![5.0f32; 16];
    for k in 0..20 {
        let before = *env.q_target();
        a.iter_mut()
            .skip(4)
            .for_each(|v| *v = if k % 2 == 0 { 5.0 } else { -3.0 });
        env.step(&p, &a, 1.0);
        for (j, (x, y)) in env.q_target().iter().zip(before).enumerate() {
            assert!((x - y).abs() <= 0.106 + 1e-6, "joint {j} moved {}", x - y);
        }
    }
}

#[test]
fn episodes_time_out_or_terminate_and_restart() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 2);
    cfg.env.episode_s = 0.05; // 5 policy steps
    let mut v = VecEnv::new(&cfg, &m);
    let zeros = vec![0.0f32; 2 * 16];
    for step in 1..=12 {
        let r = v.step(&zeros);
        let ends = step % 5 == 0;
        for res in &r {
            assert_eq!(res.timed_out, ends, "step {step}");
            assert!(!res.terminated);
        }
        let finished: Vec<_> = v.finished().collect();
        assert_eq!(finished.len(), if ends { 2 } else { 0 });
        for e in finished {
            assert_eq!(e.length, 5);
            assert!(e.timed_out);
        }
    }
    // Folding the knees with increments drops the trunk onto the ground: a termination.
    let mut cfg = calm(ActionMode::Inc, 1);
    cfg.env.episode_s = 5.0;
    let mut v = VecEnv::new(&cfg, &m);
    let mut fold = vec![0.0f32; 12];
    for leg in 0..4 {
        fold[leg * 3 + 1] = 1.0; // hips forward
        fold[leg * 3 + 2] = 1.0; // knees bend
    }
    let mut terminated = false;
    for _ in 0..200 {
        let r = v.step(&fold);
        if r[0].terminated {
            assert!(!r[0].timed_out);
            terminated = true;
            break;
        }
    }
    assert!(terminated, "the trunk never touched the ground");
}

#[test]
fn pushes_arrive_every_interval() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 1);
    cfg.env.push.enabled = true;
    cfg.env.push.interval_s = 0.5;
    cfg.env.push.force_n = [50.0, 50.0];
    let p = EnvParams::new(&cfg, &m);
    let mut env = Env::new(&p, &m, &cfg, Terrain::Flat, 0, 0);
    let a = vec![0.0f32; 16];
    let mut lateral = Vec::new();
    for _ in 0..70 {
        env.step(&p, &a, 1.0);
        lateral.push(env.sim().state().base_lin_vel_body.y.abs());
    }
    assert!(lateral[45] < 0.05, "before the first push: {}", lateral[45]);
    assert!(
        lateral[55] > 0.2,
        "0.05 s into the push at 0.5 s: {}",
        lateral[55]
    );
}

#[test]
fn commands_are_resampled_every_resample_s_inside_their_ranges_and_not_between() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 1);
    cfg.env.episode_s = 10.0;
    cfg.env.command.vx = [0.3, 2.0];
    cfg.env.command.vy = [-1.0, 1.0];
    cfg.env.command.wz = [-1.0, 1.0];
    let a = vec![0.0f32; 16];
    let changes = |cfg: &Config| {
        let p = EnvParams::new(cfg, &m);
        let mut env = Env::new(&p, &m, cfg, Terrain::Flat, 0, 0);
        let mut last = env.command();
        let mut at = Vec::new();
        for step in 1..=100 {
            env.step(&p, &a, 1.0);
            let c = env.command();
            if c != last {
                at.push(step);
                assert!((0.3..=2.0).contains(&c[0]), "{c:?}");
                assert!((-1.0..=1.0).contains(&c[1]) && (-1.0..=1.0).contains(&c[2]));
            }
            last = c;
        }
        at
    };
    // 0.25 s at 100 Hz: a new command after policy steps 25, 50, 75 and 100.
    cfg.env.command.resample_s = 0.25;
    assert_eq!(changes(&cfg), vec![25, 50, 75, 100]);
    // The paper's rule: one command per episode.
    cfg.env.command.resample_s = 0.0;
    assert_eq!(changes(&cfg), Vec::<usize>::new());
    // Not a whole number of policy steps, or shorter than one: refused by name.
    for bad in [0.255, 0.005] {
        cfg.env.command.resample_s = bad;
        let e = cfg.validate("c.toml").unwrap_err().to_string();
        assert!(e.contains("env.command.resample_s"), "{e}");
    }
}

#[test]
fn table_i_randomisation_varies_mass_and_stays_in_range() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 8);
    cfg.env.randomization.enabled = true;
    let v = VecEnv::new(&cfg, &m);
    let masses: Vec<f32> = (0..8).map(|i| v.env(i).sim().total_mass_kg()).collect();
    for w in &masses {
        assert!(*w > 0.8 * 10.5 && *w < 1.2 * 10.5, "{w}");
    }
    assert!(
        masses.windows(2).any(|p| (p[0] - p[1]).abs() > 0.05),
        "{masses:?}"
    );
    let calm_env = VecEnv::new(&calm(ActionMode::RhyInc, 1), &m);
    assert!((calm_env.env(0).sim().total_mass_kg() - 10.5).abs() < 1e-4);
}

#[test]
fn a_share_of_the_environments_is_on_hills() {
    let hills: Vec<bool> = (0..8).map(|i| on_hills(i, 0.5)).collect();
    assert_eq!(hills.iter().filter(|h| **h).count(), 4);
    assert_eq!((0..10).filter(|&i| on_hills(i, 0.3)).count(), 3);
    assert!((0..10).all(|i| !on_hills(i, 0.0)));
    assert!((0..10).all(|i| on_hills(i, 1.0)));
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 4);
    cfg.env.hills_fraction = 0.5;
    let v = VecEnv::new(&cfg, &m);
    let kinds: Vec<_> = (0..4).map(|i| v.env(i).sim().terrain().kind()).collect();
    assert_eq!(
        kinds
            .iter()
            .filter(|k| **k == rhyloc::config::TerrainKind::Hills)
            .count(),
        2
    );
}

#[test]
fn same_seed_same_rollout_for_any_thread_count() {
    let m = model();
    let run = |threads: usize, seed: u64| {
        let mut cfg = Config::default(); // full randomisation, noise, pushes, hills
        cfg.env.num_envs = 6;
        cfg.env.threads = threads;
        cfg.env.seed = seed;
        cfg.env.push.interval_s = 0.1;
        let mut v = VecEnv::new(&cfg, &m);
        let mut rewards = Vec::new();
        let mut a = vec![0.0f32; 6 * 16];
        for t in 0..30 {
            for (k, x) in a.iter_mut().enumerate() {
                *x = (((k * 7 + t * 13) % 11) as f32 / 5.0) - 1.0;
            }
            rewards.extend(v.step(&a).iter().map(|r| r.reward));
        }
        (v.obs().to_vec(), rewards)
    };
    let one = run(1, 3);
    assert_eq!(one, run(2, 3));
    assert_eq!(one, run(3, 3));
    assert_ne!(one.0, run(1, 4).0, "another seed, another rollout");
}

/// The mirror the PPO update uses (env::mirror) is the simulator's: a robot started in the
/// mirrored pose and driven with mirrored actions under the mirrored command produces the
/// mirrored observations.
#[test]
fn mirrored_actions_give_mirrored_observations_in_the_simulator() {
    use rhyloc::env::mirror::{self, MIRROR_LEG};
    use rhyloc::sim::{RESET_CLEARANCE_M, Sim};
    let m = model();
    let mode = ActionMode::RhyInc;
    let cfg = calm(mode, 1);
    let p = EnvParams::new(&cfg, &m);
    let mir = mirror::left_right(mode);
    let cmd_a = [0.8, 0.3, 0.5];
    let cmd_b = [cmd_a[0], -cmd_a[1], -cmd_a[2]];
    let rhythm_a = Rhythm {
        phase: [0.3, 2.0, 4.0, 1.1],
        freq_hz: [0.0; 4],
    };
    let rhythm_b = Rhythm {
        phase: std::array::from_fn(|l| rhythm_a.phase[MIRROR_LEG[l]]),
        freq_hz: [0.0; 4],
    };
    let mut a = (
        Sim::new(&m, &cfg.sim, Terrain::Flat),
        rhythm_a,
        p.spec.joints.q_ref,
        cmd_a,
    );
    let mut b = (
        Sim::new(&m, &cfg.sim, Terrain::Flat),
        rhythm_b,
        p.spec.joints.q_ref,
        cmd_b,
    );
    for s in [&mut a.0, &mut b.0] {
        s.reset(Vector::ZERO, 0.0, &p.spec.joints.q_ref, RESET_CLEARANCE_M);
    }
    let observe = |w: &(Sim, Rhythm, [f32; 12], [f32; 3])| {
        let mut o = vec![0.0; mode.obs_dim()];
        let s = ObsState::from(w.0.sensors().delayed(0));
        obs::build(mode, &w.3, &s, &w.2, &w.1, &mut o);
        o
    };
    let (mut act_a, mut act_b) = (vec![0.0; mode.act_dim()], vec![0.0; mode.act_dim()]);
    // Positions (joint angles, tilt, phases) must mirror closely at every step; velocities
    // jump at touchdowns, where the contact solver's order shows (one Gauss–Seidel pass over
    // contacts coupled through the whole multibody: the left foot is solved before the right
    // in both worlds), so most must. A wrong sign or permutation in the maps puts most of the
    // moving joints' velocities off, far above the bound.
    let names = obs::names(mode);
    let is_velocity = |i: usize| {
        ["lin_vel", "ang_vel", "qd_"]
            .iter()
            .any(|p| names[i].starts_with(p))
    };
    let (mut worst_position, mut velocities, mut velocities_off) = (0.0f32, 0usize, 0usize);
    let steps = 40;
    let mut off_per_value = vec![0usize; names.len()];
    for t in 0..steps {
        // An asymmetric open-loop action: frequencies and increments differ per leg.
        for (k, x) in act_a.iter_mut().enumerate() {
            *x = 0.6 * (0.21 * t as f32 + 0.9 * k as f32).sin();
        }
        mir.act.apply(&act_a, &mut act_b);
        for (w, act) in [(&mut a, &act_a), (&mut b, &act_b)] {
            let (rg, joints) = mode.split(act);
            w.1.step(
                &rg,
                p.spec.rg_f_min_hz,
                p.spec.rg_f_max_hz,
                p.spec.policy_dt_s as f32,
            );
            w.2 = p.spec.joints.targets(&joints, &w.2);
            w.0.set_q_target(&w.2);
            w.0.step_n(p.physics_steps_per_policy_step);
        }
        let (oa, ob) = (observe(&a), observe(&b));
        let mut expect = vec![0.0; oa.len()];
        mir.obs.apply(&oa, &mut expect);
        for (i, (e, o)) in expect.iter().zip(&ob).enumerate() {
            let d = (e - o).abs() / (1.0 + e.abs());
            if is_velocity(i) {
                velocities += 1;
                velocities_off += usize::from(d > 0.05);
                off_per_value[i] += usize::from(d > 0.05);
            } else {
                worst_position = worst_position.max(d);
            }
        }
    }
    let moved = (0..12).any(|j| (observe(&a)[12 + j] - p.spec.joints.q_ref[j]).abs() > 0.1);
    assert!(moved, "the action moved the joints");
    assert!(
        worst_position < 0.01,
        "largest position mismatch {worst_position}"
    );
    assert!(
        velocities_off * 15 <= velocities,
        "{velocities_off} of {velocities} velocities off by more than 5 %"
    );
    // A wrong sign or slot for one value shows in most steps where it moves.
    let (worst, count) = off_per_value
        .iter()
        .enumerate()
        .max_by_key(|(_, c)| **c)
        .expect("values");
    assert!(
        count * 4 <= steps,
        "{} is off by more than 5 % in {count} of {steps} steps",
        names[worst]
    );
}

/// `env.drag`: pulls follow each other U(gap) apart for U(duration) at U(force) newtons,
/// horizontal. On ground of friction μ = 0.05 a standing robot pulled by 30 N slides along
/// the pull as a block would: d = ½ (F/m − μ g) t².
#[test]
fn sustained_pulls_follow_their_schedule_and_slide_the_robot() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 1);
    let mu = 0.05;
    cfg.env.randomization.friction = [mu, mu]; // randomisation off: the nominal friction
    cfg.env.drag.enabled = true;
    cfg.env.drag.gap_s = [0.5, 0.5];
    cfg.env.drag.duration_s = [1.0, 1.0];
    cfg.env.drag.force_n = [30.0, 30.0];
    let p = EnvParams::new(&cfg, &m);
    let mut env = Env::new(&p, &m, &cfg, Terrain::Flat, 0, 0);
    let start = env.episode_start_s();
    let first = env.drag();
    assert!((first.from_s - (start + 0.5)).abs() < 1e-9, "{first:?}");
    assert!((first.until_s - (start + 1.5)).abs() < 1e-9, "{first:?}");
    let [fx, fy] = first.force_world_n;
    assert!(
        ((fx * fx + fy * fy).sqrt() - 30.0).abs() < 1e-3,
        "{first:?}"
    );
    let a = vec![0.0f32; 16];
    let xy = |e: &Env| {
        let p = e.sim().state().base_pos_world_m;
        [p.x as f64, p.y as f64]
    };
    // Standing still until the pull starts at 0.5 s, then 0.7 s of it.
    for _ in 0..50 {
        env.step(&p, &a, 1.0);
    }
    let before = xy(&env);
    for _ in 0..70 {
        env.step(&p, &a, 1.0);
    }
    let after = xy(&env);
    let (ux, uy) = (fx as f64 / 30.0, fy as f64 / 30.0);
    let (dx, dy) = (after[0] - before[0], after[1] - before[1]);
    let along = dx * ux + dy * uy;
    let across = -dx * uy + dy * ux;
    let mass = env.sim().total_mass_kg() as f64;
    let want = 0.5 * (30.0 / mass - mu * 9.81) * 0.7 * 0.7;
    assert!(
        (along - want).abs() < 0.2 * want && across.abs() < 0.2 * want,
        "slid {along} m along the pull and {across} across, a block would slide {want}"
    );
    // The next pull starts 0.5 s after the first ended (at the policy step that sees it end).
    for _ in 0..40 {
        env.step(&p, &a, 1.0);
    }
    let second = env.drag();
    assert!(
        (second.from_s - (first.until_s + 0.5)).abs() < 0.011,
        "{second:?}"
    );
    assert!(
        (second.until_s - second.from_s - 1.0).abs() < 1e-9,
        "{second:?}"
    );
    assert_ne!(second.force_world_n, first.force_world_n, "a new direction");
}

/// A snapshot taken during a pull continues it exactly; one from before pulls existed (the
/// bytes without the trailing pull list) still restores, with no pull under way.
#[test]
fn a_snapshot_keeps_the_pulls_and_older_snapshots_restore() {
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 2);
    cfg.env.threads = 1;
    cfg.env.drag.enabled = true;
    cfg.env.drag.gap_s = [0.1, 0.3];
    let mut v = VecEnv::new(&cfg, &m);
    let a = vec![0.1f32; 2 * 16];
    for _ in 0..40 {
        v.step(&a);
    }
    let bytes = v.snapshot();
    let mut r = VecEnv::restore(&cfg, &m, &bytes).unwrap();
    for i in 0..2 {
        assert_eq!(r.env(i).drag(), v.env(i).drag());
    }
    for _ in 0..60 {
        assert_eq!(v.step(&a), r.step(&a));
    }
    assert_eq!(v.obs(), r.obs());
    // bincode: a u64 length, then per pull two f32 and two f64.
    let old = &bytes[..bytes.len() - (8 + 2 * (2 * 4 + 2 * 8))];
    let o = VecEnv::restore(&cfg, &m, old).unwrap();
    for i in 0..2 {
        assert_eq!(o.env(i).drag(), rhyloc::env::DragState::default());
    }
}

/// docs/config.md names every key a config can hold: every key of a config with every
/// optional setting and schedule curve present (written by the config's own serialiser).
#[test]
fn the_config_reference_names_every_key() {
    use rhyloc::per_role::PerRole;
    use rhyloc::schedule::Curve;
    let mut c = Config::default();
    let curve = || Some(Curve(vec![[0.0, 0.5]]));
    c.env.increment_speed_rad_s = Some(10.0);
    c.ppo.init_std_rg = Some(0.5);
    c.ppo.mirror_loss_coef = 0.5;
    c.sim.rated_speed_rad_s = PerRole::All(5.0);
    c.curriculum.tracking_gate = 0.5;
    c.env.rg_initial_phases = rhyloc::rhythm::InitialPhases::Trot;
    let s = &mut c.schedule;
    s.start_share = 0.5;
    (s.k_c, s.entropy_coef, s.learning_rate, s.mirror_loss_coef) =
        (curve(), curve(), curve(), curve());
    (s.command_vx_max, s.command_vy, s.command_wz) = (curve(), curve(), curve());
    (s.push_scale, s.drag_scale, s.noise_scale) = (curve(), curve(), curve());
    s.reward_weights
        .insert("foot_slip".into(), Curve(vec![[0.0, -0.1]]));
    let value: toml::Value = toml::Value::try_from(&c).unwrap();
    fn keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        if let toml::Value::Table(t) = v {
            for (k, child) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                // A table of curves by term name is one key; so is a table's own name.
                if key == "schedule.reward_weights" || !child.is_table() {
                    out.push(key);
                } else {
                    keys(&key, child, out);
                }
            }
        }
    }
    let mut all = Vec::new();
    keys("", &value, &mut all);
    assert!(all.len() > 100, "{} keys", all.len());
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/config.md"),
    )
    .unwrap();
    let missing: Vec<&String> = all
        .iter()
        .filter(|k| !doc.contains(&format!("`{k}`")))
        .collect();
    assert!(missing.is_empty(), "docs/config.md lacks {missing:?}");
}

/// `env.rg_initial_phases = "trot"`: every episode starts with the diagonal pairs together
/// and half a cycle apart, and the policy's runtime contract carries the rule to deploy.
#[test]
fn a_trot_start_reaches_every_episode_and_the_policy_contract() {
    use rhyloc::rhythm::InitialPhases;
    let m = model();
    let mut cfg = calm(ActionMode::RhyInc, 1);
    cfg.env.rg_initial_phases = InitialPhases::Trot;
    let cfg = Config::parse(&toml::to_string(&cfg).unwrap(), "written").unwrap();
    assert_eq!(
        cfg.env.rg_initial_phases,
        InitialPhases::Trot,
        "written and read back"
    );
    let p = EnvParams::new(&cfg, &m);
    assert_eq!(p.spec.rg_initial_phases, InitialPhases::Trot);
    let mut env = Env::new(&p, &m, &cfg, Terrain::Flat, 0, 0);
    for _ in 0..3 {
        let [fr, fl, rr, rl] = env.rhythm().phase;
        assert!(fr == rl && fl == rr, "{:?}", env.rhythm());
        let apart = (fl - fr).rem_euclid(std::f32::consts::TAU);
        assert!(
            (apart - std::f32::consts::PI).abs() < 1e-5,
            "{:?}",
            env.rhythm()
        );
        env.reset(&p);
    }
    // The default (the paper-neutral uniform start) is left out of written configs.
    assert!(
        !toml::to_string(&Config::default())
            .unwrap()
            .contains("rg_initial_phases")
    );
}
