//! The contact and joint-limit rows of one articulated body against a fixed ground, and
//! their projected Gauss–Seidel sweeps on its generalised velocity: rapier's generic
//! (multibody) contact constraint and multibody limit constraint, with the same arithmetic.
//!
//! Each row keeps its Jacobian J (one entry per degree of freedom) and W = M⁻¹·Jᵀ side by
//! side in one buffer, as rapier lays them out, and applies an impulse λ as v += λ·W.
//! - Contact normal (per point, arm r from the link's centre of mass, ground normal n):
//!   J = J_linkᵀ·[n; r × n], effective mass m = 1/(J·W). Biased sweep:
//!   λ ← c·max(λ − m·(J·v + b), 0), b = max(d, 0)/dt + clamp(β·d, −v_max, 0), where d is the
//!   separation, β the contact's `erp_inv_dt` and c its `cfm_factor` (Box2D v3's soft
//!   step); the relax sweep uses c = 1 and b = max(d, 0)/dt.
//! - Contact friction (two rows along t₁ = (−n).orthonormal_vector(), t₂ = −n × t₁, relax
//!   sweep only): both rows' updates from the same v, then the pair capped to μ·λ_normal
//!   (a friction cone).
//! - Joint limit (a dof k past its limit): J = e_k, λ ← clamp(λ + (J·W + γ)⁻¹·(J·v + b −
//!   γ·λ)), γ = J·W·`cfm_coeff`, b the violation times the joint's `erp_inv_dt` (0 in the
//!   relax sweep); v −= Δλ·W. A joint inside its limits has no row (rapier's row there has
//!   impulse bounds [0, 0] and applies nothing).

use rapier3d::math::{DVector, Real, Vector};
use rapier3d::na;
use rapier3d::prelude::{IntegrationParameters, Multibody, RigidBodySet};
use rapier3d::utils::OrthonormalBasis;

use super::contacts::{GroundContacts, SolverManifold};

/// rapier's `utils::inv`: 1/x, or 0 for |x| ≤ 1e-20.
fn inv(x: Real) -> Real {
    if x.abs() <= 1.0e-20 { 0.0 } else { 1.0 / x }
}

/// Every limited dof of `mb`, in rapier's order of limit rows.
fn limited_dofs(mb: &Multibody) -> Vec<Limited> {
    let mut out = Vec::new();
    for (link_id, link) in mb.links().enumerate() {
        let data = &link.joint().data;
        let (locked, limited) = (data.locked_axes.bits(), data.limit_axes.bits());
        let mut free_dof = 0;
        for axis in 0..rapier3d::math::SPATIAL_DIM {
            if locked & (1 << axis) != 0 {
                continue;
            }
            if limited & (1 << axis) != 0 {
                out.push(Limited {
                    link: link_id,
                    axis,
                    dof: link.assembly_id() + free_dof,
                });
            }
            free_dof += 1;
        }
    }
    out
}

/// One joint-limit row.
#[derive(Clone, Copy, Debug)]
struct LimitRow {
    dof: usize,
    /// Offset of [J | W] in the buffer.
    j_id: usize,
    inv_lhs: Real,
    rhs: Real,
    rhs_wo_bias: Real,
    cfm_gain: Real,
    bounds: [Real; 2],
    impulse: Real,
}

/// A limited degree of freedom: its link, its axis among the joint's six, and its index
/// in the generalised coordinates.
#[derive(Clone, Copy, Debug)]
struct Limited {
    link: usize,
    axis: usize,
    dof: usize,
}

/// The joint-limit rows of a step.
#[derive(Default)]
pub struct LimitRows {
    /// Every limited dof, in rapier's order (links, then axes); found at the first build.
    limited: Option<Vec<Limited>>,
    rows: Vec<LimitRow>,
    jacobians: DVector,
    ndofs: usize,
}

impl LimitRows {
    /// One row per dof past its limit (`q < lower` or `upper < q`, strictly), at the
    /// configuration the step starts from, with the factorisation of its mass matrix.
    pub fn build(&mut self, params: &IntegrationParameters, mb: &Multibody) {
        let n = mb.ndofs();
        self.ndofs = n;
        self.rows.clear();
        let limited = self.limited.get_or_insert_with(|| limited_dofs(mb));
        let mut active = Vec::new();
        for l in limited.iter() {
            let joint = mb.link(l.link).expect("a limited dof's link").joint();
            let data = &joint.data;
            let (lo, hi) = (data.limits[l.axis].min, data.limits[l.axis].max);
            let q = joint.coords()[l.axis];
            let (min_on, max_on) = (q < lo, hi < q);
            if min_on || max_on {
                let erp_inv_dt = data.softness.erp_inv_dt(params.dt);
                let cfm_coeff = data.softness.cfm_coeff(params.dt);
                let rhs_bias = ((q - hi).max(0.0) - (lo - q).max(0.0)) * erp_inv_dt;
                active.push((l.dof, rhs_bias, cfm_coeff, min_on, max_on));
            }
        }
        let needed = active.len() * 2 * n;
        if self.jacobians.nrows() < needed {
            self.jacobians.resize_vertically_mut(needed, 0.0);
        }
        for (r, &(dof, rhs_bias, cfm_coeff, min_on, max_on)) in active.iter().enumerate() {
            let j_id = r * 2 * n;
            self.jacobians.rows_mut(j_id, 2 * n).fill(0.0);
            self.jacobians[j_id + dof] = 1.0;
            self.jacobians[j_id + n + dof] = 1.0;
            mb.solve_mass_mut(&mut self.jacobians.rows_mut(j_id + n, n));
            let lhs = self.jacobians[j_id + n + dof];
            let cfm_gain = lhs * cfm_coeff;
            let rhs_wo_bias = 0.0;
            self.rows.push(LimitRow {
                dof,
                j_id,
                inv_lhs: inv(lhs + cfm_gain),
                rhs: rhs_wo_bias + rhs_bias,
                rhs_wo_bias,
                cfm_gain,
                bounds: [
                    min_on as u32 as Real * -Real::MAX,
                    max_on as u32 as Real * Real::MAX,
                ],
                impulse: 0.0,
            });
        }
    }

    /// One sweep over the rows.
    pub fn solve(&mut self, v: &mut DVector) {
        let n = self.ndofs;
        for row in &mut self.rows {
            let vel2 = v[row.dof];
            let dvel = row.rhs + (vel2 - 0.0);
            let total = na::clamp(
                row.impulse + row.inv_lhs * (dvel - row.cfm_gain * row.impulse),
                row.bounds[0],
                row.bounds[1],
            );
            let delta = total - row.impulse;
            row.impulse = total;
            v.axpy(-delta, &self.jacobians.rows(row.j_id + n, n), 1.0);
        }
    }

    /// The relax sweep's rows: no position bias.
    pub fn remove_bias(&mut self) {
        for row in &mut self.rows {
            row.rhs = row.rhs_wo_bias;
        }
    }
}

/// A contact point's three rows.
#[derive(Clone, Copy, Debug, Default)]
struct PointRows {
    /// Offset of [J_n | W_n | J_t1 | W_t1 | J_t2 | W_t2] in the buffer.
    j_id: usize,
    r_normal: Real,
    r_tangent: [Real; 2],
    rhs: Real,
    rhs_wo_bias: Real,
    impulse: Real,
    tangent_impulse: na::Vector2<Real>,
    /// rapier's builder data: the frozen point (world), the link-side point in the link
    /// frame, and the separation rebased to them.
    local_p1: Vector,
    local_p2: Vector,
    dist0: Real,
}

/// One manifold's rows: a constraint of the solve.
#[derive(Clone, Copy, Debug, Default)]
struct ConstraintRows {
    dir1: Vector,
    tangent1: Vector,
    limit: Real,
    cfm_factor: Real,
    points: [PointRows; 4],
    num_points: usize,
}

/// The contact rows of a step.
#[derive(Default)]
pub struct ContactRows {
    constraints: Vec<ConstraintRows>,
    jacobians: DVector,
    ndofs: usize,
}

impl ContactRows {
    /// The rows of every solver manifold, at the configuration the step starts from (the
    /// build and the first substep's update of rapier's generic contact constraint).
    pub fn build(
        &mut self,
        params: &IntegrationParameters,
        mb: &Multibody,
        bodies: &RigidBodySet,
        manifolds: &[SolverManifold],
    ) {
        let n = mb.ndofs();
        self.ndofs = n;
        self.constraints.clear();
        let num_points: usize = manifolds.iter().map(|m| m.num_points).sum();
        let needed = num_points * 6 * n;
        if self.jacobians.nrows() < needed {
            self.jacobians.resize_vertically_mut(needed, 0.0);
        }
        let cfm_factor = params.static_contact_softness.cfm_factor(params.dt);
        let erp_inv_dt = params.static_contact_softness.erp_inv_dt(params.dt);
        let inv_dt = params.inv_dt();
        let max_corrective = params.max_corrective_velocity();
        let mut j_id = 0;
        for m in manifolds {
            let rb2 = &bodies[m.body];
            let link_pose = *mb
                .link(m.link_id)
                .expect("a contact's link")
                .local_to_world();
            let dir1 = -m.normal;
            let tangent1 = dir1.orthonormal_vector();
            let tangents1 = [tangent1, dir1.cross(tangent1)];
            let mut c = ConstraintRows {
                dir1,
                tangent1,
                limit: m.friction,
                cfm_factor,
                num_points: m.num_points,
                ..Default::default()
            };
            for (k, sp) in m.points[..m.num_points].iter().enumerate() {
                let p1 = sp.anchor1_world;
                let p2 = *rb2.position()
                    * (rb2.mass_properties().local_mprops.local_com + sp.anchor2_com);
                let dist = (p1 - p2).dot(dir1);
                let (point, dp2) = (sp.point_world, sp.arm2_world);
                let pr = &mut c.points[k];
                pr.j_id = j_id;
                // The normal row, then the two friction rows, solved side by side.
                let dirs = [-dir1, -tangents1[0], -tangents1[1]];
                let rows = dirs.map(|d| (d, dp2.cross(d)));
                let jw =
                    mb.fill_jacobians_lanes_pub(m.link_id, &rows, &mut j_id, &mut self.jacobians);
                pr.r_normal = inv(0.0 + jw[0]);
                pr.impulse = sp.warmstart_normal;
                let w = sp.warmstart_tangent_world;
                pr.tangent_impulse = na::Vector2::new(w.dot(tangents1[0]), w.dot(tangents1[1]));
                for j in 0..2 {
                    pr.r_tangent[j] = inv(0.0 + jw[1 + j]);
                }
                let point2 = rb2.mass_properties().world_com + dp2;
                pr.local_p1 = point;
                pr.local_p2 = rb2.position().inverse_transform_point(point2);
                pr.dist0 = dist - (point - point2).dot(dir1);

                // The first substep's update: the separation at the link's pose now.
                let p1 = rapier3d::math::Pose::IDENTITY * pr.local_p1 + Vector::ZERO * 0.0;
                let p2 = link_pose * pr.local_p2;
                let dist = pr.dist0 + (p1 - p2).dot(dir1);
                pr.rhs_wo_bias = dist.max(0.0) * inv_dt;
                let rhs_bias = (erp_inv_dt * dist).clamp(-max_corrective, 0.0);
                pr.rhs = pr.rhs_wo_bias + rhs_bias;
                pr.impulse *= params.warmstart_coefficient;
                pr.tangent_impulse *= params.warmstart_coefficient;
            }
            self.constraints.push(c);
        }
    }

    /// Applies the warm-start impulses: per constraint, every normal, then every point's two
    /// friction rows.
    pub fn warm_start(&self, v: &mut DVector) {
        let n = self.ndofs;
        for c in &self.constraints {
            for p in &c.points[..c.num_points] {
                v.axpy(p.impulse, &self.jacobians.rows(p.j_id + n, n), 1.0);
            }
            for p in &c.points[..c.num_points] {
                v.axpy(
                    p.tangent_impulse[0],
                    &self.jacobians.rows(p.j_id + 3 * n, n),
                    1.0,
                );
                v.axpy(
                    p.tangent_impulse[1],
                    &self.jacobians.rows(p.j_id + 5 * n, n),
                    1.0,
                );
            }
        }
    }

    /// One sweep: per constraint, every normal row, then (with `friction`) every point's
    /// friction pair.
    pub fn solve(&mut self, v: &mut DVector, friction: bool) {
        let n = self.ndofs;
        let jac = &self.jacobians;
        for c in &mut self.constraints {
            for p in &mut c.points[..c.num_points] {
                let dvel = 0.0 + jac.rows(p.j_id, n).dot(v) + p.rhs;
                let new = c.cfm_factor * (p.impulse - p.r_normal * dvel).max(0.0);
                let dlambda = new - p.impulse;
                p.impulse = new;
                v.axpy(dlambda, &jac.rows(p.j_id + n, n), 1.0);
            }
            if !friction {
                continue;
            }
            for p in &mut c.points[..c.num_points] {
                let limit = c.limit * p.impulse;
                let dvel0 = 0.0 + jac.rows(p.j_id + 2 * n, n).dot(v) + 0.0;
                let dvel1 = 0.0 + jac.rows(p.j_id + 4 * n, n).dot(v) + 0.0;
                let new = na::Vector2::new(
                    p.tangent_impulse[0] - p.r_tangent[0] * dvel0,
                    p.tangent_impulse[1] - p.r_tangent[1] * dvel1,
                )
                .cap_magnitude(limit);
                let dlambda = new - p.tangent_impulse;
                p.tangent_impulse = new;
                v.axpy(dlambda[0], &jac.rows(p.j_id + 3 * n, n), 1.0);
                v.axpy(dlambda[1], &jac.rows(p.j_id + 5 * n, n), 1.0);
            }
        }
    }

    /// The relax sweep's rows: no softness, no position bias.
    pub fn remove_bias_and_softness(&mut self) {
        for c in &mut self.constraints {
            c.cfm_factor = 1.0;
            for p in &mut c.points[..c.num_points] {
                p.rhs = p.rhs_wo_bias;
            }
        }
    }

    /// Writes every point's impulses back to its manifold point (the next step's warm start).
    pub fn write_back(&self, contacts: &mut GroundContacts) {
        for (m, c) in self.constraints.iter().enumerate() {
            let tangent2 = c.dir1.cross(c.tangent1);
            for (k, p) in c.points[..c.num_points].iter().enumerate() {
                let t = p.tangent_impulse;
                let world = c.tangent1 * t.x + tangent2 * t.y;
                contacts.write_back(m, k, p.impulse, [t.x, t.y], world);
            }
        }
    }
}
