//! What `rhyloc robot init` reads off an unknown URDF's kinematics: which way its base
//! faces, which leg joints turn the other way round, and a standing pose with the feet
//! under the hips.

use nalgebra::Vector3;

use super::axes::{Axis, BaseAxes};
use super::kinematics::Kinematics;
use super::layout::{JOINT_ROLES, JOINTS_PER_LEG, LEG_NAMES, NUM_JOINTS, NUM_LEGS};
use super::model::RobotModel;
use crate::error::Error;

/// Smallest cosine between a measured direction and the axis it is taken for.
pub const MIN_AXIS_COS: f64 = 0.7;
/// Smallest |cosine| between two legs' axes of one role for them to count as parallel.
pub const MIN_PARALLEL_COS: f64 = 0.99;
/// Newton iterations and tolerance (m) of the standing pose's foot placement.
const IK_ITERATIONS: usize = 50;
const IK_TOL_M: f64 = 1e-9;
/// Finite-difference step of the foot placement's Jacobian (rad).
const IK_STEP_RAD: f64 = 1e-6;
/// Start angles (hip, knee) of the foot placement: each knee bend in both directions.
const IK_STARTS_RAD: [[f64; 2]; 4] = [[0.6, -1.2], [-0.6, 1.2], [0.3, -0.6], [-0.3, 0.6]];

/// Which end of the robot a leg is at by its names: `FR_hip_joint`, `front_left`,
/// `LH_HAA`, `rear_right`, …; `None` when its names do not say.
pub fn end_by_name(names: &[&str]) -> Option<bool> {
    const FRONT: [&str; 5] = ["fr", "fl", "rf", "lf", "front"];
    const REAR: [&str; 10] = [
        "rr", "rl", "hr", "hl", "rh", "lh", "br", "bl", "rear", "hind",
    ];
    for name in names {
        let lower = name.to_ascii_lowercase();
        for token in lower.split(|c: char| !c.is_ascii_alphanumeric()) {
            let starts = |words: &[&str]| words.iter().any(|w| w.len() > 2 && token.starts_with(w));
            if FRONT.contains(&token) || starts(&FRONT) || token.starts_with("fore") {
                return Some(true);
            }
            if REAR.contains(&token) || starts(&REAR) || token.starts_with("back") {
                return Some(false);
            }
        }
    }
    None
}

/// The base frame's forward and up axes, and whether the forward sign came from the legs'
/// names (else it is assumed +).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseGuess {
    pub axes: BaseAxes,
    pub forward_from_names: bool,
}

/// The base frame's axes of a robot loaded as a survey (`urdf::Options::survey`, legs in
/// any order, in its own base frame): up is opposite to where the legs point at zero
/// angles, forward lies along the ab/ad axes, towards the legs whose names say front.
pub fn base_axes(survey: &RobotModel) -> Result<BaseGuess, Error> {
    let k = Kinematics::new(survey);
    let bad = |msg: String| Error::Urdf {
        file: survey.source.clone(),
        msg,
    };
    let down: Vector3<f64> = (0..NUM_LEGS)
        .map(|l| k.foot_pos_body(l, [0.0; 3]) - k.joint_pos_body(l, 0, [0.0; 3]))
        .sum();
    let (up, cos) = Axis::nearest(&-down);
    if cos < MIN_AXIS_COS {
        return Err(bad(format!(
            "cannot tell which way is up: at zero joint angles the legs point along {:?} in \
             the base frame, near no axis; give [base] forward and up in the profile",
            down.normalize().as_slice()
        )));
    }
    let first = k.joint_axis_body(0, 0, [0.0; 3]);
    let line: Vector3<f64> = (0..NUM_LEGS)
        .map(|l| {
            let a = k.joint_axis_body(l, 0, [0.0; 3]);
            if a.dot(&first) < 0.0 { -a } else { a }
        })
        .sum();
    let (along, cos) = Axis::nearest(&line);
    if cos < MIN_AXIS_COS || along.vector().dot(&up.vector()) != 0.0 {
        return Err(bad(format!(
            "cannot tell which way is forward: the ab/ad joints turn about {:?}, which is not \
             a horizontal axis of the base (up is {}); give [base] forward and up",
            line.normalize().as_slice(),
            up.name()
        )));
    }
    let mut ahead = (0.0, 0usize);
    let mut behind = (0.0, 0usize);
    for l in 0..NUM_LEGS {
        let names = [
            survey.legs[l].joints[0].name.as_str(),
            survey.legs[l].bodies[0].link.as_str(),
        ];
        let x = k.joint_pos_body(l, 0, [0.0; 3]).dot(&along.vector());
        match end_by_name(&names) {
            Some(true) => ahead = (ahead.0 + x, ahead.1 + 1),
            Some(false) => behind = (behind.0 + x, behind.1 + 1),
            None => {}
        }
    }
    let from_names = ahead.1 > 0 && behind.1 > 0;
    let flip = from_names && ahead.0 / (ahead.1 as f64) < behind.0 / (behind.1 as f64);
    let forward = if flip {
        Axis::nearest(&-along.vector()).0
    } else {
        along
    };
    Ok(BaseGuess {
        axes: BaseAxes { forward, up },
        forward_from_names: from_names,
    })
}

/// Leg joints to reverse so that each role turns about one axis on all four legs: per role
/// the axis most legs share (its + sign on a tie); `model` in rhyloc's trunk frame.
pub fn reversed_joints(model: &RobotModel) -> Result<Vec<String>, Error> {
    let k = Kinematics::new(model);
    let mut out = Vec::new();
    for (role, role_name) in JOINT_ROLES.iter().enumerate() {
        let axes: Vec<Vector3<f64>> = (0..NUM_LEGS)
            .map(|l| k.joint_axis_body(l, role, [0.0; 3]))
            .collect();
        let (reference, _) = Axis::nearest(&axes[0]);
        let r = reference.vector();
        for (l, a) in axes.iter().enumerate() {
            if a.dot(&r).abs() < MIN_PARALLEL_COS {
                return Err(Error::Urdf {
                    file: model.source.clone(),
                    msg: format!(
                        "the {} joints do not turn about one line: {} {:?} against {} {:?}; \
                         rhyloc's left-right mirror needs each role's axes parallel",
                        role_name,
                        model.legs[l].joints[role].name,
                        a.as_slice(),
                        model.legs[0].joints[role].name,
                        axes[0].as_slice()
                    ),
                });
            }
        }
        let agreeing = axes.iter().filter(|a| a.dot(&r) > 0.0).count();
        let keep_sign = match agreeing * 2 {
            n if n > NUM_LEGS => 1.0,
            n if n < NUM_LEGS => -1.0,
            _ => r.sum(),
        };
        for (l, a) in axes.iter().enumerate() {
            if a.dot(&r) * keep_sign < 0.0 {
                out.push(model.legs[l].joints[role].name.clone());
            }
        }
    }
    Ok(out)
}

/// A standing pose: ab/ad at 0 (or mid-range if 0 is outside its limits), and hip and
/// knee placing each foot under its hip joint at `reach_fraction` of the straight leg's
/// length below it, the knee pointing backwards where the limits allow (as on the bundled
/// robots), else forwards.
pub fn stance(model: &RobotModel, reach_fraction: f64) -> Result<[f64; NUM_JOINTS], Error> {
    let k = Kinematics::new(model);
    let mut q = [0.0; NUM_JOINTS];
    for l in 0..NUM_LEGS {
        let j = &model.legs[l].joints;
        let inside = |i: usize, v: f64| v > j[i].lower_rad && v < j[i].upper_rad;
        let abad = if inside(0, 0.0) {
            0.0
        } else {
            0.5 * (j[0].lower_rad + j[0].upper_rad)
        };
        let thigh = Vector3::from(j[2].origin.xyz_m).norm();
        let shank = Vector3::from(model.legs[l].foot.center_in_shank_m).norm();
        let hip = k.joint_pos_body(l, 1, [abad, 0.0, 0.0]);
        let target = [hip.x, hip.z - reach_fraction * (thigh + shank)];
        let solutions: Vec<[f64; 2]> = IK_STARTS_RAD
            .iter()
            .filter_map(|s| place_foot(&k, l, abad, *s, target))
            .filter(|[h, n]| inside(1, *h) && inside(2, *n))
            .collect();
        let knee_x = |s: &[f64; 2]| k.joint_pos_body(l, 2, [abad, s[0], s[1]]).x;
        let best = solutions
            .iter()
            .find(|s| knee_x(s) < hip.x)
            .or(solutions.first())
            .ok_or_else(|| Error::Urdf {
                file: model.source.clone(),
                msg: format!(
                    "{} leg: no hip and knee angles inside the joints' limits put the foot {:.3} m \
                     under the hip; give the standing pose in the profile",
                    LEG_NAMES[l],
                    reach_fraction * (thigh + shank)
                ),
            })?;
        q[l * JOINTS_PER_LEG..(l + 1) * JOINTS_PER_LEG].copy_from_slice(&[abad, best[0], best[1]]);
    }
    Ok(q)
}

/// Newton's method on the foot's (x, z) in the body frame over (hip, knee) from `start`;
/// the angles wrapped to (−π, π], or `None` if it does not converge.
fn place_foot(
    k: &Kinematics,
    leg: usize,
    abad: f64,
    start: [f64; 2],
    target: [f64; 2],
) -> Option<[f64; 2]> {
    let xz = |s: [f64; 2]| {
        let p = k.foot_pos_body(leg, [abad, s[0], s[1]]);
        nalgebra::Vector2::new(p.x - target[0], p.z - target[1])
    };
    let mut s = start;
    for _ in 0..IK_ITERATIONS {
        let r = xz(s);
        if r.norm() < IK_TOL_M {
            let wrap = |a: f64| {
                (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            };
            return Some(s.map(wrap));
        }
        let col = |i: usize| {
            let mut t = s;
            t[i] += IK_STEP_RAD;
            (xz(t) - r) / IK_STEP_RAD
        };
        let jac = nalgebra::Matrix2::from_columns(&[col(0), col(1)]);
        let step = jac.try_inverse()? * r;
        // A bounded step keeps Newton's method from jumping between the two knee branches.
        let scale = (0.3 / step.norm()).min(1.0);
        s = [s[0] - scale * step[0], s[1] - scale * step[1]];
    }
    None
}

/// Signs of the scripted trot's gait keys at pose `q`: +1 if a larger hip angle moves the
/// foot forward (`trot_hip_amplitude_rad`), +1 if a larger knee angle lifts it
/// (`trot_knee_lift_rad`); from the FR leg.
pub fn swing_signs(model: &RobotModel, q: &[f64; NUM_JOINTS]) -> (f64, f64) {
    let k = Kinematics::new(model);
    let leg_q = [q[0], q[1], q[2]];
    let moved = |i: usize| {
        let mut t = leg_q;
        t[i] += IK_STEP_RAD;
        k.foot_pos_body(0, t) - k.foot_pos_body(0, leg_q)
    };
    (moved(1).x.signum(), moved(2).z.signum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leg_ends_by_their_names() {
        assert_eq!(end_by_name(&["FR_hip_joint"]), Some(true));
        assert_eq!(end_by_name(&["RL_hip_joint"]), Some(false));
        assert_eq!(end_by_name(&["LH_HAA"]), Some(false));
        assert_eq!(end_by_name(&["RF_HAA"]), Some(true));
        assert_eq!(end_by_name(&["front_left_abad"]), Some(true));
        assert_eq!(end_by_name(&["hind_right_hip"]), Some(false));
        assert_eq!(end_by_name(&["leg3_joint1", "link3"]), None);
        assert_eq!(end_by_name(&["torso", "RR_hip_motor"]), Some(false));
    }
}
