//! One robot in one rapier3d world (docs/spec.md §3).
//!
//! Choices (figures in docs/simulator.md and docs/design.md, "Simulator"):
//! - **Multibody joints** (reduced coordinates, as MuJoCo, PhysX articulations and
//!   Featherstone's algorithms): the trunk is the free root of one rapier multibody and the
//!   12 revolute joints are its links, so the joint-space inertia M(q) is exact and the rotor
//!   inertia is joint-space armature added to M's diagonal, not to any body. Impulse joints
//!   (13 bodies held together by constraints) cost about a third as much per step but
//!   cannot express armature: a rotor term on a body couples it to the parent's rotation,
//!   and a velocity-motor row is solved before the joint's lock rows with the link's own
//!   centre-of-mass inertia, which at one solver iteration made the knee's effective
//!   armature 1.3× and the ab/ad's 2.5× too large (docs/simulator.md, "Rotor inertia").
//! - **1 solver iteration** (`SimConfig::solver_iterations`): one iteration stands, trots,
//!   lands a drop and takes a push at 2 kHz (tests/sim.rs).
//! - **Stiff ground contacts** (`SimConfig::contact_frequency_hz`), because the shank
//!   weighs 0.064 kg (see its doc).
//! - **Joint limits enforced** by rapier (+11 % instructions per step).
//! - **Explicit PD torques** computed by us each physics step (the paper's actuator model,
//!   with speed and torque limits rapier's motors do not have), applied as equal and
//!   opposite torques on the two bodies of each joint.
//! - **Only trunk and feet collide, and only with the ground** (collision groups), no
//!   self-collision: fewer pairs for the broad and narrow phase.
//! - **No sleeping** (`can_sleep(false)`): a standing robot would otherwise fall asleep and
//!   ignore its motors.
//! - One robot per world, worlds stepped in parallel by [`parallel`]: no cross-talk, and the
//!   same seed gives bit-identical results for any thread count.
//! - **Stepped by [`articulated`]** (`SimConfig::engine`), the robot's own step on rapier's
//!   multibody and parry's queries, bit for bit what rapier's general pipeline
//!   (`PhysicsWorld::step`, `Engine::Pipeline`) computes for this world, at 0.59× its
//!   instructions; the pipeline still processes the reset's changes (its refresh step).

pub mod actuator;
pub mod articulated;
pub mod config;
pub mod parallel;
pub mod sensors;
pub mod terrain;

use rapier3d::prelude::*;

use crate::robot::{self, JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS, RobotModel};
pub use actuator::{Actuator, MotorGains};
pub use config::{Engine, GRAVITY_M_S2, SimConfig};
/// The math types of the simulator's readouts (glam, f32).
pub use rapier3d::prelude::{Rotation, Vector};
pub use sensors::{SensorFrame, SensorHistory};
pub use terrain::{Terrain, TerrainConfig, TerrainKind};

/// Height of the lowest foot above the ground when a robot is placed at rest (m): just
/// clear, so an episode starts without an impact.
pub const RESET_CLEARANCE_M: f32 = 0.001;
/// A foot (or the trunk) is "in contact" when a contact point of its pair with the ground
/// is at most this far from touching (m). rapier also reports speculative contacts up to
/// its prediction distance (2 cm), which are not touches.
pub const CONTACT_DISTANCE_M: f32 = 0.001;

/// Index of a revolute multibody joint's angle in its coordinates (the joint frame's x axis,
/// after the three translations).
const JOINT_COORD: usize = 3;

const GROUP_GROUND: Group = Group::GROUP_1;
const GROUP_ROBOT: Group = Group::GROUP_2;

/// Everything the simulator can tell about the robot at one instant. World frame is z up;
/// `_body` quantities are in the trunk frame (x forward, y left, z up).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotState {
    pub time_s: f64,
    pub base_pos_world_m: Vector,
    pub base_rot_world: Rotation,
    pub base_lin_vel_world: Vector,
    pub base_lin_vel_body: Vector,
    pub base_ang_vel_world: Vector,
    pub base_ang_vel_body: Vector,
    /// Unit gravity direction in the trunk (IMU) frame; (0, 0, −1) when level.
    pub gravity_body: Vector,
    /// Height of the trunk origin above the terrain directly below it (m).
    pub base_height_m: f32,
    pub q_rad: [f32; NUM_JOINTS],
    pub qd_rad_s: [f32; NUM_JOINTS],
    /// Torque applied in the last physics step (N·m).
    pub tau_nm: [f32; NUM_JOINTS],
    /// Foot sphere centres.
    pub foot_pos_world_m: [Vector; NUM_LEGS],
    pub foot_vel_world: [Vector; NUM_LEGS],
    /// Lowest point of the foot sphere above the terrain below its centre (m).
    pub foot_height_m: [f32; NUM_LEGS],
    pub foot_contact: [bool; NUM_LEGS],
    /// The trunk touches the ground (the termination condition).
    pub trunk_contact: bool,
}

impl RobotState {
    /// Angle between the trunk's z axis and the world's z axis (rad).
    pub fn tilt_rad(&self) -> f32 {
        (-self.gravity_body.z).clamp(-1.0, 1.0).acos()
    }
}

/// The static description of joint `j` as the step loop needs it.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct JointInfo {
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
    /// The joint in the robot's multibody, and the index of the link it moves.
    handle: MultibodyJointHandle,
    link_id: usize,
    /// Child frame relative to the parent frame at q = 0.
    origin: Pose,
    /// Rotation axis in the child frame (unit).
    axis: Vector,
}

/// Number of rigid bodies of the robot: the trunk, then the child body of each joint.
pub const NUM_BODIES: usize = 1 + NUM_JOINTS;

/// A body's nominal mass properties, kept for randomisation.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct NominalBody {
    handle: RigidBodyHandle,
    inertial: robot::Inertial,
}

/// What [`Sim::new`] builds of the legs: the joints in order, the feet (collider, centre in
/// the shank frame, radius), the other leg colliders that touch the ground, and the joint
/// limits (rad).
struct Legs {
    joints: Vec<JointInfo>,
    feet: Vec<(ColliderHandle, Vector, f32)>,
    leg_colliders: Vec<ColliderHandle>,
    q_lower: [f32; NUM_JOINTS],
    q_upper: [f32; NUM_JOINTS],
}

/// Turns the robot model into rapier objects in the order rapier needs them: the world
/// with the config's step, bodies with their links' mass properties (kept as nominal for
/// randomisation), colliders with the config's friction in the robot's groups, the
/// multibody's joints.
struct Builder<'a> {
    cfg: &'a SimConfig,
    world: PhysicsWorld,
    nominal: Vec<NominalBody>,
    friction: f32,
    robot_groups: InteractionGroups,
    ground_groups: InteractionGroups,
}

impl<'a> Builder<'a> {
    fn new(cfg: &'a SimConfig) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -cfg.gravity_m_s2 as f32);
        world.integration_parameters.dt = cfg.dt_s as f32;
        world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
        let contact = SpringCoefficients::new(
            cfg.contact_frequency_hz as f32,
            cfg.contact_damping_ratio as f32,
        );
        world.integration_parameters.contact_softness = contact;
        world.integration_parameters.static_contact_softness = contact;
        Builder {
            cfg,
            world,
            nominal: Vec::with_capacity(NUM_BODIES),
            friction: cfg.friction as f32,
            robot_groups: InteractionGroups::new(GROUP_ROBOT, GROUP_GROUND, Default::default()),
            ground_groups: InteractionGroups::new(GROUP_GROUND, GROUP_ROBOT, Default::default()),
        }
    }

    /// A dynamic body with `b`'s mass properties.
    fn body(&mut self, b: &robot::Body) -> RigidBodyHandle {
        let handle = self.world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .additional_mass_properties(mass_props(&b.inertial, 1.0, 1.0)),
        );
        self.nominal.push(NominalBody {
            handle,
            inertial: b.inertial,
        });
        handle
    }

    /// Collider `s` on body `parent` (massless: the body has its link's mass).
    fn attach(&mut self, s: &robot::Collider, parent: RigidBodyHandle) -> ColliderHandle {
        let c = ColliderBuilder::new(shape_of(&s.shape))
            .position(pose_of(&s.origin))
            .density(0.0)
            .friction(self.friction)
            .collision_groups(self.robot_groups);
        let w = &mut self.world;
        w.colliders.insert_with_parent(c, parent, &mut w.bodies)
    }

    /// Every leg's bodies, colliders and joints under `trunk`, leg by leg from the hip.
    fn legs(&mut self, model: &RobotModel, trunk: RigidBodyHandle) -> Legs {
        let mut legs = Legs {
            joints: Vec::with_capacity(NUM_JOINTS),
            feet: Vec::with_capacity(NUM_LEGS),
            leg_colliders: Vec::new(),
            q_lower: [0.0; NUM_JOINTS],
            q_upper: [0.0; NUM_JOINTS],
        };
        for (l, leg) in model.legs.iter().enumerate() {
            let mut parent = trunk;
            for k in 0..JOINTS_PER_LEG {
                let (jm, bm) = (&leg.joints[k], &leg.bodies[k]);
                let child = self.body(bm);
                let is_shank = k == JOINTS_PER_LEG - 1;
                for c in &bm.colliders {
                    let is_foot = is_shank
                        && matches!(c.shape, robot::Shape::Sphere { .. })
                        && c.origin.xyz_m == leg.foot.center_in_shank_m;
                    if is_foot {
                        let h = self.attach(c, child);
                        let centre = v3(leg.foot.center_in_shank_m);
                        legs.feet.push((h, centre, leg.foot.radius_m as f32));
                    } else if self.cfg.leg_ground_collision {
                        let h = self.attach(c, child);
                        legs.leg_colliders.push(h);
                    }
                }
                let j = l * JOINTS_PER_LEG + k;
                legs.q_lower[j] = jm.lower_rad as f32;
                legs.q_upper[j] = jm.upper_rad as f32;
                legs.joints.push(self.joint(jm, parent, child));
                parent = child;
            }
        }
        legs
    }

    /// The revolute joint `jm` of the multibody between `parent` and `child`.
    fn joint(
        &mut self,
        jm: &robot::Joint,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
    ) -> JointInfo {
        let axis = v3(jm.axis).normalize();
        let origin = pose_of(&jm.origin);
        // Joint frames whose x axis is the rotation axis, identical at q = 0, so rapier's
        // joint angle is our q and the URDF limits apply as they are.
        let x_to_axis = Rotation::from_rotation_arc(Vector::X, axis);
        let mut builder = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(origin * Pose::from_rotation(x_to_axis))
            .local_frame2(Pose::from_rotation(x_to_axis))
            .contacts_enabled(false);
        if self.cfg.joint_limits {
            builder = builder.limits(JointAxis::AngX, [jm.lower_rad as f32, jm.upper_rad as f32]);
        }
        let handle = self
            .world
            .multibody_joints
            .insert(parent, child, builder.build(), true)
            .expect("the legs form a tree under the trunk");
        let (_, link_id) = self
            .world
            .multibody_joints
            .get(handle)
            .expect("just inserted");
        JointInfo {
            parent,
            child,
            handle,
            link_id,
            origin,
            axis,
        }
    }
}

/// The actuator in a snapshot as snapshots held it before per-role limits existed: kp, kd,
/// one peak torque and one no-load speed (bincode has no tags to tell layouts apart), so
/// the environments in older checkpoints still restore.
mod actuator_snapshot {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::Actuator;
    use crate::per_role::PerRole;

    pub fn serialize<S: Serializer>(a: &Actuator, s: S) -> Result<S::Ok, S::Error> {
        let (t, v) = (a.torque_limit_nm.role(0), a.speed_limit_rad_s.role(0));
        (a.kp, a.kd, t, v).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Actuator, D::Error> {
        let (kp, kd, t, v) = <(f32, f32, f32, f32)>::deserialize(d)?;
        Ok(Actuator {
            kp,
            kd,
            torque_limit_nm: PerRole::All(t),
            speed_limit_rad_s: PerRole::All(v),
            rated_speed_rad_s: PerRole::All(0.0),
        })
    }
}

/// One robot, its ground and its actuators in a rapier world. Serialisable as a snapshot
/// (everything but the terrain, which [`Sim::from_snapshot`] takes back).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Sim {
    world: PhysicsWorld,
    /// Snapshots keep the layout they had before per-role limits (see
    /// `actuator_snapshot`); [`Sim::set_actuator`] puts the configured one back.
    #[serde(with = "actuator_snapshot")]
    actuator: Actuator,
    /// Motor-strength scale per joint (Table I).
    motor_strength: [f32; NUM_JOINTS],
    trunk: RigidBodyHandle,
    nominal: Vec<NominalBody>,
    sensors: SensorHistory,
    /// Σ|τ| per joint and the number of steps summed, since the last `take_mean_abs_torque`.
    abs_tau_sum: [f32; NUM_JOINTS],
    abs_tau_steps: u32,
    joints: [JointInfo; NUM_JOINTS],
    feet: [(ColliderHandle, Vector, f32); NUM_LEGS],
    trunk_colliders: Vec<ColliderHandle>,
    ground: ColliderHandle,
    #[serde(skip)]
    terrain: Terrain,
    q_target: [f32; NUM_JOINTS],
    /// A driver's full per-joint commands (deploy); `None`: the PD on `q_target` (training).
    motor_commands: Option<[MotorGains; NUM_JOINTS]>,
    q_lower: [f32; NUM_JOINTS],
    q_upper: [f32; NUM_JOINTS],
    tau: [f32; NUM_JOINTS],
    push_force_world: Vector,
    push_until_s: f64,
    /// A force (N, world frame) on the trunk's centre of mass at every step until changed,
    /// set by its user each policy step (a training pull): not in snapshots.
    #[serde(skip)]
    steady_force_world: Vector,
    /// The articulated step's state when `sim.engine` is `articulated` (`None`: rapier's
    /// pipeline steps the world). Snapshots carry it after the simulator's own bytes.
    #[serde(skip)]
    articulated: Option<articulated::ArticulatedStep>,
    /// Physics steps since construction; time is steps × dt (no drift from summing).
    steps: u64,
    time_s: f64,
    dt_s: f64,
}

fn v3(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

fn pose_of(o: &robot::Origin) -> Pose {
    let q = o.rotation();
    let r = Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
    Pose::from_parts(v3(o.xyz_m), r)
}

/// Mass properties of a link scaled by `mass_scale` and `inertia_scale`.
fn mass_props(b: &robot::Inertial, mass_scale: f32, inertia_scale: f32) -> MassProperties {
    let i = &b.inertia;
    let m = Matrix::from_cols(
        Vector::new(i[0][0] as f32, i[1][0] as f32, i[2][0] as f32),
        Vector::new(i[0][1] as f32, i[1][1] as f32, i[2][1] as f32),
        Vector::new(i[0][2] as f32, i[1][2] as f32, i[2][2] as f32),
    );
    MassProperties::with_inertia_matrix(
        v3(b.com_m),
        b.mass_kg as f32 * mass_scale,
        m * inertia_scale,
    )
}

fn shape_of(s: &robot::Shape) -> SharedShape {
    match *s {
        robot::Shape::Box { half_extents_m: h } => {
            SharedShape::cuboid(h[0] as f32, h[1] as f32, h[2] as f32)
        }
        robot::Shape::Sphere { radius_m } => SharedShape::ball(radius_m as f32),
        robot::Shape::Capsule { radius_m, length_m } => {
            SharedShape::capsule_z((length_m / 2.0) as f32, radius_m as f32)
        }
        robot::Shape::Cylinder { radius_m, length_m } => {
            // parry cylinders are along y; URDF cylinders along z. Round-edged, not needed:
            // a capsule of the same length is the collision proxy we use.
            SharedShape::capsule_z((length_m / 2.0) as f32, radius_m as f32)
        }
        robot::Shape::ConvexHull { ref hull } => {
            let points: Vec<Vector> = hull.points_m.iter().map(|p| v3(*p)).collect();
            // The hull's own faces: no second quickhull, and what collides is what the
            // loader measured and the viewers draw.
            SharedShape::convex_mesh(points, &hull.faces)
                .expect("the loader's hull is convex with volume (robot::mesh::hull)")
        }
    }
}

/// The articulated step for a robot built by [`Sim::new`]: every robot collider paired with
/// the ground, in the order they were inserted (trunk, then each leg's feet and links).
fn articulated_step(
    world: &PhysicsWorld,
    ground: ColliderHandle,
    any_joint: &JointInfo,
    trunk_colliders: &[ColliderHandle],
    feet: &[(ColliderHandle, Vector, f32)],
    leg_colliders: &[ColliderHandle],
) -> articulated::ArticulatedStep {
    let mut handles: Vec<ColliderHandle> = trunk_colliders.to_vec();
    handles.extend(feet.iter().map(|f| f.0));
    handles.extend_from_slice(leg_colliders);
    handles.sort_by_key(|h| h.into_raw_parts());
    let pairs = handles
        .into_iter()
        .map(|h| {
            let body = world.colliders[h]
                .parent()
                .expect("a robot collider has a body");
            let link = world
                .multibody_joints
                .rigid_body_link(body)
                .expect("every robot body is a multibody link");
            articulated::contacts::GroundPair::new(h, body, link.id)
        })
        .collect();
    articulated::ArticulatedStep::new(
        articulated::contacts::GroundContacts::new(ground, pairs),
        any_joint.handle,
    )
}

impl Sim {
    /// Builds the robot standing in pose `q_ref` with its feet on `terrain` near the origin.
    /// The robot of `model` in a world of its own on `terrain`, at rest at q_ref.
    pub fn new(model: &RobotModel, cfg: &SimConfig, terrain: Terrain) -> Sim {
        let mut b = Builder::new(cfg);
        let ground_body = b.world.bodies.insert(RigidBodyBuilder::fixed());
        let ground = b.world.colliders.insert_with_parent(
            terrain
                .collider()
                .friction(b.friction)
                .collision_groups(b.ground_groups),
            ground_body,
            &mut b.world.bodies,
        );
        let trunk = b.body(&model.trunk);
        if cfg.fix_base {
            b.world.bodies[trunk].set_body_type(RigidBodyType::Fixed, true);
        }
        let trunk_colliders: Vec<ColliderHandle> = model
            .trunk
            .colliders
            .iter()
            .map(|c| b.attach(c, trunk))
            .collect();
        let legs = b.legs(model, trunk);
        let Builder { world, nominal, .. } = b;
        let articulated = (cfg.engine == Engine::Articulated).then(|| {
            articulated_step(
                &world,
                ground,
                &legs.joints[0],
                &trunk_colliders,
                &legs.feet,
                &legs.leg_colliders,
            )
        });
        let mut sim = Sim {
            world,
            articulated,
            actuator: Actuator::from_config(cfg),
            motor_strength: [1.0; NUM_JOINTS],
            trunk,
            nominal,
            sensors: SensorHistory::new(((cfg.sensor_history_s / cfg.dt_s).ceil() as usize).max(1)),
            abs_tau_sum: [0.0; NUM_JOINTS],
            abs_tau_steps: 0,
            joints: legs.joints.try_into().expect("12 joints"),
            feet: legs.feet.try_into().expect("4 feet"),
            trunk_colliders,
            ground,
            terrain,
            q_target: [0.0; NUM_JOINTS],
            motor_commands: None,
            q_lower: legs.q_lower,
            q_upper: legs.q_upper,
            tau: [0.0; NUM_JOINTS],
            push_force_world: Vector::ZERO,
            steady_force_world: Vector::ZERO,
            push_until_s: 0.0,
            steps: 0,
            time_s: 0.0,
            dt_s: cfg.dt_s,
        };
        sim.set_armature(
            &robot::dynamics::armature_per_joint(&cfg.armature_kgm2).map(|a| a as f32),
        );
        let q = model.q_ref_rad().map(|v| v as f32);
        sim.reset(Vector::ZERO, 0.0, &q, 0.0);
        sim.order_articulated_pairs();
        sim
    }

    /// The articulated step solves the pairs in the order rapier's pipeline does: the
    /// order its broad phase found them in (its contact graph's), which the reset's
    /// refresh step has just established and which stays fixed (every robot collider
    /// overlaps the ground's bounding box for good).
    fn order_articulated_pairs(&mut self) {
        let Some(a) = &mut self.articulated else {
            return;
        };
        let ground = self.ground;
        let order: Vec<ColliderHandle> = self
            .world
            .narrow_phase
            .contact_pairs()
            .map(|p| {
                if p.collider1 == ground {
                    p.collider2
                } else {
                    p.collider1
                }
            })
            .collect();
        a.contacts.order_pairs_as(&order);
    }

    /// Places the robot at horizontal position `xy` (z ignored), heading `yaw_rad`, joints at
    /// `q`, at rest, with its lowest foot `clearance_m` above the terrain; targets ← `q`.
    pub fn reset(&mut self, xy: Vector, yaw_rad: f32, q: &[f32; NUM_JOINTS], clearance_m: f32) {
        let rot = Rotation::from_rotation_z(yaw_rad);
        let mut base = Pose::from_parts(Vector::new(xy.x, xy.y, 0.0), rot);
        // Feet relative to the base at z = 0, then lift so the lowest one clears the ground.
        let poses = self.forward_kinematics(&base, q);
        let mut lift = f32::MIN;
        for (l, &(_, center, radius)) in self.feet.iter().enumerate() {
            let p = poses[l * JOINTS_PER_LEG + JOINTS_PER_LEG - 1].transform_point(center);
            lift = lift.max(self.terrain.height_at(p.x, p.y) - (p.z - radius));
        }
        base.translation.z = lift + clearance_m;
        let poses = self.forward_kinematics(&base, q);
        let bodies = &mut self.world.bodies;
        let mut place = |h: RigidBodyHandle, p: Pose| {
            let b = &mut bodies[h];
            b.set_position(p, true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(Vector::ZERO, true);
            b.reset_forces(true);
            b.reset_torques(true);
        };
        place(self.trunk, base);
        for (j, p) in poses.iter().enumerate() {
            place(self.joints[j].child, *p);
        }
        self.set_multibody_state(q);
        self.q_target = *q;
        self.tau = [0.0; NUM_JOINTS];
        self.abs_tau_sum = [0.0; NUM_JOINTS];
        self.abs_tau_steps = 0;
        self.push_until_s = 0.0;
        self.push_force_world = Vector::ZERO;
        self.steady_force_world = Vector::ZERO;
        // Refresh contacts for the new placement without advancing time.
        let dt = self.world.integration_parameters.dt;
        self.world.integration_parameters.dt = 0.0;
        self.world.step();
        self.world.integration_parameters.dt = dt;
        if let Some(a) = &mut self.articulated {
            a.refresh_contacts(&self.world);
        }
        let frame = self.sensor_frame_now();
        self.sensors.fill(frame);
    }

    /// The robot's multibody with its root pose read from the trunk body (which also
    /// settles the root's degrees of freedom), and the bodies.
    fn multibody_synced(&mut self) -> (&mut Multibody, &mut RigidBodySet) {
        let world = &mut self.world;
        let (mb, _) = world
            .multibody_joints
            .get_mut_internal(self.joints[0].handle)
            .expect("the robot's multibody");
        mb.forward_kinematics(&world.bodies, true);
        (mb, &mut world.bodies)
    }

    /// Sets the multibody's joint coordinates to `q` and all its generalised velocities to
    /// zero, its root pose from the trunk body, and the links' bodies from both.
    fn set_multibody_state(&mut self, q: &[f32; NUM_JOINTS]) {
        let joints = self.joints;
        let (mb, bodies) = self.multibody_synced();
        let mut disp = vec![0.0; mb.ndofs()];
        for (ji, q) in joints.iter().zip(q) {
            let link = mb.link(ji.link_id).expect("a joint's link");
            disp[link.assembly_id()] = q - link.joint().coords()[JOINT_COORD];
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
    }

    /// Sets each joint's armature (reflected rotor inertia, kg·m²) in the multibody, and
    /// removes rapier's default joint damping (0.1 N·m·s/rad on every revolute joint): the
    /// actuator's Kd is the only damping the paper's robot has.
    fn set_armature(&mut self, armature_kgm2: &[f32; NUM_JOINTS]) {
        let joints = self.joints;
        let (mb, _) = self.multibody_synced();
        mb.damping_mut().fill(0.0);
        for (ji, a) in joints.iter().zip(armature_kgm2) {
            let id = mb.link(ji.link_id).expect("a joint's link").assembly_id();
            mb.armature_mut()[id] = *a;
        }
    }

    /// The sensors' view of the current state.
    fn sensor_frame_now(&self) -> SensorFrame {
        let mut f = SensorFrame::default();
        for j in 0..NUM_JOINTS {
            let (q, qd, _) = self.joint_q_qd(j);
            f.q_rad[j] = q;
            f.qd_rad_s[j] = qd;
        }
        self.fill_imu(&mut f);
        f
    }

    fn fill_imu(&self, f: &mut SensorFrame) {
        let (linvel, angvel) = self.trunk_twist();
        let inv = self.world.bodies[self.trunk].rotation().inverse();
        f.base_lin_vel_body = inv * linvel;
        f.base_ang_vel_body = inv * angvel;
        f.gravity_body = inv * Vector::new(0.0, 0.0, -1.0);
    }

    /// The robot's multibody.
    fn multibody(&self) -> &Multibody {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.joints[0].handle)
            .expect("the robot's multibody");
        mb
    }

    /// The trunk's centre-of-mass velocity and angular velocity (world frame), from the
    /// multibody's generalised velocities: rapier writes the links' body velocities at the
    /// start of the next step, so after a step they are one step old.
    fn trunk_twist(&self) -> (Vector, Vector) {
        let mb = self.multibody();
        if mb.root().joint().ndofs() == 0 {
            return (Vector::ZERO, Vector::ZERO);
        }
        let v = mb.generalized_velocity();
        (Vector::new(v[0], v[1], v[2]), Vector::new(v[3], v[4], v[5]))
    }

    /// Velocity (world frame) of the point `p_world` fixed to leg `leg`'s shank: the trunk's
    /// twist plus each joint's rate about its axis through its origin;
    /// `trunk_twist` is [`Sim::trunk_twist`], `qd_rad_s` the joint rates.
    fn shank_point_velocity(
        &self,
        leg: usize,
        p_world: Vector,
        (v_com, w): (Vector, Vector),
        qd_rad_s: &[f32; NUM_JOINTS],
    ) -> Vector {
        let com = self.world.bodies[self.trunk].center_of_mass();
        let mut v = v_com + w.cross(p_world - com);
        let legs = leg * JOINTS_PER_LEG..(leg + 1) * JOINTS_PER_LEG;
        for (ji, qd) in self.joints[legs.clone()].iter().zip(&qd_rad_s[legs]) {
            let child = &self.world.bodies[ji.child];
            let axis = *child.rotation() * ji.axis;
            v += axis.cross(p_world - child.translation()) * qd;
        }
        v
    }

    /// The simulator's complete state as bytes (bincode), terrain excepted.
    pub fn snapshot(&self) -> Vec<u8> {
        let mut bytes = bincode::serialize(self).expect("a simulator serialises");
        if let Some(a) = &self.articulated {
            bincode::serialize_into(&mut bytes, a).expect("the articulated step serialises");
        }
        bytes
    }

    /// The step path that advances this simulator.
    pub fn engine(&self) -> Engine {
        if self.articulated.is_some() {
            Engine::Articulated
        } else {
            Engine::Pipeline
        }
    }

    /// The actuator model the PD torques are limited by.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// Sets the actuator model (after [`Sim::from_snapshot`], whose snapshot holds only kp,
    /// kd and the ab/ad role's limits).
    pub fn set_actuator(&mut self, actuator: Actuator) {
        self.actuator = actuator;
    }

    /// Rebuilds a simulator from [`Sim::snapshot`] bytes and its terrain. The actuator comes
    /// back with kp, kd and the ab/ad role's peak torque and no-load speed only: restore a
    /// per-role or rated-speed motor with [`Sim::set_actuator`] (`VecEnv::restore` does).
    pub fn from_snapshot(bytes: &[u8], terrain: Terrain) -> Result<Sim, String> {
        let mut reader = std::io::Cursor::new(bytes);
        let mut sim: Sim = bincode::deserialize_from(&mut reader).map_err(|e| e.to_string())?;
        if (reader.position() as usize) < bytes.len() {
            let a: articulated::ArticulatedStep =
                bincode::deserialize_from(&mut reader).map_err(|e| e.to_string())?;
            sim.articulated = Some(a);
        }
        sim.terrain = terrain;
        Ok(sim)
    }

    /// Sensor history, newest first through [`SensorHistory::delayed`].
    pub fn sensors(&self) -> &SensorHistory {
        &self.sensors
    }

    /// Scales every body's mass and inertia from its nominal value (Table I); bodies in
    /// the order trunk, then the child body of each joint.
    pub fn set_mass_scales(
        &mut self,
        mass_scale: &[f32; NUM_BODIES],
        inertia_scale: &[f32; NUM_BODIES],
    ) {
        for (k, n) in self.nominal.iter().enumerate() {
            let mp = mass_props(&n.inertial, mass_scale[k], inertia_scale[k]);
            self.world.bodies[n.handle].set_additional_mass_properties(mp, true);
        }
    }

    /// Total mass of the robot as simulated (kg).
    pub fn total_mass_kg(&self) -> f32 {
        self.nominal
            .iter()
            .map(|n| self.world.bodies[n.handle].mass())
            .sum()
    }

    /// Mean |τ| per joint over the physics steps since the last call (N·m), then restarts.
    pub fn take_mean_abs_torque(&mut self) -> [f32; NUM_JOINTS] {
        let n = self.abs_tau_steps.max(1) as f32;
        let mean = self.abs_tau_sum.map(|s| s / n);
        self.abs_tau_sum = [0.0; NUM_JOINTS];
        self.abs_tau_steps = 0;
        mean
    }

    /// World poses of the 12 leg bodies for base pose `base` and joint angles `q`.
    fn forward_kinematics(&self, base: &Pose, q: &[f32; NUM_JOINTS]) -> [Pose; NUM_JOINTS] {
        let mut out = [Pose::IDENTITY; NUM_JOINTS];
        for l in 0..NUM_LEGS {
            let mut pose = *base;
            for k in 0..JOINTS_PER_LEG {
                let j = l * JOINTS_PER_LEG + k;
                let ji = &self.joints[j];
                pose = pose
                    * ji.origin
                    * Pose::from_rotation(Rotation::from_axis_angle(ji.axis, q[j]));
                out[j] = pose;
            }
        }
        out
    }

    /// Sets the PD targets q̂ (rad), clamped to the joint limits.
    pub fn set_q_target(&mut self, q_target: &[f32; NUM_JOINTS]) {
        self.motor_commands = None;
        let limits = self.q_lower.iter().zip(&self.q_upper);
        for ((t, q), (lo, hi)) in self.q_target.iter_mut().zip(q_target).zip(limits) {
            *t = q.clamp(*lo, *hi);
        }
    }

    /// Drives every joint by a motor command (q_des, q̇_des, kp, kd, τ_ff) from now on, as a
    /// hardware motor controller would; [`Sim::set_q_target`] returns to the config's PD.
    pub fn set_motor_commands(&mut self, c: &[MotorGains; NUM_JOINTS]) {
        self.motor_commands = Some(*c);
    }

    pub fn q_target(&self) -> &[f32; NUM_JOINTS] {
        &self.q_target
    }

    /// Joint limits (rad) from the URDF.
    pub fn joint_limits(&self) -> (&[f32; NUM_JOINTS], &[f32; NUM_JOINTS]) {
        (&self.q_lower, &self.q_upper)
    }

    /// Motor-strength scale of every joint (1 = nominal).
    pub fn set_motor_strength(&mut self, s: f32) {
        self.motor_strength = [s; NUM_JOINTS];
    }

    /// Motor-strength scale per joint (Table I randomises each motor).
    pub fn set_motor_strengths(&mut self, s: &[f32; NUM_JOINTS]) {
        self.motor_strength = *s;
    }

    /// Ground friction coefficient (feet and trunk against the terrain).
    pub fn set_friction(&mut self, mu: f32) {
        self.world.colliders[self.ground].set_friction(mu);
        for &(h, _, _) in &self.feet {
            self.world.colliders[h].set_friction(mu);
        }
        for &h in &self.trunk_colliders {
            self.world.colliders[h].set_friction(mu);
        }
    }

    /// Applies `force_world` (N) at the trunk's centre of mass for `duration_s` from now.
    pub fn push(&mut self, force_world: Vector, duration_s: f64) {
        self.push_force_world = force_world;
        self.push_until_s = self.time_s + duration_s;
    }

    /// Applies `force_world` (N) at the trunk's centre of mass at every step from now on,
    /// beside any push, until set again (zero ends it; a reset does too).
    pub fn set_steady_force(&mut self, force_world: Vector) {
        self.steady_force_world = force_world;
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Physics time step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Replaces the terrain used for height queries (after a restore: the colliders in the
    /// snapshot already hold the ground shape).
    pub fn set_terrain(&mut self, terrain: Terrain) {
        self.terrain = terrain;
    }

    /// Joint angle and rate of joint `j` (the multibody's generalised coordinate and
    /// velocity), and its axis in the world frame.
    #[inline]
    fn joint_q_qd(&self, j: usize) -> (f32, f32, Vector) {
        let ji = &self.joints[j];
        let mb = self.multibody();
        let link = mb.link(ji.link_id).expect("a joint's link");
        let q = link.joint().coords()[JOINT_COORD];
        let qd = mb.generalized_velocity()[link.assembly_id()];
        let axis_world = *self.world.bodies[ji.child].rotation() * ji.axis;
        (q, qd, axis_world)
    }

    /// Advances one physics step: PD torques from the current state, push, rapier step.
    pub fn step(&mut self) {
        let mut axes = [Vector::ZERO; NUM_JOINTS];
        let mut frame = SensorFrame::default();
        for (j, axis) in axes.iter_mut().enumerate() {
            let (q, qd, a) = self.joint_q_qd(j);
            frame.q_rad[j] = q;
            frame.qd_rad_s[j] = qd;
            let role = j % JOINTS_PER_LEG;
            self.tau[j] = match &self.motor_commands {
                None => self
                    .actuator
                    .torque(role, self.q_target[j], q, qd, self.motor_strength[j]),
                Some(c) => self
                    .actuator
                    .torque_command(role, &c[j], q, qd, self.motor_strength[j]),
            };
            self.abs_tau_sum[j] += self.tau[j].abs();
            *axis = a;
        }
        self.abs_tau_steps += 1;
        // The sensors sample the state this step starts from.
        self.fill_imu(&mut frame);
        self.sensors.push(frame);
        let bodies = &mut self.world.bodies;
        bodies[self.trunk].reset_torques(false);
        for ji in &self.joints {
            bodies[ji.child].reset_torques(false);
        }
        for (j, ji) in self.joints.iter().enumerate() {
            let t = axes[j] * self.tau[j];
            bodies[ji.child].add_torque(t, false);
            bodies[ji.parent].add_torque(-t, false);
        }
        let trunk = &mut bodies[self.trunk];
        trunk.reset_forces(false);
        if self.time_s < self.push_until_s {
            trunk.add_force(self.push_force_world, false);
        }
        if self.steady_force_world != Vector::ZERO {
            trunk.add_force(self.steady_force_world, false);
        }
        match &mut self.articulated {
            Some(a) => a.step(&mut self.world),
            None => self.world.step(),
        }
        self.steps += 1;
        self.time_s = self.steps as f64 * self.dt_s;
    }

    /// Runs `n` physics steps.
    pub fn step_n(&mut self, n: usize) {
        for _ in 0..n {
            self.step();
        }
    }

    fn touching(&self, collider: ColliderHandle) -> bool {
        if let Some(a) = &self.articulated {
            return a.contacts.touching(collider, CONTACT_DISTANCE_M);
        }
        self.world
            .narrow_phase
            .contact_pair(collider, self.ground)
            .is_some_and(|pair| {
                pair.manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|p| p.dist <= CONTACT_DISTANCE_M))
            })
    }

    /// Reads out the full robot state.
    pub fn state(&self) -> RobotState {
        let b = &self.world.bodies[self.trunk];
        let rot = *b.rotation();
        let inv = rot.inverse();
        let pos = b.translation();
        let (linvel, angvel) = self.trunk_twist();
        let mut s = RobotState {
            time_s: self.time_s,
            base_pos_world_m: pos,
            base_rot_world: rot,
            base_lin_vel_world: linvel,
            base_lin_vel_body: inv * linvel,
            base_ang_vel_world: angvel,
            base_ang_vel_body: inv * angvel,
            gravity_body: inv * Vector::new(0.0, 0.0, -1.0),
            base_height_m: pos.z - self.terrain.height_at(pos.x, pos.y),
            tau_nm: self.tau,
            trunk_contact: self.trunk_colliders.iter().any(|&c| self.touching(c)),
            ..Default::default()
        };
        for j in 0..NUM_JOINTS {
            let (q, qd, _) = self.joint_q_qd(j);
            s.q_rad[j] = q;
            s.qd_rad_s[j] = qd;
        }
        for (l, &(h, center, radius)) in self.feet.iter().enumerate() {
            let shank = &self.world.bodies[self.joints[l * JOINTS_PER_LEG + 2].child];
            let p = shank.position().transform_point(center);
            s.foot_pos_world_m[l] = p;
            s.foot_vel_world[l] = self.shank_point_velocity(l, p, (linvel, angvel), &s.qd_rad_s);
            s.foot_height_m[l] = p.z - radius - self.terrain.height_at(p.x, p.y);
            s.foot_contact[l] = self.touching(h);
        }
        s
    }
}
