//! The paper's 15 reward terms (Sec. III-E, SPEC.md §4), one function each, weights from
//! config. Terms 4–15 are multiplied by the curriculum factor k_c. The paper's "(a b)" is
//! a − b; c_x = 1/max(|v̂x|, 0.2) and likewise c_y, c_w.

use rapier3d::math::Vector;

use crate::config::RewardConfig;
use crate::robot::{NUM_JOINTS, NUM_LEGS};

pub const NUM_TERMS: usize = 15;

/// Term names in order (CSV columns, logs).
pub const TERM_NAMES: [&str; NUM_TERMS] = [
    "forward_velocity",
    "lateral_velocity",
    "angular_velocity",
    "balance",
    "twist",
    "foot_slip",
    "foot_stance",
    "foot_clear",
    "foot_z_velocity",
    "joint_constraints",
    "joint_torque",
    "joint_velocity",
    "action_smooth",
    "rg_frequency",
    "rg_phase",
];

/// Exponent coefficients inside the paper's kernels.
pub const K_FORWARD: f32 = 3.0;
pub const K_LATERAL: f32 = 3.0;
pub const K_ANGULAR: f32 = 1.5;
pub const K_BALANCE_VZ: f32 = 2.5;
pub const K_BALANCE_WXY: f32 = 2.0;

/// Everything the reward looks at after one policy step (simulator truth, not sensors).
#[derive(Clone, Copy, Debug, Default)]
pub struct RewardInput<'a> {
    /// (v̂x, v̂y, ω̂z).
    pub command: [f32; 3],
    pub lin_vel_body: Vector,
    pub ang_vel_body: Vector,
    /// (roll, pitch) of the trunk (rad).
    pub roll_pitch: [f32; 2],
    pub foot_vel_world: [Vector; NUM_LEGS],
    pub foot_height_m: [f32; NUM_LEGS],
    /// Stance or swing per leg: the RG's I_f with the RG, the simulator's contacts without.
    pub stance: [bool; NUM_LEGS],
    /// Î_f: simulator contacts.
    pub contact: [bool; NUM_LEGS],
    /// RG frequencies (Hz); `None` without the RG (terms 14–15 are then 0).
    pub rg_freq_hz: Option<[f32; NUM_LEGS]>,
    pub q_rad: [f32; NUM_JOINTS],
    pub q_ref_rad: [f32; NUM_JOINTS],
    /// |τ| per joint over the step (N·m).
    pub abs_tau_nm: [f32; NUM_JOINTS],
    pub qd_rad_s: [f32; NUM_JOINTS],
    /// Raw policy outputs o_t and o_{t−1}.
    pub action: &'a [f32],
    pub prev_action: &'a [f32],
}

/// Weights, c1..c4 and thresholds as f32, ready for the step loop.
#[derive(Clone, Debug, PartialEq)]
pub struct RewardParams {
    pub w: [f32; NUM_TERMS],
    pub c: [f32; 4],
    pub coef_min: f32,
    pub foot_height_threshold_m: f32,
}

impl RewardParams {
    pub fn new(cfg: &RewardConfig) -> Self {
        RewardParams {
            w: cfg.weights.as_array().map(|v| v as f32),
            c: cfg.c.map(|v| v as f32),
            coef_min: cfg.command_coef_min as f32,
            foot_height_threshold_m: cfg.foot_height_threshold_m as f32,
        }
    }
}

/// 1 / max(|x|, min).
#[inline]
pub fn command_coef(x: f32, min: f32) -> f32 {
    1.0 / x.abs().max(min)
}

fn sq(v: f32) -> f32 {
    v * v
}

/// 1) w·exp(−3 c_x (v_x − v̂_x)²)
pub fn forward_velocity(w: f32, cx: f32, vx: f32, vx_cmd: f32) -> f32 {
    w * (-K_FORWARD * cx * sq(vx - vx_cmd)).exp()
}

/// 2) w·exp(−3 c_y (v_y − v̂_y)²)
pub fn lateral_velocity(w: f32, cy: f32, vy: f32, vy_cmd: f32) -> f32 {
    w * (-K_LATERAL * cy * sq(vy - vy_cmd)).exp()
}

/// 3) w·exp(−1.5 c_w (ω_z − ω̂_z)²)
pub fn angular_velocity(w: f32, cw: f32, wz: f32, wz_cmd: f32) -> f32 {
    w * (-K_ANGULAR * cw * sq(wz - wz_cmd)).exp()
}

/// 4) w·(exp(−2.5 c_x v_z²) + exp(−2 c_x ‖ω_xy‖²))
pub fn balance(w: f32, cx: f32, vz: f32, wx: f32, wy: f32) -> f32 {
    w * ((-K_BALANCE_VZ * cx * sq(vz)).exp() + (-K_BALANCE_WXY * cx * (sq(wx) + sq(wy))).exp())
}

/// 5) w·c_x‖θ_xy‖ (w < 0)
pub fn twist(w: f32, cx: f32, roll_pitch: [f32; 2]) -> f32 {
    w * cx * (sq(roll_pitch[0]) + sq(roll_pitch[1])).sqrt()
}

/// 6) w·c_x Σ_stance ‖v_f,xy‖ (w < 0)
pub fn foot_slip(w: f32, cx: f32, stance: &[bool; NUM_LEGS], foot_vel: &[Vector; NUM_LEGS]) -> f32 {
    let s: f32 = (0..NUM_LEGS)
        .filter(|&i| stance[i])
        .map(|i| (sq(foot_vel[i].x) + sq(foot_vel[i].y)).sqrt())
        .sum();
    w * cx * s
}

/// 7) w·Σ_stance [h_f < threshold]
pub fn foot_stance(w: f32, stance: &[bool; NUM_LEGS], h: &[f32; NUM_LEGS], thr: f32) -> f32 {
    w * (0..NUM_LEGS).filter(|&i| stance[i] && h[i] < thr).count() as f32
}

/// 8) w·c1 Σ_swing [h_f > threshold]
pub fn foot_clear(
    w: f32,
    c1: f32,
    stance: &[bool; NUM_LEGS],
    h: &[f32; NUM_LEGS],
    thr: f32,
) -> f32 {
    w * c1 * (0..NUM_LEGS).filter(|&i| !stance[i] && h[i] > thr).count() as f32
}

/// 9) w·c_x Σ v_f,z² (w < 0)
pub fn foot_z_velocity(w: f32, cx: f32, foot_vel: &[Vector; NUM_LEGS]) -> f32 {
    w * cx * foot_vel.iter().map(|v| sq(v.z)).sum::<f32>()
}

/// 10) w·c_x ‖q − q_ref‖² (w < 0)
pub fn joint_constraints(w: f32, cx: f32, q: &[f32; NUM_JOINTS], q_ref: &[f32; NUM_JOINTS]) -> f32 {
    w * cx * (0..NUM_JOINTS).map(|j| sq(q[j] - q_ref[j])).sum::<f32>()
}

/// 11) w·c2·c_x Σ|τ| (w < 0)
pub fn joint_torque(w: f32, c2: f32, cx: f32, abs_tau: &[f32; NUM_JOINTS]) -> f32 {
    w * c2 * cx * abs_tau.iter().sum::<f32>()
}

/// 12) w·c3·c_x ‖q̇‖² (w < 0)
pub fn joint_velocity(w: f32, c3: f32, cx: f32, qd: &[f32; NUM_JOINTS]) -> f32 {
    w * c3 * cx * qd.iter().map(|v| sq(*v)).sum::<f32>()
}

/// 13) w·c4·c_x ‖o_t − o_{t−1}‖ (w < 0)
pub fn action_smooth(w: f32, c4: f32, cx: f32, o: &[f32], o_prev: &[f32]) -> f32 {
    let d: f32 = o.iter().zip(o_prev).map(|(a, b)| sq(a - b)).sum();
    w * c4 * cx * d.sqrt()
}

/// 14) w·c_x Σ_stance f (w < 0): a large share of stance is expected.
pub fn rg_frequency(w: f32, cx: f32, stance: &[bool; NUM_LEGS], f: &[f32; NUM_LEGS]) -> f32 {
    w * cx
        * (0..NUM_LEGS)
            .filter(|&i| stance[i])
            .map(|i| f[i])
            .sum::<f32>()
}

/// 15) w·Σ [I_f = Î_f]: the RG's contact agrees with the simulator's.
pub fn rg_phase(w: f32, rg_stance: &[bool; NUM_LEGS], contact: &[bool; NUM_LEGS]) -> f32 {
    w * (0..NUM_LEGS)
        .filter(|&i| rg_stance[i] == contact[i])
        .count() as f32
}

/// All 15 terms, weighted, with terms 4–15 multiplied by `k_c`.
pub fn terms(p: &RewardParams, x: &RewardInput, k_c: f32) -> [f32; NUM_TERMS] {
    let [vx_cmd, vy_cmd, wz_cmd] = x.command;
    let cx = command_coef(vx_cmd, p.coef_min);
    let cy = command_coef(vy_cmd, p.coef_min);
    let cw = command_coef(wz_cmd, p.coef_min);
    let [c1, c2, c3, c4] = p.c;
    let thr = p.foot_height_threshold_m;
    let w = &p.w;
    let (v, om) = (x.lin_vel_body, x.ang_vel_body);
    let mut t = [
        forward_velocity(w[0], cx, v.x, vx_cmd),
        lateral_velocity(w[1], cy, v.y, vy_cmd),
        angular_velocity(w[2], cw, om.z, wz_cmd),
        balance(w[3], cx, v.z, om.x, om.y),
        twist(w[4], cx, x.roll_pitch),
        foot_slip(w[5], cx, &x.stance, &x.foot_vel_world),
        foot_stance(w[6], &x.stance, &x.foot_height_m, thr),
        foot_clear(w[7], c1, &x.stance, &x.foot_height_m, thr),
        foot_z_velocity(w[8], cx, &x.foot_vel_world),
        joint_constraints(w[9], cx, &x.q_rad, &x.q_ref_rad),
        joint_torque(w[10], c2, cx, &x.abs_tau_nm),
        joint_velocity(w[11], c3, cx, &x.qd_rad_s),
        action_smooth(w[12], c4, cx, x.action, x.prev_action),
        x.rg_freq_hz
            .map_or(0.0, |f| rg_frequency(w[13], cx, &x.stance, &f)),
        x.rg_freq_hz
            .map_or(0.0, |_| rg_phase(w[14], &x.stance, &x.contact)),
    ];
    for v in t.iter_mut().skip(3) {
        *v *= k_c;
    }
    t
}
