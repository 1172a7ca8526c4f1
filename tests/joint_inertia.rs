//! Rotor inertia acts in joint space: a joint's effective inertia about its axis is the
//! link side's (from the URDF) plus the armature N²·I_rotor, and nothing else. Checked
//! against values computed here by hand from the URDF's mass properties.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rhyloc::config::{SimConfig, TerrainKind};
use rhyloc::robot::dynamics;
use rhyloc::robot::{self, Inertial, JOINTS_PER_LEG, NUM_JOINTS, RobotModel};
use rhyloc::sim::{MotorGains, Sim, Terrain};

fn model() -> RobotModel {
    robot::urdf::load(&rhyloc::default_urdf_path()).expect("bundled URDF loads")
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn tensor(i: &Inertial) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| i.inertia[r][c])
}

/// Inertia (kg·m²) of the bodies `(inertial, pose of its frame in the joint frame)` about
/// the unit `axis` through the joint frame's origin: Steiner's parallel-axis theorem.
fn about_axis(parts: &[(Inertial, UnitQuaternion<f64>, Vector3<f64>)], axis: Vector3<f64>) -> f64 {
    parts
        .iter()
        .map(|(b, rot, origin)| {
            let c = origin + rot * v3(b.com_m);
            let i_c = rot.to_rotation_matrix().matrix()
                * tensor(b)
                * rot.to_rotation_matrix().matrix().transpose();
            let perp = c - axis * c.dot(&axis);
            axis.dot(&(i_c * axis)) + b.mass_kg * perp.norm_squared()
        })
        .sum()
}

/// A fixed-base robot without gravity or damping in which only joint `free` of leg 0 moves:
/// every other joint is held by collapsing its limits onto q_ref.
fn one_joint_sim(free: usize, cfg: &SimConfig) -> Sim {
    let mut m = model();
    let q_ref = robot::q_ref();
    for (j, q) in q_ref.iter().enumerate() {
        if j != free {
            let joint = &mut m.legs[j / JOINTS_PER_LEG].joints[j % JOINTS_PER_LEG];
            joint.lower_rad = q - 1e-6;
            joint.upper_rad = q + 1e-6;
        }
    }
    Sim::new(&m, cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0))
}

fn free_cfg() -> SimConfig {
    SimConfig {
        fix_base: true,
        gravity_m_s2: 0.0,
        kd: 0.0,
        ..SimConfig::default()
    }
}

/// Period (s) of joint `j`'s free oscillation about q_ref from an offset of `amp_rad`,
/// from the mean spacing of its upward zero crossings over `cycles` cycles.
fn period_s(sim: &mut Sim, j: usize, amp_rad: f32, cycles: usize) -> f64 {
    let q_ref = robot::q_ref().map(|v| v as f32);
    let mut q0 = q_ref;
    q0[j] += amp_rad;
    sim.reset(rapier3d::math::Vector::ZERO, 0.0, &q0, 0.5);
    sim.set_q_target(&q_ref);
    let mut crossings = Vec::new();
    let mut prev = sim.state().q_rad[j] - q_ref[j];
    while crossings.len() <= cycles {
        sim.step();
        let e = sim.state().q_rad[j] - q_ref[j];
        if prev < 0.0 && e >= 0.0 {
            // Linear interpolation of the crossing inside the step.
            let frac = (-prev / (e - prev)) as f64;
            crossings.push(sim.time_s() - sim.dt_s() * (1.0 - frac));
        }
        prev = e;
        assert!(sim.time_s() < 10.0, "joint {j} does not oscillate");
    }
    (crossings[cycles] - crossings[0]) / cycles as f64
}

#[test]
fn one_joint_swings_at_the_frequency_of_its_link_inertia_plus_armature() {
    let m = model();
    let cfg = free_cfg();
    let leg = &m.legs[0];
    let q_ref = robot::q_ref();
    // Knee: the shank (with its foot) about the knee axis.
    let knee_axis = v3(leg.joints[2].axis);
    let i_knee = about_axis(
        &[(
            leg.bodies[2].inertial,
            UnitQuaternion::identity(),
            Vector3::zeros(),
        )],
        knee_axis,
    );
    // Hip with the knee held at q_ref: the thigh, and the shank placed by the knee joint.
    let hip_axis = v3(leg.joints[1].axis);
    let knee_rot = leg.joints[2].origin.rotation()
        * UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(knee_axis), q_ref[2]);
    let i_hip = about_axis(
        &[
            (
                leg.bodies[1].inertial,
                UnitQuaternion::identity(),
                Vector3::zeros(),
            ),
            (
                leg.bodies[2].inertial,
                knee_rot,
                v3(leg.joints[2].origin.xyz_m),
            ),
        ],
        hip_axis,
    );
    for (j, i_link) in [(2, i_knee), (1, i_hip)] {
        let arm = cfg.armature_kgm2[j % JOINTS_PER_LEG];
        let expected = 2.0 * std::f64::consts::PI * ((i_link + arm) / cfg.kp).sqrt();
        let mut sim = one_joint_sim(j, &cfg);
        let measured = period_s(&mut sim, j, 0.02, 10);
        println!(
            "joint {j}: I_link {i_link:.6} + armature {arm:.6}: period {measured:.5} s, expected {expected:.5} s"
        );
        assert!(
            (measured / expected - 1.0).abs() < 0.02,
            "joint {j}: period {measured} s, expected {expected} s from I_link {i_link} + armature {arm}"
        );
    }
}

/// Joint accelerations (rad/s²) from rest at q_ref when joint `j` gets a torque step of
/// `tau_nm` (no PD on it) and every other joint its PD on q_ref (`hold`) or nothing: the
/// mean over the first `steps` physics steps, from the joint rates they reach.
fn accel_response(
    sim: &mut Sim,
    j: usize,
    tau_nm: f32,
    hold: bool,
    steps: usize,
) -> [f64; NUM_JOINTS] {
    let q_ref = robot::q_ref().map(|v| v as f32);
    sim.reset(rapier3d::math::Vector::ZERO, 0.0, &q_ref, 0.5);
    let cfg = SimConfig::default();
    let cmd: [MotorGains; NUM_JOINTS] = std::array::from_fn(|k| MotorGains {
        q_des: q_ref[k],
        kp: if hold && k != j { cfg.kp as f32 } else { 0.0 },
        kd: if hold && k != j { cfg.kd as f32 } else { 0.0 },
        tau_ff: if k == j { tau_nm } else { 0.0 },
        ..MotorGains::default()
    });
    sim.set_motor_commands(&cmd);
    sim.step_n(steps);
    let t = steps as f64 * sim.dt_s();
    sim.state().qd_rad_s.map(|qd| qd as f64 / t)
}

fn q_ref() -> [f64; NUM_JOINTS] {
    robot::q_ref()
}

#[test]
fn a_knee_acceleration_loads_the_hip_by_the_links_coupling_only() {
    // Fixed base, the hip and ab/ad held by their PD, a torque step on the knee: the hip's
    // reaction is set by the links' coupling M_hk. Rotor inertia on the shank body (the old
    // model) would add the knee's armature to M_hk and M_hh as well.
    let cfg = free_cfg();
    let m = model();
    let arm = dynamics::armature_per_joint(&cfg.armature_kgm2);
    let leg_block = |mm: &nalgebra::DMatrix<f64>| mm.view((0, 0), (3, 3)).into_owned();
    let joint_space = leg_block(&dynamics::fixed_base_mass_matrix(&m, &q_ref(), &arm));
    // The old model: A_knee about the knee axis on the shank, which the hip axis (parallel)
    // also turns, so it enters M_hh, M_hk and M_kk.
    let mut on_body = joint_space.clone();
    let a_k = cfg.armature_kgm2[2];
    let sign = v3(m.legs[0].joints[1].axis).dot(&v3(m.legs[0].joints[2].axis));
    on_body[(1, 1)] += a_k;
    on_body[(1, 2)] += sign * a_k;
    on_body[(2, 1)] += sign * a_k;
    let ratio = |mm: &nalgebra::DMatrix<f64>| {
        let inv = mm.clone().try_inverse().unwrap();
        inv[(1, 2)] / inv[(2, 2)]
    };
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    // One step: the PD on the held joints starts at zero (on target, at rest).
    let acc = accel_response(&mut sim, 2, 0.5, true, 1);
    let measured = acc[1] / acc[2];
    let (expected, old) = (ratio(&joint_space), ratio(&on_body));
    println!(
        "hip/knee acceleration: measured {measured:.4}, joint space {expected:.4}, on the body {old:.4}"
    );
    assert!(
        (measured / expected - 1.0).abs() < 0.03,
        "hip/knee acceleration {measured}, joint-space model {expected} (armature on the body: {old})"
    );
    assert!(
        (old - expected).abs() > 0.5 * expected.abs(),
        "the test must tell the models apart"
    );
}

#[test]
fn the_whole_robots_joint_space_inertia_at_q_ref_matches_the_urdf_plus_armature() {
    // Floating in free fall (no gravity, no contact), a small torque step on one joint at a
    // time: q̈_j = [(M + A)⁻¹]_jj τ with M the URDF's floating-base inertia.
    let cfg = SimConfig {
        gravity_m_s2: 0.0,
        ..SimConfig::default()
    };
    let m = model();
    let arm = dynamics::armature_per_joint(&cfg.armature_kgm2);
    let inv = dynamics::mass_matrix(&m, &q_ref(), &arm)
        .try_inverse()
        .unwrap();
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    let tau = 0.2;
    let mut worst: f64 = 0.0;
    for j in 0..NUM_JOINTS {
        let acc = accel_response(&mut sim, j, tau, false, 20);
        let measured = tau as f64 / acc[j];
        let expected = 1.0 / inv[(dynamics::BASE_DOFS + j, dynamics::BASE_DOFS + j)];
        println!(
            "joint {j}: effective inertia {measured:.6} kg m^2, from the URDF + armature {expected:.6}"
        );
        worst = worst.max((measured / expected - 1.0).abs());
    }
    assert!(worst < 0.03, "worst relative error {worst}");
}

/// Largest joint rate (rad/s) of a fixed-base robot holding q_ref under gravity, over the
/// second half of 1 s.
fn hanging_max_rate(cfg: &SimConfig) -> f32 {
    let mut sim = Sim::new(
        &model(),
        cfg,
        Terrain::new(TerrainKind::Flat, &cfg.terrain, 0),
    );
    let q_ref = robot::q_ref().map(|v| v as f32);
    sim.reset(rapier3d::math::Vector::ZERO, 0.0, &q_ref, 0.3);
    sim.set_q_target(&q_ref);
    let steps = (1.0 / sim.dt_s()) as usize;
    let mut worst: f32 = 0.0;
    for k in 0..steps {
        sim.step();
        if k >= steps / 2 {
            let s = sim.state();
            worst = s.qd_rad_s.iter().fold(worst, |w, v| w.max(v.abs()));
        }
    }
    worst
}

#[test]
fn explicit_pd_at_2khz_holds_the_light_shank_still_with_its_rotor_inertia() {
    // Kd·dt / I: 2 · 0.0005 / 0.000486 ≈ 2.1 for the bare shank (explicit damping diverges
    // above 2); with the knee's armature it is 0.17.
    let cfg = SimConfig {
        fix_base: true,
        ..SimConfig::default()
    };
    let with_rotor = hanging_max_rate(&cfg);
    assert!(
        with_rotor < 1e-3,
        "joint rates {with_rotor} rad/s while holding"
    );
    let bare = hanging_max_rate(&SimConfig {
        armature_kgm2: [0.0; 3],
        ..cfg
    });
    assert!(
        bare > 1.0,
        "without rotor inertia the knee chatters: {bare} rad/s"
    );
}

/// Random tree of `n` dofs (each dof's parent is an earlier one or none) with a matrix
/// M = Lᵀ·D·L of exactly the tree's sparsity pattern (entries only between a dof and its
/// ancestors), as a joint-space inertia has.
fn tree_spd(n: usize, rng: &mut rand_chacha::ChaCha8Rng) -> (Vec<usize>, nalgebra::DMatrix<f64>) {
    use rand::Rng;
    let parent: Vec<usize> = (0..n)
        .map(|k| {
            if k == 0 || rng.random_bool(0.15) {
                usize::MAX
            } else {
                rng.random_range(0..k)
            }
        })
        .collect();
    let mut l = nalgebra::DMatrix::<f64>::identity(n, n);
    for k in 0..n {
        let mut i = parent[k];
        while i != usize::MAX {
            l[(k, i)] = rng.random_range(-1.0..1.0);
            i = parent[i];
        }
    }
    let d = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |_, _| {
        rng.random_range(0.1..2.0)
    }));
    (parent, l.transpose() * d * l)
}

#[test]
fn the_tree_factorisation_solves_like_a_dense_lu() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for n in [1, 2, 6, 18, 40, 70] {
        let (parent, m) = tree_spd(n, &mut rng);
        let mut ldl = rapier3d::dynamics::TreeLdl::new();
        assert!(
            ldl.factorize(&parent, |r, c| m[(r, c)] as f32),
            "n = {n}: M is SPD"
        );
        let b = nalgebra::DMatrix::<f64>::from_fn(n, 3, |r, c| ((r * 7 + c * 3) % 5) as f64 - 2.0);
        let expected = m.clone().lu().solve(&b).expect("M is invertible");
        let mut x = b.map(|v| v as f32);
        ldl.solve_mut(&mut x);
        let scale = expected.amax().max(1.0);
        for (got, want) in x.iter().zip(expected.iter()) {
            assert!(
                (*got as f64 - want).abs() <= 2e-3 * scale,
                "n = {n}: tree solve {got} against dense LU {want}"
            );
        }
    }
    // An indefinite matrix is reported, not silently factorised.
    let parent = [usize::MAX, 0];
    let indefinite = [[1.0f32, 2.0], [2.0, 1.0]];
    let mut ldl = rapier3d::dynamics::TreeLdl::new();
    assert!(!ldl.factorize(&parent, |r, c| indefinite[r][c]));
}

/// Rows loaded one by one (ancestors nearest first, as the multibody's mass-matrix assembly
/// writes them) and eliminated in place give the factors the matrix read entry by entry
/// gives, to the bit, and a factorisation laid out for another tree is laid out again.
#[test]
fn rows_loaded_in_place_factorise_as_the_matrix_read_entry_by_entry() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let mut loaded = rapier3d::dynamics::TreeLdl::new();
    for n in [1, 6, 18, 40] {
        let (parent, m) = tree_spd(n, &mut rng);
        let mut read = rapier3d::dynamics::TreeLdl::new();
        assert!(read.factorize(&parent, |r, c| m[(r, c)] as f32));
        loaded.prepare(&parent);
        for k in 0..n {
            let (row, diag) = loaded.load_row(k);
            let mut i = parent[k];
            for entry in row.iter_mut() {
                *entry = m[(k, i)] as f32;
                i = parent[i];
            }
            assert_eq!(
                i,
                usize::MAX,
                "n = {n}: row {k} covers its ancestors exactly"
            );
            *diag = m[(k, k)] as f32;
        }
        assert!(loaded.factorize_loaded());
        let b = nalgebra::DMatrix::<f32>::from_fn(n, 2, |r, c| ((r * 5 + c) % 7) as f32 - 3.0);
        let (mut x_read, mut x_loaded) = (b.clone(), b);
        read.solve_mut(&mut x_read);
        loaded.solve_mut(&mut x_loaded);
        assert_eq!(x_read, x_loaded, "n = {n}");
    }
}

/// Several right-hand sides solved side by side give each column's one-at-a-time solve to
/// the bit, with zero entries in some columns (which the one-at-a-time solve skips) and
/// fewer columns than lanes.
#[test]
fn lanes_solve_each_column_as_the_single_solve_does() {
    use rand::{Rng, SeedableRng};
    use rapier3d::dynamics::TREE_LDL_LANES as LANES;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for n in [1, 6, 18, 40] {
        let (parent, m) = tree_spd(n, &mut rng);
        let mut ldl = rapier3d::dynamics::TreeLdl::new();
        assert!(ldl.factorize(&parent, |r, c| m[(r, c)] as f32));
        for used in 1..=3 {
            // Right-hand sides with about a third of their entries exactly zero.
            let b: Vec<Vec<f32>> = (0..used)
                .map(|_| {
                    (0..n)
                        .map(|_| {
                            if rng.random_bool(0.33) {
                                0.0
                            } else {
                                rng.random_range(-1.0f32..1.0)
                            }
                        })
                        .collect()
                })
                .collect();
            let mut lanes = vec![[0.0f32; LANES]; n];
            for (c, col) in b.iter().enumerate() {
                for (k, v) in col.iter().enumerate() {
                    lanes[k][c] = *v;
                }
            }
            ldl.solve_lanes(&mut lanes, used);
            for (c, col) in b.iter().enumerate() {
                let mut single = nalgebra::DMatrix::from_column_slice(n, 1, col);
                ldl.solve_mut(&mut single);
                for k in 0..n {
                    assert_eq!(
                        lanes[k][c].to_bits(),
                        single[(k, 0)].to_bits(),
                        "n = {n}, {used} columns, column {c}, entry {k}"
                    );
                }
            }
        }
    }
}

/// Largest linear and angular momentum (world frame, the latter about the world origin)
/// of the floating robot over 1 s without gravity or ground contact, each relative to the
/// largest momentum its joints alone carry, and the largest trunk rotation (rad), at physics
/// step `dt_s`. The robot starts at rest, legs offset from q_ref, the PD pulling them back.
/// The momentum is computed here from the URDF alone: the first six rows of the
/// floating-base inertia (`robot::dynamics::mass_matrix`) times the generalised velocity are
/// the linear momentum and the angular momentum about the trunk origin, in trunk axes.
fn floating_momentum_drift(dt_s: f64) -> (f64, f64, f64) {
    let m = model();
    let cfg = SimConfig {
        gravity_m_s2: 0.0,
        dt_s,
        ..SimConfig::default()
    };
    let arm = dynamics::armature_per_joint(&cfg.armature_kgm2);
    let mut sim = Sim::new(&m, &cfg, Terrain::new(TerrainKind::Flat, &cfg.terrain, 0));
    let q_ref = robot::q_ref().map(|v| v as f32);
    // An asymmetric start: the legs swing towards q_ref at different rates and phases.
    let offsets = [
        0.2, 0.4, -0.5, -0.1, -0.3, 0.6, 0.15, 0.5, -0.4, 0.0, -0.45, 0.3,
    ];
    let mut q0 = q_ref;
    for (q, o) in q0.iter_mut().zip(offsets) {
        *q += o;
    }
    sim.reset(rapier3d::math::Vector::ZERO, 0.0, &q0, 1.0);
    sim.set_q_target(&q_ref);

    let (mut worst_p, mut worst_l, mut scale_p, mut scale_l) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut turned_rad = 0.0f64;
    for _ in 0..(1.0 / dt_s).round() as usize {
        sim.step();
        let s = sim.state();
        let q: [f64; NUM_JOINTS] = s.q_rad.map(|v| v as f64);
        let mut u = nalgebra::DVector::<f64>::zeros(dynamics::NUM_DOFS);
        for a in 0..3 {
            u[a] = s.base_lin_vel_body[a] as f64;
            u[3 + a] = s.base_ang_vel_body[a] as f64;
        }
        for j in 0..NUM_JOINTS {
            u[6 + j] = s.qd_rad_s[j] as f64;
        }
        let mm = dynamics::mass_matrix(&m, &q, &arm);
        let h = mm.rows(0, 6) * &u;
        let h_joints = mm.view((0, 6), (6, NUM_JOINTS)) * u.rows(6, NUM_JOINTS);
        let r = s.base_rot_world;
        let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        ));
        let x = v3([
            s.base_pos_world_m.x as f64,
            s.base_pos_world_m.y as f64,
            s.base_pos_world_m.z as f64,
        ]);
        let p_world = rot * h.fixed_rows::<3>(0).into_owned();
        let l_world = rot * h.fixed_rows::<3>(3).into_owned() + x.cross(&p_world);
        worst_p = worst_p.max(p_world.norm());
        worst_l = worst_l.max(l_world.norm());
        scale_p = scale_p.max(h_joints.fixed_rows::<3>(0).norm());
        scale_l = scale_l.max(h_joints.fixed_rows::<3>(3).norm());
        turned_rad = turned_rad.max(rot.angle());
    }
    assert!(
        scale_l > 0.05 && turned_rad > 0.01,
        "the legs must move the trunk: joint angular momentum {scale_l:.4}, trunk turned {turned_rad:.4} rad"
    );
    (worst_p / scale_p, worst_l / scale_l, turned_rad)
}

/// The PD torques between the links are internal: the floating robot's momentum, zero at
/// rest, stays zero however its legs swing and its trunk turns in reaction, up to the
/// integrator's error. The simulator is semi-implicit Euler with explicit Coriolis and
/// gyroscopic forces (as MuJoCo's Euler integrator), first order: the drift must be small at
/// 0.5 ms and halve with the step, which a wrong bias force (a drift that does not vanish
/// with dt) would not do.
#[test]
fn internal_torques_leave_the_floating_robots_momentum_at_zero() {
    let (p1, l1, _) = floating_momentum_drift(5e-4);
    let (p2, l2, _) = floating_momentum_drift(2.5e-4);
    assert!(
        p1 <= 0.03 && l1 <= 0.03,
        "momentum drift at 0.5 ms: linear {p1:.4}, angular {l1:.4}"
    );
    for (name, a, b) in [("linear", p1, p2), ("angular", l1, l2)] {
        assert!(
            (1.6..=2.5).contains(&(a / b)),
            "{name} momentum drift {a:.5} at 0.5 ms and {b:.5} at 0.25 ms: not first order in dt"
        );
    }
}
