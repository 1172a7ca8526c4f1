//! Left–right mirror symmetry of the MDP, for the PPO update's mirror loss (rsl_rl's
//! symmetry module). Reflecting the world in the trunk's x–z plane maps a state to a state
//! and an action to an action, and the reward is unchanged, so a good policy satisfies
//! π(M_o s) = M_a π(s). Nothing in the paper's MDP tells the policy so; without it PPO
//! often settles on a gait with one leg held up or stepping at its own rate.
//!
//! The URDF's legs share joint axes (ab/ad about x, hip and knee about y) and the left
//! legs' origins mirror the right ones', so the reflection swaps FR↔FL and RR↔RL, negates
//! rotations about x and z (ab/ad angles and rates, ω_x, ω_z, the command ω̂_z), negates
//! lateral components (v_y, g_y, v̂_y), and keeps the rest. RG phases and frequencies, and
//! the policy's frequency outputs, move with their legs.

use crate::action::ActionMode;
use crate::robot::{JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS};

/// The leg each leg becomes in the mirror, in [`crate::robot::LEG_NAMES`] order
/// (FR, FL, RR, RL).
pub const MIRROR_LEG: [usize; NUM_LEGS] = [1, 0, 3, 2];

/// A signed permutation of a vector: `out[i] = sign[i] · x[src[i]]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SignedPerm {
    pub src: Vec<usize>,
    pub sign: Vec<f32>,
}

impl SignedPerm {
    pub fn len(&self) -> usize {
        self.src.len()
    }

    pub fn is_empty(&self) -> bool {
        self.src.is_empty()
    }

    /// Applies the permutation to every row of a row-major buffer (rows of `len()`).
    pub fn apply(&self, x: &[f32], out: &mut [f32]) {
        let d = self.len();
        assert_eq!(x.len(), out.len(), "mirror buffers");
        for (xr, or) in x.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            for ((o, &s), &k) in or.iter_mut().zip(&self.src).zip(&self.sign) {
                *o = k * xr[s];
            }
        }
    }

    fn push(&mut self, src: usize, sign: f32) {
        self.src.push(src);
        self.sign.push(sign);
    }

    /// Appends the next 3-vector block with per-axis signs.
    fn push_vec3(&mut self, signs: [f32; 3]) {
        let at = self.len();
        for (a, s) in signs.into_iter().enumerate() {
            self.push(at + a, s);
        }
    }

    /// Appends the next 12 joint values: legs swapped, ab/ad negated.
    fn push_joints(&mut self) {
        let at = self.len();
        for j in 0..NUM_JOINTS {
            let (leg, role) = (j / JOINTS_PER_LEG, j % JOINTS_PER_LEG);
            let sign = if role == 0 { -1.0 } else { 1.0 };
            self.push(at + MIRROR_LEG[leg] * JOINTS_PER_LEG + role, sign);
        }
    }

    /// Appends the next per-leg block (`width` values per leg), legs swapped.
    fn push_per_leg(&mut self, width: usize) {
        let at = self.len();
        for partner in MIRROR_LEG {
            for k in 0..width {
                self.push(at + partner * width + k, 1.0);
            }
        }
    }
}

/// The mirror of observations and of actions of one action mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    pub obs: SignedPerm,
    pub act: SignedPerm,
}

const LATERAL: [f32; 3] = [1.0, -1.0, 1.0];
/// Angular velocities are axial vectors: the in-plane axes flip, the normal one stays.
const AXIAL: [f32; 3] = [-1.0, 1.0, -1.0];

/// The left–right mirror of `mode`'s observation ([`super::obs`]) and action
/// ([`ActionMode::split`]) layouts, block by block in their order.
pub fn left_right(mode: ActionMode) -> Mirror {
    let mut obs = SignedPerm::default();
    // Command (v̂x, v̂y, ω̂z), linear velocity, angular velocity, gravity.
    obs.push_vec3([1.0, -1.0, -1.0]);
    obs.push_vec3(LATERAL);
    obs.push_vec3(AXIAL);
    obs.push_vec3(LATERAL);
    // q, q̇, q_e.
    for _ in 0..3 {
        obs.push_joints();
    }
    let mut act = SignedPerm::default();
    if mode.has_rg() {
        // (sin φ, cos φ) per leg, then the frequencies; the action's frequency outputs.
        obs.push_per_leg(2);
        obs.push_per_leg(1);
        act.push_per_leg(1);
    }
    act.push_joints();
    assert_eq!(obs.len(), mode.obs_dim(), "mirror of the observation");
    assert_eq!(act.len(), mode.act_dim(), "mirror of the action");
    Mirror { obs, act }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirroring_twice_is_the_identity_for_every_mode() {
        for mode in ActionMode::ALL {
            let m = left_right(mode);
            for p in [&m.obs, &m.act] {
                let x: Vec<f32> = (0..p.len()).map(|i| i as f32 + 1.0).collect();
                let (mut y, mut z) = (vec![0.0; x.len()], vec![0.0; x.len()]);
                p.apply(&x, &mut y);
                p.apply(&y, &mut z);
                assert_eq!(z, x, "{}", mode.name());
                assert_ne!(y, x, "{}", mode.name());
            }
        }
    }

    #[test]
    fn the_mirror_of_named_entries_is_their_partner() {
        let mode = ActionMode::RhyInc;
        let names = crate::runtime::obs::names(mode);
        let m = left_right(mode);
        let at = |n: &str| names.iter().position(|x| x == n).unwrap();
        let cases = [
            ("cmd_vy", "cmd_vy", -1.0),
            ("cmd_wz", "cmd_wz", -1.0),
            ("lin_vel_x", "lin_vel_x", 1.0),
            ("ang_vel_x", "ang_vel_x", -1.0),
            ("ang_vel_y", "ang_vel_y", 1.0),
            ("gravity_y", "gravity_y", -1.0),
            ("q_FR_abad", "q_FL_abad", -1.0),
            ("qd_RL_hip", "qd_RR_hip", 1.0),
            ("q_err_RR_knee", "q_err_RL_knee", 1.0),
            ("cos_phase_FL", "cos_phase_FR", 1.0),
            ("freq_RL", "freq_RR", 1.0),
        ];
        for (dst, src, sign) in cases {
            let i = at(dst);
            assert_eq!((m.obs.src[i], m.obs.sign[i]), (at(src), sign), "{dst}");
        }
        // Action: 4 frequencies, then joints; FL's ab/ad increment is FR's, negated.
        assert_eq!((m.act.src[1], m.act.sign[1]), (0, 1.0));
        assert_eq!((m.act.src[4 + 3], m.act.sign[4 + 3]), (4, -1.0));
        assert_eq!((m.act.src[4 + 11], m.act.sign[4 + 11]), (4 + 8, 1.0));
    }
}
