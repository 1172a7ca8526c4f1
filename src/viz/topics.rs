//! The robot view's topics, declared once.

use super::{frames, scene};

/// Topics of the robot's view, declared once: (topic, what it holds).
pub const TOPICS: [(&str, &str); 5] = [
    (
        frames::TOPIC,
        "foxglove.FrameTransforms: world → trunk → every link (true), world → trunk_estimated",
    ),
    (
        scene::ROBOT_TOPIC,
        "foxglove.SceneUpdate: the links' collision shapes, locked to their frames",
    ),
    (
        scene::FEET_TOPIC,
        "foxglove.SceneUpdate: the feet, green in contact, grey in the air",
    ),
    (
        scene::TERRAIN_TOPIC,
        "foxglove.SceneUpdate: the ground (a plane, or the hills as a triangle mesh)",
    ),
    (
        scene::VELOCITY_TOPIC,
        "foxglove.SceneUpdate: commanded (blue), true (green), estimated (orange) velocity",
    ),
];
