//! The robot's joint-space (generalised) inertia from the model alone, in f64: what the
//! simulator's rigid bodies and rotor inertia must add up to. Used to check the simulator
//! and to quote effective inertias in the docs.
//!
//! Generalised velocities u = (v_base 3, ω_base 3, q̇ 12), all in the trunk frame at the
//! given joint angles (the trunk at the origin, unrotated); `v_base` is the velocity of the
//! trunk frame's origin. Kinetic energy ½ uᵀ M u with
//! M = Σ_bodies m Jᵥᵀ Jᵥ + J_ωᵀ I J_ω (+ diag(armature) on the joint rows): the composite
//! rigid-body sum written with explicit body Jacobians, Featherstone's eq. 2.62 form.

use nalgebra::{DMatrix, Isometry3, Matrix3, Point3, Unit, UnitQuaternion, Vector3};

use super::layout::{JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS};
use super::model::{Inertial, RobotModel};

/// Degrees of freedom of the floating base.
pub const BASE_DOFS: usize = 6;
/// Generalised coordinates of the floating-base robot.
pub const NUM_DOFS: usize = BASE_DOFS + NUM_JOINTS;

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Adds one body's m Jᵥᵀ Jᵥ + J_ωᵀ I J_ω to `m`. `pose` is the body frame in the trunk frame;
/// `joints` are the (origin, unit axis, generalised index) of the joints moving it.
fn add_body(
    m: &mut DMatrix<f64>,
    b: &Inertial,
    pose: &Isometry3<f64>,
    joints: &[(Point3<f64>, Vector3<f64>, usize)],
) {
    let com = pose * Point3::from(b.com_m);
    let r = pose.rotation.to_rotation_matrix();
    let i_local = Matrix3::from_fn(|i, k| b.inertia[i][k]);
    let i_world = r.matrix() * i_local * r.matrix().transpose();
    let mut jv = DMatrix::<f64>::zeros(3, NUM_DOFS);
    let mut jw = DMatrix::<f64>::zeros(3, NUM_DOFS);
    for d in 0..3 {
        jv[(d, d)] = 1.0;
        jw[(d, 3 + d)] = 1.0;
    }
    // ω × (c − o) = −[c − o]ₓ ω for the base's rotation about the trunk origin.
    let arm = -skew(&com.coords);
    jv.view_mut((0, 3), (3, 3)).copy_from(&arm);
    for (origin, axis, idx) in joints {
        let col = axis.cross(&(com - origin));
        for d in 0..3 {
            jv[(d, *idx)] = col[d];
            jw[(d, *idx)] = axis[d];
        }
    }
    let i_dyn = DMatrix::from_fn(3, 3, |i, k| i_world[(i, k)]);
    *m += jv.transpose() * &jv * b.mass_kg + jw.transpose() * i_dyn * &jw;
}

/// The 18 × 18 generalised inertia at joint angles `q_rad` with `armature_kgm2` (per joint,
/// N²·I_rotor) on the joint diagonal.
pub fn mass_matrix(
    model: &RobotModel,
    q_rad: &[f64; NUM_JOINTS],
    armature_kgm2: &[f64; NUM_JOINTS],
) -> DMatrix<f64> {
    let mut m = DMatrix::<f64>::zeros(NUM_DOFS, NUM_DOFS);
    add_body(&mut m, &model.trunk.inertial, &Isometry3::identity(), &[]);
    for l in 0..NUM_LEGS {
        let leg = &model.legs[l];
        let mut pose = Isometry3::identity();
        let mut chain = Vec::with_capacity(JOINTS_PER_LEG);
        for k in 0..JOINTS_PER_LEG {
            let j = l * JOINTS_PER_LEG + k;
            let joint = &leg.joints[k];
            pose *= joint.origin.isometry();
            let axis_local = Unit::new_normalize(Vector3::from(joint.axis));
            let axis = pose.rotation * axis_local.into_inner();
            chain.push((Point3::from(pose.translation.vector), axis, BASE_DOFS + j));
            pose *= UnitQuaternion::from_axis_angle(&axis_local, q_rad[j]);
            add_body(&mut m, &leg.bodies[k].inertial, &pose, &chain);
        }
    }
    for j in 0..NUM_JOINTS {
        m[(BASE_DOFS + j, BASE_DOFS + j)] += armature_kgm2[j];
    }
    m
}

/// The joints' block of [`mass_matrix`]: the generalised inertia with the trunk held fixed.
pub fn fixed_base_mass_matrix(
    model: &RobotModel,
    q_rad: &[f64; NUM_JOINTS],
    armature_kgm2: &[f64; NUM_JOINTS],
) -> DMatrix<f64> {
    mass_matrix(model, q_rad, armature_kgm2)
        .view((BASE_DOFS, BASE_DOFS), (NUM_JOINTS, NUM_JOINTS))
        .into_owned()
}

/// Per-joint armature from per-role values (ab/ad, hip, knee).
pub fn armature_per_joint(per_role_kgm2: &[f64; JOINTS_PER_LEG]) -> [f64; NUM_JOINTS] {
    std::array::from_fn(|j| per_role_kgm2[j % JOINTS_PER_LEG])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Body, Collider, Foot, Joint, Leg, Origin, Shape};

    /// A robot whose legs are point masses `m` at the end of massless links along −z of
    /// lengths (0, l1, l2), ab/ad about x, hip and knee about y: in the hip–knee plane each
    /// leg is the textbook double pendulum.
    fn pendulum_robot(m1: f64, m2: f64, l1: f64, l2: f64) -> RobotModel {
        let point = |m: f64, z: f64| Inertial {
            mass_kg: m,
            com_m: [0.0, 0.0, z],
            inertia: [[0.0; 3]; 3],
        };
        let body = |i: Inertial| Body {
            link: String::new(),
            inertial: i,
            colliders: vec![Collider {
                shape: Shape::Sphere { radius_m: 0.01 },
                origin: Origin::default(),
            }],
        };
        let joint = |z: f64, axis: [f64; 3]| Joint {
            name: String::new(),
            origin: Origin {
                xyz_m: [0.0, 0.0, z],
                rpy_rad: [0.0; 3],
            },
            axis,
            lower_rad: -3.0,
            upper_rad: 3.0,
            effort_nm: 0.0,
            velocity_rad_s: 0.0,
        };
        let leg = Leg {
            joints: [
                joint(0.0, [1.0, 0.0, 0.0]),
                joint(0.0, [0.0, 1.0, 0.0]),
                joint(-l1, [0.0, 1.0, 0.0]),
            ],
            bodies: [
                body(point(0.0, 0.0)),
                body(point(m1, -l1)),
                body(point(m2, -l2)),
            ],
            foot: Foot {
                link: String::new(),
                center_in_shank_m: [0.0, 0.0, -l2],
                radius_m: 0.01,
            },
        };
        RobotModel {
            name: "pendulum".into(),
            source: String::new(),
            urdf_sha256: String::new(),
            inertia_balanced: Vec::new(),
            inertia_from_collision: Vec::new(),
            trunk: body(Inertial {
                mass_kg: 1.0,
                com_m: [0.0; 3],
                inertia: [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]],
            }),
            legs: [leg.clone(), leg.clone(), leg.clone(), leg],
            profile: std::sync::Arc::new(crate::robot::RobotProfile::bundled()),
        }
    }

    #[test]
    fn a_double_pendulum_leg_has_the_textbook_inertia() {
        // M11 = m1 l1² + m2 (l1² + l2² + 2 l1 l2 cos q2), M12 = m2 (l2² + l1 l2 cos q2),
        // M22 = m2 l2², joints 1 (hip) and 2 (knee) of each leg.
        let (m1, m2, l1, l2) = (0.7, 0.3, 0.2, 0.15);
        let model = pendulum_robot(m1, m2, l1, l2);
        let q2 = 0.9;
        let mut q = [0.0; NUM_JOINTS];
        for l in 0..NUM_LEGS {
            q[l * 3 + 1] = -0.4;
            q[l * 3 + 2] = q2;
        }
        let arm = [0.01; NUM_JOINTS];
        let m = fixed_base_mass_matrix(&model, &q, &arm);
        let c = q2.cos();
        let m11 = m1 * l1 * l1 + m2 * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c) + 0.01;
        let m12 = m2 * (l2 * l2 + l1 * l2 * c);
        let m22 = m2 * l2 * l2 + 0.01;
        for l in 0..NUM_LEGS {
            let (h, k) = (l * 3 + 1, l * 3 + 2);
            assert!((m[(h, h)] - m11).abs() < 1e-12, "{} vs {m11}", m[(h, h)]);
            assert!((m[(h, k)] - m12).abs() < 1e-12);
            assert!((m[(k, h)] - m12).abs() < 1e-12);
            assert!((m[(k, k)] - m22).abs() < 1e-12);
            // Legs do not couple through a fixed base.
            assert_eq!(m[(h, (h + 3) % NUM_JOINTS)], 0.0);
        }
    }

    #[test]
    fn the_floating_base_block_is_the_total_mass_and_the_composite_inertia() {
        let model = pendulum_robot(0.7, 0.3, 0.2, 0.15);
        let q = [0.0; NUM_JOINTS];
        let m = mass_matrix(&model, &q, &[0.0; NUM_JOINTS]);
        let total = model.total_mass_kg();
        for d in 0..3 {
            assert!((m[(d, d)] - total).abs() < 1e-12);
        }
        // Pitch (about y through the trunk origin): the trunk's 0.1 plus Σ m z² of the points.
        let pitch = 0.1 + 4.0 * (0.7 * 0.2f64.powi(2) + 0.3 * 0.35f64.powi(2));
        assert!((m[(4, 4)] - pitch).abs() < 1e-12, "{}", m[(4, 4)]);
        // Symmetric and positive definite.
        assert!((&m - m.transpose()).amax() < 1e-12);
        assert!(m.clone().cholesky().is_some());
    }
}
