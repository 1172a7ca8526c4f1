//! URDF → [`RobotModel`].
//!
//! The legs are found by structure, not by name, so any URDF with a trunk, four 3-joint
//! revolute legs and a sphere foot on each loads the same way:
//! - the root link (never a child) is the trunk; links on fixed joints merge into their parent;
//! - the four revolute joints on the trunk are the ab/ad joints; a leg is front if its x > 0
//!   and right if its y < 0 in the trunk frame, giving the order FR, FL, RR, RL;
//! - below each ab/ad joint the chain must continue with exactly one revolute joint twice
//!   (hip, knee); the sphere on the last body (or a fixed child of it) is the foot.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::{Body, Collider, Foot, Inertial, Joint, Leg, NUM_LEGS, Origin, RobotModel, Shape};
use crate::error::Error;

/// Reads and checks a URDF file.
pub fn load(path: &Path) -> Result<RobotModel, Error> {
    let file = path.display().to_string();
    let text = crate::files::read_text(path, "cannot read URDF")?;
    parse(&text, &file)
}

/// Parses URDF text; `file` names the source in error messages.
pub fn parse(text: &str, file: &str) -> Result<RobotModel, Error> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| Error::Urdf {
        file: file.into(),
        msg: format!("not a valid URDF: {e}"),
    })?;
    Builder::new(&robot, file).build()
}

fn iso(o: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = o.xyz.0;
    let [r, p, yaw] = o.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn origin_of(i: &Isometry3<f64>) -> Origin {
    let (r, p, y) = i.rotation.euler_angles();
    Origin {
        xyz_m: [i.translation.x, i.translation.y, i.translation.z],
        rpy_rad: [r, p, y],
    }
}

/// Mass properties accumulated in a body frame.
#[derive(Default)]
struct MassAcc {
    mass: f64,
    /// Σ m·c
    first_moment: Vector3<f64>,
    /// Σ (I_c + m (|c|² E − c cᵀ)): inertia about the body-frame origin.
    inertia_origin: Matrix3<f64>,
}

/// Relative tolerance of the inertia checks (of the largest principal moment): URDFs print
/// their tensors to a few digits, and a thin rod or a point mass sits exactly on the bound.
pub const INERTIA_REL_TOL: f64 = 1e-6;

/// Why a link's inertia tensor cannot belong to a real body, or `None` if it can: every
/// principal moment non-negative (positive when `definite`), and each at most the sum of the
/// other two (the triangle inequality, which holds for every mass distribution). Checked on
/// the principal moments, so it does not depend on the frame the tensor is written in.
pub fn inertia_violation(i: &Matrix3<f64>, definite: bool) -> Option<String> {
    if !i.iter().all(|v| v.is_finite()) {
        return Some("the inertia tensor is not finite".into());
    }
    let mut ev: Vec<f64> = i.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    let tol = INERTIA_REL_TOL * ev[2].abs().max(f64::MIN_POSITIVE);
    let [a, b, c] = [ev[0], ev[1], ev[2]];
    if definite && a <= tol {
        return Some(format!(
            "the inertia tensor is not positive definite (principal moments {a:.6e}, {b:.6e}, {c:.6e} kg m^2)"
        ));
    }
    if a < -tol {
        return Some(format!(
            "the inertia tensor has a negative principal moment ({a:.6e}, {b:.6e}, {c:.6e} kg m^2)"
        ));
    }
    if a + b < c - tol {
        return Some(format!(
            "the inertia tensor violates the triangle inequality: principal moments {a:.6e} + \
             {b:.6e} < {c:.6e} kg m^2 (no mass distribution has them)"
        ));
    }
    None
}

fn inertia_matrix(i: &urdf_rs::Inertia) -> Matrix3<f64> {
    Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    )
}

impl MassAcc {
    fn add(&mut self, inertial: &urdf_rs::Inertial, link_in_body: &Isometry3<f64>) {
        let m = inertial.mass.value;
        if m <= 0.0 {
            return;
        }
        let i_local = inertia_matrix(&inertial.inertia);
        let frame = link_in_body * iso(&inertial.origin);
        let r = frame.rotation.to_rotation_matrix();
        let i_body = r.matrix() * i_local * r.matrix().transpose();
        let c = frame.translation.vector;
        self.mass += m;
        self.first_moment += c * m;
        self.inertia_origin += i_body + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
    }

    fn finish(&self) -> Inertial {
        if self.mass <= 0.0 {
            return Inertial::default();
        }
        let c = self.first_moment / self.mass;
        let i_com =
            self.inertia_origin - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.mass;
        let mut inertia = [[0.0; 3]; 3];
        for (r, row) in inertia.iter_mut().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v = i_com[(r, k)];
            }
        }
        Inertial {
            mass_kg: self.mass,
            com_m: [c.x, c.y, c.z],
            inertia,
        }
    }
}

struct Builder<'a> {
    file: &'a str,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    /// Joints by parent link name.
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    root: Option<&'a str>,
    robot_name: &'a str,
}

/// A body under construction: its merged links and where each sits in the body frame.
struct Merged<'a> {
    link: &'a str,
    mass: MassAcc,
    colliders: Vec<(Collider, &'a str)>,
    /// Revolute (or other movable) joints leaving this body, with the joint's parent-link
    /// pose in the body frame.
    exits: Vec<(&'a urdf_rs::Joint, Isometry3<f64>)>,
    /// Names of the fixed joints merged into this body.
    fixed: Vec<&'a str>,
}

impl<'a> Builder<'a> {
    fn new(robot: &'a urdf_rs::Robot, file: &'a str) -> Self {
        let links = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &robot.joints {
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let child_links: Vec<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !child_links.contains(n))
            .collect();
        Builder {
            file,
            links,
            children,
            root: if roots.len() == 1 {
                Some(roots[0])
            } else {
                None
            },
            robot_name: &robot.name,
        }
    }

    fn err(&self, msg: String) -> Error {
        Error::Urdf {
            file: self.file.into(),
            msg,
        }
    }

    fn link(&self, name: &str, referenced_by: &str) -> Result<&'a urdf_rs::Link, Error> {
        self.links.get(name).copied().ok_or_else(|| {
            self.err(format!(
                "joint '{referenced_by}' refers to link '{name}', which is not defined"
            ))
        })
    }

    fn shape(&self, g: &urdf_rs::Geometry, link: &str) -> Result<Shape, Error> {
        use urdf_rs::Geometry as G;
        let pos = |v: f64, what: &str| -> Result<f64, Error> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(self.err(format!(
                    "link '{link}': collision {what} must be positive, got {v}"
                )))
            }
        };
        Ok(match g {
            G::Box { size } => Shape::Box {
                half_extents_m: [
                    pos(size.0[0], "box size")? / 2.0,
                    pos(size.0[1], "box size")? / 2.0,
                    pos(size.0[2], "box size")? / 2.0,
                ],
            },
            G::Sphere { radius } => Shape::Sphere {
                radius_m: pos(*radius, "sphere radius")?,
            },
            G::Capsule { radius, length } => Shape::Capsule {
                radius_m: pos(*radius, "capsule radius")?,
                length_m: pos(*length, "capsule length")?,
            },
            G::Cylinder { radius, length } => Shape::Cylinder {
                radius_m: pos(*radius, "cylinder radius")?,
                length_m: pos(*length, "cylinder length")?,
            },
            G::Mesh { filename, .. } => {
                return Err(self.err(format!(
                    "link '{link}' uses a mesh collision geometry ('{filename}'); rhyloc \
                     supports box, sphere, capsule and cylinder collision primitives"
                )));
            }
        })
    }

    /// Collects `start` and every link hanging below it on fixed joints into one body.
    fn merge(&self, start: &'a str) -> Result<Merged<'a>, Error> {
        let mut m = Merged {
            link: start,
            mass: MassAcc::default(),
            colliders: Vec::new(),
            exits: Vec::new(),
            fixed: Vec::new(),
        };
        let mut stack: Vec<(&'a str, Isometry3<f64>)> = vec![(start, Isometry3::identity())];
        while let Some((name, pose)) = stack.pop() {
            let link = self.links[name];
            self.check_inertial(link)?;
            m.mass.add(&link.inertial, &pose);
            for c in &link.collision {
                let shape = self.shape(&c.geometry, name)?;
                m.colliders.push((
                    Collider {
                        shape,
                        origin: origin_of(&(pose * iso(&c.origin))),
                    },
                    name,
                ));
            }
            for j in self.children.get(name).map(Vec::as_slice).unwrap_or(&[]) {
                let child = self.link(&j.child.link, &j.name)?;
                match j.joint_type {
                    urdf_rs::JointType::Fixed => {
                        m.fixed.push(&j.name);
                        stack.push((child.name.as_str(), pose * iso(&j.origin)))
                    }
                    _ => m.exits.push((j, pose)),
                }
            }
        }
        Ok(m)
    }

    /// A link's own mass and inertia as written: a finite, non-negative mass, and for a
    /// link with mass a tensor some mass distribution has (it may be singular: a point
    /// mass or a thin rod merged into a larger body is fine).
    fn check_inertial(&self, link: &urdf_rs::Link) -> Result<(), Error> {
        let m = link.inertial.mass.value;
        if !(m.is_finite() && m >= 0.0) {
            return Err(self.err(format!(
                "link '{}': mass must be finite and non-negative, got {m}",
                link.name
            )));
        }
        if m > 0.0
            && let Some(why) = inertia_violation(&inertia_matrix(&link.inertial.inertia), false)
        {
            return Err(self.err(format!("link '{}': {why}", link.name)));
        }
        Ok(())
    }

    /// The simulated body of a merged link group; a moving body's inertia about its
    /// centre of mass must be positive definite (a rigid body with a zero principal moment
    /// has no defined rotation about that axis).
    fn body(&self, m: &Merged) -> Result<Body, Error> {
        let inertial = m.mass.finish();
        let i = Matrix3::from_fn(|r, c| inertial.inertia[r][c]);
        if let Some(why) = inertia_violation(&i, true) {
            return Err(self.err(format!(
                "link '{}' (with the links fixed to it): {why}",
                m.link
            )));
        }
        Ok(Body {
            link: m.link.to_string(),
            inertial,
            colliders: m.colliders.iter().map(|(c, _)| *c).collect(),
        })
    }

    fn revolute(&self, j: &urdf_rs::Joint, parent_pose: &Isometry3<f64>) -> Result<Joint, Error> {
        if !matches!(j.joint_type, urdf_rs::JointType::Revolute) {
            return Err(self.err(format!(
                "joint '{}' is {:?}; leg joints must be revolute",
                j.name, j.joint_type
            )));
        }
        let a = Vector3::from(j.axis.xyz.0);
        let n = a.norm();
        if !(n.is_finite() && n > 1e-9) {
            return Err(self.err(format!("joint '{}' has a zero rotation axis", j.name)));
        }
        let (lo, hi) = (j.limit.lower, j.limit.upper);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(self.err(format!(
                "joint '{}': limits must satisfy lower < upper, got [{lo}, {hi}]",
                j.name
            )));
        }
        Ok(Joint {
            name: j.name.clone(),
            origin: origin_of(&(parent_pose * iso(&j.origin))),
            axis: [a.x / n, a.y / n, a.z / n],
            lower_rad: lo,
            upper_rad: hi,
            effort_nm: j.limit.effort,
            velocity_rad_s: j.limit.velocity,
        })
    }

    fn build(&self) -> Result<RobotModel, Error> {
        let root = self.root.ok_or_else(|| {
            self.err("expected exactly one root link (a link that is no joint's child)".into())
        })?;
        let trunk = self.merge(root)?;
        if trunk.exits.len() != NUM_LEGS {
            let names: Vec<&str> = trunk.exits.iter().map(|(j, _)| j.name.as_str()).collect();
            return Err(self.err(format!(
                "expected {NUM_LEGS} revolute ab/ad joints on the trunk link '{root}', found {}: {names:?}",
                trunk.exits.len()
            )));
        }
        let mut slots: [Option<Leg>; NUM_LEGS] = Default::default();
        for (abad, pose) in &trunk.exits {
            let leg = self.leg(abad, pose)?;
            let [x, y, _] = leg.joints[0].origin.xyz_m;
            let slot = match (x > 0.0, y < 0.0) {
                (true, true) => 0,
                (true, false) => 1,
                (false, true) => 2,
                (false, false) => 3,
            };
            if slots[slot].is_some() {
                return Err(self.err(format!(
                    "two legs at the {} corner (joint '{}' at x = {x}, y = {y}); expected one leg \
                     per corner, front x > 0, right y < 0",
                    super::LEG_NAMES[slot],
                    abad.name
                )));
            }
            slots[slot] = Some(leg);
        }
        let legs = slots.map(|l| l.expect("four exits fill four distinct slots"));
        if trunk.mass.mass <= 0.0 {
            return Err(self.err(format!("trunk link '{root}' has no mass")));
        }
        let trunk_body = self.body(&trunk)?;
        Ok(RobotModel {
            name: self.robot_name.to_string(),
            source: self.file.to_string(),
            trunk: trunk_body,
            legs,
        })
    }

    fn leg(&self, abad: &'a urdf_rs::Joint, pose: &Isometry3<f64>) -> Result<Leg, Error> {
        let mut joints = Vec::with_capacity(3);
        let mut bodies = Vec::with_capacity(3);
        let mut fixed: Vec<&str> = Vec::new();
        let mut joint = abad;
        let mut parent_pose = *pose;
        loop {
            joints.push(self.revolute(joint, &parent_pose)?);
            let child = self.link(&joint.child.link, &joint.name)?;
            let m = self.merge(&child.name)?;
            if m.mass.mass <= 0.0 {
                return Err(self.err(format!(
                    "link '{}' (moved by joint '{}') has no mass",
                    child.name, joint.name
                )));
            }
            fixed.extend(&m.fixed);
            let done = joints.len() == 3;
            match (done, m.exits.len()) {
                (false, 1) => {
                    bodies.push(self.body(&m)?);
                    joint = m.exits[0].0;
                    parent_pose = m.exits[0].1;
                }
                (false, n) => {
                    return Err(self.err(format!(
                        "leg starting at joint '{}': the chain ends at link '{}' after {} revolute \
                         joint(s) ({n} movable joints below it; fixed joints merged on the way: \
                         {fixed:?}); expected 3 (ab/ad, hip, knee)",
                        abad.name,
                        child.name,
                        joints.len()
                    )));
                }
                (true, 0) => {
                    let foot = m
                        .colliders
                        .iter()
                        .filter_map(|(c, link)| match c.shape {
                            Shape::Sphere { radius_m } => Some((c, *link, radius_m)),
                            _ => None,
                        })
                        .max_by(|a, b| {
                            let da = norm(a.0.origin.xyz_m);
                            let db = norm(b.0.origin.xyz_m);
                            da.total_cmp(&db)
                        })
                        .map(|(c, link, radius_m)| Foot {
                            link: link.to_string(),
                            center_in_shank_m: c.origin.xyz_m,
                            radius_m,
                        })
                        .ok_or_else(|| {
                            self.err(format!(
                                "leg starting at joint '{}': no sphere collision (the foot) on link \
                                 '{}' or its fixed children",
                                abad.name, child.name
                            ))
                        })?;
                    bodies.push(self.body(&m)?);
                    let joints: [Joint; 3] = joints.try_into().expect("3 joints");
                    let bodies: [Body; 3] = bodies.try_into().expect("3 bodies");
                    return Ok(Leg {
                        joints,
                        bodies,
                        foot,
                    });
                }
                (true, _) => {
                    return Err(self.err(format!(
                        "leg starting at joint '{}': link '{}' after the knee joint '{}' has more \
                         movable joints; expected 3 per leg",
                        abad.name, child.name, joint.name
                    )));
                }
            }
        }
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Rotation of an [`Origin`] as a quaternion.
pub fn rotation(o: &Origin) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(o.rpy_rad[0], o.rpy_rad[1], o.rpy_rad[2])
}
