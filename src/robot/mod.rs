//! The robot as rhyloc sees it: a trunk and four legs of three revolute joints each,
//! built from a URDF by [`urdf::load`]. Independent of the simulator, so deployment and
//! kinematics can use it without rapier.

pub mod dynamics;
pub mod kinematics;
pub mod mesh;
pub mod profile;
pub mod urdf;

use std::path::Path;
use std::sync::Arc;

pub use profile::{CollisionSpec, RobotProfile};

/// Where the bundled Mini Cheetah URDF comes from in the source tree (named in messages).
pub const BUNDLED_URDF_NAME: &str = "assets/mini_cheetah.urdf";
/// The bundled Mini Cheetah URDF, compiled in.
pub const BUNDLED_URDF: &str = include_str!("../../assets/mini_cheetah.urdf");

/// The bundled robot.
pub fn bundled() -> Result<RobotModel, crate::Error> {
    urdf::parse(BUNDLED_URDF, &format!("{BUNDLED_URDF_NAME} (bundled)"))
}

/// The robot of a command line: the profile `--robot` names (or the bundled Mini Cheetah
/// profile) with its URDF, or the URDF `--urdf` names instead of the profile's. The
/// profile is checked against the URDF (joint names, the pose within the limits, and the
/// standing height when the URDF is the profile's own) and carried on the model.
pub fn load(
    profile_path: Option<&Path>,
    urdf_path: Option<&Path>,
) -> Result<RobotModel, crate::Error> {
    let (profile, profile_file) = match profile_path {
        Some(p) => (RobotProfile::load(p)?, p.display().to_string()),
        None => (
            RobotProfile::bundled(),
            profile::BUNDLED_PROFILE_NAME.to_string(),
        ),
    };
    let urdf = match (urdf_path, profile_path) {
        (Some(u), _) => Some(u.to_path_buf()),
        (None, Some(p)) => Some(profile.urdf_path(p)),
        (None, None) => None,
    };
    let mut model = match &urdf {
        Some(u) => urdf::load_with(u, &urdf::Options::of(&profile, u))?,
        None => bundled()?,
    };
    // The profile's standing height is a claim about its own URDF, not about another.
    profile.check_model(&model, &profile_file, urdf_path.is_none())?;
    model.profile = Arc::new(profile);
    Ok(model)
}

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

/// A rigid pose: translation (m) and roll-pitch-yaw (rad, URDF convention: R = Rz(y) Ry(p) Rx(r)).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Origin {
    pub xyz_m: [f64; 3],
    pub rpy_rad: [f64; 3],
}

impl Origin {
    /// The pose as an isometry (child frame in parent frame).
    pub fn isometry(&self) -> nalgebra::Isometry3<f64> {
        let [x, y, z] = self.xyz_m;
        nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), urdf::rotation(self))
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

/// The whole robot, legs in [`LEG_NAMES`] order.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    pub name: String,
    /// The file it was read from (for messages).
    pub source: String,
    pub trunk: Body,
    pub legs: [Leg; NUM_LEGS],
    /// What the URDF does not say (pose, gains, limits): the bundled Mini Cheetah profile
    /// unless [`load`] was given one.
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
