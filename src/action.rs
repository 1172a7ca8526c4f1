//! The policy's action and how it becomes joint targets: the four modes the paper compares
//! (docs/spec.md §4), joint-position increments (Eqs. 2–3), clamping to the joint limits.

use serde::{Deserialize, Serialize};

use crate::robot::{JOINT_ROLES, JOINTS_PER_LEG, LEG_NAMES, NUM_JOINTS, NUM_LEGS};

/// Which action space and whether the rhythm generator is in the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// q̂ = q_ref + s·clip(o), no RG.
    Pos,
    /// q̂ = q̂_prev + Δq_max·clip(o), no RG.
    Inc,
    /// As `Pos`, with the RG.
    RhyPos,
    /// As `Inc`, with the RG (the paper's method).
    RhyInc,
}

/// Observation size with the RG: 3 + 3 + 3 + 3 + 12 + 12 + 12 + 8 + 4.
pub const OBS_DIM_RG: usize = 60;
/// Observation size without it (no phases, no frequencies).
pub const OBS_DIM_NO_RG: usize = 48;

impl ActionMode {
    pub const ALL: [ActionMode; 4] = [
        ActionMode::Pos,
        ActionMode::Inc,
        ActionMode::RhyPos,
        ActionMode::RhyInc,
    ];

    pub fn has_rg(self) -> bool {
        matches!(self, ActionMode::RhyPos | ActionMode::RhyInc)
    }

    pub fn incremental(self) -> bool {
        matches!(self, ActionMode::Inc | ActionMode::RhyInc)
    }

    /// Action size: 4 RG frequencies (if any) then 12 joint commands.
    pub fn act_dim(self) -> usize {
        if self.has_rg() {
            NUM_LEGS + NUM_JOINTS
        } else {
            NUM_JOINTS
        }
    }

    pub fn obs_dim(self) -> usize {
        if self.has_rg() {
            OBS_DIM_RG
        } else {
            OBS_DIM_NO_RG
        }
    }

    /// The mode named `name` (`pos`, `inc`, `rhy_pos`, `rhy_inc`).
    pub fn from_name(name: &str) -> Option<ActionMode> {
        ActionMode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The paper's reward coefficients c1..c4 of this mode (docs/spec.md §4).
    pub fn paper_c(self) -> [f64; 4] {
        match self {
            ActionMode::Pos => [0.6, 1.2, 1.2, 7.5],
            ActionMode::Inc => [0.7, 1.0, 1.0, 1.0],
            ActionMode::RhyPos => [0.8, 1.2, 1.2, 7.5],
            ActionMode::RhyInc => [1.0, 1.0, 1.0, 1.0],
        }
    }

    /// The mode as configs, checkpoints and tables spell it (its serde spelling).
    pub fn name(self) -> &'static str {
        match self {
            ActionMode::Pos => "pos",
            ActionMode::Inc => "inc",
            ActionMode::RhyPos => "rhy_pos",
            ActionMode::RhyInc => "rhy_inc",
        }
    }

    /// Where the RG frequency outputs sit in an action: first, one per leg; empty without RG.
    pub fn rg_outputs(self) -> std::ops::Range<usize> {
        if self.has_rg() { 0..NUM_LEGS } else { 0..0 }
    }

    /// Names of the action entries, in order: RG frequency outputs (if any), then joint
    /// outputs (for ONNX metadata and logs).
    pub fn action_names(self) -> Vec<String> {
        let rg = LEG_NAMES[..self.rg_outputs().len()]
            .iter()
            .map(|l| format!("rg_freq_{l}"));
        let joints = (0..NUM_JOINTS).map(|j| {
            format!(
                "joint_{}_{}",
                LEG_NAMES[j / JOINTS_PER_LEG],
                JOINT_ROLES[j % JOINTS_PER_LEG]
            )
        });
        rg.chain(joints).collect()
    }

    /// Splits an action into (RG outputs, joint outputs); RG outputs are zero without RG.
    pub fn split(self, action: &[f32]) -> ([f32; NUM_LEGS], [f32; NUM_JOINTS]) {
        assert_eq!(
            action.len(),
            self.act_dim(),
            "action size for mode {}",
            self.name()
        );
        let mut rg = [0.0; NUM_LEGS];
        let mut joints = [0.0; NUM_JOINTS];
        let rg_out = self.rg_outputs();
        rg[..rg_out.len()].copy_from_slice(&action[rg_out.clone()]);
        joints.copy_from_slice(&action[rg_out.end..rg_out.end + NUM_JOINTS]);
        (rg, joints)
    }
}

/// The joint-command layer: mode, scales and limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointCommand {
    pub mode: ActionMode,
    /// s in q̂ = q_ref + s·clip(o) (rad).
    pub pos_scale_rad: f32,
    /// Δq_max = q̇_max·T (Eq. 3), rad per policy step.
    pub dq_max_rad: f32,
    pub q_ref: [f32; NUM_JOINTS],
    pub q_lower: [f32; NUM_JOINTS],
    pub q_upper: [f32; NUM_JOINTS],
}

impl JointCommand {
    /// q̂_t from the joint outputs `o` and the previous targets (Eq. 2 in the incremental
    /// modes), clamped to the joint limits.
    pub fn targets(&self, o: &[f32; NUM_JOINTS], prev: &[f32; NUM_JOINTS]) -> [f32; NUM_JOINTS] {
        std::array::from_fn(|j| {
            let u = o[j].clamp(-1.0, 1.0);
            let q = if self.mode.incremental() {
                prev[j] + self.dq_max_rad * u
            } else {
                self.q_ref[j] + self.pos_scale_rad * u
            };
            q.clamp(self.q_lower[j], self.q_upper[j])
        })
    }
}

impl std::fmt::Display for ActionMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn cmd(mode: ActionMode) -> JointCommand {
        JointCommand {
            mode,
            pos_scale_rad: 0.5,
            dq_max_rad: 10.6 * 0.01,
            q_ref: crate::robot::q_ref().map(|v| v as f32),
            q_lower: [-0.8, -2.0, 0.3].repeat(4).try_into().unwrap(),
            q_upper: [0.8, 1.6, 2.6].repeat(4).try_into().unwrap(),
        }
    }

    #[test]
    fn sizes_per_mode() {
        let (rg, j) = ActionMode::RhyInc.split(&(0..16).map(|v| v as f32).collect::<Vec<_>>());
        assert_eq!(rg, [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(j[0], 4.0);
        let (rg, j) = ActionMode::Inc.split(&[7.0; 12]);
        assert_eq!((rg, j[11]), ([0.0; 4], 7.0));
    }

    #[test]
    fn positions_are_around_q_ref() {
        let c = cmd(ActionMode::Pos);
        let mut o = [0.0; 12];
        o[1] = 0.5;
        o[2] = 7.0; // clipped to 1
        let q = c.targets(&o, &[0.0; 12]);
        assert_eq!(q[0], 0.0);
        assert!((q[1] - (-0.8 + 0.25)).abs() < 1e-6);
        assert!((q[2] - 2.1).abs() < 1e-6);
    }

    #[test]
    fn increments_never_exceed_dq_max_and_stay_in_limits() {
        let c = cmd(ActionMode::RhyInc);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut q = c.q_ref;
        for _ in 0..10_000 {
            let o: [f32; 12] = std::array::from_fn(|_| rng.random_range(-4.0..4.0));
            let next = c.targets(&o, &q);
            for j in 0..12 {
                assert!(
                    (next[j] - q[j]).abs() <= c.dq_max_rad + 1e-6,
                    "step {}",
                    next[j] - q[j]
                );
                assert!(next[j] >= c.q_lower[j] && next[j] <= c.q_upper[j]);
            }
            q = next;
        }
        // Eq. 2 exactly, inside the limits.
        let q0 = c.q_ref;
        let next = c.targets(&[0.5; 12], &q0);
        assert!((next[1] - (q0[1] + 0.053)).abs() < 1e-6);
    }
}
