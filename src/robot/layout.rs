//! The legs and joints every robot has, in the order used everywhere, and the standing
//! pose of the bundled robot.

/// Number of legs.
pub const NUM_LEGS: usize = 4;
/// Revolute joints per leg: ab/ad, hip, knee.
pub const JOINTS_PER_LEG: usize = crate::per_role::NUM_ROLES;
/// Actuated joints in all.
pub const NUM_JOINTS: usize = NUM_LEGS * JOINTS_PER_LEG;

/// Leg order used everywhere (docs/spec.md §2): front-right, front-left, rear-right, rear-left.
pub const LEG_NAMES: [&str; NUM_LEGS] = ["FR", "FL", "RR", "RL"];
/// Joint roles within a leg, in order.
pub const JOINT_ROLES: [&str; JOINTS_PER_LEG] = ["abad", "hip", "knee"];

/// Standing pose per leg (ab/ad, hip, knee) in rad, docs/spec.md §2 (knees pointing backwards).
pub const Q_REF_LEG: [f64; JOINTS_PER_LEG] = [0.0, -0.8, 1.6];

/// The standing pose for all 12 joints, legs in [`LEG_NAMES`] order.
pub fn q_ref() -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for (i, v) in q.iter_mut().enumerate() {
        *v = Q_REF_LEG[i % JOINTS_PER_LEG];
    }
    q
}
