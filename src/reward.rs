//! The paper's 15 reward terms (Sec. III-E, docs/spec.md §4), one function each, declared
//! once in [`TERMS`] (name, default weight, whether the curriculum scales it, function):
//! the config's weight keys, the CSV columns and the sweep's term numbers all come from it.
//! Terms 4–15 are multiplied by the curriculum factor k_c. The paper's "(a b)" is a − b;
//! c_x = 1/max(|v̂x|, 0.2) and likewise c_y, c_w.

use rapier3d::math::Vector;

use crate::action::ActionMode;
use crate::robot::{NUM_JOINTS, NUM_LEGS};

pub const NUM_TERMS: usize = 15;

/// The paper's c1..c4 for `mode` (Sec. III-E): the scales of terms 8 (foot clear), 10
/// (joint torque), 11 (joint velocity) and 12 (action smoothness).
pub fn paper_c(mode: ActionMode) -> [f64; 4] {
    match mode {
        ActionMode::Pos => [0.6, 1.2, 1.2, 7.5],
        ActionMode::Inc => [0.7, 1.0, 1.0, 1.0],
        ActionMode::RhyPos => [0.8, 1.2, 1.2, 7.5],
        ActionMode::RhyInc => [1.0, 1.0, 1.0, 1.0],
    }
}

/// Index of term 1, forward-velocity tracking, in [`TERMS`] (the curriculum's gate reads it).
pub const FORWARD_VELOCITY: usize = 0;

/// One reward term.
pub struct Term {
    /// Its key in `[reward.weights]` and its CSV column (`reward_NAME`).
    pub name: &'static str,
    /// The paper's weight (signs included).
    pub default_weight: f64,
    /// Multiplied by the curriculum factor k_c.
    pub curriculum: bool,
    /// The weighted value for weight w.
    pub value: fn(f32, &Context) -> f32,
}

/// What a term's function sees: the step's input and the coefficients derived from it.
pub struct Context<'a> {
    pub x: &'a RewardInput<'a>,
    pub cx: f32,
    pub cy: f32,
    pub cw: f32,
    /// c1..c4 of the mode.
    pub c: [f32; 4],
    pub foot_height_threshold_m: f32,
}

/// The 15 terms in the paper's order.
pub const TERMS: [Term; NUM_TERMS] = [
    Term {
        name: "forward_velocity",
        default_weight: 2.0,
        curriculum: false,
        value: |w, k| forward_velocity(w, k.cx, k.x.lin_vel_body.x, k.x.command[0]),
    },
    Term {
        name: "lateral_velocity",
        default_weight: 2.0,
        curriculum: false,
        value: |w, k| lateral_velocity(w, k.cy, k.x.lin_vel_body.y, k.x.command[1]),
    },
    Term {
        name: "angular_velocity",
        default_weight: 1.5,
        curriculum: false,
        value: |w, k| angular_velocity(w, k.cw, k.x.ang_vel_body.z, k.x.command[2]),
    },
    Term {
        name: "balance",
        default_weight: 1.3,
        curriculum: true,
        value: |w, k| {
            let (v, om) = (k.x.lin_vel_body, k.x.ang_vel_body);
            balance(w, k.cx, v.z, om.x, om.y)
        },
    },
    Term {
        name: "twist",
        default_weight: -0.6,
        curriculum: true,
        value: |w, k| twist(w, k.cx, k.x.roll_pitch),
    },
    Term {
        name: "foot_slip",
        default_weight: -0.07,
        curriculum: true,
        value: |w, k| foot_slip(w, k.cx, &k.x.stance, &k.x.foot_vel_world),
    },
    Term {
        name: "foot_stance",
        default_weight: 1.0,
        curriculum: true,
        value: |w, k| {
            foot_stance(
                w,
                &k.x.stance,
                &k.x.foot_height_m,
                k.foot_height_threshold_m,
            )
        },
    },
    Term {
        name: "foot_clear",
        default_weight: 0.7,
        curriculum: true,
        value: |w, k| {
            let thr = k.foot_height_threshold_m;
            foot_clear(w, k.c[0], &k.x.stance, &k.x.foot_height_m, thr)
        },
    },
    Term {
        name: "foot_z_velocity",
        default_weight: -0.03,
        curriculum: true,
        value: |w, k| foot_z_velocity(w, k.cx, &k.x.foot_vel_world),
    },
    Term {
        name: "joint_constraints",
        default_weight: -0.8,
        curriculum: true,
        value: |w, k| joint_constraints(w, k.cx, &k.x.q_rad, &k.x.q_ref_rad),
    },
    Term {
        name: "joint_torque",
        default_weight: -0.0012,
        curriculum: true,
        value: |w, k| joint_torque(w, k.c[1], k.cx, &k.x.abs_tau_nm),
    },
    Term {
        name: "joint_velocity",
        default_weight: -0.0008,
        curriculum: true,
        value: |w, k| joint_velocity(w, k.c[2], k.cx, &k.x.qd_rad_s),
    },
    Term {
        name: "action_smooth",
        default_weight: -0.016,
        curriculum: true,
        value: |w, k| action_smooth(w, k.c[3], k.cx, k.x.action, k.x.prev_action),
    },
    Term {
        name: "rg_frequency",
        default_weight: -0.03,
        curriculum: true,
        value: |w, k| {
            k.x.rg_freq_hz
                .map_or(0.0, |f| rg_frequency(w, k.cx, &k.x.stance, &f))
        },
    },
    Term {
        name: "rg_phase",
        default_weight: 1.0,
        curriculum: true,
        value: |w, k| {
            k.x.rg_freq_hz
                .map_or(0.0, |_| rg_phase(w, &k.x.stance, &k.x.contact))
        },
    },
];

/// Term names in order (CSV columns, config keys).
pub const TERM_NAMES: [&str; NUM_TERMS] = {
    let mut n = [""; NUM_TERMS];
    let mut i = 0;
    while i < NUM_TERMS {
        n[i] = TERMS[i].name;
        i += 1;
    }
    n
};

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
    /// Whether k_c multiplies each term: [`Term::curriculum`], less the terms a config
    /// exempts (`curriculum.exempt`).
    pub scaled_by_k_c: [bool; NUM_TERMS],
}

/// Whether k_c scales each term, as [`TERMS`] declares it.
pub fn curriculum_terms() -> [bool; NUM_TERMS] {
    TERMS.map(|t| t.curriculum)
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

/// All 15 terms, weighted, the curriculum's multiplied by `k_c`.
pub fn terms(p: &RewardParams, x: &RewardInput, k_c: f32) -> [f32; NUM_TERMS] {
    let [vx_cmd, vy_cmd, wz_cmd] = x.command;
    let k = Context {
        x,
        cx: command_coef(vx_cmd, p.coef_min),
        cy: command_coef(vy_cmd, p.coef_min),
        cw: command_coef(wz_cmd, p.coef_min),
        c: p.c,
        foot_height_threshold_m: p.foot_height_threshold_m,
    };
    std::array::from_fn(|i| {
        let v = (TERMS[i].value)(p.w[i], &k);
        if p.scaled_by_k_c[i] { v * k_c } else { v }
    })
}
