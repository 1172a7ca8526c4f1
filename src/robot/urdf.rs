//! URDF → [`RobotModel`].
//!
//! The legs are found by structure, not by name, so any URDF with a trunk, four 3-joint
//! revolute legs and a sphere foot on each loads the same way:
//! - the root link (never a child) is the trunk; links on fixed joints merge into their parent;
//! - the four revolute joints on the trunk are the ab/ad joints; a leg is front if its x > 0
//!   and right if its y < 0 in the trunk frame, giving the order FR, FL, RR, RL;
//! - below each ab/ad joint the chain must continue with exactly one revolute joint twice
//!   (hip, knee); the sphere on the last body (or a fixed child of it) is the foot.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::axes::BaseAxes;
use super::layout::NUM_LEGS;
use super::mesh;
use super::model::{
    BalancedInertia, Body, Collider, Foot, Inertial, Joint, Leg, Origin, RobotModel, Shape,
};
use super::profile::{CollisionSpec, FeetSpec, LimitSpec, RobotProfile};
use crate::error::Error;

/// What a robot profile adds to a URDF when it is loaded.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The URDF's folder, where its mesh files are looked up; without it a mesh is refused.
    pub dir: Option<PathBuf>,
    /// Limits by joint name: required for continuous leg joints, and narrowing revolute ones.
    pub joint_limits: BTreeMap<String, LimitSpec>,
    pub feet: FeetSpec,
    /// Links whose meshes are split into convex parts, and how many at most.
    pub collision: CollisionSpec,
    /// Replace an inertia that breaks the triangle inequality with [`balanced_inertia`].
    pub balance_inertia: bool,
    /// Take an all-zero link inertia from the link's collision shapes
    /// ([`RobotProfile::inertia_from_collision`]).
    pub inertia_from_collision: bool,
    /// The base link's forward and up axes, when not +x and +z.
    pub base: Option<BaseAxes>,
    /// Leg joints turned about their URDF axis negated ([`RobotProfile::reversed_joints`]).
    pub reversed_joints: Vec<String>,
    /// A first look at an unknown URDF (`rhyloc robot init`): a continuous joint without
    /// limits gets [−π, π], a body may have a singular inertia, and legs that are not one
    /// per corner keep the URDF's order.
    pub survey: bool,
}

impl Options {
    /// The options a profile gives for a URDF at `urdf_path`.
    pub fn of(profile: &RobotProfile, urdf_path: &Path) -> Self {
        Options {
            dir: Some(urdf_path.parent().unwrap_or(Path::new(".")).to_path_buf()),
            joint_limits: profile.joints.clone(),
            feet: profile.feet.clone(),
            collision: profile.collision.clone(),
            balance_inertia: profile.balance_inertia,
            inertia_from_collision: profile.inertia_from_collision,
            base: profile.base,
            reversed_joints: profile.reversed_joints.clone(),
            survey: false,
        }
    }
}

/// Reads and checks a URDF file.
pub fn load(path: &Path) -> Result<RobotModel, Error> {
    let opts = Options {
        dir: Some(path.parent().unwrap_or(Path::new(".")).to_path_buf()),
        ..Options::default()
    };
    load_with(path, &opts)
}

/// Reads and checks a URDF file with a profile's additions.
pub fn load_with(path: &Path, opts: &Options) -> Result<RobotModel, Error> {
    let file = path.display().to_string();
    let text = crate::files::read_text(path, "cannot read URDF")?;
    parse_with(&text, &file, opts)
}

/// Parses URDF text; `file` names the source in error messages. Meshes are refused
/// (there is no folder to find them in).
pub fn parse(text: &str, file: &str) -> Result<RobotModel, Error> {
    parse_with(text, file, &Options::default())
}

/// Parses URDF text with a profile's additions.
pub fn parse_with(text: &str, file: &str, opts: &Options) -> Result<RobotModel, Error> {
    let robot = read_raw(text, file)?;
    let mut model = Builder::new(&robot, file, opts).build()?;
    model.urdf_sha256 = sha256_hex(text.as_bytes());
    Ok(model)
}

/// URDF text as urdf-rs reads it, before any check; `file` names it in messages.
pub fn read_raw(text: &str, file: &str) -> Result<urdf_rs::Robot, Error> {
    urdf_rs::read_from_string(text).map_err(|e| Error::Urdf {
        file: file.into(),
        msg: format!("not a valid URDF: {e}"),
    })
}

/// SHA-256 of `bytes` as lowercase hex (what `sha256sum` prints).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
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

/// The nearest inertia (in principal moments, Euclidean, about the same principal axes)
/// that some mass distribution has, for a tensor whose principal moments a ≤ b ≤ c break
/// the triangle inequality (a + b < c): with the excess d = c − a − b, a + d/3, b + d/3
/// and c − d/3, which puts it on the bound a + b = c. `None` when the tensor keeps the
/// inequality (or has a negative moment, which this does not mend). MuJoCo's
/// `balanceinertia` instead sets all three to their mean.
pub fn balanced_inertia(i: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let e = i.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&x, &y| e.eigenvalues[x].total_cmp(&e.eigenvalues[y]));
    let [a, b, c] = order.map(|k| e.eigenvalues[k]);
    let tol = INERTIA_REL_TOL * c.abs().max(f64::MIN_POSITIVE);
    if a < -tol || a + b >= c - tol {
        return None;
    }
    let d = c - a - b;
    let mut moments = e.eigenvalues;
    moments[order[0]] = a + d / 3.0;
    moments[order[1]] = b + d / 3.0;
    moments[order[2]] = c - d / 3.0;
    let v = &e.eigenvectors;
    Some(v * Matrix3::from_diagonal(&moments) * v.transpose())
}

fn sorted_moments(i: &Matrix3<f64>) -> [f64; 3] {
    let mut ev: Vec<f64> = i.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    [ev[0], ev[1], ev[2]]
}

/// A URDF `<inertia>` as a symmetric matrix (kg·m²).
pub fn inertia_matrix(i: &urdf_rs::Inertia) -> Matrix3<f64> {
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
    /// Link inertias replaced so far ([`Options::balance_inertia`]).
    balanced: RefCell<Vec<BalancedInertia>>,
    /// Links whose inertia came from their collision shapes so far
    /// ([`Options::inertia_from_collision`]).
    from_collision: RefCell<Vec<String>>,
    opts: &'a Options,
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
    /// Every merged link's frame in the body frame.
    link_poses: Vec<(&'a str, Isometry3<f64>)>,
}

impl<'a> Builder<'a> {
    fn new(robot: &'a urdf_rs::Robot, file: &'a str, opts: &'a Options) -> Self {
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
            opts,
            balanced: RefCell::new(Vec::new()),
            from_collision: RefCell::new(Vec::new()),
        }
    }

    /// Every link is the child of at most one joint: a URDF is a tree (a link with two
    /// parents would be merged twice, and a loop would never end).
    fn check_one_parent(&self) -> Result<(), Error> {
        let mut parents: HashMap<&str, Vec<&str>> = HashMap::new();
        for j in self.children.values().flatten() {
            parents
                .entry(j.child.link.as_str())
                .or_default()
                .push(j.name.as_str());
        }
        let mut twice: Vec<(&str, Vec<&str>)> =
            parents.into_iter().filter(|(_, js)| js.len() > 1).collect();
        twice.sort();
        match twice.first() {
            None => Ok(()),
            Some((link, joints)) => {
                let mut joints = joints.clone();
                joints.sort();
                Err(self.err(format!(
                    "link '{link}' is the child of {} joints {joints:?}; a URDF is a tree, each \
                     link the child of one joint at most",
                    joints.len()
                )))
            }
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

    /// The shapes one collision element of `link` collides as: one, or the convex parts of
    /// a mesh on a link the profile decomposes.
    fn shapes(&self, g: &urdf_rs::Geometry, link: &str) -> Result<Vec<Shape>, Error> {
        let c = &self.opts.collision;
        match g {
            urdf_rs::Geometry::Mesh { filename, scale }
                if c.decompose.iter().any(|l| l == link) =>
            {
                let parts = self
                    .mesh_triangles(filename, scale.as_ref(), link)
                    .and_then(|(t, path)| {
                        mesh::decompose(&t, c.max_parts)
                            .map_err(|why| self.mesh_err(filename, &path, link, why))
                    })?;
                Ok(parts
                    .into_iter()
                    .map(|h| Shape::ConvexHull { hull: Arc::new(h) })
                    .collect())
            }
            _ => Ok(vec![self.shape(g, link)?]),
        }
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
            G::Mesh { filename, scale } => Shape::ConvexHull {
                hull: Arc::new(self.mesh_hull(filename, scale.as_ref(), link)?),
            },
        })
    }

    /// The convex hull of the mesh `filename` (scaled), which `link` collides as.
    fn mesh_hull(
        &self,
        filename: &str,
        scale: Option<&urdf_rs::Vec3>,
        link: &str,
    ) -> Result<mesh::Hull, Error> {
        let (tris, path) = self.mesh_triangles(filename, scale, link)?;
        mesh::hull(&tris).map_err(|why| self.mesh_err(filename, &path, link, why))
    }

    /// The triangles of the mesh `filename` (scaled) of `link`, and where it was read.
    fn mesh_triangles(
        &self,
        filename: &str,
        scale: Option<&urdf_rs::Vec3>,
        link: &str,
    ) -> Result<(mesh::Triangles, PathBuf), Error> {
        let Some(dir) = &self.opts.dir else {
            return Err(self.err(format!(
                "link '{link}': mesh '{filename}' needs the URDF's folder: load the URDF from a file"
            )));
        };
        let path = mesh::resolve(filename, dir);
        let scale = scale.map_or([1.0; 3], |v| v.0);
        if !scale.iter().all(|v| v.is_finite() && *v != 0.0) {
            return Err(self.err(format!(
                "link '{link}': mesh '{filename}' has scale {scale:?}; every factor must be finite and non-zero"
            )));
        }
        match mesh::read(&path, scale) {
            Ok(t) => Ok((t, path)),
            Err(why) => Err(self.mesh_err(filename, &path, link, why)),
        }
    }

    fn mesh_err(&self, filename: &str, path: &Path, link: &str, why: String) -> Error {
        self.err(format!(
            "link '{link}': collision mesh '{filename}' ({}): {why}",
            path.display()
        ))
    }

    /// Every link the profile decomposes exists and collides as a mesh.
    fn check_decompose(&self) -> Result<(), Error> {
        for name in &self.opts.collision.decompose {
            let Some(link) = self.links.get(name.as_str()) else {
                return Err(self.err(format!(
                    "collision.decompose names link '{name}', which is not defined"
                )));
            };
            let has_mesh = link
                .collision
                .iter()
                .any(|c| matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }));
            if !has_mesh {
                return Err(self.err(format!(
                    "collision.decompose names link '{name}', which has no collision mesh"
                )));
            }
        }
        Ok(())
    }

    /// Collects `start` and every link hanging below it on fixed joints into one body whose
    /// frame is `start`'s turned by `frame_in_link` (the identity but for the trunk of a base
    /// with other axes).
    fn merge(&self, start: &'a str, frame_in_link: Isometry3<f64>) -> Result<Merged<'a>, Error> {
        let mut m = Merged {
            link: start,
            mass: MassAcc::default(),
            colliders: Vec::new(),
            exits: Vec::new(),
            fixed: Vec::new(),
            link_poses: Vec::new(),
        };
        let mut stack: Vec<(&'a str, Isometry3<f64>)> = vec![(start, frame_in_link)];
        while let Some((name, pose)) = stack.pop() {
            let link = self.links[name];
            m.link_poses.push((name, pose));
            let inertial = self.check_inertial(link)?;
            m.mass.add(&inertial, &pose);
            for c in &link.collision {
                for shape in self.shapes(&c.geometry, name)? {
                    m.colliders.push((
                        Collider {
                            shape,
                            origin: origin_of(&(pose * iso(&c.origin))),
                        },
                        name,
                    ));
                }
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
    /// With `balance_inertia`, a tensor that breaks the triangle inequality is replaced by
    /// [`balanced_inertia`] (and recorded); the inertial to merge is returned.
    fn check_inertial<'l>(
        &self,
        link: &'l urdf_rs::Link,
    ) -> Result<std::borrow::Cow<'l, urdf_rs::Inertial>, Error> {
        let m = link.inertial.mass.value;
        if !(m.is_finite() && m >= 0.0) {
            return Err(self.err(format!(
                "link '{}': mass must be finite and non-negative, got {m}",
                link.name
            )));
        }
        let i = inertia_matrix(&link.inertial.inertia);
        if m > 0.0
            && self.opts.inertia_from_collision
            && i == Matrix3::zeros()
            && let Some(derived) = self.inertia_from_shapes(link)?
        {
            self.from_collision.borrow_mut().push(link.name.clone());
            return Ok(std::borrow::Cow::Owned(derived));
        }
        if m > 0.0
            && let Some(why) = inertia_violation(&i, false)
        {
            if self.opts.balance_inertia
                && let Some(fixed) = balanced_inertia(&i)
            {
                self.balanced.borrow_mut().push(BalancedInertia {
                    link: link.name.clone(),
                    moments_before_kgm2: sorted_moments(&i),
                    moments_after_kgm2: sorted_moments(&fixed),
                });
                let mut inertial = link.inertial.clone();
                let t = &mut inertial.inertia;
                (t.ixx, t.iyy, t.izz) = (fixed[(0, 0)], fixed[(1, 1)], fixed[(2, 2)]);
                (t.ixy, t.ixz, t.iyz) = (fixed[(0, 1)], fixed[(0, 2)], fixed[(1, 2)]);
                return Ok(std::borrow::Cow::Owned(inertial));
            }
            let hint = if why.contains("triangle") {
                " (`balance_inertia = true` in the robot profile replaces it with the nearest \
                 valid one)"
            } else {
                ""
            };
            return Err(self.err(format!("link '{}': {why}{hint}", link.name)));
        }
        Ok(std::borrow::Cow::Borrowed(&link.inertial))
    }

    /// `link`'s inertial with the inertia of its collision shapes at uniform density
    /// scaled to its mass, about its own centre of mass and in its inertial frame; `None`
    /// when it has no collision volume.
    fn inertia_from_shapes(
        &self,
        link: &urdf_rs::Link,
    ) -> Result<Option<urdf_rs::Inertial>, Error> {
        let mut parts = Vec::new();
        for c in &link.collision {
            for shape in self.shapes(&c.geometry, &link.name)? {
                parts.push((shape, iso(&c.origin)));
            }
        }
        let Some(solid) = super::shape_inertia::of_placed(&parts) else {
            return Ok(None);
        };
        let mut inertial = link.inertial.clone();
        let r = iso(&inertial.origin).rotation.to_rotation_matrix();
        let i = r.matrix().transpose()
            * solid.inertia
            * r.matrix()
            * (inertial.mass.value / solid.volume_m3);
        let t = &mut inertial.inertia;
        (t.ixx, t.iyy, t.izz) = (i[(0, 0)], i[(1, 1)], i[(2, 2)]);
        (t.ixy, t.ixz, t.iyz) = (i[(0, 1)], i[(0, 2)], i[(1, 2)]);
        Ok(Some(inertial))
    }

    /// The simulated body of a merged link group; a moving body's inertia about its
    /// centre of mass must be positive definite (a rigid body with a zero principal moment
    /// has no defined rotation about that axis).
    fn body(&self, m: &Merged) -> Result<Body, Error> {
        let inertial = m.mass.finish();
        let i = Matrix3::from_fn(|r, c| inertial.inertia[r][c]);
        if let Some(why) = inertia_violation(&i, true).filter(|_| !self.opts.survey) {
            return Err(self.err(format!(
                "link '{}' (with the links fixed to it): {why}",
                m.link
            )));
        }
        Ok(Body {
            link: m.link.to_string(),
            inertial,
            colliders: m.colliders.iter().map(|(c, _)| c.clone()).collect(),
        })
    }

    fn revolute(&self, j: &urdf_rs::Joint, parent_pose: &Isometry3<f64>) -> Result<Joint, Error> {
        let given = self.opts.joint_limits.get(&j.name);
        match (&j.joint_type, given) {
            (urdf_rs::JointType::Revolute, _) | (urdf_rs::JointType::Continuous, Some(_)) => {}
            (urdf_rs::JointType::Continuous, None) if self.opts.survey => {}
            (urdf_rs::JointType::Continuous, None) => {
                return Err(self.err(format!(
                    "joint '{}' is continuous: give its limits in the robot profile \
                     ([joints.{}] lower_rad, upper_rad)",
                    j.name, j.name
                )));
            }
            (t, _) => {
                return Err(self.err(format!(
                    "joint '{}' is {t:?}; leg joints must be revolute (or continuous with limits \
                     from the robot profile)",
                    j.name
                )));
            }
        }
        let a = Vector3::from(j.axis.xyz.0);
        let n = a.norm();
        if !(n.is_finite() && n > 1e-9) {
            return Err(self.err(format!("joint '{}' has a zero rotation axis", j.name)));
        }
        let (lo, hi) = self.limits_of(j, given)?;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(self.err(format!(
                "joint '{}': limits must satisfy lower < upper, got [{lo}, {hi}]",
                j.name
            )));
        }
        let s = if self.reversed(j) { -1.0 / n } else { 1.0 / n };
        Ok(Joint {
            name: j.name.clone(),
            origin: origin_of(&(parent_pose * iso(&j.origin))),
            axis: [a.x * s, a.y * s, a.z * s],
            lower_rad: lo,
            upper_rad: hi,
            effort_nm: j.limit.effort,
            velocity_rad_s: j.limit.velocity,
        })
    }

    /// The foot of the leg whose last body is `m`: with `feet.links`, the named link's
    /// sphere (or a `feet.radius_m` sphere added at its origin); otherwise the sphere
    /// farthest from the shank's origin.
    fn foot(&self, m: &mut Merged<'a>, abad: &urdf_rs::Joint, shank: &str) -> Result<Foot, Error> {
        let opts: &'a Options = self.opts;
        let feet = &opts.feet;
        let named = match &feet.links {
            None => None,
            Some(links) => {
                let on_leg: Vec<&str> = links
                    .iter()
                    .map(String::as_str)
                    .filter(|l| m.link_poses.iter().any(|(n, _)| n == l))
                    .collect();
                match on_leg.as_slice() {
                    [one] => Some(*one),
                    _ => {
                        return Err(self.err(format!(
                            "leg starting at joint '{}': expected one of the robot profile's \
                             feet.links {links:?} on link '{shank}' or its fixed children, found {on_leg:?}",
                            abad.name
                        )));
                    }
                }
            }
        };
        if let (Some(link), Some(radius_m)) = (named, feet.radius_m) {
            if link == m.link {
                return Err(self.err(format!(
                    "leg starting at joint '{}': feet.links names the shank '{link}' itself, whose \
                     origin is the knee; with feet.radius_m name a foot link fixed to the shank",
                    abad.name
                )));
            }
            let pose = m
                .link_poses
                .iter()
                .find(|(n, _)| *n == link)
                .expect("found above")
                .1;
            let center = [pose.translation.x, pose.translation.y, pose.translation.z];
            // The profile's sphere replaces any the foot link carries at its origin, so the
            // leg has one foot.
            m.colliders.retain(|(c, l)| {
                !(*l == link && matches!(c.shape, Shape::Sphere { .. }) && c.origin.xyz_m == center)
            });
            m.colliders.push((
                Collider {
                    shape: Shape::Sphere { radius_m },
                    origin: Origin {
                        xyz_m: center,
                        rpy_rad: [0.0; 3],
                    },
                },
                link,
            ));
            return Ok(Foot {
                link: link.to_string(),
                center_in_shank_m: center,
                radius_m,
            });
        }
        m.colliders
            .iter()
            .filter(|(_, l)| named.is_none_or(|n| n == *l))
            .filter_map(|(c, link)| match c.shape {
                Shape::Sphere { radius_m } => Some((c, *link, radius_m)),
                _ => None,
            })
            .max_by(|a, b| norm(a.0.origin.xyz_m).total_cmp(&norm(b.0.origin.xyz_m)))
            .map(|(c, link, radius_m)| Foot {
                link: link.to_string(),
                center_in_shank_m: c.origin.xyz_m,
                radius_m,
            })
            .ok_or_else(|| {
                self.err(format!(
                    "leg starting at joint '{}': no sphere collision (the foot) on {}; give the \
                     robot profile's feet.links and feet.radius_m for feet that are meshes or bare links",
                    abad.name,
                    named.map_or(format!("link '{shank}' or its fixed children"), |n| format!("link '{n}'"))
                ))
            })
    }

    /// Whether the profile reverses joint `j`.
    fn reversed(&self, j: &urdf_rs::Joint) -> bool {
        self.opts.reversed_joints.contains(&j.name)
    }

    /// A leg joint's limits (rhyloc's sign: negated for a reversed joint): the URDF's, or
    /// the profile's for a continuous joint, or the profile's narrowing a revolute joint's
    /// (never widening them); a survey's continuous joint without them: [−π, π].
    fn limits_of(
        &self,
        j: &urdf_rs::Joint,
        given: Option<&LimitSpec>,
    ) -> Result<(f64, f64), Error> {
        let continuous = matches!(j.joint_type, urdf_rs::JointType::Continuous);
        let urdf = match (self.reversed(j), continuous) {
            (_, true) => (-std::f64::consts::PI, std::f64::consts::PI),
            (true, false) => (-j.limit.upper, -j.limit.lower),
            (false, false) => (j.limit.lower, j.limit.upper),
        };
        let Some(g) = given else { return Ok(urdf) };
        if continuous {
            return Ok((g.lower_rad, g.upper_rad));
        }
        if g.lower_rad < urdf.0 || g.upper_rad > urdf.1 {
            return Err(self.err(format!(
                "joint '{}': the robot profile's limits [{}, {}] widen the URDF's [{}, {}]; a \
                 profile may only narrow a revolute joint's limits",
                j.name, g.lower_rad, g.upper_rad, urdf.0, urdf.1
            )));
        }
        Ok((g.lower_rad, g.upper_rad))
    }

    fn build(&self) -> Result<RobotModel, Error> {
        self.check_decompose()?;
        self.check_one_parent()?;
        let root = self.root.ok_or_else(|| {
            self.err("expected exactly one root link (a link that is no joint's child)".into())
        })?;
        let base = self.opts.base.unwrap_or(BaseAxes::STANDARD).to_trunk();
        let trunk = self.merge(root, Isometry3::from_parts(Default::default(), base.into()))?;
        if trunk.exits.len() != NUM_LEGS {
            let names: Vec<&str> = trunk.exits.iter().map(|(j, _)| j.name.as_str()).collect();
            return Err(self.err(format!(
                "expected {NUM_LEGS} revolute ab/ad joints on the trunk link '{root}', found {}: {names:?}",
                trunk.exits.len()
            )));
        }
        let legs: Vec<Leg> = trunk
            .exits
            .iter()
            .map(|(abad, pose)| self.leg(abad, pose))
            .collect::<Result<_, _>>()?;
        let legs = self.at_corners(legs)?;
        if trunk.mass.mass <= 0.0 {
            return Err(self.err(format!("trunk link '{root}' has no mass")));
        }
        let trunk_body = self.body(&trunk)?;
        Ok(RobotModel {
            name: self.robot_name.to_string(),
            source: self.file.to_string(),
            urdf_sha256: String::new(),
            inertia_balanced: self.balanced.take(),
            inertia_from_collision: self.from_collision.take(),
            trunk: trunk_body,
            legs,
            profile: Arc::new(RobotProfile::bundled()),
        })
    }

    /// The legs at their corners of the trunk frame (front x > 0, right y < 0), in
    /// [`super::layout::LEG_NAMES`] order; a survey whose legs are not one per corner
    /// keeps them in the URDF's order.
    fn at_corners(&self, legs: Vec<Leg>) -> Result<[Leg; NUM_LEGS], Error> {
        let mut slots: [Option<Leg>; NUM_LEGS] = Default::default();
        for leg in &legs {
            let [x, y, _] = leg.joints[0].origin.xyz_m;
            let slot = match (x > 0.0, y < 0.0) {
                (true, true) => 0,
                (true, false) => 1,
                (false, true) => 2,
                (false, false) => 3,
            };
            if slots[slot].is_some() {
                if self.opts.survey {
                    return Ok(legs.try_into().expect("four legs"));
                }
                return Err(self.err(format!(
                    "two legs at the {} corner (joint '{}' at x = {x}, y = {y}); expected one leg \
                     per corner, front x > 0, right y < 0",
                    super::layout::LEG_NAMES[slot],
                    leg.joints[0].name
                )));
            }
            slots[slot] = Some(leg.clone());
        }
        Ok(slots.map(|l| l.expect("four legs fill four distinct slots")))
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
            let m = self.merge(&child.name, Isometry3::identity())?;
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
                    let mut m = m;
                    let foot = self.foot(&mut m, abad, &child.name)?;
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
