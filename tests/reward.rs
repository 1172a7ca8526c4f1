//! Each of the 15 reward terms against a value computed by hand from the paper's formulas
//! (docs/spec.md §4) for one constructed state.

use rapier3d::math::Vector;
use rhyloc::config::{CurriculumConfig, RewardConfig};
use rhyloc::env::reward_params;
use rhyloc::reward::{self, NUM_TERMS, RewardInput, TERM_NAMES};

fn close(got: f32, want: f64, what: &str) {
    let tol = 1e-5 * want.abs().max(1.0);
    assert!(
        (got as f64 - want).abs() <= tol,
        "{what}: got {got}, hand-computed {want}"
    );
}

/// A state with every quantity non-trivial. Command (1.25, 0.05, −0.5): c_x = 0.8,
/// c_y = 1/max(0.05, 0.2) = 5 (the clamp), c_w = 2.
fn input<'a>(action: &'a [f32], prev: &'a [f32], rg: bool) -> RewardInput<'a> {
    let mut q = rhyloc::robot::q_ref().map(|v| v as f32);
    q[1] += 0.1; // FR hip
    q[5] -= 0.2; // FL knee
    let mut qd = [0.0f32; 12];
    qd[2] = 3.0;
    qd[7] = -2.0;
    let mut tau = [0.0f32; 12];
    tau[2] = 4.0;
    tau[5] = 6.0;
    tau[11] = 2.0;
    RewardInput {
        command: [1.25, 0.05, -0.5],
        lin_vel_body: Vector::new(1.0, 0.1, 0.05),
        ang_vel_body: Vector::new(0.2, -0.1, -0.3),
        roll_pitch: [0.03, -0.04],
        foot_vel_world: [
            Vector::new(0.3, 0.4, 0.1), // FR: |xy| = 0.5
            Vector::new(0.0, 0.0, -0.2),
            Vector::new(0.6, 0.8, 0.0), // RR: |xy| = 1.0
            Vector::new(1.0, 0.0, 0.5),
        ],
        foot_height_m: [0.005, 0.05, 0.02, 0.001],
        stance: [true, false, true, false],
        contact: [true, true, false, false],
        rg_freq_hz: rg.then_some([1.0, 2.0, 3.0, 4.0]),
        q_rad: q,
        q_ref_rad: rhyloc::robot::q_ref().map(|v| v as f32),
        abs_tau_nm: tau,
        qd_rad_s: qd,
        action,
        prev_action: prev,
    }
}

#[test]
fn every_term_matches_the_hand_computed_value() {
    let cfg = RewardConfig {
        c: [1.0, 1.2, 1.3, 7.5],
        ..RewardConfig::default()
    };
    let p = reward_params(&cfg, &CurriculumConfig::default());
    let mut action = vec![0.0f32; 16];
    let mut prev = vec![0.0f32; 16];
    action[0] = 0.3;
    prev[0] = -0.1; // Δ 0.4
    action[7] = -0.3; // Δ −0.3 → ‖Δ‖ = 0.5
    let k_c: f32 = 0.5;
    let t = reward::terms(&p, &input(&action, &prev, true), k_c);
    let k_c = k_c as f64;
    let (cx, cy, cw): (f64, f64, f64) = (0.8, 5.0, 2.0);
    let want: [f64; NUM_TERMS] = [
        2.0 * (-3.0f64 * cx * 0.25f64.powi(2)).exp(), // 1: vx 1.0 vs 1.25
        2.0 * (-3.0f64 * cy * 0.05f64.powi(2)).exp(), // 2: vy 0.1 vs 0.05
        1.5 * (-1.5f64 * cw * 0.2f64.powi(2)).exp(),  // 3: wz −0.3 vs −0.5
        k_c * 1.3 * ((-2.5f64 * cx * 0.0025).exp() + (-2.0f64 * cx * 0.05).exp()), // 4
        k_c * -0.6 * cx * 0.05,                       // 5: ‖(0.03, −0.04)‖ = 0.05
        k_c * -0.07 * cx * (0.5 + 1.0),               // 6: stance feet FR, RR
        k_c * 1.0 * 1.0,                              // 7: FR 0.005 < 0.01; RR 0.02 not
        k_c * 0.7 * 1.0 * 1.0,                        // 8: swing FL 0.05 > 0.01; RL 0.001 not
        k_c * -0.03 * cx * (0.01 + 0.04 + 0.0 + 0.25), // 9: Σ v_z²
        k_c * -0.8 * cx * (0.01 + 0.04),              // 10: ‖q − q_ref‖²
        k_c * -0.0012 * 1.2 * cx * 12.0,              // 11: Σ|τ|
        k_c * -0.0008 * 1.3 * cx * 13.0,              // 12: ‖q̇‖²
        k_c * -0.016 * 7.5 * cx * 0.5,                // 13: ‖o − o_prev‖
        k_c * -0.03 * cx * (1.0 + 3.0),               // 14: stance legs' f
        k_c * 1.0 * 2.0,                              // 15: agree on FR, RL
    ];
    for i in 0..NUM_TERMS {
        close(t[i], want[i], TERM_NAMES[i]);
    }
}

#[test]
fn without_the_rg_terms_14_and_15_are_off() {
    let p = reward_params(&RewardConfig::default(), &CurriculumConfig::default());
    let a = vec![0.0f32; 12];
    let t = reward::terms(&p, &input(&a, &a, false), 1.0);
    assert_eq!((t[13], t[14]), (0.0, 0.0));
    assert!(t[6] > 0.0, "stance terms still score");
}

#[test]
fn weights_come_from_config_and_curriculum_spares_terms_1_to_3() {
    let mut cfg = RewardConfig::default();
    cfg.weights.set("forward_velocity", 10.0);
    cfg.weights.set("foot_stance", 0.0);
    let p = reward_params(&cfg, &CurriculumConfig::default());
    let a = vec![0.0f32; 16];
    let full = reward::terms(&p, &input(&a, &a, true), 1.0);
    let zero_kc = reward::terms(&p, &input(&a, &a, true), 0.0);
    close(
        full[0],
        10.0 * (-3.0f64 * 0.8 * 0.0625).exp(),
        "weighted term 1",
    );
    assert_eq!(full[6], 0.0);
    assert_eq!(&zero_kc[..3], &full[..3]);
    assert!(zero_kc[3..].iter().all(|v| *v == 0.0));
}

#[test]
fn a_zero_command_gives_finite_coefficients() {
    assert_eq!(reward::command_coef(0.0, 0.2), 5.0);
    assert_eq!(reward::command_coef(-0.5, 0.2), 2.0);
}

/// The index the tracking gate reads is the term that answers the forward-speed error
/// alone: of two states that differ only in v_x, it is the one term that differs, and it
/// is term 1's hand-computed value at zero error.
#[test]
fn the_gate_reads_the_term_that_answers_forward_speed() {
    use rhyloc::reward::FORWARD_VELOCITY;
    let p = reward_params(&RewardConfig::default(), &CurriculumConfig::default());
    let a = vec![0.0f32; 16];
    let slow = input(&a, &a, true);
    let tracked = RewardInput {
        lin_vel_body: Vector::new(1.25, 0.1, 0.05),
        ..input(&a, &a, true)
    };
    let (t0, t1) = (
        reward::terms(&p, &slow, 1.0),
        reward::terms(&p, &tracked, 1.0),
    );
    let changed: Vec<usize> = (0..NUM_TERMS).filter(|&i| t0[i] != t1[i]).collect();
    assert_eq!(changed, [FORWARD_VELOCITY]);
    close(t1[FORWARD_VELOCITY], 2.0, "term 1 at zero error");
}

#[test]
fn an_exempt_term_keeps_its_full_weight_at_k_c_zero() {
    let curriculum = CurriculumConfig {
        exempt: vec!["rg_phase".into(), "foot_clear".into()],
        ..CurriculumConfig::default()
    };
    let p = reward_params(&RewardConfig::default(), &curriculum);
    let a = vec![0.0f32; 16];
    let t = reward::terms(&p, &input(&a, &a, true), 0.0);
    // The state of the hand-computed test: swing FL above the threshold (term 8, 0.7 · c1 1),
    // RG and contact agreeing on FR and RL (term 15, 1.0 · 2).
    close(t[7], 0.7, "foot_clear, exempt");
    close(t[14], 2.0, "rg_phase, exempt");
    for i in (3..NUM_TERMS).filter(|i| ![7, 14].contains(i)) {
        assert_eq!(t[i], 0.0, "{} is still scaled by k_c", TERM_NAMES[i]);
    }
}
