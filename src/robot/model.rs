//! The robot's bodies, joints, legs and feet as read from its URDF, with its profile.

use std::sync::Arc;

use super::layout::{JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS};
use super::mesh;
use super::profile::RobotProfile;

/// A rigid pose: translation (m) and roll-pitch-yaw (rad, URDF convention: R = Rz(y) Ry(p) Rx(r)).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Origin {
    pub xyz_m: [f64; 3],
    pub rpy_rad: [f64; 3],
}

impl Origin {
    /// The rotation as a quaternion.
    pub fn rotation(&self) -> nalgebra::UnitQuaternion<f64> {
        let [r, p, y] = self.rpy_rad;
        nalgebra::UnitQuaternion::from_euler_angles(r, p, y)
    }

    /// The pose as an isometry (child frame in parent frame).
    pub fn isometry(&self) -> nalgebra::Isometry3<f64> {
        let [x, y, z] = self.xyz_m;
        nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), self.rotation())
    }
}

/// Mass properties of one rigid body, in its link frame.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Inertial {
    pub mass_kg: f64,
    /// Centre of mass in the link frame.
    pub com_m: [f64; 3],
    /// Inertia about the centre of mass, expressed in the link frame (kg·m²).
    pub inertia: [[f64; 3]; 3],
}

/// A collision shape. Capsules and cylinders are along the shape frame's z axis
/// (the URDF convention); `length_m` is the distance between the end-cap centres. A mesh
/// collides as its convex hull.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Box { half_extents_m: [f64; 3] },
    Sphere { radius_m: f64 },
    Capsule { radius_m: f64, length_m: f64 },
    Cylinder { radius_m: f64, length_m: f64 },
    ConvexHull { hull: Arc<mesh::Hull> },
}

/// A collision shape placed in a link frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Collider {
    pub shape: Shape,
    pub origin: Origin,
}

/// One simulated rigid body: a URDF link with every fixed-joint descendant merged into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the URDF link that defines this body's frame.
    pub link: String,
    pub inertial: Inertial,
    /// Collision shapes in this body's frame (merged links included).
    pub colliders: Vec<Collider>,
}

/// A revolute leg joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    /// Pose of the child body's frame relative to the parent body's frame at q = 0.
    pub origin: Origin,
    /// Unit rotation axis in the child (= joint) frame.
    pub axis: [f64; 3],
    pub lower_rad: f64,
    pub upper_rad: f64,
    /// Torque limit from the URDF (N·m); the actuator model uses the configured one.
    pub effort_nm: f64,
    /// Speed limit from the URDF (rad/s).
    pub velocity_rad_s: f64,
}

/// The foot: a sphere on the last body of a leg.
#[derive(Clone, Debug, PartialEq)]
pub struct Foot {
    /// Name of the URDF link that carries the sphere.
    pub link: String,
    /// Sphere centre in the shank body's frame.
    pub center_in_shank_m: [f64; 3],
    pub radius_m: f64,
}

/// One leg: three joints, the three bodies they move (ab/ad link, thigh, shank), the foot.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    pub joints: [Joint; JOINTS_PER_LEG],
    pub bodies: [Body; JOINTS_PER_LEG],
    pub foot: Foot,
}

/// A link inertia replaced by [`super::urdf::balanced_inertia`] (profile `balance_inertia = true`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BalancedInertia {
    pub link: String,
    /// Principal moments as written and as used, ascending (kg·m²).
    pub moments_before_kgm2: [f64; 3],
    pub moments_after_kgm2: [f64; 3],
}

impl BalancedInertia {
    /// `link 'FR_thigh': principal moments 1e-3, 1e-3, 5e-3 → 2e-3, 2e-3, 4e-3 kg m^2 (the
    /// largest changed by 20 %)`.
    pub fn line(&self) -> String {
        let f = |m: &[f64; 3]| format!("{:.6e}, {:.6e}, {:.6e}", m[0], m[1], m[2]);
        let c = self.moments_before_kgm2[2];
        let change = (c - self.moments_after_kgm2[2]) / c;
        format!(
            "link '{}': principal moments {} → {} kg m^2 (the largest {:.1} % smaller)",
            self.link,
            f(&self.moments_before_kgm2),
            f(&self.moments_after_kgm2),
            100.0 * change
        )
    }
}

/// The whole robot, legs in [`LEG_NAMES`] order.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    pub name: String,
    /// The file it was read from (for messages).
    pub source: String,
    /// SHA-256 of the URDF text it was built from (lowercase hex; empty when built in code).
    pub urdf_sha256: String,
    /// Link inertias replaced because they broke the triangle inequality (profile
    /// `balance_inertia = true`), in the order the links were read.
    pub inertia_balanced: Vec<BalancedInertia>,
    /// Links whose all-zero inertia was taken from their collision shapes (profile
    /// `inertia_from_collision = true`), in the order they were read.
    pub inertia_from_collision: Vec<String>,
    pub trunk: Body,
    pub legs: [Leg; NUM_LEGS],
    /// What the URDF does not say (pose, gains, limits): the bundled Mini Cheetah profile
    /// unless [`super::load`] was given one.
    pub profile: Arc<RobotProfile>,
}

impl RobotModel {
    /// Total mass in kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.trunk.inertial.mass_kg
            + self
                .legs
                .iter()
                .flat_map(|l| l.bodies.iter())
                .map(|b| b.inertial.mass_kg)
                .sum::<f64>()
    }

    /// The standing pose of the 12 joints (rad), from the profile.
    pub fn q_ref_rad(&self) -> [f64; NUM_JOINTS] {
        self.profile.q_ref_rad()
    }

    /// Joint `j` (0..12) in [`LEG_NAMES`] × [`JOINT_ROLES`] order.
    pub fn joint(&self, j: usize) -> &Joint {
        &self.legs[j / JOINTS_PER_LEG].joints[j % JOINTS_PER_LEG]
    }

    /// Lower and upper joint limits (rad) for all 12 joints.
    pub fn joint_limits(&self) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS]) {
        let mut lo = [0.0; NUM_JOINTS];
        let mut hi = [0.0; NUM_JOINTS];
        for j in 0..NUM_JOINTS {
            lo[j] = self.joint(j).lower_rad;
            hi[j] = self.joint(j).upper_rad;
        }
        (lo, hi)
    }
}
