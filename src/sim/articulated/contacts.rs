//! The robot's contacts with its ground, found by parry's queries on each robot collider
//! against the ground shape (no broad phase: every robot collider is a pair with the ground),
//! and turned into solver contacts as rapier's narrow phase does: the same manifolds (parry's
//! persistent contact-manifold dispatcher, so warm-start data follows each point), the same
//! clustering of a heightfield's per-triangle manifolds, the same reduction to 4 points and
//! order of points, and the same frozen lever arms at the midpoint between the two surfaces.
//!
//! rapier's contact recycling is reproduced too: a pair whose relative pose moved less than
//! the recycle distance since its last full update (and whose colliders turned by less than
//! about 11°) keeps that update's solver contacts, frozen normal and arms, without a query;
//! the solver still measures their separation at the bodies' current poses. It never fires
//! on flat ground, whose half-space has an infinite extent; on a heightfield it can hold a
//! quiet foot's contact.

use rapier3d::geometry::{
    ColliderHandle, ColliderSet, ContactManifold, cluster_manifolds_for_solver,
    reduce_manifold_naive, transfer_warmstart_data,
};
use rapier3d::math::{MAX_MANIFOLD_POINTS, Pose, Real, Rotation, Vector};
use rapier3d::parry::query::{
    ContactManifoldsWorkspace, DefaultQueryDispatcher, PersistentQueryDispatcher,
};
use rapier3d::parry::utils::PoseOpt;
use rapier3d::prelude::{CoefficientCombineRule, RigidBodyHandle, RigidBodySet};
use rapier3d::utils::OrthonormalBasis;

/// One robot collider and its contacts with the ground.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct GroundPair {
    pub collider: ColliderHandle,
    /// The collider's body and that body's link in the robot's multibody.
    pub body: RigidBodyHandle,
    pub link_id: usize,
    manifolds: Vec<ContactManifold>,
    clusters: Vec<ContactManifold>,
    clusters_prev: Vec<ContactManifold>,
    /// parry's per-pair cache for composite shapes (a heightfield's triangles); rebuilt
    /// after a restore, as rapier's narrow phase does with its own.
    #[serde(skip)]
    workspace: Option<ContactManifoldsWorkspace>,
    /// Whether the solver manifolds of the last update were the clusters.
    uses_clusters: bool,
    /// The last full update's solver manifolds, reused while the pair is recycled.
    solver: Vec<SolverManifold>,
    /// The relative configuration of the last full update.
    recycle: Option<RecycleState>,
}

/// rapier's `ContactRecycleState`: the pair's configuration at its last full update.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct RecycleState {
    /// The robot collider's pose relative to the ground's.
    pos12: Pose,
    /// Both colliders' world rotations.
    rot1: Rotation,
    rot2: Rotation,
    /// The largest distance of a point of either shape from its collider's origin (m).
    max_extent: Real,
    /// The drift below which the pair is recycled (m).
    max_drift: Real,
}

impl RecycleState {
    /// Whether a pair at `pos12` with collider rotations `rot1`, `rot2` may keep its last
    /// full update (rapier's `relative_pose_drift` and `relative_rot_cos` tests).
    fn holds(&self, pos12: &Pose, rot1: Rotation, rot2: Rotation) -> bool {
        let trans = (pos12.translation - self.pos12.translation).length();
        let delta_rot = pos12.rotation * self.pos12.rotation.inverse();
        let rot_chord =
            2.0 * Vector::new(delta_rot.x, delta_rot.y, delta_rot.z).length() * self.max_extent;
        let drift = trans + rot_chord;
        let rot_cos = |base: Rotation, cur: Rotation| {
            let c = base.dot(cur);
            2.0 * c * c - 1.0
        };
        let cos = rot_cos(self.rot1, rot1).min(rot_cos(self.rot2, rot2));
        drift <= self.max_drift && cos > 0.98
    }
}

/// A contact point as the solver takes it (rapier's `SolverContact` after localisation).
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct SolverPoint {
    /// The point's index in its solver manifold (where its impulses are written back).
    pub point_id: usize,
    /// The ground-side anchor on the contact plane (world), and the robot-side anchor in
    /// the link's centre-of-mass frame.
    pub anchor1_world: Vector,
    pub anchor2_com: Vector,
    /// Separation (m): negative in penetration.
    pub dist: Real,
    /// The frozen lever arms: the midpoint between the two surfaces (world), and that point
    /// relative to the link's centre of mass (world frame).
    pub point_world: Vector,
    pub arm2_world: Vector,
    /// Last step's impulses at this point, for the warm start.
    pub warmstart_normal: Real,
    pub warmstart_tangent_world: Vector,
}

/// A manifold's solver contacts: one constraint of the solve.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct SolverManifold {
    pub pair: usize,
    /// Index of the manifold among its pair's solver manifolds.
    pub manifold: usize,
    /// The ground's outward normal (world).
    pub normal: Vector,
    pub friction: Real,
    pub link_id: usize,
    pub body: RigidBodyHandle,
    pub points: [SolverPoint; MAX_MANIFOLD_POINTS],
    pub num_points: usize,
}

/// Every robot–ground pair, and this step's solver manifolds in solve order.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct GroundContacts {
    pub ground: ColliderHandle,
    pub pairs: Vec<GroundPair>,
    #[serde(skip)]
    pub solver: Vec<SolverManifold>,
}

impl GroundPair {
    pub fn new(collider: ColliderHandle, body: RigidBodyHandle, link_id: usize) -> GroundPair {
        GroundPair {
            collider,
            body,
            link_id,
            manifolds: Vec::new(),
            clusters: Vec::new(),
            clusters_prev: Vec::new(),
            workspace: None,
            uses_clusters: false,
            solver: Vec::new(),
            recycle: None,
        }
    }

    /// The manifolds the solver saw at the last update.
    pub fn solver_manifolds(&self) -> &[ContactManifold] {
        if self.uses_clusters {
            &self.clusters
        } else {
            &self.manifolds
        }
    }

    fn solver_manifolds_mut(&mut self) -> &mut [ContactManifold] {
        if self.uses_clusters {
            &mut self.clusters
        } else {
            &mut self.manifolds
        }
    }

    /// The manifolds parry found (a heightfield's: one per triangle).
    pub fn manifolds(&self) -> &[ContactManifold] {
        &self.manifolds
    }
}

/// Poses of a pair's two colliders: the ground's and the robot collider's (world), from
/// their bodies' poses and the colliders' offsets.
fn collider_pose(colliders: &ColliderSet, bodies: &RigidBodySet, h: ColliderHandle) -> Pose {
    let co = &colliders[h];
    let offset = co.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
    match co.parent() {
        Some(b) => *bodies[b].position() * offset,
        None => *co.position(),
    }
}

impl GroundContacts {
    pub fn new(ground: ColliderHandle, pairs: Vec<GroundPair>) -> GroundContacts {
        GroundContacts {
            ground,
            pairs,
            solver: Vec::new(),
        }
    }

    /// Puts the pairs in the order of `colliders` (pairs not named keep their order, after
    /// the named ones): the solve order of their contacts.
    pub fn order_pairs_as(&mut self, colliders: &[ColliderHandle]) {
        let rank = |h: ColliderHandle| colliders.iter().position(|c| *c == h).unwrap_or(usize::MAX);
        self.pairs.sort_by_key(|p| rank(p.collider));
    }

    /// Finds every pair's contacts at the bodies' current poses and builds the solver
    /// manifolds (rapier's `NarrowPhase::compute_contacts` for these pairs, with
    /// `prediction_m` its prediction distance), recycling a pair that moved less than
    /// `recycle_m` since its last full update (`None`: no recycling this time, as after a
    /// reset, whose new placement and friction rapier's pipeline treats as changes).
    pub fn update(
        &mut self,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        prediction_m: Real,
        recycle_m: Option<Real>,
    ) {
        let pos1 = collider_pose(colliders, bodies, self.ground);
        self.solver.clear();
        for (p, pair) in self.pairs.iter_mut().enumerate() {
            let pos2 = collider_pose(colliders, bodies, pair.collider);
            let pos12 = pos1.inv_mul(&pos2);
            let recycled = recycle_m.is_some()
                && pair
                    .recycle
                    .is_some_and(|st| st.holds(&pos12, pos1.rotation, pos2.rotation));
            if recycled {
                // The frozen solver contacts, with the impulses last written back.
                let manifolds = if pair.uses_clusters {
                    &pair.clusters
                } else {
                    &pair.manifolds
                };
                for sm in &mut pair.solver {
                    for sp in &mut sm.points[..sm.num_points] {
                        let data = &manifolds[sm.manifold].points[sp.point_id].data;
                        sp.warmstart_normal = data.warmstart_impulse;
                        sp.warmstart_tangent_world = data.warmstart_tangent_world;
                    }
                }
            } else {
                pair.full_update(
                    p,
                    colliders,
                    bodies,
                    self.ground,
                    (&pos1, &pos2),
                    prediction_m,
                );
                if let Some(recycle_m) = recycle_m.filter(|r| *r > 0.0) {
                    pair.record_recycle_state(
                        colliders,
                        self.ground,
                        (&pos1, &pos2),
                        recycle_m,
                        prediction_m,
                    );
                }
            }
            self.solver.extend_from_slice(&pair.solver);
        }
    }

    /// Writes a point's solved impulses back to its manifold point, for the next step's warm
    /// start and for readers of the contacts: normal `normal`, friction `tangent` along
    /// `(tangent1, normal × tangent1 ... )` given as its world vector `tangent_world`.
    pub fn write_back(
        &mut self,
        m: usize,
        k: usize,
        normal: Real,
        tangent: [Real; 2],
        tangent_world: Vector,
    ) {
        let sm = self.solver[m];
        let sp = sm.points[k];
        let manifold = &mut self.pairs[sm.pair].solver_manifolds_mut()[sm.manifold];
        let data = &mut manifold.points[sp.point_id].data;
        data.warmstart_impulse = normal;
        data.warmstart_tangent_impulse = tangent.into();
        data.warmstart_tangent_world = tangent_world;
        data.impulse = normal;
        data.tangent_impulse = tangent.into();
    }

    /// Whether collider `h` has a contact point at most `distance_m` from touching the
    /// ground (parry's manifolds, as rapier's narrow phase reports them).
    pub fn touching(&self, h: ColliderHandle, distance_m: Real) -> bool {
        self.pairs.iter().filter(|p| p.collider == h).any(|p| {
            p.manifolds
                .iter()
                .any(|m| m.points.iter().any(|c| c.dist <= distance_m))
        })
    }
}

impl GroundPair {
    /// Queries the pair at `pos1`, `pos2` (the ground's and the robot collider's world poses)
    /// and rebuilds its solver manifolds; `p` is the pair's index.
    fn full_update(
        &mut self,
        p: usize,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        ground: ColliderHandle,
        (pos1, pos2): (&Pose, &Pose),
        prediction_m: Real,
    ) {
        let (ground, co2) = (&colliders[ground], &colliders[self.collider]);
        let pos12 = pos1.inv_mul(pos2);
        let pair = self;
        pair.solver.clear();
        let _ = DefaultQueryDispatcher.contact_manifolds(
            &pos12,
            ground.shape(),
            co2.shape(),
            prediction_m,
            &mut pair.manifolds,
            &mut pair.workspace,
        );
        let friction = CoefficientCombineRule::combine(
            ground.friction(),
            co2.friction(),
            ground.friction_combine_rule(),
            co2.friction_combine_rule(),
        );
        pair.uses_clusters = pair.manifolds.len() > 1;
        if pair.uses_clusters {
            std::mem::swap(&mut pair.clusters, &mut pair.clusters_prev);
            cluster_manifolds_for_solver(
                &pair.manifolds,
                &pair.clusters_prev,
                &mut pair.clusters,
                prediction_m,
            );
        } else if !pair.clusters.is_empty() {
            transfer_warmstart_data(&pair.clusters, &mut pair.manifolds, prediction_m);
            pair.clusters.clear();
            pair.clusters_prev.clear();
        }
        let body = &bodies[pair.body];
        let com_pose = body
            .position()
            .prepend_translation(body.mass_properties().local_mprops.local_com);
        let (link_id, body_handle) = (pair.link_id, pair.body);
        for (m, manifold) in (if pair.uses_clusters {
            &mut pair.clusters
        } else {
            &mut pair.manifolds
        })
        .iter_mut()
        .enumerate()
        {
            let world_pos1 = manifold.subshape_pos1().prepend_to(pos1);
            let world_pos2 = manifold.subshape_pos2().prepend_to(pos2);
            let normal = world_pos1.rotation * manifold.local_n1;
            manifold.data.normal = normal;
            let mut out = SolverManifold {
                pair: p,
                manifold: m,
                normal,
                friction,
                link_id,
                body: body_handle,
                ..Default::default()
            };
            for &id in &selected_points(manifold, prediction_m) {
                let Some(id) = id else { break };
                let c = &manifold.points[id];
                if c.dist >= prediction_m {
                    continue;
                }
                let anchor1 = world_pos1 * c.local_p1;
                let anchor2 = world_pos2 * c.local_p2;
                // rapier's localisation: the ground side keeps world anchors.
                let shift = (anchor2 - anchor1).dot(normal) - c.dist;
                let p1 = anchor1 + normal * shift;
                let point = (p1 + anchor2) * 0.5;
                out.points[out.num_points] = SolverPoint {
                    point_id: id,
                    anchor1_world: p1,
                    anchor2_com: com_pose.inverse_transform_point(anchor2),
                    dist: c.dist,
                    point_world: point,
                    arm2_world: point - com_pose.translation,
                    warmstart_normal: c.data.warmstart_impulse,
                    warmstart_tangent_world: c.data.warmstart_tangent_world,
                };
                out.num_points += 1;
            }
            for k in 0..out.num_points {
                let sp = out.points[k];
                let data = &mut manifold.points[sp.point_id].data;
                data.solver_dp1 = sp.point_world;
                data.solver_dp2 = sp.arm2_world;
            }
            if out.num_points > 0 {
                pair.solver.push(out);
            }
        }
    }

    /// Records the configuration of the full update just made (rapier's recycle state).
    fn record_recycle_state(
        &mut self,
        colliders: &ColliderSet,
        ground: ColliderHandle,
        (pos1, pos2): (&Pose, &Pose),
        recycle_m: Real,
        prediction_m: Real,
    ) {
        let max_extent = match &self.recycle {
            Some(st) => st.max_extent,
            None => {
                let origin_radius = |h: ColliderHandle| {
                    let aabb = colliders[h].shape().compute_local_aabb();
                    aabb.mins.length().max(aabb.maxs.length())
                };
                origin_radius(ground).max(origin_radius(self.collider))
            }
        };
        // rapier's `has_any_active_contact`: a solver manifold with a solver contact.
        let active = !self.solver.is_empty();
        self.recycle = Some(RecycleState {
            pos12: pos1.inv_mul(pos2),
            rot1: pos1.rotation,
            rot2: pos2.rotation,
            max_extent,
            max_drift: if active {
                recycle_m
            } else {
                recycle_m.min(prediction_m)
            },
        });
    }
}

/// The points of `manifold` the solver takes, in its order: rapier's reduction to at most
/// four (the deepest, the farthest from it, and the two extremes across them), sorted on the
/// contact plane by their coordinates in `local_n1`'s orthonormal basis.
fn selected_points(manifold: &ContactManifold, prediction_m: Real) -> [Option<usize>; 4] {
    let mut selected = [0, 1, 2, 3];
    let mut num_selected = MAX_MANIFOLD_POINTS.min(manifold.points.len());
    reduce_manifold_naive(manifold, &mut selected, &mut num_selected, prediction_m);
    if num_selected > 1 {
        let basis = manifold.local_n1.orthonormal_basis();
        let mut keyed = [(0.0, 0.0, 0); MAX_MANIFOLD_POINTS];
        for (i, sel) in selected[..num_selected].iter().enumerate() {
            let p = manifold.points[*sel].local_p1;
            keyed[i] = (p.dot(basis[0]), p.dot(basis[1]), *sel);
        }
        for i in 1..num_selected {
            let k = keyed[i];
            let mut j = i;
            while j > 0 && (keyed[j - 1].0 > k.0 || (keyed[j - 1].0 == k.0 && keyed[j - 1].1 > k.1))
            {
                keyed[j] = keyed[j - 1];
                j -= 1;
            }
            keyed[j] = k;
        }
        for (i, k) in keyed[..num_selected].iter().enumerate() {
            selected[i] = k.2;
        }
    }
    let mut out = [None; 4];
    for (o, s) in out.iter_mut().zip(&selected[..num_selected]) {
        *o = Some(*s);
    }
    out
}
