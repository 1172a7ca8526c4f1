//! The scene a viewer draws (`foxglove.SceneUpdate`): each link's collision shapes in its
//! own frame, the feet coloured by contact, the ground, and the velocity arrows.

use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, TriangleListPrimitive, Vector3,
};
use nalgebra::UnitQuaternion;

use super::frames::{WORLD_FRAME, stamp};
use crate::robot::{Body, Foot, LEG_NAMES, Origin, RobotModel, Shape};
use crate::sim::Terrain;

pub const ROBOT_TOPIC: &str = "/scene/robot";
pub const FEET_TOPIC: &str = "/scene/feet";
pub const TERRAIN_TOPIC: &str = "/scene/terrain";
pub const VELOCITY_TOPIC: &str = "/scene/velocity";

/// Half the side of the square of hills sent to the viewer around the start (m): an
/// episode at 2 m/s for 10 s stays inside it; the whole grid would be megabytes.
pub const TERRAIN_WINDOW_M: f32 = 12.0;
/// Side of the plane drawn for flat ground (m).
const FLAT_SIDE_M: f64 = 2.0 * TERRAIN_WINDOW_M as f64;
/// Thickness of that plane (m); its top face is the ground (z = 0).
const FLAT_THICKNESS_M: f64 = 0.01;
/// Arrow length per m/s of velocity (m).
const ARROW_M_PER_MPS: f64 = 0.4;
/// Arrows start this far above the trunk frame's origin (m).
const ARROW_HEIGHT_M: f64 = 0.15;
/// Shaft diameter of the arrows (m); heads are twice as wide.
const ARROW_SHAFT_M: f64 = 0.015;
/// Below this speed (m/s) no arrow is drawn.
const ARROW_MIN_MPS: f64 = 1e-3;

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}
pub const TRUNK: Color = rgba(0.25, 0.35, 0.55, 1.0);
pub const LINK: Color = rgba(0.7, 0.7, 0.72, 1.0);
pub const FOOT_CONTACT: Color = rgba(0.1, 0.8, 0.2, 1.0);
pub const FOOT_AIR: Color = rgba(0.45, 0.45, 0.45, 1.0);
pub const GROUND: Color = rgba(0.55, 0.5, 0.42, 1.0);
pub const COMMAND: Color = rgba(0.15, 0.45, 0.95, 1.0);
pub const TRUE_VELOCITY: Color = rgba(0.1, 0.75, 0.25, 1.0);
pub const ESTIMATED_VELOCITY: Color = rgba(0.95, 0.55, 0.1, 1.0);

fn v3(p: [f64; 3]) -> Vector3 {
    Vector3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn quat(r: UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: r.i,
        y: r.j,
        z: r.k,
        w: r.w,
    }
}

fn pose_at(p: [f64; 3], r: UnitQuaternion<f64>) -> Option<Pose> {
    Some(Pose {
        position: Some(v3(p)),
        orientation: Some(quat(r)),
    })
}

fn pose(o: &Origin) -> Option<Pose> {
    pose_at(o.xyz_m, o.rotation())
}

/// A pose `dz` along the shape frame's z axis from `o` (a capsule's end caps).
fn offset_z(o: &Origin, dz: f64) -> Option<Pose> {
    let r = o.rotation();
    let p = nalgebra::Vector3::from(o.xyz_m) + r * nalgebra::Vector3::new(0.0, 0.0, dz);
    pose_at(p.into(), r)
}

fn sphere(pose: Option<Pose>, radius_m: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose,
        size: Some(v3([2.0 * radius_m; 3])),
        color: Some(color),
    }
}

/// Whether a collider is the leg's foot sphere (drawn apart, coloured by contact).
pub fn is_foot(shape: &Shape, origin: &Origin, foot: Option<&Foot>) -> bool {
    match (shape, foot) {
        (Shape::Sphere { radius_m }, Some(f)) => {
            *radius_m == f.radius_m && origin.xyz_m == f.center_in_shank_m
        }
        _ => false,
    }
}

/// A body's collision shapes (all but its foot, drawn by [`feet`]) in its link frame.
fn body_entity(t_s: f64, body: &Body, foot: Option<&Foot>, color: Color) -> SceneEntity {
    let mut e = SceneEntity {
        timestamp: Some(stamp(t_s)),
        frame_id: body.link.clone(),
        id: format!("link/{}", body.link),
        frame_locked: true,
        ..Default::default()
    };
    for c in &body.colliders {
        let o = &c.origin;
        match c.shape {
            _ if is_foot(&c.shape, o, foot) => {}
            Shape::Box { half_extents_m: h } => e.cubes.push(CubePrimitive {
                pose: pose(o),
                size: Some(v3(h.map(|v| 2.0 * v))),
                color: Some(color),
            }),
            Shape::Sphere { radius_m } => e.spheres.push(sphere(pose(o), radius_m, color)),
            Shape::Cylinder { radius_m, length_m } => e.cylinders.push(CylinderPrimitive {
                pose: pose(o),
                size: Some(v3([2.0 * radius_m, 2.0 * radius_m, length_m])),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(color),
            }),
            Shape::Capsule { radius_m, length_m } => {
                e.cylinders.push(CylinderPrimitive {
                    pose: pose(o),
                    size: Some(v3([2.0 * radius_m, 2.0 * radius_m, length_m])),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: Some(color),
                });
                for end in [-0.5, 0.5] {
                    e.spheres
                        .push(sphere(offset_z(o, end * length_m), radius_m, color));
                }
            }
            Shape::ConvexHull { ref hull } => e.triangles.push(TriangleListPrimitive {
                pose: pose(o),
                points: hull
                    .points_m
                    .iter()
                    .map(|p| Point3 {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                    })
                    .collect(),
                color: Some(color),
                colors: vec![],
                indices: hull.faces.iter().flatten().copied().collect(),
            }),
        }
    }
    e
}

/// Every link's shapes, each entity locked to its link's frame.
pub fn robot(model: &RobotModel, t_s: f64) -> SceneUpdate {
    let mut entities = vec![body_entity(t_s, &model.trunk, None, TRUNK)];
    for leg in &model.legs {
        for (k, body) in leg.bodies.iter().enumerate() {
            let foot = (k + 1 == leg.bodies.len()).then_some(&leg.foot);
            entities.push(body_entity(t_s, body, foot, LINK));
        }
    }
    SceneUpdate {
        deletions: vec![],
        entities,
    }
}

/// The four feet in their shank frames, green when in contact with the ground.
pub fn feet(model: &RobotModel, t_s: f64, contact: [bool; crate::robot::NUM_LEGS]) -> SceneUpdate {
    let entities = model
        .legs
        .iter()
        .zip(LEG_NAMES)
        .zip(contact)
        .map(|((leg, name), down)| {
            let shank = leg.bodies.last().expect("three bodies a leg");
            let color = if down { FOOT_CONTACT } else { FOOT_AIR };
            let p = leg.foot.center_in_shank_m;
            SceneEntity {
                timestamp: Some(stamp(t_s)),
                frame_id: shank.link.clone(),
                id: format!("foot/{name}"),
                frame_locked: true,
                spheres: vec![sphere(
                    pose_at(p, UnitQuaternion::identity()),
                    leg.foot.radius_m,
                    color,
                )],
                ..Default::default()
            }
        })
        .collect();
    SceneUpdate {
        deletions: vec![],
        entities,
    }
}

/// The ground in the world frame: a plane for flat ground, the hills' triangles within
/// [`TERRAIN_WINDOW_M`] of `around_xy_m` (the surface the robot collides with).
pub fn terrain(terrain: &Terrain, around_xy_m: [f32; 2], t_s: f64) -> SceneUpdate {
    let mut e = SceneEntity {
        timestamp: Some(stamp(t_s)),
        frame_id: WORLD_FRAME.into(),
        id: "terrain".into(),
        frame_locked: true,
        ..Default::default()
    };
    match terrain {
        Terrain::Flat => e.cubes.push(CubePrimitive {
            pose: pose_at(
                [
                    around_xy_m[0] as f64,
                    around_xy_m[1] as f64,
                    -FLAT_THICKNESS_M / 2.0,
                ],
                UnitQuaternion::identity(),
            ),
            size: Some(v3([FLAT_SIDE_M, FLAT_SIDE_M, FLAT_THICKNESS_M])),
            color: Some(GROUND),
        }),
        Terrain::Hills(grid) => {
            let (points, indices) =
                grid.mesh_around(around_xy_m[0], around_xy_m[1], TERRAIN_WINDOW_M);
            e.triangles.push(TriangleListPrimitive {
                pose: pose_at([0.0; 3], UnitQuaternion::identity()),
                points: points
                    .iter()
                    .map(|p| Point3 {
                        x: p[0] as f64,
                        y: p[1] as f64,
                        z: p[2] as f64,
                    })
                    .collect(),
                color: Some(GROUND),
                colors: vec![],
                indices,
            });
        }
    }
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

/// Horizontal velocities in the body frame (vx, vy in m/s) to draw as arrows.
#[derive(Clone, Copy, Debug)]
pub struct Arrows {
    pub command: [f64; 2],
    pub truth: Option<[f64; 2]>,
    pub estimated: Option<[f64; 2]>,
}

fn arrow(v: [f64; 2], color: Color) -> Option<ArrowPrimitive> {
    let speed = v[0].hypot(v[1]);
    (speed > ARROW_MIN_MPS).then(|| {
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, v[1].atan2(v[0]));
        let length = speed * ARROW_M_PER_MPS;
        ArrowPrimitive {
            pose: pose_at([0.0, 0.0, ARROW_HEIGHT_M], yaw),
            shaft_length: 0.75 * length,
            shaft_diameter: ARROW_SHAFT_M,
            head_length: 0.25 * length,
            head_diameter: 2.0 * ARROW_SHAFT_M,
            color: Some(color),
        }
    })
}

/// The commanded, true and estimated velocity as arrows above the trunk, in its frame.
pub fn velocity(model: &RobotModel, t_s: f64, a: &Arrows) -> SceneUpdate {
    let arrows = [
        Some((a.command, COMMAND)),
        a.truth.map(|v| (v, TRUE_VELOCITY)),
        a.estimated.map(|v| (v, ESTIMATED_VELOCITY)),
    ]
    .into_iter()
    .flatten()
    .filter_map(|(v, c)| arrow(v, c))
    .collect();
    SceneUpdate {
        deletions: vec![],
        entities: vec![SceneEntity {
            timestamp: Some(stamp(t_s)),
            frame_id: model.trunk.link.clone(),
            id: "velocity".into(),
            frame_locked: true,
            arrows,
            ..Default::default()
        }],
    }
}
