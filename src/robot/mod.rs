//! The robot as rhyloc sees it: a trunk and four legs of three revolute joints each,
//! built from a URDF by [`urdf::load`]. Independent of the simulator, so deployment and
//! kinematics can use it without rapier.

pub mod axes;
pub mod bundled;
mod check;
pub mod compare;
pub mod detect;
pub mod dynamics;
pub mod kinematics;
pub mod layout;
pub mod mesh;
pub mod model;
pub mod profile;
pub mod shape_inertia;
pub mod urdf;

use std::path::Path;
use std::sync::Arc;

pub use layout::{JOINT_ROLES, JOINTS_PER_LEG, LEG_NAMES, NUM_JOINTS, NUM_LEGS, Q_REF_LEG, q_ref};
pub use model::{
    BalancedInertia, Body, Collider, Foot, Inertial, Joint, Leg, Origin, RobotModel, Shape,
};
pub use profile::{CollisionSpec, RobotProfile};

pub use bundled::{BUNDLED_URDF, BUNDLED_URDF_NAME};
pub use check::urdf_per_role;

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

/// The robot to run a policy on that was trained on `trained` (the profile its file
/// stores): with `--robot`, that profile as [`load`] reads it (the caller then refuses one
/// that disagrees with the policy); without, `trained` itself, on the URDF `--urdf` names,
/// for a bundled robot the URDF compiled in, or else the URDF the policy was trained on
/// (`recorded`: its path when it was trained, which must still hold a file).
pub fn load_for_policy(
    trained: &RobotProfile,
    profile_path: Option<&Path>,
    urdf_path: Option<&Path>,
    recorded: Option<&compare::ModelSummary>,
) -> Result<RobotModel, crate::Error> {
    if profile_path.is_some() {
        return load(profile_path, urdf_path);
    }
    let file = format!("the policy's robot profile '{}'", trained.name);
    let recorded_urdf = recorded
        .and_then(|r| r.urdf_path.as_deref())
        .map(Path::new)
        .filter(|p| p.is_file());
    let from_file = |u: &Path| -> Result<RobotModel, crate::Error> {
        let m = urdf::load_with(u, &urdf::Options::of(trained, u))?;
        trained.check_model(&m, &file, false)?;
        Ok(m)
    };
    let mut model = match (urdf_path, bundled::for_profile(trained), recorded_urdf) {
        (Some(u), _, _) => from_file(u)?,
        (None, Some(b), _) => b.model(trained)?,
        (None, None, Some(u)) => from_file(u)?,
        (None, None, None) => {
            let was = recorded
                .and_then(|r| r.urdf_path.as_deref())
                .map_or(String::new(), |p| {
                    format!(" (it was trained on '{p}', not found)")
                });
            return Err(crate::Error::invalid(
                "robot",
                format!(
                    "the policy was trained on robot profile '{}', which is not bundled{was}: \
                     give that profile with `robot` (or its URDF with `urdf`)",
                    trained.name
                ),
            ));
        }
    };
    model.profile = Arc::new(trained.clone());
    Ok(model)
}
